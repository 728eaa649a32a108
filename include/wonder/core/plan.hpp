//! @file plan.hpp
//! @brief A joint plan: for every agent either a chosen candidate or "keep the base plan".
//!
//! Plans name candidates by index into each agent's feasible set, so a PlanEvaluator can look
//! the trajectories up and plans stay cheap to copy. `base ⊕ (i, τ)` of the paper is
//! `plan.with(i, k)`.
#ifndef WONDER_CORE_PLAN_HPP
#define WONDER_CORE_PLAN_HPP

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <wonder/config.hpp>
#include <wonder/core/ids.hpp>

namespace wonder {

//! Per-agent choice of candidate; an agent without a choice follows the base plan.
class JointPlan {
public:
    JointPlan() = default;
    //! A plan in which every one of `agent_count` agents follows the base plan.
    explicit JointPlan(std::size_t agent_count) : choice_(agent_count, none) {}

    [[nodiscard]] std::size_t agent_count() const noexcept { return choice_.size(); }

    //! Every one of `agent_count` agents back to the base plan, keeping storage.
    void reset_all(std::size_t agent_count) { choice_.assign(agent_count, none); }

    [[nodiscard]] bool has_choice(AgentId agent) const noexcept {
        return choice_[agent.index()] != none;
    }

    //! The chosen candidate, or nullopt when the agent follows the base plan.
    [[nodiscard]] std::optional<CandidateIndex> choice(AgentId agent) const noexcept {
        const std::int64_t value = choice_[agent.index()];
        if (value == none) {
            return std::nullopt;
        }
        return CandidateIndex{static_cast<CandidateIndex::rep_type>(value)};
    }

    void assign(AgentId agent, CandidateIndex candidate) {
        WONDER_ASSERT(agent.index() < choice_.size(), "agent outside the plan");
        choice_[agent.index()] = candidate.value();
    }

    void reset(AgentId agent) { choice_[agent.index()] = none; }

    //! This plan with one agent's choice replaced: the paper's `plan ⊕ (i, τ)`.
    [[nodiscard]] JointPlan with(AgentId agent, CandidateIndex candidate) const {
        JointPlan copy = *this;
        copy.assign(agent, candidate);
        return copy;
    }

    friend bool operator==(const JointPlan&, const JointPlan&) = default;

private:
    static constexpr std::int64_t none = -1;
    std::vector<std::int64_t> choice_;
};

//! What a PlanEvaluator says of a plan: its metric vector, balanced score and connectivity.
struct PlanValue {
    double score = 0.0;           ///< the balanced score J
    double connectivity = 1.0;    ///< C in [0, 1]; 1 when every agent reaches a root
    std::vector<double> metrics;  ///< the metric vector the score is built from (may be empty)
};

}  // namespace wonder

#endif  // WONDER_CORE_PLAN_HPP
