//! @file parallel_planner.hpp
//! @brief ParallelPlanner: the deployable counterpart of the oracle `stacca` method
//! (`sinha2025stacca`, issue 13): every UAV takes its best H-step trajectory by its world model
//! against the hover base (no commits known: the others are assumed to hover), and all the
//! choices are applied together. No negotiation and no messages: each UAV decides from its own
//! view, so nothing accounts for what the others' moves do to its gain (the composition gap of
//! `eq:ParallelGain`), and no link guard (as the oracle `stacca`, which loses connectivity in
//! some episodes; docs/experiments.md).
//!
//! Like OnboardPlanner it sees only the OnboardEnvironment: no radio field, no evaluator.
#ifndef WONDER_ONBOARD_PARALLEL_PLANNER_HPP
#define WONDER_ONBOARD_PARALLEL_PLANNER_HPP

#include <cstddef>
#include <cstdint>
#include <vector>

#include <wonder/concepts/world_model.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/core/ordering.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/onboard/onboard_environment.hpp>
#include <wonder/onboard/planner.hpp>

namespace wonder::onboard {

//! Each UAV's best candidate under the empty context, all at once (file comment). One planner
//! serves one thread.
template <class Model>
requires WorldModel<Model, OnboardEnvironment>
class ParallelPlanner {
public:
    explicit ParallelPlanner(const Model& model) : model_(&model) {}

    //! The joint plan of the swarm at its current state. `seed` is unused (the choice is
    //! deterministic); it keeps the planners' interface.
    [[nodiscard]] OnboardPlan plan(const OnboardEnvironment& env, std::uint64_t /*seed*/) {
        OnboardPlan out;
        out.plan = JointPlan(env.agent_count());
        for (std::size_t i = 0; i < env.agent_count(); ++i) {
            const AgentId agent = agent_at(i);
            const auto& candidates = env.candidates(agent);
            if (candidates.empty()) {
                continue;
            }
            scores_.reset(candidates.size(), model_->latent_dim(), 0);
            model_->score(agent_view(env, agent), {}, scores_);
            scores_.check(agent);
            top_k_indices(scores_.scores(), 1, ranked_);
            if (ranked_.empty()) {
                continue;  // every candidate excluded: hover (the base)
            }
            const CandidateIndex choice{static_cast<CandidateIndex::rep_type>(ranked_.front())};
            out.plan.assign(agent, choice);
            if (choice != env.hover_candidate(agent)) {
                ++out.fallback_moves;
            }
        }
        return out;
    }

private:
    const Model* model_;
    CandidateScores scores_;
    std::vector<std::size_t> ranked_;
};

}  // namespace wonder::onboard

#endif  // WONDER_ONBOARD_PARALLEL_PLANNER_HPP
