//! @file election_actor.hpp
//! @brief The learned election of `app:election_loss`: an actor over the pool's proposals plus
//! End, a centralised critic, the PPO objective with its gradients, and the Policy that elects
//! with the actor.
//!
//! Actor: every proposal k of the pool gets a logit phi(x_k) from its features x_k
//! (election_features: the transmitted score in units of 0.01, the round as a fraction of R, log(1
//! + number of committed trajectories) and the proposal's latent); End gets psi(mean_k x_k). The
//! policy is the softmax over the K + 1 logits. Critic: V(s) from a centralised state vector s the
//! trainer chooses (it sees what no single UAV sees).
//!
//! PPO (clip epsilon 0.2, value coefficient 0.5, entropy coefficient 0.01, SPEC §3), over a
//! batch of decisions d with action a_d, old log-probability, advantage A_d and return R_d:
//!   L = mean_d[ -min(rho_d A_d, clip(rho_d, 1 - eps, 1 + eps) A_d) ]
//!     - c_ent mean_d H(pi_d) + c_v mean_d Huber(V(s_d) - R_d),  rho_d = pi(a_d) / pi_old(a_d).
//! The surrogate and entropy terms and generalised advantage estimation are ppo.hpp's, shared
//! with MAPPO's actor. The reward the trainer feeds GAE is the balanced-score improvement minus
//! lambda_c (1 - C), lambda_c = 1 (election_reward). Gradients are checked against finite
//! differences in tests/nn/election_actor.test.cpp.
#ifndef WONDER_NN_ELECTION_ACTOR_HPP
#define WONDER_NN_ELECTION_ACTOR_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include <wonder/concepts/policy.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/losses.hpp>
#include <wonder/nn/mlp.hpp>
#include <wonder/nn/model_io.hpp>
#include <wonder/nn/ppo.hpp>

namespace wonder::nn {

//! Features per proposal: score / election_score_unit, round / R, log(1 + |context|), then the
//! latent.
inline constexpr std::size_t election_base_features = 3;

//! The unit the actor sees a transmitted score in. Scores are predicted changes of J, typically
//! 1e-3 to 1e-2 (onboard::delta_unit is the same 0.01): in raw units the score feature is a
//! hundred times smaller than the others and the actor's first layer, initialised for inputs of
//! order 1, cannot tell proposals apart by it.
inline constexpr double election_score_unit = 0.01;

//! The actor's input for a pool (features x K): one column per proposal. Latents shorter than
//! latent_dim are zero-padded, longer ones cut.
template <class Trajectory>
[[nodiscard]] Eigen::MatrixXd election_features(std::span<const Proposal<Trajectory>> pool,
                                                std::size_t context_size,
                                                const ElectionInfo& info,
                                                std::size_t latent_dim) {
    const auto rows = static_cast<Eigen::Index>(election_base_features + latent_dim);
    Eigen::MatrixXd x = Eigen::MatrixXd::Zero(rows, static_cast<Eigen::Index>(pool.size()));
    const double round = static_cast<double>(info.round) /
                         static_cast<double>(std::max<std::uint32_t>(1, info.round_limit));
    const double context = std::log1p(static_cast<double>(context_size));
    for (std::size_t k = 0; k < pool.size(); ++k) {
        const auto c = static_cast<Eigen::Index>(k);
        x(0, c) = pool[k].score / election_score_unit;
        x(1, c) = round;
        x(2, c) = context;
        const std::size_t n = std::min(latent_dim, pool[k].latent.size());
        for (std::size_t j = 0; j < n; ++j) {
            x(static_cast<Eigen::Index>(election_base_features + j), c) = pool[k].latent[j];
        }
    }
    return x;
}

//! Reward of one election step: J improvement minus lambda_c (1 - C).
[[nodiscard]] inline double election_reward(double score_before,
                                            double score_after,
                                            double connectivity_after,
                                            double lambda_c = 1.0) noexcept {
    return (score_after - score_before) - lambda_c * (1.0 - connectivity_after);
}

//! Constants of the PPO objective (SPEC §3).
struct PpoParams {
    double clip = 0.2;
    double value_coefficient = 0.5;
    double entropy_coefficient = 0.01;
    double huber_delta = 1.0;  //!< of the critic's Huber loss
};

//! One recorded election for the PPO update.
struct ElectionSample {
    Eigen::MatrixXd features;   //!< the actor's input (election_features), features x K
    Eigen::Index action = 0;    //!< 0..K-1 a proposal, K End
    double old_log_prob = 0.0;  //!< log pi_old(action)
    double advantage = 0.0;
    double value_target = 0.0;  //!< the critic's target (return)
    Eigen::VectorXd state;      //!< the critic's centralised input
};

//! The PPO objective's terms (weighted as in the objective) and their sum.
struct PpoLoss {
    double policy = 0.0;
    double entropy = 0.0;  //!< -c_ent mean H
    double value = 0.0;    //!< c_v mean Huber
    double clipped_fraction = 0.0;
    [[nodiscard]] double total() const noexcept { return policy + entropy + value; }
};

//! Gradients for the proposal head, the End head and the critic.
struct ElectionGradients {
    MlpGradients proposal;
    MlpGradients end;
    MlpGradients critic;
};

//! The actor (proposal and End heads) and the centralised critic.
class ElectionActor {
public:
    ElectionActor() = default;

