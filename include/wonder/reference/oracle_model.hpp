//! @file oracle_model.hpp
//! @brief The oracle world model: exact Δμ from a PlanEvaluator (the paper's "Exhausted" view).
//!
//! Not deployable: it evaluates whole joint plans, which no UAV can do on board. It is the
//! reference the learned models are measured against and what WONDER (oracle) runs with.
#ifndef WONDER_REFERENCE_ORACLE_MODEL_HPP
#define WONDER_REFERENCE_ORACLE_MODEL_HPP

#include <cstddef>
#include <span>
#include <utility>

#include <wonder/concepts/environment.hpp>
#include <wonder/concepts/plan_evaluator.hpp>
#include <wonder/concepts/world_model.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/error.hpp>

namespace wonder::reference {

//! What the oracle's latent z holds.
enum class OracleLatent {
    metrics,                   ///< the exact metric changes Δμ
    metrics_and_connectivity,  ///< Δμ, then ΔC (a connectivity-aware election can read it)
};

//! Scores candidate k of agent i as ΔJ = J(base ⊕ context ⊕ (i, k)) − J(base ⊕ context)
//! (`eq:target_metric_change`); the latent and Δμ̂ are the exact metric changes.
template <PlanEvaluator V>
class OracleModel {
public:
    //! Δ are taken against `base` with the committed context applied on top.
    OracleModel(V& evaluator, JointPlan base, OracleLatent latent = OracleLatent::metrics)
        : evaluator_(&evaluator), base_(std::move(base)), latent_(latent) {
        if (base_.agent_count() != evaluator.agent_count()) {
            detail::fail(ErrorCode::invalid_argument, "oracle base plan covers ",
                         base_.agent_count(), " agents, evaluator has ", evaluator.agent_count());
        }
        metric_dim_ = evaluator_->evaluate(base_).metrics.size();
    }
    explicit OracleModel(V& evaluator)
        : OracleModel(evaluator, JointPlan(evaluator.agent_count())) {}

    [[nodiscard]] std::size_t latent_dim() const noexcept {
        return metric_dim_ + (latent_ == OracleLatent::metrics_and_connectivity ? 1 : 0);
    }
    //! Plan evaluations made by score() so far.
    [[nodiscard]] std::size_t evaluations() const noexcept { return evaluations_; }
    [[nodiscard]] const JointPlan& base() const noexcept { return base_; }

    template <Environment E>
    void score(const AgentView<E>& view,
               std::span<const Commit<trajectory_t<E>>> context,
               CandidateScores& out) const {
        JointPlan plan = base_;
        for (const auto& commit : context) {
            plan.assign(commit.agent, commit.candidate);
        }
        const PlanValue before = evaluator_->evaluate(plan);
        out.reset(view.candidates.size(), latent_dim(), metric_dim_);
        for (std::size_t k = 0; k < view.candidates.size(); ++k) {
            plan.assign(view.agent, CandidateIndex{static_cast<CandidateIndex::rep_type>(k)});
            const PlanValue after = evaluator_->evaluate(plan);
            if (after.metrics.size() != metric_dim_) {
                detail::fail(ErrorCode::model_error, "evaluator returned ", after.metrics.size(),
                             " metrics, expected ", metric_dim_);
            }
            out.score(k) = static_cast<float>(after.score - before.score);
            auto latent = out.latent(k);
            auto delta = out.delta(k);
            for (std::size_t m = 0; m < metric_dim_; ++m) {
                latent[m] = static_cast<float>(after.metrics[m] - before.metrics[m]);
                delta[m] = latent[m];
            }
            if (latent_ == OracleLatent::metrics_and_connectivity) {
                latent[metric_dim_] = static_cast<float>(after.connectivity - before.connectivity);
            }
        }
        evaluations_ += view.candidates.size() + 1;
    }

private:
    V* evaluator_;
    JointPlan base_;
    OracleLatent latent_ = OracleLatent::metrics;
    std::size_t metric_dim_ = 0;
    mutable std::size_t evaluations_ = 0;  // a counter, not state the scores depend on
};

}  // namespace wonder::reference

#endif  // WONDER_REFERENCE_ORACLE_MODEL_HPP
