//! @file recall.hpp
//! @brief The recall of `fig:Stage1_Ensemble_Recall` as the paper measures it, for learned world
//! models on scenes they never trained on.
//!
//! At every synchronisation state of an episode (before the method decides) the ideal
//! sequential rule runs for R rounds with the simulator's exact evaluator against the hover base
//! (diagnostics/recall.hpp): each round, the globally counterfactual-best (UAV, trajectory) of the
//! UAVs not yet committed is committed, and the learned model ranks every active UAV's feasible
//! set under the same committed context, on board (OnboardEnvironment, LearnedWorldModel). A round
//! is a hit at K_c when the union of the UAVs' local Top-K_c holds the ideal action, i.e. when the
//! ideal trajectory ranks among its own UAV's K_c best (`local_rank < K_c`); "after reductions" a
//! round is a hit when the ideal action is among the K_c best of all active UAVs' candidates
//! (`global_rank < K_c`), what the subgraph reductions and a relay that spans the swarm keep.
//! One RecallRecord per (state, round, model); recall at any K_c follows from the ranks.
//!
//! Intervals: rounds of one scene are not independent (same geometry, consecutive states), so
//! the 95 % interval is a percentile bootstrap over scenes (resampled with replacement, seeded).
#ifndef WONDER_TRAINING_RECALL_HPP
#define WONDER_TRAINING_RECALL_HPP

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <wonder/core/plan.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/diagnostics/recall.hpp>
#include <wonder/harness/deployable_method.hpp>
#include <wonder/nn/jepa.hpp>
#include <wonder/onboard/onboard_environment.hpp>
#include <wonder/onboard/world_model.hpp>
#include <wonder/swarm/episode.hpp>
#include <wonder/swarm/methods.hpp>
#include <wonder/swarm/radio_environment.hpp>

namespace wonder::training {

//! One round of the ideal sequence as one model ranked it.
struct RecallRecord {
    std::string split;
    std::uint64_t scene_seed = 0;
    std::uint64_t episode_seed = 0;
    std::size_t model = 0;  //!< index into the models measured
    std::size_t state = 0;  //!< synchronisation state of the episode, from 0
    std::size_t round = 0;  //!< r, from 0
    std::size_t local_rank = 0;
    std::size_t global_rank = 0;
    std::size_t active = 0;
};

//! Runs `method` for one episode and, at each of its first `states` synchronisation states,
//! the recall of every model (file comment). Appends the records.
inline void measure_recall(swarm::RadioEnvironment& env,
                           swarm::Method& method,
                           const swarm::EpisodeConfig& config,
                           std::span<const nn::JepaWorldModel* const> models,
                           std::size_t rounds,
                           std::size_t states,
                           const std::string& split,
                           std::uint64_t scene_seed,
                           std::vector<RecallRecord>& out) {
    const auto map = harness::static_map_of(env);
    std::vector<onboard::LearnedWorldModel> learned;
    learned.reserve(models.size());
    for (const nn::JepaWorldModel* m : models) {
        learned.emplace_back(*m);
    }
    std::size_t state = 0;
    diagnostics::RecallOptions options;
    options.rounds = rounds;
    options.k_c = 1;
    (void)swarm::run_episode(
        env, method, config, "recall", [&](const swarm::StepRecord& s, std::size_t) {
            if (!s.sync || state >= states || s.step >= config.warmup_steps + config.method_steps) {
                return;
            }
            const onboard::OnboardEnvironment onboard = harness::onboard_view_of(env, *map);
            const JointPlan base(env.agent_count());
            for (std::size_t m = 0; m < learned.size(); ++m) {
                const diagnostics::RecallResult r =
                    diagnostics::top_k_recall(onboard, env, learned[m], base, options);
                for (const auto& round : r.rounds) {
                    out.push_back({split, scene_seed, config.seed, m, state, round.round,
                                   round.local_rank, round.global_rank, round.active});
                }
            }
            ++state;
        });
}

//! Recall at one K_c with its scene-bootstrap interval.
struct RecallEstimate {
    std::size_t rounds = 0;
    double recall = 0.0;
    double lo = 0.0;  //!< 95 % percentile-bootstrap bounds over scenes
    double hi = 0.0;
};

//! The recall of `model` at K_c over the records of `split`, local (union of local Top-K_c) or
//! after reductions (global rank), with a bootstrap over scenes of `resamples` draws.
[[nodiscard]] inline RecallEstimate recall_estimate(std::span<const RecallRecord> records,
                                                    const std::string& split,
                                                    std::size_t model,
                                                    std::size_t k_c,
                                                    bool after_reductions,
                                                    std::uint64_t seed = 0,
                                                    std::size_t resamples = 1000) {
    std::map<std::uint64_t, std::array<std::size_t, 2>> by_scene;  // hits, rounds
    for (const RecallRecord& r : records) {
        if (r.split != split || r.model != model) {
            continue;
        }
        const std::size_t rank = after_reductions ? r.global_rank : r.local_rank;
        auto& s = by_scene[r.scene_seed];
        s[0] += rank < k_c ? 1 : 0;
        s[1] += 1;
    }
    RecallEstimate e;
    std::size_t hits = 0;
    std::vector<std::array<std::size_t, 2>> scenes;
    for (const auto& [seed_, s] : by_scene) {
        hits += s[0];
        e.rounds += s[1];
        scenes.push_back(s);
    }
    if (e.rounds == 0) {
        return e;
    }
    e.recall = static_cast<double>(hits) / static_cast<double>(e.rounds);
    Rng rng(seed);
    std::vector<double> draws;
    draws.reserve(resamples);
    for (std::size_t b = 0; b < resamples; ++b) {
        std::size_t h = 0;
        std::size_t n = 0;
        for (std::size_t k = 0; k < scenes.size(); ++k) {
            const auto& s = scenes[rng.below(scenes.size())];
            h += s[0];
            n += s[1];
        }
        draws.push_back(n == 0 ? 0.0 : static_cast<double>(h) / static_cast<double>(n));
    }
    std::sort(draws.begin(), draws.end());
    e.lo = draws[static_cast<std::size_t>(0.025 * static_cast<double>(resamples - 1))];
    e.hi = draws[static_cast<std::size_t>(0.975 * static_cast<double>(resamples - 1))];
    return e;
}

}  // namespace wonder::training

#endif  // WONDER_TRAINING_RECALL_HPP
