//! @file recall.hpp
//! @brief Recall of retained Top-K pools (`fig:Stage1_Ensemble_Recall`), the empirical side of
//! `ass:proposal`: along the ideal sequential rule, does the union of the agents' local Top-K_c
//! under a WorldModel contain the round's counterfactual-best (agent, candidate)?
//!
//! The ideal sequence is the one of sequential.hpp, run with the exact PlanEvaluator. At every
//! round each uncommitted agent ranks its feasible set with the world model under the same
//! committed context; ranks use core/ordering.hpp (score descending, then lower candidate index
//! inside an agent, then lower agent id across agents). The union of local Top-K_c holds the
//! ideal action exactly when the ideal candidate ranks among the top K_c of its own agent, so
//! each round records that local rank, and recall at any K follows from the ranks. The global
//! rank (among every active agent's candidates) is recorded too: it is what the pool after full
//! relay, the Top-K_c of the union, retains.
//!
//! The world model's scores must be taken against the same base plan as the evaluator's (an
//! OracleModel built on the same evaluator and base has recall 1 at every K_c ≥ 1, up to float
//! ties).
#ifndef WONDER_DIAGNOSTICS_RECALL_HPP
#define WONDER_DIAGNOSTICS_RECALL_HPP

#include <cstddef>
#include <cstdint>
#include <optional>
#include <ranges>
#include <span>
#include <vector>

#include <wonder/concepts/environment.hpp>
#include <wonder/concepts/plan_evaluator.hpp>
#include <wonder/concepts/world_model.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/core/ordering.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/diagnostics/counterfactual.hpp>
#include <wonder/diagnostics/sequential.hpp>
#include <wonder/error.hpp>

namespace wonder::diagnostics {

//! Options of the recall diagnostic.
struct RecallOptions {
    std::size_t rounds = 3;  ///< R: rounds of the ideal sequence to examine
    std::size_t k_c = 3;     ///< K_c of the local Top-K whose union is tested (>= 1)
    //! Width of Δμ̂ handed to the model's CandidateScores; nullopt = the model's latent_dim().
    std::optional<std::size_t> metric_dim;
    //! Subgraph of every agent for its AgentView; empty = SubgraphId{0} for all (world models
    //! that ignore the subgraph see no difference).
    std::vector<SubgraphId> subgraph_of;
};

//! One round of the ideal sequence as the world model saw it.
struct RecallRound {
    std::size_t round = 0;        ///< r, from 0
    CounterfactualChoice ideal;   ///< the counterfactual-best (agent, candidate) of round r
    std::size_t local_rank = 0;   ///< 0-based rank of ideal.candidate in its agent's ranking
    std::size_t global_rank = 0;  ///< 0-based rank of ideal among all active agents' candidates
    std::size_t active = 0;       ///< uncommitted agents with a non-empty feasible set
    bool hit = false;             ///< local_rank < K_c: the union of local Top-K_c holds ideal
};

//! Recall along one instance's ideal sequence.
struct RecallResult {
    std::size_t k_c = 0;
    std::vector<RecallRound> rounds;  ///< rounds that had an ideal action (at most R)

