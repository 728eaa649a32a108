//! @file counterfactual.hpp
//! @brief Counterfactual gains Δ^CF, each agent's counterfactual-best trajectory τ_i^CF and the
//! parallel plan of `eq:ParallelGain` (`def:counterfactual_composition_gap`).
//!
//! Everything here is evaluated exactly with a PlanEvaluator: these are the oracle quantities of
//! the paper's Sections III and V, never something a deployed agent could compute.
#ifndef WONDER_DIAGNOSTICS_COUNTERFACTUAL_HPP
#define WONDER_DIAGNOSTICS_COUNTERFACTUAL_HPP

#include <cmath>
#include <cstddef>
#include <optional>
#include <ranges>
#include <span>
#include <vector>

#include <wonder/concepts/environment.hpp>
#include <wonder/concepts/plan_evaluator.hpp>
#include <wonder/config.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/error.hpp>

namespace wonder::detail {

//! Throws when the environment, evaluator and base plan disagree on the swarm.
template <Environment E, PlanEvaluator V>
void check_diagnostic_inputs(const E& env, V& evaluator, const JointPlan& base) {
    const std::size_t n = env.agent_count();
    if (static_cast<std::size_t>(evaluator.agent_count()) != n) {
        fail(ErrorCode::invalid_argument, "diagnostics: the evaluator has ",
             evaluator.agent_count(), " agents but the environment has ", n);
    }
    if (base.agent_count() != n) {
        fail(ErrorCode::invalid_argument, "diagnostics: the base plan covers ", base.agent_count(),
             " agents but the environment has ", n);
    }
    for (std::size_t i = 0; i < n; ++i) {
        const auto choice = base.choice(agent_at(i));
        if (choice && choice->index() >= std::ranges::size(env.candidates(agent_at(i)))) {
            fail(ErrorCode::invalid_argument, "diagnostics: the base plan gives agent ", i,
                 " candidate ", *choice, " outside its feasible set of ",
                 std::ranges::size(env.candidates(agent_at(i))));
        }
    }
}

}  // namespace wonder::detail

namespace wonder::diagnostics {

//! The balanced score J of a plan (`eq:constrained_deployment_problem`), read off the evaluator.
//! Throws wonder::Error (model_error) on a NaN score, which would make every argmax arbitrary.
template <PlanEvaluator V>
[[nodiscard]] double balanced_score(V& evaluator, const JointPlan& plan) {
    const double score = static_cast<PlanValue>(evaluator.evaluate(plan)).score;
    if (std::isnan(score)) {
        wonder::detail::fail(ErrorCode::model_error, "diagnostics: the evaluator returned a NaN ",
                             "balanced score");
    }
    return score;
}

//! Counterfactual gain Δ^CF(τ_{i,k}; base) = J(base ⊕ (i, τ_{i,k})) − J(base)
//! (`def:counterfactual_composition_gap`). `base_score` is J(base), passed in because callers
//! evaluate many candidates against one base.
template <PlanEvaluator V>
[[nodiscard]] double counterfactual_gain(V& evaluator,
                                         const JointPlan& base,
                                         double base_score,
                                         AgentId agent,
                                         CandidateIndex candidate) {
    return balanced_score(evaluator, base.with(agent, candidate)) - base_score;
}

//! Δ^CF(τ_{i,k}; base), evaluating J(base) as well.
template <PlanEvaluator V>
[[nodiscard]] double counterfactual_gain(V& evaluator,
                                         const JointPlan& base,
                                         AgentId agent,
                                         CandidateIndex candidate) {
    return counterfactual_gain(evaluator, base, balanced_score(evaluator, base), agent, candidate);
}

//! An agent's counterfactual-best trajectory τ_i^CF and its gain Δ^CF(τ_i^CF; base).
struct CounterfactualChoice {
    AgentId agent;
    CandidateIndex candidate;
    double gain = 0.0;
    friend bool operator==(const CounterfactualChoice&, const CounterfactualChoice&) = default;
};

//! Every agent's counterfactual gains against one base plan, and its τ_i^CF.
struct CounterfactualSet {
    JointPlan base;           ///< the reference plan the gains are taken against
    double base_score = 0.0;  ///< J(base)
    //! Δ^CF(τ_{i,k}; base) for every candidate k of every considered agent i; empty for agents
    //! that were not considered or have an empty feasible set.
    std::vector<std::vector<double>> gains;
    //! τ_i^CF by agent: the argmax of gains[i], ties to the lowest candidate index; nullopt for
    //! agents not considered or with an empty feasible set (they have no counterfactual).
    std::vector<std::optional<CounterfactualChoice>> best;

