//! @file losses.hpp
//! @brief The losses of the JEPA world model and the election actor (`app:jepa_loss`,
//! `app:election_loss`), each returning its value and, when asked, its gradient.
//!
//! - huber: the reconstruction loss of `eq:target_reconstruction_loss` (mean over entries).
//! - normalised_alignment: `eq:alignment_loss`, || z/|z| - sg(z+/|z+|) ||^2 per column, mean
//!   over columns; the gradient flows into z only (stop-gradient on the target).
//! - coherence: `eq:coherence_loss`, nearby endpoints pulled to nearby normalised target latents.
//! - softmax_cross_entropy: `eq:ranking_loss`, -log softmax(s / sigma)[k*] over one pool.
//! Gradients are derived by hand; tests/nn/losses.test.cpp checks them by finite differences.
#ifndef WONDER_NN_LOSSES_HPP
#define WONDER_NN_LOSSES_HPP

#include <cmath>
#include <cstddef>

#include <Eigen/Core>

#include <wonder/error.hpp>

namespace wonder::nn {

namespace detail {
inline void check_same_shape(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const char* what) {
    if (a.rows() != b.rows() || a.cols() != b.cols() || a.size() == 0) {
        wonder::detail::fail(ErrorCode::invalid_argument, what, ": prediction is ", a.rows(), "x",
                             a.cols(), ", target ", b.rows(), "x", b.cols(),
                             " (need the same, non-empty shape)");
    }
}

//! Huber of every residual r: 0.5 r^2 for |r| <= delta, delta (|r| - 0.5 delta) beyond.
[[nodiscard]] inline Eigen::ArrayXXd huber_values(const Eigen::ArrayXXd& r, double delta) {
    const Eigen::ArrayXXd a = r.abs();
    return (a <= delta).select(0.5 * r * r, delta * (a - 0.5 * delta));
}

//! The derivative of huber_values with respect to r: r clamped to [-delta, delta].
[[nodiscard]] inline Eigen::ArrayXXd huber_slopes(const Eigen::ArrayXXd& r, double delta) {
    return r.max(-delta).min(delta);
}

inline void check_huber_delta(double delta) {
    if (!(delta > 0.0) || !std::isfinite(delta)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "Huber delta ", delta,
                             " (need a positive finite value)");
    }
}

//! dL/dz for u = z / (|z| + eps) given g = dL/du: g/d - z (z . g) / (|z| d^2), d = |z| + eps
//! (the second term vanishes at z = 0).
[[nodiscard]] inline Eigen::VectorXd normalise_backward(const Eigen::VectorXd& z,
                                                        const Eigen::VectorXd& g,
                                                        double eps) {
    const double norm = z.norm();
    const double d = norm + eps;
    Eigen::VectorXd out = g / d;
    if (norm > 0.0) {
        out -= z * (z.dot(g) / (norm * d * d));
    }
    return out;
}
}  // namespace detail

//! Mean Huber loss over all entries: 0.5 r^2 for |r| <= delta, delta (|r| - 0.5 delta) beyond,
//! r = prediction - target. Writes dL/dprediction to `grad` when it is not null.
[[nodiscard]] inline double huber(const Eigen::MatrixXd& prediction,
                                  const Eigen::MatrixXd& target,
                                  double delta,
                                  Eigen::MatrixXd* grad = nullptr) {
    detail::check_same_shape(prediction, target, "Huber loss");
    detail::check_huber_delta(delta);
    const Eigen::ArrayXXd r = (prediction - target).array();
    const double n = static_cast<double>(r.size());
    if (grad != nullptr) {
        *grad = (detail::huber_slopes(r, delta) / n).matrix();
    }
    return detail::huber_values(r, delta).sum() / n;
}

//! Mean over columns of || z/(|z| + eps) - t/(|t| + eps) ||^2 with t treated as a constant
//! (stop-gradient). Writes dL/dz to `grad` when it is not null. eps keeps a zero latent finite
//! (SPEC: epsilon_z = 1e-8).
[[nodiscard]] inline double normalised_alignment(const Eigen::MatrixXd& z,
                                                 const Eigen::MatrixXd& target,
                                                 double eps = 1e-8,
                                                 Eigen::MatrixXd* grad = nullptr) {
    detail::check_same_shape(z, target, "alignment loss");
    const double cols = static_cast<double>(z.cols());
    double sum = 0.0;
    if (grad != nullptr) {
        grad->resize(z.rows(), z.cols());
    }
    for (Eigen::Index c = 0; c < z.cols(); ++c) {
        const Eigen::VectorXd u = z.col(c) / (z.col(c).norm() + eps);
        const Eigen::VectorXd t = target.col(c) / (target.col(c).norm() + eps);
        const Eigen::VectorXd diff = u - t;
        sum += diff.squaredNorm();
        if (grad != nullptr) {
            grad->col(c) = detail::normalise_backward(z.col(c), 2.0 * diff / cols, eps);
        }
    }
    return sum / cols;
}

