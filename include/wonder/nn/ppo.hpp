//! @file ppo.hpp
//! @brief The parts of PPO (Schulman et al. 2017) that every categorical policy of wonder shares:
//! the softmax over a decision's logits, the clipped surrogate with its entropy bonus and their
//! gradient with respect to the logits, and generalised advantage estimation. The learned
//! election (election_actor.hpp, a pool plus End) and MAPPO's actor (mappo_actor.hpp, a
//! feasible set) both call ppo_surrogate, so the objective is written once.
//!
//! For one decision with logits l (K entries), chosen action a, old log-probability
//! log pi_old(a), advantage A, clip eps and entropy coefficient c, over a batch of n decisions:
//!   p = softmax(l), rho = exp(log p_a - log pi_old(a)), H = -sum_j p_j log p_j,
//!   policy term  -min(rho A, clip(rho, 1 - eps, 1 + eps) A) / n,
//!   entropy term -c H / n.
//! Gradients with respect to l: -A rho (onehot(a) - p) / n while the unclipped branch is the
//! minimum (the clipped one is flat in l), and c p_j (log p_j + H) / n for the entropy term.
//! tests/nn/ppo.test.cpp checks both against central finite differences and the closed forms.
#ifndef WONDER_NN_PPO_HPP
#define WONDER_NN_PPO_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include <Eigen/Core>

#include <wonder/error.hpp>

namespace wonder::nn {

//! The categorical distribution of a decision's logits.
struct Categorical {
    Eigen::VectorXd probabilities;      //!< softmax(l)
    Eigen::VectorXd log_probabilities;  //!< l - logsumexp(l)
    double entropy = 0.0;               //!< -sum p log p
};

//! softmax of `logits` (at least one, all finite), computed with the largest logit subtracted.
[[nodiscard]] inline Categorical categorical(const Eigen::VectorXd& logits) {
    if (logits.size() == 0 || !logits.allFinite()) {
        wonder::detail::fail(ErrorCode::invalid_argument, "categorical over ", logits.size(),
                             " logits", logits.size() == 0 ? "" : " holding a non-finite value",
                             " (need at least one, all finite)");
    }
    const double top = logits.maxCoeff();
    const Eigen::ArrayXd e = (logits.array() - top).exp();
    const double lse = top + std::log(e.sum());
    Categorical c;
    c.probabilities = (e / e.sum()).matrix();
    c.log_probabilities = (logits.array() - lse).matrix();
    c.entropy = -(c.probabilities.array() * c.log_probabilities.array()).sum();
    return c;
}

//! One decision's share of the PPO objective (file comment).
struct PpoSurrogate {
    double policy = 0.0;   //!< -min(rho A, clip(rho) A) / n
    double entropy = 0.0;  //!< -c H / n
    bool clipped = false;  //!< the clipped branch is the minimum (no policy gradient)
    double ratio = 1.0;    //!< rho
};

//! The clipped surrogate and entropy bonus of one decision in a batch of `batch` decisions;
//! adds their gradient with respect to the logits to `d_logits` (resized and zeroed by the
//! caller to logits.size()) when it is not null. Throws wonder::Error on an action outside the
//! logits or a batch size below 1.
inline PpoSurrogate ppo_surrogate(const Eigen::VectorXd& logits,
                                  Eigen::Index action,
                                  double old_log_prob,
                                  double advantage,
                                  double clip,
                                  double entropy_coefficient,
                                  double batch,
                                  Eigen::VectorXd* d_logits = nullptr) {
    if (action < 0 || action >= logits.size()) {
        wonder::detail::fail(ErrorCode::invalid_argument, "PPO action ", action, " of ",
                             logits.size(), " logits");
    }
    if (!(batch >= 1.0)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "PPO batch of ", batch,
                             " decisions (need at least 1)");
    }
    if (d_logits != nullptr && d_logits->size() != logits.size()) {
        wonder::detail::fail(ErrorCode::invalid_argument, "PPO logit gradient of ",
                             d_logits->size(), " entries for ", logits.size(), " logits");
    }
    const Categorical pi = categorical(logits);
    const Eigen::VectorXd& p = pi.probabilities;
    const Eigen::VectorXd& log_p = pi.log_probabilities;
    PpoSurrogate out;
    const double ratio = std::exp(log_p(action) - old_log_prob);
    const double a = advantage;
    const double clipped = std::clamp(ratio, 1.0 - clip, 1.0 + clip);
    out.clipped = ratio * a > clipped * a;  // min picks the clipped branch
    out.ratio = ratio;
    out.policy = -std::min(ratio * a, clipped * a) / batch;
    out.entropy = -entropy_coefficient * pi.entropy / batch;
    if (d_logits != nullptr) {
        if (!out.clipped) {
            // d(-rho A)/dl = -A rho (onehot(a) - p).
            Eigen::VectorXd onehot = Eigen::VectorXd::Zero(logits.size());
            onehot(action) = 1.0;
            *d_logits += (-a * ratio / batch) * (onehot - p);
        }
        // d(-c H)/dl_j = c p_j (log p_j + H).
        *d_logits +=
            (entropy_coefficient / batch) * (p.array() * (log_p.array() + pi.entropy)).matrix();
    }
    return out;
}

//! Generalised advantage estimation over one episode of T steps: values has T + 1 entries (the
//! last is the bootstrap value, 0 at a terminal state). Returns the advantages; the critic's
//! targets are advantages + values[0..T).
[[nodiscard]] inline std::vector<double> generalised_advantages(std::span<const double> rewards,
                                                                std::span<const double> values,
                                                                double gamma,
                                                                double lambda) {
    if (values.size() != rewards.size() + 1) {
        wonder::detail::fail(ErrorCode::invalid_argument, "GAE: ", rewards.size(), " rewards need ",
                             rewards.size() + 1, " values, got ", values.size());
    }
    if (!(gamma >= 0.0 && gamma <= 1.0) || !(lambda >= 0.0 && lambda <= 1.0)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "GAE: gamma ", gamma, ", lambda ", lambda,
                             " (need values in [0, 1])");
    }
    std::vector<double> advantages(rewards.size());
    double running = 0.0;
    for (std::size_t t = rewards.size(); t-- > 0;) {
        const double delta = rewards[t] + gamma * values[t + 1] - values[t];
        running = delta + gamma * lambda * running;
        advantages[t] = running;
    }
    return advantages;
}

}  // namespace wonder::nn

#endif  // WONDER_NN_PPO_HPP