    //! Seeded networks: heads of one tanh hidden layer over features_dim inputs, a critic over
    //! state_dim inputs.
    ElectionActor(std::size_t latent_dim,
                  std::size_t state_dim,
                  std::size_t hidden,
                  std::uint64_t seed)
        : latent_dim_(latent_dim) {
        const std::size_t f = election_base_features + latent_dim;
        const auto head = [&](std::size_t in, std::uint64_t stream) {
            return Mlp(MlpShape{{in, hidden, 1}, Activation::tanh, Activation::identity},
                       derive_seed(seed, stream));
        };
        proposal_ = head(f, 1);
        end_ = head(f, 2);
        critic_ = head(state_dim, 3);
    }

    [[nodiscard]] std::size_t latent_dim() const noexcept { return latent_dim_; }
    [[nodiscard]] std::size_t feature_dim() const noexcept {
        return election_base_features + latent_dim_;
    }
    [[nodiscard]] Mlp& proposal_head() noexcept { return proposal_; }
    [[nodiscard]] Mlp& end_head() noexcept { return end_; }
    [[nodiscard]] Mlp& critic() noexcept { return critic_; }
    [[nodiscard]] const Mlp& proposal_head() const noexcept { return proposal_; }
    [[nodiscard]] const Mlp& end_head() const noexcept { return end_; }
    [[nodiscard]] const Mlp& critic() const noexcept { return critic_; }

    //! The K + 1 logits (proposals, then End) for a pool's features.
    [[nodiscard]] Eigen::VectorXd logits(const Eigen::MatrixXd& features) const {
        check_features(features);
        Eigen::VectorXd out(features.cols() + 1);
        out.head(features.cols()) = proposal_.forward(features).row(0).transpose();
        out(features.cols()) = end_.forward(features.rowwise().mean())(0, 0);
        return out;
    }

    //! The policy's probabilities over the K + 1 actions.
    [[nodiscard]] Eigen::VectorXd probabilities(const Eigen::MatrixXd& features) const {
        const Eigen::VectorXd l = logits(features);
        const Eigen::VectorXd e = (l.array() - l.maxCoeff()).exp().matrix();
        return e / e.sum();
    }

    [[nodiscard]] ElectionGradients zero_gradients() const {
        return {proposal_.zero_gradients(), end_.zero_gradients(), critic_.zero_gradients()};
    }

    //! The PPO objective over `samples`; adds its gradients to `grads` when it is not null.
    PpoLoss loss(std::span<const ElectionSample> samples,
                 const PpoParams& params,
                 ElectionGradients* grads = nullptr) const {
        if (samples.empty()) {
            wonder::detail::fail(ErrorCode::invalid_argument, "PPO loss of no samples");
        }
        const double n = static_cast<double>(samples.size());
        PpoLoss out;
        for (const ElectionSample& s : samples) {
            check_features(s.features);
            const Eigen::Index k = s.features.cols();
            if (s.action < 0 || s.action > k) {
                wonder::detail::fail(ErrorCode::invalid_argument, "PPO sample action ", s.action,
                                     " for a pool of ", k, " (End is ", k, ")");
            }
            MlpCache proposal_cache;
            MlpCache end_cache;
            Eigen::VectorXd l(k + 1);
            l.head(k) = proposal_.forward(s.features, proposal_cache).row(0).transpose();
            l(k) = end_.forward(s.features.rowwise().mean(), end_cache)(0, 0);
            Eigen::VectorXd d_logits = Eigen::VectorXd::Zero(k + 1);
            const PpoSurrogate term = ppo_surrogate(l, s.action, s.old_log_prob, s.advantage,
                                                    params.clip, params.entropy_coefficient, n,
                                                    grads != nullptr ? &d_logits : nullptr);
            out.policy += term.policy;
            out.clipped_fraction += (term.clipped ? 1.0 : 0.0) / n;
            out.entropy += term.entropy;
            if (grads != nullptr) {
                (void)proposal_.backward(proposal_cache, d_logits.head(k).transpose(),
                                         grads->proposal);
                (void)end_.backward(end_cache, Eigen::MatrixXd::Constant(1, 1, d_logits(k)),
                                    grads->end);
            }

            MlpCache critic_cache;
            const Eigen::MatrixXd v = critic_.forward(s.state, critic_cache);
            Eigen::MatrixXd d_v;
            out.value += params.value_coefficient *
                         huber(v, Eigen::MatrixXd::Constant(1, 1, s.value_target),
                               params.huber_delta, grads != nullptr ? &d_v : nullptr) /
                         n;
            if (grads != nullptr) {
                (void)critic_.backward(critic_cache, (params.value_coefficient / n) * d_v,
                                       grads->critic);
            }
        }
        return out;
    }

