//! @file world_model.hpp
//! @brief The learned radio world model on board: the JEPA deployment path as a WorldModel of
//! OnboardEnvironment (`alg:inference_proposal_election`, line 2: rank the feasible set).
//!
//! For UAV i and the commits it knows, every candidate k gets its deployment input x_k
//! (deployment_input.hpp), the deployment latent z_k = E_theta(x_k) and the predicted metric
//! change Delta mu_hat_k = delta_unit * P_theta(z_k) (normalised metrics,
//! `eq:target_metric_change`); its score is upsilon_k = w^T Delta mu_hat_k with the metric weights
//! w of `tab:params`, so upsilon predicts the change of the balanced score J and is comparable
//! across UAVs (the reductions compare it). The latent sent in the proposal is z_k. The model reads
//! only the AgentView: candidates, and the UAV's view through the observation pointer.
#ifndef WONDER_ONBOARD_WORLD_MODEL_HPP
#define WONDER_ONBOARD_WORLD_MODEL_HPP

#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include <Eigen/Dense>

#include <wonder/concepts/world_model.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/jepa.hpp>
#include <wonder/onboard/deployment_input.hpp>
#include <wonder/onboard/onboard_environment.hpp>
#include <wonder/physics/metrics.hpp>

namespace wonder::onboard {

//! The networks predict metric changes in units of delta_unit (normalised metrics move by 1e-3
//! to 1e-2 per move; networks train better on values near 1).
inline constexpr double delta_unit = 0.01;

//! The metric weights w of `tab:params` (J = w^T norm(mu)).
[[nodiscard]] inline std::array<double, physics::metric_count> default_metric_weights() {
    return physics::MetricParams{}.weights;
}

//! A WorldModel of OnboardEnvironment backed by the deployment path of a JepaWorldModel.
class LearnedWorldModel {
public:
    explicit LearnedWorldModel(
        const nn::JepaWorldModel& model,
        std::array<double, physics::metric_count> weights = default_metric_weights(),
        ObservationParams params = {})
        : model_(&model), params_(params) {
        const nn::JepaShape& s = model.shape();
        if (s.feature_dim != deployment_input_size || s.metric_dim != physics::metric_count) {
            wonder::detail::fail(ErrorCode::invalid_argument, "JEPA model takes ", s.feature_dim,
                                 " features and predicts ", s.metric_dim,
                                 " metrics; the on-board deployment input has ",
                                 deployment_input_size, " features and ", physics::metric_count,
                                 " metrics");
        }
        weights_ = Eigen::Map<const Eigen::VectorXd>(weights.data(),
                                                     static_cast<Eigen::Index>(weights.size()));
    }

    [[nodiscard]] std::size_t latent_dim() const noexcept { return model_->shape().latent_dim; }
    [[nodiscard]] const nn::JepaWorldModel& networks() const noexcept { return *model_; }

    //! The deployment inputs of every candidate of the view under the context, one column each.
    [[nodiscard]] Eigen::MatrixXd inputs(const AgentView<OnboardEnvironment>& view,
                                         std::span<const Commit<swarm::Trajectory>> context) const {
        const UavView& uav = checked(view);
        const std::size_t k = view.candidates.size();
        Eigen::MatrixXd x(static_cast<Eigen::Index>(deployment_input_size),
                          static_cast<Eigen::Index>(k));
        if (k == 0) {
            return x;
        }
        const DeploymentInput input(uav, context, params_);
        std::vector<float> column(deployment_input_size);
        for (std::size_t c = 0; c < k; ++c) {
            const auto d = view.candidates[c].displacement();
            input.write(view.candidates[c], {uav.point.ix + d[0], uav.point.iy + d[1]}, column);
            for (std::size_t f = 0; f < deployment_input_size; ++f) {
                x(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(c)) = column[f];
            }
        }
        return x;
    }

    //! Fills scores, latents and predicted metric changes of every candidate of view.agent.
    void score(const AgentView<OnboardEnvironment>& view,
               std::span<const Commit<swarm::Trajectory>> context,
               CandidateScores& out) const {
        const std::size_t k = view.candidates.size();
        out.reset(k, latent_dim(), physics::metric_count);
        if (k == 0) {
            return;
        }
        const Eigen::MatrixXd z = model_->latents(inputs(view, context));
        const Eigen::MatrixXd delta = delta_unit * model_->predictor().forward(z);
        for (std::size_t c = 0; c < k; ++c) {
            const auto col = static_cast<Eigen::Index>(c);
            out.score(c) = static_cast<float>(weights_.dot(delta.col(col)));
            auto latent = out.latent(c);
            for (std::size_t j = 0; j < latent.size(); ++j) {
                latent[j] = static_cast<float>(z(static_cast<Eigen::Index>(j), col));
            }
            auto d = out.delta(c);
            for (std::size_t m = 0; m < d.size(); ++m) {
                d[m] = static_cast<float>(delta(static_cast<Eigen::Index>(m), col));
            }
        }
    }

private:
    static const UavView& checked(const AgentView<OnboardEnvironment>& view) {
        if (view.observation == nullptr || view.observation->map == nullptr) {
            wonder::detail::fail(ErrorCode::invalid_argument,
                                 "the on-board world model needs the UAV's view and map");
        }
        return *view.observation;
    }

    const nn::JepaWorldModel* model_;
    ObservationParams params_;
    Eigen::VectorXd weights_;
};

static_assert(WorldModel<LearnedWorldModel, OnboardEnvironment>);

}  // namespace wonder::onboard

#endif  // WONDER_ONBOARD_WORLD_MODEL_HPP
