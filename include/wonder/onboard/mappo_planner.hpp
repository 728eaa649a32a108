//! @file mappo_planner.hpp
//! @brief MappoPlanner: the deployable MAPPO baseline (issue 13, `yu2022surprising`;
//! docs/learning.md "MAPPO"). At each synchronisation every UAV scores its own feasible set with
//! the shared actor (nn/mappo_actor.hpp) from its on-board inputs x_k = (o_i, candidate k's
//! features) under the empty context (deployment_input.hpp: no negotiation, so nothing is
//! committed), takes the most probable candidate, and all the choices are applied together.
//! No messages and no link guard: MAPPO has no communication, and without announced plans a
//! UAV cannot keep its tree links against its neighbours' moves (the guard of link_guard.hpp
//! needs them). As `stacca-learned`, the table then shows the connectivity the policy keeps by
//! itself.
//!
//! For training, `sample` draws each UAV's candidate from the policy instead, with a uniform
//! keyed by (seed, UAV), and every decision is kept (last_decisions()) with its inputs, its
//! log-probability and the UAV's o_i, which the centralised critic concatenates. Like the other
//! planners it sees only the OnboardEnvironment: no radio field, no evaluator.
#ifndef WONDER_ONBOARD_MAPPO_PLANNER_HPP
#define WONDER_ONBOARD_MAPPO_PLANNER_HPP

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include <wonder/core/ids.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/mappo_actor.hpp>
#include <wonder/onboard/deployment_input.hpp>
#include <wonder/onboard/observation.hpp>
#include <wonder/onboard/onboard_environment.hpp>
#include <wonder/onboard/planner.hpp>

namespace wonder::onboard {

//! One UAV's decision at one synchronisation.
struct MappoDecisionRecord {
    AgentId agent;
    Eigen::MatrixXd features;  //!< deployment_input_size x K, the actor's input
    Eigen::Index action = 0;   //!< the candidate taken
    double log_prob = 0.0;     //!< log pi(action) when it was taken
    LocalObservation observation{};
};

//! Every UAV's candidate by the shared actor, all at once (file comment). One planner serves
//! one thread.
class MappoPlanner {
public:
    //! Greedy (deployed) or sampling (training) over `actor`, which must outlive the planner
    //! and take deployment_input_size features.
    explicit MappoPlanner(const nn::MappoActor& actor,
                          bool sample = false,
                          ObservationParams params = {})
        : actor_(&actor), sample_(sample), params_(params) {
        if (actor.input_size() != deployment_input_size) {
            wonder::detail::fail(ErrorCode::invalid_argument, "MAPPO actor takes ",
                                 actor.input_size(), " features; the on-board input has ",
                                 deployment_input_size);
        }
    }

    //! The joint plan of the swarm at its current state. `seed` keys the draws when sampling;
    //! the greedy choice does not use it.
    [[nodiscard]] OnboardPlan plan(const OnboardEnvironment& env, std::uint64_t seed) {
        OnboardPlan out;
        out.plan = JointPlan(env.agent_count());
        decisions_.clear();
        for (std::size_t i = 0; i < env.agent_count(); ++i) {
            const AgentId agent = agent_at(i);
            const UavView& uav = env.view(agent);
            const auto& candidates = env.candidates(agent);
            MappoDecisionRecord d;
            d.agent = agent;
            d.observation = local_observation(uav, params_);
            if (candidates.empty()) {
                decisions_.push_back(std::move(d));  // no choice: hovers (the base)
                continue;
            }
            d.features = deployment_inputs(uav, candidates, {}, params_, d.observation);
            const nn::Categorical pi = actor_->policy(d.features);
            if (sample_) {
                Rng rng(derive_seed(seed, i));
                d.action = nn::MappoActor::draw(pi.probabilities, rng.uniform());
            } else {
                (void)pi.probabilities.maxCoeff(&d.action);  // the first of equals
            }
            d.log_prob = pi.log_probabilities(d.action);
            const CandidateIndex choice{static_cast<CandidateIndex::rep_type>(d.action)};
            out.plan.assign(agent, choice);
            if (choice != env.hover_candidate(agent)) {
                ++out.fallback_moves;
            }
            decisions_.push_back(std::move(d));
        }
        return out;
    }

    //! The decisions of the last plan(), one per UAV in agent order (features empty for a UAV
    //! without candidates).
    [[nodiscard]] const std::vector<MappoDecisionRecord>& last_decisions() const noexcept {
        return decisions_;
    }

    [[nodiscard]] const nn::MappoActor& actor() const noexcept { return *actor_; }

private:
    const nn::MappoActor* actor_;
    bool sample_;
    ObservationParams params_;
    std::vector<MappoDecisionRecord> decisions_;
};

}  // namespace wonder::onboard

#endif  // WONDER_ONBOARD_MAPPO_PLANNER_HPP