    [[nodiscard]] std::size_t hits() const noexcept {
        std::size_t count = 0;
        for (const RecallRound& round : rounds) {
            count += round.hit ? 1 : 0;
        }
        return count;
    }
    //! Share of rounds whose union of local Top-K_c held the ideal action; nullopt if no round.
    [[nodiscard]] std::optional<double> recall() const noexcept { return recall_at(k_c); }
    //! The same for any K ≥ 1, from the recorded ranks.
    [[nodiscard]] std::optional<double> recall_at(std::size_t k) const noexcept {
        if (rounds.empty()) {
            return std::nullopt;
        }
        std::size_t count = 0;
        for (const RecallRound& round : rounds) {
            count += round.local_rank < k ? 1 : 0;
        }
        return static_cast<double>(count) / static_cast<double>(rounds.size());
    }
};

//! Runs the ideal sequential rule for `options.rounds` rounds from `base` with the exact
//! `evaluator`, and at each round ranks every active agent's feasible set with `model` under
//! the committed context (Commit records carry the committed trajectories, round from 1 and the
//! exact gain as score). Throws wonder::Error on K_c = 0, a subgraph list of the wrong size, or
//! a NaN score from the model.
template <Environment E, PlanEvaluator V, class M>
requires WorldModel<M, E>
[[nodiscard]] RecallResult top_k_recall(const E& env,
                                        V& evaluator,
                                        const M& model,
                                        const JointPlan& base,
                                        const RecallOptions& options = {}) {
    if (options.k_c == 0) {
        wonder::detail::fail(ErrorCode::invalid_argument, "top_k_recall: k_c must be >= 1");
    }
    const std::size_t n = env.agent_count();
    if (!options.subgraph_of.empty() && options.subgraph_of.size() != n) {
        wonder::detail::fail(ErrorCode::invalid_argument, "top_k_recall: subgraph_of has ",
                             options.subgraph_of.size(), " entries for ", n, " agents");
    }
    using T = trajectory_t<E>;
    const std::size_t latent_dim = model.latent_dim();
    const std::size_t metric_dim = options.metric_dim.value_or(latent_dim);

    RecallResult result;
    result.k_c = options.k_c;
    JointPlan context_plan = base;
    std::vector<Commit<T>> context;
    std::vector<bool> committed(n, false);
    CandidateScores scores;
    std::vector<std::size_t> order;

    for (std::size_t r = 0; r < options.rounds; ++r) {
        std::vector<AgentId> remaining;
        for (std::size_t i = 0; i < n; ++i) {
            if (!committed[i]) {
                remaining.push_back(agent_at(i));
            }
        }
        const CounterfactualSet set = counterfactual_best(env, evaluator, context_plan, remaining);
        const auto ideal = ideal_commit(set);
        if (!ideal) {
            break;
        }
        RecallRound round;
        round.round = r;
        round.ideal = *ideal;

        // The model's score of the ideal action, and how many candidates of any active agent
        // rank before it in the one total order.
        float ideal_score = 0.0F;
        std::vector<std::vector<float>> all_scores(n);
        for (const AgentId agent : remaining) {
            const auto& candidates = env.candidates(agent);
            const std::size_t count = std::ranges::size(candidates);
            if (count == 0) {
                continue;
            }
            ++round.active;
            const auto& neighbours = env.neighbours(agent);
            AgentView<E> view{
                agent,
                options.subgraph_of.empty() ? SubgraphId{0} : options.subgraph_of[agent.index()],
                std::span<const T>(std::ranges::data(candidates), count),
                std::span<const AgentId>(std::ranges::data(neighbours),
                                         std::ranges::size(neighbours)),
                {}};
            if constexpr (ObservingEnvironment<E>) {
                view.observation = env.observe(agent);
            }
            scores.reset(count, latent_dim, metric_dim);
            model.score(view, std::span<const Commit<T>>(context), scores);
            scores.check(agent);
            all_scores[agent.index()] = scores.scores();
            if (agent == ideal->agent) {
                top_k_indices(scores.scores(), count, order);
                round.local_rank = count;  // an excluded ideal ranks after every candidate
                for (std::size_t pos = 0; pos < order.size(); ++pos) {
                    if (order[pos] == ideal->candidate.index()) {
                        round.local_rank = pos;
                    }
                }
                ideal_score = scores.score(ideal->candidate.index());
            }
        }
        const ProposalKey ideal_key{ideal->agent, ideal->candidate};
        for (const AgentId agent : remaining) {
            const auto& agent_scores = all_scores[agent.index()];
            for (std::size_t k = 0; k < agent_scores.size(); ++k) {
                const ProposalKey key{agent, CandidateIndex{static_cast<std::uint32_t>(k)}};
                if (ranks_before(agent_scores[k], key, ideal_score, ideal_key)) {
                    ++round.global_rank;
                }
            }
        }
        round.hit = round.local_rank < options.k_c;
        result.rounds.push_back(round);

        const auto& candidates = env.candidates(ideal->agent);
        context.push_back(Commit<T>{
            ideal->agent, ideal->candidate, std::ranges::data(candidates)[ideal->candidate.index()],
            static_cast<std::uint32_t>(r + 1), static_cast<float>(ideal->gain)});
        context_plan.assign(ideal->agent, ideal->candidate);
        committed[ideal->agent.index()] = true;
    }
    return result;
}

//! Pools recall over many instances: hits and rounds add up (`fig:Stage1_Ensemble_Recall`
//! reports the share over all examined rounds).
struct RecallTally {
    std::size_t hits = 0;
    std::size_t rounds = 0;

    void add(const RecallResult& result) {
        hits += result.hits();
        rounds += result.rounds.size();
    }
    //! hits / rounds; nullopt before any round.
    [[nodiscard]] std::optional<double> recall() const noexcept {
        if (rounds == 0) {
            return std::nullopt;
        }
        return static_cast<double>(hits) / static_cast<double>(rounds);
    }
};

}  // namespace wonder::diagnostics

#endif  // WONDER_DIAGNOSTICS_RECALL_HPP
