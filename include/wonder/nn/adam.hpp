//! @file adam.hpp
//! @brief The Adam optimiser (Kingma & Ba 2015) over a flat parameter vector, with optional
//! decoupled weight decay (AdamW), as the training stages of `alg:wonder_training` use it, and
//! the gradient-norm clipping MAPPO applies before each step.
#ifndef WONDER_NN_ADAM_HPP
#define WONDER_NN_ADAM_HPP

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>

#include <Eigen/Core>

#include <wonder/error.hpp>

namespace wonder::nn {

//! Hyper-parameters of Adam.
struct AdamParams {
    double learning_rate = 1e-3;
    double beta1 = 0.9;
    double beta2 = 0.999;
    double epsilon = 1e-8;
    double weight_decay = 0.0;  //!< decoupled: theta -= lr * weight_decay * theta per step

    //! Throws wonder::Error naming the parameter out of range.
    void validate() const {
        if (!(learning_rate > 0.0) || !std::isfinite(learning_rate)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "Adam learning rate ", learning_rate,
                                 " (need a positive finite value)");
        }
        if (!(beta1 >= 0.0 && beta1 < 1.0) || !(beta2 >= 0.0 && beta2 < 1.0)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "Adam betas ", beta1, ", ", beta2,
                                 " (need values in [0, 1))");
        }
        if (!(epsilon > 0.0) || !(weight_decay >= 0.0) || !std::isfinite(weight_decay)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "Adam epsilon ", epsilon,
                                 ", weight decay ", weight_decay,
                                 " (need epsilon > 0, weight decay >= 0)");
        }
    }
};

//! Gradient-norm clipping as PyTorch's nn.utils.clip_grad_norm_ does it (MAPPO clips each
//! network's gradient to norm 10, on-policy's max_grad_norm): with n = |g|_2, g is scaled by
//! max_norm / (n + 1e-6) when that factor is below 1 and left alone otherwise. Returns n, the
//! norm before clipping. A non-finite gradient throws and leaves g unchanged.
inline double clip_gradient_norm(Eigen::VectorXd& g, double max_norm) {
    if (!(max_norm > 0.0) || !std::isfinite(max_norm)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "gradient clip norm ", max_norm,
                             " (need a positive finite value)");
    }
    if (!g.allFinite()) {
        wonder::detail::fail(ErrorCode::invalid_input,
                             "gradient clipping: non-finite gradient (diverged training?)");
    }
    const double norm = g.norm();
    const double factor = max_norm / (norm + 1e-6);
    if (factor < 1.0) {
        g *= factor;
    }
    return norm;
}

//! Adam state for n parameters: first and second moment estimates and the step count.
class Adam {
public:
    Adam(std::size_t parameters, AdamParams params) : params_(params) {
        params_.validate();
        m_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(parameters));
        v_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(parameters));
    }

    //! An optimiser resumed from saved state (first_moment(), second_moment(), steps() of
    //! another), so a resumed training continues as if it had not stopped. Throws on moments of
    //! different lengths, non-finite moments or a negative second moment.
    Adam(AdamParams params,
         Eigen::VectorXd first_moment,
         Eigen::VectorXd second_moment,
         std::uint64_t steps)
        : params_(params),
          m_(std::move(first_moment)),
          v_(std::move(second_moment)),
          steps_(steps) {
        params_.validate();
        if (m_.size() != v_.size() || !m_.allFinite() || !v_.allFinite() ||
            (v_.size() > 0 && v_.minCoeff() < 0.0)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "Adam state of ", m_.size(), " and ",
                                 v_.size(),
                                 " moments (need equal lengths, finite values, a second moment "
                                 ">= 0)");
        }
    }

    //! One update of theta with gradient g (same length as the optimiser). A non-finite
    //! gradient throws and leaves theta and the state unchanged.
    void step(Eigen::VectorXd& theta, const Eigen::VectorXd& g) {
        if (theta.size() != m_.size() || g.size() != m_.size()) {
            wonder::detail::fail(ErrorCode::invalid_argument, "Adam over ", m_.size(),
                                 " parameters got ", theta.size(), " parameters and ", g.size(),
                                 " gradients");
        }
        if (!g.allFinite()) {
            wonder::detail::fail(ErrorCode::invalid_input,
                                 "Adam: non-finite gradient (diverged training?)");
        }
        ++steps_;
        const double b1 = params_.beta1;
        const double b2 = params_.beta2;
        m_ = b1 * m_ + (1.0 - b1) * g;
        v_ = b2 * v_ + (1.0 - b2) * g.cwiseProduct(g);
        const double t = static_cast<double>(steps_);
        const double m_scale = 1.0 / (1.0 - std::pow(b1, t));
        const double v_scale = 1.0 / (1.0 - std::pow(b2, t));
        if (params_.weight_decay > 0.0) {
            theta *= 1.0 - params_.learning_rate * params_.weight_decay;
        }
        theta.array() -= params_.learning_rate * (m_.array() * m_scale) /
                         ((v_.array() * v_scale).sqrt() + params_.epsilon);
    }

    [[nodiscard]] std::uint64_t steps() const noexcept { return steps_; }
    //! The first moment estimate m (saved to resume).
    [[nodiscard]] const Eigen::VectorXd& first_moment() const noexcept { return m_; }
    //! The second moment estimate v (saved to resume).
    [[nodiscard]] const Eigen::VectorXd& second_moment() const noexcept { return v_; }
    [[nodiscard]] const AdamParams& params() const noexcept { return params_; }

private:
    AdamParams params_;
    Eigen::VectorXd m_;
    Eigen::VectorXd v_;
    std::uint64_t steps_ = 0;
};

}  // namespace wonder::nn

#endif  // WONDER_NN_ADAM_HPP