    [[nodiscard]] std::size_t agent_count() const noexcept { return best.size(); }

    //! The agents that have a τ^CF, in increasing id.
    [[nodiscard]] std::vector<AgentId> agents_with_choice() const {
        std::vector<AgentId> out;
        for (const auto& choice : best) {
            if (choice) {
                out.push_back(choice->agent);
            }
        }
        return out;
    }
};

//! Δ^CF of every candidate and τ_i^CF for each agent in `agents` (none when it is empty)
//! against `base`. Costs Σ_i |feasible set of i| + 1 plan evaluations. Throws wonder::Error when
//! the evaluator, environment, plan and agent list disagree on the swarm.
template <Environment E, PlanEvaluator V>
[[nodiscard]] CounterfactualSet counterfactual_best(const E& env,
                                                    V& evaluator,
                                                    const JointPlan& base,
                                                    std::span<const AgentId> agents) {
    wonder::detail::check_diagnostic_inputs(env, evaluator, base);
    const std::size_t n = env.agent_count();
    CounterfactualSet set;
    set.base = base;
    set.base_score = balanced_score(evaluator, base);
    set.gains.resize(n);
    set.best.resize(n);
    for (const AgentId agent : agents) {
        if (agent.index() >= n) {
            wonder::detail::fail(ErrorCode::invalid_argument, "diagnostics: agent ", agent,
                                 " is outside the swarm of ", n);
        }
        const std::size_t count = std::ranges::size(env.candidates(agent));
        auto& gains = set.gains[agent.index()];
        gains.assign(count, 0.0);
        std::optional<CounterfactualChoice> best;
        for (std::size_t k = 0; k < count; ++k) {
            const CandidateIndex candidate{static_cast<CandidateIndex::rep_type>(k)};
            gains[k] = counterfactual_gain(evaluator, base, set.base_score, agent, candidate);
            // Strictly greater: an equal later candidate never displaces an earlier one.
            if (!best || gains[k] > best->gain) {
                best = CounterfactualChoice{agent, candidate, gains[k]};
            }
        }
        set.best[agent.index()] = best;
    }
    return set;
}

//! counterfactual_best for every agent of the swarm.
template <Environment E, PlanEvaluator V>
[[nodiscard]] CounterfactualSet counterfactual_best(const E& env,
                                                    V& evaluator,
                                                    const JointPlan& base) {
    std::vector<AgentId> all;
    all.reserve(env.agent_count());
    for (std::size_t i = 0; i < env.agent_count(); ++i) {
        all.push_back(agent_at(i));
    }
    return counterfactual_best(env, evaluator, base, std::span<const AgentId>(all));
}

//! base ⊕ ((i, τ_i^CF))_{i ∈ S}: the agents of `subset` that have a τ^CF in `set` take it, every
//! other agent keeps its entry of the base plan. An empty subset gives the base plan.
[[nodiscard]] inline JointPlan parallel_plan(const CounterfactualSet& set,
                                             std::span<const AgentId> subset) {
    JointPlan plan = set.base;
    for (const AgentId agent : subset) {
        WONDER_ASSERT(agent.index() < set.best.size(), "agent outside the counterfactual set");
        if (const auto& choice = set.best[agent.index()]) {
            plan.assign(choice->agent, choice->candidate);
        }
    }
    return plan;
}

//! The parallel plan of `eq:ParallelGain`: base ⊕ ((i, τ_i^CF))_i over every agent with a τ^CF.
[[nodiscard]] inline JointPlan parallel_plan(const CounterfactualSet& set) {
    const std::vector<AgentId> agents = set.agents_with_choice();
    return parallel_plan(set, agents);
}

}  // namespace wonder::diagnostics

#endif  // WONDER_DIAGNOSTICS_COUNTERFACTUAL_HPP
