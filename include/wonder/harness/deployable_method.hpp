//! @file deployable_method.hpp
//! @brief DeployableMethod: a deployable planner (onboard/planner.hpp) as a closed-loop method
//! of the simulator's episodes (swarm/methods.hpp).
//!
//! This is the one place where the simulator and the on-board code meet, and it only hands
//! information one way: at each decision state it builds every UAV's view from the simulator's
//! positions over a StaticMap made from the scene (an OnboardEnvironment: what each UAV's radio
//! and routing would tell it), asks the planner for a joint plan, and turns the plan into the
//! steps the episode executes. The planner never receives the RadioEnvironment, so it cannot
//! read the radio field or evaluate a plan; tests/harness checks that replacing the field (other
//! material coefficients) leaves its decisions unchanged. The candidate sets the UAVs compute on
//! board are checked to be the simulator's, so plan indices mean the same trajectories.
#ifndef WONDER_HARNESS_DEPLOYABLE_METHOD_HPP
#define WONDER_HARNESS_DEPLOYABLE_METHOD_HPP

#include <cstddef>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include <wonder/core/plan.hpp>
#include <wonder/error.hpp>
#include <wonder/onboard/onboard_environment.hpp>
#include <wonder/onboard/planner.hpp>
#include <wonder/onboard/static_map.hpp>
#include <wonder/swarm/methods.hpp>
#include <wonder/swarm/radio_environment.hpp>

namespace wonder::harness {

//! The static-map parameters of a simulator configuration: its link and mobility parameters
//! (the radio field's parameters are not part of what a UAV carries).
[[nodiscard]] inline onboard::StaticMapParams static_map_params(
    const swarm::RadioEnvironmentParams& params, onboard::VisibilityParams visibility = {}) {
    onboard::StaticMapParams p;
    p.a2a = params.a2a;
    p.mobility = params.mobility;
    p.visibility = visibility;
    return p;
}

//! The static map a UAV of this simulator carries: the simulator's scene and
//! static_map_params of its configuration.
[[nodiscard]] inline std::unique_ptr<onboard::StaticMap> static_map_of(
    const swarm::RadioEnvironment& env, onboard::VisibilityParams visibility = {}) {
    return std::make_unique<onboard::StaticMap>(env.scene(),
                                                static_map_params(env.params(), visibility));
}

//! The swarm's on-board views at the simulator's current state. Throws wonder::Error when the
//! feasible sets computed on board differ from the simulator's (a map or parameter mismatch).
[[nodiscard]] inline onboard::OnboardEnvironment onboard_view_of(const swarm::RadioEnvironment& env,
                                                                 const onboard::StaticMap& map) {
    onboard::OnboardEnvironment onboard(
        map, std::vector<swarm::LatticePoint>(env.positions().begin(), env.positions().end()));
    for (std::size_t i = 0; i < env.agent_count(); ++i) {
        const AgentId a = agent_at(i);
        if (onboard.candidates(a) != env.candidates(a) ||
            onboard.neighbours(a) != env.neighbours(a)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "UAV ", i,
                                 ": the on-board map gives other candidates or neighbours than the "
                                 "simulator (different scene or parameters)");
        }
    }
    return onboard;
}

//! The static map of the simulator a method decides in, made on the first decision and again
//! when the method is handed another simulator.
class StaticMapCache {
public:
    [[nodiscard]] const onboard::StaticMap& of(const swarm::RadioEnvironment& env) {
        if (!map_ || &env != env_) {
            map_ = static_map_of(env);
            env_ = &env;
        }
        return *map_;
    }

private:
    std::unique_ptr<onboard::StaticMap> map_;
    const swarm::RadioEnvironment* env_ = nullptr;
};

//! The simulator's record of an on-board plan: the plan, its H steps and what the negotiation
//! did. No plan was evaluated to decide.
[[nodiscard]] inline swarm::Decision decision_of(const onboard::OnboardPlan& plan,
                                                 const swarm::RadioEnvironment& env) {
    swarm::Decision d;
    d.plan = plan.plan;
    d.stats.negotiated = true;
    d.stats.commits = plan.negotiation.commits.size();
    d.stats.rounds = plan.negotiation.rounds_run;
    d.stats.proposals = plan.negotiation.traffic.total_proposals();
    d.stats.bits = plan.total_bits();
    d.stats.evaluations = 0;
    d.stats.moved = swarm::detail::moved_count(env, d.plan);
    d.steps = env.plan_steps(d.plan);
    return d;
}

//! A planner behind the swarm::Method interface (file comment). `Planner` has
//! `OnboardPlan plan(const OnboardEnvironment&, std::uint64_t seed)`.
template <class Planner>
class DeployableMethod final : public swarm::Method {
public:
    explicit DeployableMethod(std::unique_ptr<Planner> planner) : planner_(std::move(planner)) {
        if (!planner_) {
            wonder::detail::fail(ErrorCode::invalid_argument,
                                 "a deployable method needs a planner");
        }
    }

    [[nodiscard]] swarm::Decision decide(swarm::RadioEnvironment& env,
                                         const swarm::DecisionContext& ctx) override {
        const onboard::OnboardEnvironment onboard = onboard_view_of(env, maps_.of(env));
        last_ = planner_->plan(onboard, ctx.seed);
        return decision_of(last_, env);
    }

    [[nodiscard]] const onboard::OnboardPlan& last_plan() const noexcept { return last_; }
    [[nodiscard]] Planner& planner() noexcept { return *planner_; }

private:
    std::unique_ptr<Planner> planner_;
    StaticMapCache maps_;
    onboard::OnboardPlan last_;
};

}  // namespace wonder::harness

#endif  // WONDER_HARNESS_DEPLOYABLE_METHOD_HPP