//! `eq:coherence_loss` for one UAV and round: the mean over ordered pairs k != k' of
//! exp(-|p_k - p_k'|_1 / tau) |u_k - u_k'|^2, u = z+/(|z+| + eps) the normalised target latents
//! (columns of `latents`) and p the trajectories' endpoints (columns of `endpoints`, in the
//! units tau is given in; SPEC: tau_coh = 0.25). Writes dL/dlatents to `grad` when it is not
//! null. Fewer than two candidates give 0.
[[nodiscard]] inline double coherence(const Eigen::MatrixXd& latents,
                                      const Eigen::MatrixXd& endpoints,
                                      double tau = 0.25,
                                      double eps = 1e-8,
                                      Eigen::MatrixXd* grad = nullptr) {
    if (latents.cols() != endpoints.cols() || latents.rows() == 0 || endpoints.rows() == 0) {
        wonder::detail::fail(ErrorCode::invalid_argument, "coherence loss: ", latents.cols(),
                             " latents of dimension ", latents.rows(), " for ", endpoints.cols(),
                             " endpoints of dimension ", endpoints.rows());
    }
    if (!(tau > 0.0) || !std::isfinite(tau)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "coherence loss: tau ", tau,
                             " (need a positive finite value)");
    }
    const Eigen::Index k = latents.cols();
    if (grad != nullptr) {
        grad->setZero(latents.rows(), k);
    }
    if (k < 2) {
        return 0.0;
    }
    Eigen::MatrixXd u(latents.rows(), k);
    for (Eigen::Index c = 0; c < k; ++c) {
        u.col(c) = latents.col(c) / (latents.col(c).norm() + eps);
    }
    const double pairs = static_cast<double>(k * (k - 1));
    double sum = 0.0;
    Eigen::MatrixXd du = Eigen::MatrixXd::Zero(latents.rows(), k);
    for (Eigen::Index a = 0; a < k; ++a) {
        for (Eigen::Index b = a + 1; b < k; ++b) {
            const double w =
                std::exp(-(endpoints.col(a) - endpoints.col(b)).lpNorm<1>() / tau) / pairs;
            const Eigen::VectorXd diff = u.col(a) - u.col(b);
            sum += 2.0 * w * diff.squaredNorm();  // (a, b) and (b, a)
            du.col(a) += 4.0 * w * diff;
            du.col(b) -= 4.0 * w * diff;
        }
    }
    if (grad != nullptr) {
        for (Eigen::Index c = 0; c < k; ++c) {
            grad->col(c) = detail::normalise_backward(latents.col(c), du.col(c), eps);
        }
    }
    return sum;
}

//! -log softmax(scores / sigma)[target] over one pool of scores (eq:ranking_loss for one UAV
//! and round); writes dL/dscores to `grad` when it is not null. Stable for large scores
//! (log-sum-exp around the maximum).
[[nodiscard]] inline double softmax_cross_entropy(const Eigen::VectorXd& scores,
                                                  Eigen::Index target,
                                                  double sigma = 1.0,
                                                  Eigen::VectorXd* grad = nullptr) {
    if (scores.size() == 0 || target < 0 || target >= scores.size()) {
        wonder::detail::fail(ErrorCode::invalid_argument, "ranking loss: target ", target,
                             " in a pool of ", scores.size());
    }
    if (!(sigma > 0.0) || !std::isfinite(sigma)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "ranking loss: sigma ", sigma,
                             " (need a positive finite value)");
    }
    if (!scores.allFinite()) {
        wonder::detail::fail(ErrorCode::invalid_input, "ranking loss: a non-finite score");
    }
    const Eigen::VectorXd x = scores / sigma;
    const double top = x.maxCoeff();
    const Eigen::VectorXd e = (x.array() - top).exp().matrix();
    const double total = e.sum();
    if (grad != nullptr) {
        *grad = e / (total * sigma);
        (*grad)(target) -= 1.0 / sigma;
    }
    return top + std::log(total) - x(target);
}

}  // namespace wonder::nn

#endif  // WONDER_NN_LOSSES_HPP
