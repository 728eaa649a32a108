//! @file value_loss.hpp
//! @brief MAPPO's critic loss: the clipped Huber value loss of on-policy's
//! R_MAPPO.cal_value_loss (onpolicy/algorithms/r_mappo/r_mappo.py) with its defaults
//! use_clipped_value_loss, use_huber_loss (delta 10) and use_valuenorm. Clipping the value
//! keeps the critic near the predictions it made when the rollout was collected, as PPO's ratio
//! clip does for the actor.
//!
//! Per sample, with v the critic's prediction, v_old its prediction at collection time (both in
//! the normalised space the critic learns in), t = ValueNorm::normalize(return) the target and
//! c the PPO clip 0.2:
//!   v_c = v_old + clamp(v - v_old, -c, c),
//!   l = max(Huber(t - v), Huber(t - v_c)),
//! and the loss is the mean of l over the batch. Gradient: the branch the max takes; the clipped
//! branch carries none once |v - v_old| > c (the clamp is flat there); at a tie each branch
//! takes half, as PyTorch's torch.max splits it. tests/nn/value_loss.test.cpp checks hand values
//! on both sides of delta and of the clip and the gradient by finite differences.
//!
//! on-policy updates the normaliser with the batch's returns inside cal_value_loss, just before
//! normalising them. Here the loss does not change the normaliser: the trainer calls
//! ValueNorm::update(returns) first, which keeps the loss a function of its inputs. The weight
//! on this loss (on-policy's value_loss_coef) is the caller's.
#ifndef WONDER_NN_VALUE_LOSS_HPP
#define WONDER_NN_VALUE_LOSS_HPP

#include <cmath>

#include <Eigen/Core>

#include <wonder/error.hpp>
#include <wonder/nn/losses.hpp>
#include <wonder/nn/value_norm.hpp>

namespace wonder::nn {

//! Constants of the clipped value loss; the defaults are on-policy's.
struct ValueLossParams {
    double clip = 0.2;          //!< clip_param, shared with the actor's ratio clip
    double huber_delta = 10.0;  //!< huber_delta

    //! Throws wonder::Error naming the parameter out of range.
    void validate() const {
        if (!(clip > 0.0) || !std::isfinite(clip)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "value loss clip ", clip,
                                 " (need a positive finite value)");
        }
        detail::check_huber_delta(huber_delta);
    }
};

//! The clipped Huber value loss (file comment) of predictions `values` against `returns`,
//! normalised by `norm` (nullptr: the returns are the targets as they are, on-policy without
//! value normalisation). `old_values` are the predictions at collection time. All three have
//! one shape. Writes dL/dvalues to `grad` when it is not null.
[[nodiscard]] inline double clipped_value_loss(const Eigen::MatrixXd& values,
                                               const Eigen::MatrixXd& old_values,
                                               const Eigen::MatrixXd& returns,
                                               const ValueNorm* norm,
                                               const ValueLossParams& params = {},
                                               Eigen::MatrixXd* grad = nullptr) {
    detail::check_same_shape(values, old_values, "clipped value loss (old values)");
    detail::check_same_shape(values, returns, "clipped value loss (returns)");
    params.validate();
    if (!values.allFinite() || !old_values.allFinite() || !returns.allFinite()) {
        wonder::detail::fail(ErrorCode::invalid_input,
                             "clipped value loss: a non-finite value, old value or return");
    }
    const Eigen::ArrayXXd target = (norm != nullptr ? norm->normalize(returns) : returns).array();
    const Eigen::ArrayXXd step = values.array() - old_values.array();
    const Eigen::ArrayXXd clipped = old_values.array() + step.max(-params.clip).min(params.clip);
    const Eigen::ArrayXXd error = target - values.array();
    const Eigen::ArrayXXd error_clipped = target - clipped;
    const Eigen::ArrayXXd loss = detail::huber_values(error, params.huber_delta);
    const Eigen::ArrayXXd loss_clipped = detail::huber_values(error_clipped, params.huber_delta);
    const double n = static_cast<double>(values.size());
    if (grad != nullptr) {
        // d/dv of Huber(t - v) is -slope(t - v); of Huber(t - v_c), -slope(t - v_c) while the
        // clamp passes v through (|v - v_old| <= c, PyTorch's clamp passes the bounds too).
        const Eigen::ArrayXXd d_plain = -detail::huber_slopes(error, params.huber_delta);
        const Eigen::ArrayXXd d_clipped =
            (step.abs() <= params.clip)
                .select(-detail::huber_slopes(error_clipped, params.huber_delta), 0.0);
        const Eigen::ArrayXXd d =
            (loss > loss_clipped)
                .select(d_plain,
                        (loss < loss_clipped).select(d_clipped, 0.5 * (d_plain + d_clipped)));
        *grad = (d / n).matrix();
    }
    return loss.max(loss_clipped).sum() / n;
}

}  // namespace wonder::nn

#endif  // WONDER_NN_VALUE_LOSS_HPP