    //! The three networks under their names, for save_models.
    [[nodiscard]] std::vector<NamedMlp> named_networks() const {
        return {
            {"election.proposal", proposal_}, {"election.end", end_}, {"election.critic", critic_}};
    }

    //! The actor held by the networks of a model file; throws wonder::Error naming a missing
    //! network or heads that do not fit together.
    [[nodiscard]] static ElectionActor from_networks(const std::vector<NamedMlp>& networks) {
        ElectionActor a;
        a.proposal_ = find_network(networks, "election.proposal");
        a.end_ = find_network(networks, "election.end");
        a.critic_ = find_network(networks, "election.critic");
        if (a.proposal_.input_size() < election_base_features ||
            a.end_.input_size() != a.proposal_.input_size() || a.proposal_.output_size() != 1 ||
            a.end_.output_size() != 1 || a.critic_.output_size() != 1) {
            wonder::detail::fail(
                ErrorCode::parse_error, "election networks do not fit together (proposal head ",
                a.proposal_.input_size(), " -> ", a.proposal_.output_size(), ", End head ",
                a.end_.input_size(), " -> ", a.end_.output_size(), ")");
        }
        a.latent_dim_ = a.proposal_.input_size() - election_base_features;
        return a;
    }

private:
    void check_features(const Eigen::MatrixXd& features) const {
        if (features.cols() == 0 || features.rows() != static_cast<Eigen::Index>(feature_dim())) {
            wonder::detail::fail(ErrorCode::invalid_argument, "election features are ",
                                 features.rows(), "x", features.cols(), "; the actor takes ",
                                 feature_dim(), " rows and a non-empty pool");
        }
    }

    std::size_t latent_dim_ = 0;
    Mlp proposal_;
    Mlp end_;
    Mlp critic_;
};

//! The Policy that elects with an ElectionActor: the most probable action (greedy), or a draw
//! from the policy with the round's shared seed, so every subgraph holding the same pool elects
//! the same proposal (concepts/policy.hpp). An empty pool is End.
struct LearnedElection {
    const ElectionActor* actor = nullptr;
    bool sample = false;

    template <class Trajectory>
    [[nodiscard]] Election elect(std::span<const Proposal<Trajectory>> pool,
                                 std::span<const Commit<Trajectory>> context,
                                 const ElectionInfo& info) const {
        if (actor == nullptr) {
            wonder::detail::fail(ErrorCode::invalid_argument, "LearnedElection has no actor");
        }
        if (pool.empty()) {
            return Election::end();
        }
        const Eigen::VectorXd p = actor->probabilities(
            election_features(pool, context.size(), info, actor->latent_dim()));
        Eigen::Index choice = 0;
        if (sample) {
            Rng rng(info.seed);
            double u = rng.uniform();
            choice = p.size() - 1;
            for (Eigen::Index i = 0; i < p.size(); ++i) {
                if (u < p(i)) {
                    choice = i;
                    break;
                }
                u -= p(i);
            }
        } else {
            (void)p.maxCoeff(&choice);  // the first of equals
        }
        return choice == static_cast<Eigen::Index>(pool.size())
                   ? Election::end()
                   : Election::pick(static_cast<std::size_t>(choice));
    }
};

}  // namespace wonder::nn

#endif  // WONDER_NN_ELECTION_ACTOR_HPP
