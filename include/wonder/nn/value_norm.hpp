//! @file value_norm.hpp
//! @brief MAPPO's value normalisation (`yu2022surprising`, on-policy's onpolicy/utils/valuenorm.py
//! with its defaults): the critic learns returns standardised by a running mean and variance, so
//! the scale of the reward does not set the size of the critic's steps.
//!
//! State: exponential moving averages m (mean) and q (mean of squares) of the returns, and the
//! debiasing term d, all 0 at first. update(batch) with the batch's mean and mean of squares:
//!   m <- beta m + (1 - beta) mean,  q <- beta q + (1 - beta) mean(x^2),  d <- beta d + (1 - beta),
//! beta = 0.99999 (one step per batch: on-policy's per_element_update is off). The debiased
//! statistics are mu = m / max(d, eps) and var = max(q / max(d, eps) - mu^2, 1e-2), eps = 1e-5;
//! normalize(x) = (x - mu) / sqrt(var) and denormalize(y) = y sqrt(var) + mu.
//! After t updates d = 1 - beta^t, so mu is the EMA with weights beta^(t-k) (1 - beta) divided by
//! their sum; tests/nn/value_norm.test.cpp checks that closed form.
#ifndef WONDER_NN_VALUE_NORM_HPP
#define WONDER_NN_VALUE_NORM_HPP

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include <wonder/error.hpp>

namespace wonder::nn {

//! Constants of a ValueNorm; the defaults are on-policy's.
struct ValueNormParams {
    double beta = 0.99999;       //!< weight of the old statistics per update
    double epsilon = 1e-5;       //!< floor of the debiasing term
    double min_variance = 1e-2;  //!< floor of the debiased variance

    //! Throws wonder::Error naming the parameter out of range.
    void validate() const {
        if (!(beta > 0.0 && beta < 1.0)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "value norm beta ", beta,
                                 " (need a value in (0, 1))");
        }
        if (!(epsilon > 0.0) || !std::isfinite(epsilon) || !(min_variance > 0.0) ||
            !std::isfinite(min_variance)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "value norm epsilon ", epsilon,
                                 ", minimum variance ", min_variance,
                                 " (need positive finite values)");
        }
    }
};

//! Running statistics of scalar returns (file comment). A value type; its state (mean,
//! mean_square, debiasing_term) is what a trainer saves to resume.
class ValueNorm {
public:
    ValueNorm() = default;
    explicit ValueNorm(ValueNormParams params) : params_(params) { params_.validate(); }

    //! A normaliser resumed from saved state; throws on non-finite state or a debiasing term
    //! outside [0, 1).
    ValueNorm(ValueNormParams params, double mean, double mean_square, double debiasing_term)
        : ValueNorm(params) {
        if (!std::isfinite(mean) || !std::isfinite(mean_square) ||
            !(debiasing_term >= 0.0 && debiasing_term < 1.0)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "value norm state mean ", mean,
                                 ", mean square ", mean_square, ", debiasing term ", debiasing_term,
                                 " (need finite values and a debiasing term in [0, 1))");
        }
        mean_ = mean;
        mean_square_ = mean_square;
        debiasing_ = debiasing_term;
    }

    //! One update with a batch of returns (every entry of `returns`, any shape).
    void update(const Eigen::MatrixXd& returns) {
        if (returns.size() == 0) {
            wonder::detail::fail(ErrorCode::invalid_argument, "value norm update with no returns");
        }
        if (!returns.allFinite()) {
            wonder::detail::fail(ErrorCode::invalid_input,
                                 "value norm update with a non-finite return");
        }
        const double b = params_.beta;
        mean_ = b * mean_ + (1.0 - b) * returns.mean();
        mean_square_ = b * mean_square_ + (1.0 - b) * returns.array().square().mean();
        debiasing_ = b * debiasing_ + (1.0 - b);
    }

    //! The debiased mean mu.
    [[nodiscard]] double mean() const noexcept {
        return mean_ / std::max(debiasing_, params_.epsilon);
    }

    //! The debiased variance, at least min_variance.
    [[nodiscard]] double variance() const noexcept {
        const double mu = mean();
        return std::max(mean_square_ / std::max(debiasing_, params_.epsilon) - mu * mu,
                        params_.min_variance);
    }

    //! (x - mu) / sqrt(var), entrywise.
    [[nodiscard]] Eigen::MatrixXd normalize(const Eigen::MatrixXd& x) const {
        return ((x.array() - mean()) / std::sqrt(variance())).matrix();
    }

    //! y sqrt(var) + mu, entrywise: the inverse of normalize.
    [[nodiscard]] Eigen::MatrixXd denormalize(const Eigen::MatrixXd& y) const {
        return (y.array() * std::sqrt(variance()) + mean()).matrix();
    }

    [[nodiscard]] const ValueNormParams& params() const noexcept { return params_; }
    //! The raw (biased) running mean m.
    [[nodiscard]] double running_mean() const noexcept { return mean_; }
    //! The raw (biased) running mean of squares q.
    [[nodiscard]] double running_mean_square() const noexcept { return mean_square_; }
    //! d = 1 - beta^t after t updates from the start.
    [[nodiscard]] double debiasing_term() const noexcept { return debiasing_; }

private:
    ValueNormParams params_;
    double mean_ = 0.0;
    double mean_square_ = 0.0;
    double debiasing_ = 0.0;
};

}  // namespace wonder::nn

#endif  // WONDER_NN_VALUE_NORM_HPP
