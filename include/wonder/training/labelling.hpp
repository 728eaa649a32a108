//! @file labelling.hpp
//! @brief Training labels from real negotiation rounds (`alg:wonder_training`, stage 1 line 2):
//! every time a UAV scores its feasible set during a negotiation, the oracle's exact metric
//! changes of all its candidates under the context it knew become one labelled situation
//! (sample_file.hpp).
//!
//! - LabelSink collects situations; `state` is set by the method before each decision.
//! - RecordingOracle wraps the oracle world model a method negotiates with and records what it
//!   computed (stage 1: the contexts are those of WONDER (oracle)'s own negotiations).
//! - OracleLabeller wraps an on-board world model: it scores as the wrapped model does and asks
//!   the oracle for the same UAV and context on the side (stage 3: fresh labels under the
//!   current learned model's negotiations). Its scores are the wrapped model's, so the
//!   negotiation, and every decision, is the deployable method's.
//! - LabellingOracleMethod is `wonder-oracle` with a RecordingOracle: the same decisions.
//! - LabellingLearnedMethod is the deployable learned planner with an OracleLabeller: the same
//!   decisions as the deployable method, labelled.
#ifndef WONDER_TRAINING_LABELLING_HPP
#define WONDER_TRAINING_LABELLING_HPP

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include <wonder/concepts/world_model.hpp>
#include <wonder/core/params.hpp>
#include <wonder/error.hpp>
#include <wonder/harness/deployable_method.hpp>
#include <wonder/harness/onboard_oracle.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/nn/jepa.hpp>
#include <wonder/onboard/onboard_environment.hpp>
#include <wonder/onboard/planner.hpp>
#include <wonder/onboard/world_model.hpp>
#include <wonder/physics/metrics.hpp>
#include <wonder/swarm/methods.hpp>
#include <wonder/swarm/radio_environment.hpp>
#include <wonder/training/sample_file.hpp>

namespace wonder::training {

//! Where labelled situations go.
struct LabelSink {
    std::vector<Situation> situations;
    std::uint32_t state = 0;  //!< decision state index, set before each decision

    //! Records one situation from scores whose delta() are the exact normalised Delta mu.
    void record(std::span<const swarm::LatticePoint> positions,
                AgentId agent,
                std::span<const Commit<swarm::Trajectory>> context,
                const CandidateScores& exact) {
        if (exact.metric_dim() != physics::metric_count) {
            wonder::detail::fail(ErrorCode::invalid_argument, "labels of ", exact.metric_dim(),
                                 " metrics (need ", physics::metric_count, ")");
        }
        Situation s;
        s.state = state;
        s.positions.assign(positions.begin(), positions.end());
        s.agent = agent;
        for (const auto& c : context) {
            s.context.push_back({c.agent, c.candidate, c.trajectory});
        }
        s.delta_mu.resize(exact.size());
        for (std::size_t k = 0; k < exact.size(); ++k) {
            const auto d = exact.delta(k);
            std::copy(d.begin(), d.end(), s.delta_mu[k].begin());
        }
        situations.push_back(std::move(s));
    }
};

//! A world model over the simulator that records every scoring of `Inner` (an oracle whose
//! delta() is the exact Delta mu) into a sink.
template <class Inner>
class RecordingOracle {
public:
    RecordingOracle(const Inner& inner, const swarm::RadioEnvironment& env, LabelSink& sink)
        : inner_(&inner), env_(&env), sink_(&sink) {}

    [[nodiscard]] std::size_t latent_dim() const { return inner_->latent_dim(); }

    void score(const AgentView<swarm::RadioEnvironment>& view,
               std::span<const Commit<swarm::Trajectory>> context,
               CandidateScores& out) const {
        inner_->score(view, context, out);
        sink_->record(env_->positions(), view.agent, context, out);
    }

private:
    const Inner* inner_;
    const swarm::RadioEnvironment* env_;
    LabelSink* sink_;
};

//! An on-board world model that labels what it scores with the oracle on the side.
template <class Inner>
class OracleLabeller {
public:
    OracleLabeller(const Inner& inner, swarm::RadioEnvironment& env, LabelSink& sink)
        : inner_(&inner), env_(&env), oracle_(env), sink_(&sink) {}

    [[nodiscard]] std::size_t latent_dim() const { return inner_->latent_dim(); }

    void score(const AgentView<onboard::OnboardEnvironment>& view,
               std::span<const Commit<swarm::Trajectory>> context,
               CandidateScores& out) const {
        inner_->score(view, context, out);
        oracle_.score(view, context, exact_);  // its delta() are the exact Delta mu
        sink_->record(env_->positions(), view.agent, context, exact_);
    }

private:
    const Inner* inner_;
    const swarm::RadioEnvironment* env_;
    harness::OnboardOracleModel oracle_;
    LabelSink* sink_;
    mutable CandidateScores exact_;
};

//! `wonder-oracle` (swarm/methods.hpp) recording its oracle's labels: the same decisions.
class LabellingOracleMethod final : public swarm::Method {
public:
    LabellingOracleMethod(NegotiationParams params, LabelSink& sink)
        : params_(params), sink_(&sink) {
        params_.validate();
    }

    [[nodiscard]] swarm::Decision decide(swarm::RadioEnvironment& env,
                                         const swarm::DecisionContext& ctx) override {
        sink_->state = static_cast<std::uint32_t>(ctx.decision);
        const swarm::ConnectivityOracle oracle(env);
        const RecordingOracle<swarm::ConnectivityOracle> model(oracle, env, *sink_);
        NegotiationParams params = params_;
        params.seed = ctx.seed;
        negotiator_.run(env, model, swarm::ConnectivityAwarePolicy{}, params, result_);
        return swarm::detail::negotiated_decision(env, result_, oracle.evaluations(), true);
    }

private:
    NegotiationParams params_;
    LabelSink* sink_;
    Negotiator<swarm::RadioEnvironment,
               RecordingOracle<swarm::ConnectivityOracle>,
               swarm::ConnectivityAwarePolicy>
        negotiator_;
    NegotiationResult<swarm::Trajectory> result_;
};

//! The deployable learned planner (onboard/planner.hpp) whose world model is an OracleLabeller:
//! it decides exactly as the deployable method with the same networks and election, and labels
//! every scoring of its negotiations with the oracle on the side (stage 3's fresh labels).
template <class Pol>
class LabellingLearnedMethod final : public swarm::Method {
public:
    LabellingLearnedMethod(const nn::JepaWorldModel& world,
                           Pol policy,
                           onboard::PlannerOptions options,
                           LabelSink& sink)
        : model_(world), policy_(std::move(policy)), options_(options), sink_(&sink) {}

    [[nodiscard]] swarm::Decision decide(swarm::RadioEnvironment& env,
                                         const swarm::DecisionContext& ctx) override {
        sink_->state = static_cast<std::uint32_t>(ctx.decision);
        const onboard::OnboardEnvironment onboard = harness::onboard_view_of(env, maps_.of(env));
        const OracleLabeller<onboard::LearnedWorldModel> labelled(model_, env, *sink_);
        onboard::OnboardPlanner<OracleLabeller<onboard::LearnedWorldModel>, Pol> planner(
            labelled, policy_, options_);
        return harness::decision_of(planner.plan(onboard, ctx.seed), env);
    }

private:
    onboard::LearnedWorldModel model_;
    Pol policy_;
    onboard::PlannerOptions options_;
    LabelSink* sink_;
    harness::StaticMapCache maps_;
};

}  // namespace wonder::training

#endif  // WONDER_TRAINING_LABELLING_HPP
