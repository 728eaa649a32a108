//! @file onboard_oracle.hpp
//! @brief Diagnostics, not deployable: the deployable planner (onboard/planner.hpp: the
//! negotiation behind the on-board link guard, then the root-first fallbacks) run with the
//! oracle's exact scores instead of a learned world model.
//!
//! They split the learned WONDER's gap to WONDER (oracle) into what the world model costs and
//! what the on-board planner costs. `wonder-oracle` differs from the learned `wonder` in two
//! ways: its scores are exact, and it keeps C = 1 by evaluating each joint plan's connectivity
//! (swarm/methods.hpp) where a UAV has only the link guard. `wonder-oracle-onboard` changes only
//! the scores: the planner, the guard, the fallbacks and the election (the deterministic
//! reduction of reference::GreedyPolicy) are the deployable method's. `-unguarded` also drops
//! the guard, which shows what the guard alone costs (connectivity then is not kept).
//!
//! The scores come from swarm::ConnectivityOracle over the simulator, for the same UAV,
//! candidates and committed context the on-board planner asks about (OnboardOracleModel, which
//! the stage-3 labeller of training/labelling.hpp also asks on the side). The planner itself
//! still sees only the on-board views.
#ifndef WONDER_HARNESS_ONBOARD_ORACLE_HPP
#define WONDER_HARNESS_ONBOARD_ORACLE_HPP

#include <cstddef>
#include <memory>
#include <optional>
#include <span>

#include <wonder/core/params.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/harness/deployable_method.hpp>
#include <wonder/onboard/onboard_environment.hpp>
#include <wonder/onboard/planner.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/swarm/methods.hpp>
#include <wonder/swarm/radio_environment.hpp>

namespace wonder::harness {

//! A world model over the on-board views whose scores are the oracle's exact Delta J (and its
//! latent the exact Delta mu and Delta C_min) for the same UAV and context.
class OnboardOracleModel {
public:
    explicit OnboardOracleModel(swarm::RadioEnvironment& env) : env_(&env), oracle_(env) {}

    [[nodiscard]] std::size_t latent_dim() const { return oracle_.latent_dim(); }
    //! Plans evaluated so far.
    [[nodiscard]] std::size_t evaluations() const noexcept { return oracle_.evaluations(); }

    void score(const AgentView<onboard::OnboardEnvironment>& view,
               std::span<const Commit<swarm::Trajectory>> context,
               CandidateScores& out) const {
        const auto& candidates = env_->candidates(view.agent);
        const AgentView<swarm::RadioEnvironment> truth{
            view.agent,
            view.subgraph,
            std::span<const swarm::Trajectory>(candidates.data(), candidates.size()),
            view.neighbours,
            {}};
        oracle_.score(truth, context, out);
    }

private:
    swarm::RadioEnvironment* env_;
    swarm::ConnectivityOracle oracle_;
};

//! The deployable planner with OnboardOracleModel's scores and the greedy election (file
//! comment). `guard` off drops the link guard.
class OnboardOracleMethod final : public swarm::Method {
public:
    OnboardOracleMethod(NegotiationParams negotiation,
                        bool guard,
                        std::optional<LinkFaults> link_faults = std::nullopt) {
        options_.negotiation = negotiation;
        options_.guard = guard;
        options_.link_faults = link_faults;
        options_.negotiation.validate();
    }

    [[nodiscard]] swarm::Decision decide(swarm::RadioEnvironment& env,
                                         const swarm::DecisionContext& ctx) override {
        const onboard::OnboardEnvironment onboard = onboard_view_of(env, maps_.of(env));
        const OnboardOracleModel model(env);
        onboard::OnboardPlanner<OnboardOracleModel, reference::GreedyPolicy> planner(
            model, reference::GreedyPolicy{}, options_);
        swarm::Decision d = decision_of(planner.plan(onboard, ctx.seed), env);
        d.stats.evaluations = model.evaluations();  // not zero: it is not deployable
        return d;
    }

private:
    onboard::PlannerOptions options_;
    StaticMapCache maps_;
};

//! Registers `wonder-oracle-onboard` and `wonder-oracle-onboard-unguarded` (file comment).
inline void add_onboard_oracle_methods(swarm::MethodRegistry& registry) {
    registry.add("wonder-oracle-onboard",
                 "diagnostic (oracle scores): the deployable planner, link guard and root-first "
                 "fallbacks with exact scores and the greedy election",
                 [](const swarm::MethodOptions& o) -> std::unique_ptr<swarm::Method> {
                     return std::make_unique<OnboardOracleMethod>(o.negotiation, true,
                                                                  o.link_faults);
                 });
    registry.add("wonder-oracle-onboard-unguarded",
                 "diagnostic (oracle scores): as wonder-oracle-onboard without the link guard "
                 "(connectivity not kept)",
                 [](const swarm::MethodOptions& o) -> std::unique_ptr<swarm::Method> {
                     return std::make_unique<OnboardOracleMethod>(o.negotiation, false,
                                                                  o.link_faults);
                 });
}

}  // namespace wonder::harness

#endif  // WONDER_HARNESS_ONBOARD_ORACLE_HPP
