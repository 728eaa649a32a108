//! @file election_training.hpp
//! @brief Stage 2 of `alg:wonder_training`: the election actor trained with PPO in closed loop,
//! the world model frozen, on the pools the real protocol produces (`app:election_loss`).
//!
//! Rollouts. ElectionRolloutMethod is the deployable planner (onboard/planner.hpp: learned world
//! model behind the link guard, negotiation over the A2A graph, root-first fallbacks) whose
//! election is the actor drawing from its policy with the round's shared seed, run as the method
//! of ordinary episodes on the train scenes. It watches each negotiation (an Observer of its
//! rounds): every subgraph's election in a round is one PPO sample (its view's features, the
//! action it elected, the log-probability of that action), duplicates of one view in a round
//! counted once. A negotiation is one PPO episode of at most R steps (one per round; terminal at
//! End or after R rounds, gamma = 1).
//!
//! Reward of round r (`eq:app_election_reward`): w^T[mu(plan^{r+1}) - mu(plan^r)] -
//! lambda_c (1 - C(plan^{r+1})), plan^r being the commits before round r (the others hovering),
//! evaluated by the simulator at the end of the synchronisation period; C is the minimum over the
//! period's steps (the hard constraint holds at every step). A round whose elections ended the
//! negotiation earns 0. The simulator evaluates rewards for training only; the decisions never
//! see it.
//!
//! Critic (centralised, `app:election_loss`): V(s_r) of s_r = [the seven normalised metrics of
//! the state, J(plan^r) - J(state), r / R, committed UAVs / N, the best, mean and count of the
//! round's proposal scores over all views], changes of J in units of onboard::delta_unit.
//! Advantages by GAE(lambda) per negotiation, normalised per update batch; PPO constants of
//! `tab:training_params` (clip 0.2, value 0.5, entropy 0.01), Adam, several epochs of mini-batches
//! per batch of rollouts.
#ifndef WONDER_TRAINING_ELECTION_TRAINING_HPP
#define WONDER_TRAINING_ELECTION_TRAINING_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <numeric>
#include <set>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <wonder/concepts/observer.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/harness/deployable_method.hpp>
#include <wonder/nn/adam.hpp>
#include <wonder/nn/election_actor.hpp>
#include <wonder/onboard/planner.hpp>
#include <wonder/onboard/world_model.hpp>
#include <wonder/physics/metrics.hpp>
#include <wonder/swarm/methods.hpp>
#include <wonder/swarm/radio_environment.hpp>

namespace wonder::training {

//! Width of the critic's state s_r (file comment).
inline constexpr std::size_t election_state_dim = physics::metric_count + 6;

//! One round of one negotiation, before advantages: its samples, reward and critic state.
struct ElectionStep {
    std::vector<nn::ElectionSample> samples;  //!< the round's distinct elections
    double reward = 0.0;
    Eigen::VectorXd state;
    bool ended = false;  //!< the round's elections ended the negotiation
};

//! What the rollouts of one batch gave, one negotiation per entry.
struct ElectionRollouts {
    std::vector<std::vector<ElectionStep>> negotiations;
    std::vector<double> final_scores;  //!< J at the end of each episode
    std::vector<double> min_connectivity;
};

//! The planner's election during rollouts: the actor, sampling with the shared round seed.
using RolloutPlanner = onboard::OnboardPlanner<onboard::LearnedWorldModel, nn::LearnedElection>;

//! The deployable planner with a sampling actor, recording PPO steps (file comment).
class ElectionRolloutMethod final : public swarm::Method {
public:
    ElectionRolloutMethod(const nn::JepaWorldModel& world,
                          const nn::ElectionActor& actor,
                          onboard::PlannerOptions options,
                          ElectionRollouts& sink,
                          double lambda_c = 1.0)
        : model_(world),
          actor_(&actor),
          planner_(model_, nn::LearnedElection{&actor, true}, options),
          sink_(&sink),
          lambda_c_(lambda_c) {}

    [[nodiscard]] swarm::Decision decide(swarm::RadioEnvironment& env,
                                         const swarm::DecisionContext& ctx) override {
        if (!map_) {
            map_ = harness::static_map_of(env);
        }
        const onboard::OnboardEnvironment onboard = harness::onboard_view_of(env, *map_);
        RecordingObserver<swarm::Trajectory> seen;
        const onboard::OnboardPlan plan = planner_.plan(onboard, ctx.seed, seen);
        record(env, ctx, seen, plan);
        return harness::decision_of(plan, env);
    }

private:
    void record(swarm::RadioEnvironment& env,
                const swarm::DecisionContext& ctx,
                const RecordingObserver<swarm::Trajectory>& seen,
                const onboard::OnboardPlan& plan) {
        const std::size_t n = env.agent_count();
        const std::size_t rounds = planner_.options().negotiation.rounds;
        const Partition& partition = planner_.partition();
        const auto distance = partition.subgraph_graph().all_distances();
        const std::size_t k_dep = planner_.options().negotiation.k_dep;
        const physics::Metrics& base = env.metrics();
        JointPlan partial(n);
        PlanValue before = env.evaluate(partial);
        std::vector<ElectionStep> steps;
        std::vector<Commit<swarm::Trajectory>> so_far;
        for (const auto& round : seen.rounds) {
            ElectionStep step;
            const ElectionInfo info{round.round, static_cast<std::uint32_t>(rounds),
                                    derive_seed(ctx.seed, round.round)};
            std::set<std::vector<ProposalKey>> distinct;
            double best = -1e30;
            double sum = 0.0;
            std::size_t count = 0;
            bool any_end = false;
            for (std::size_t s = 0; s < round.views.size(); ++s) {
                const SubgraphVote vote = round.votes[s];
                const auto& view = round.views[s];
                if (vote.kind == VoteKind::abstain || view.empty()) {
                    continue;
                }
                std::vector<ProposalKey> keys;
                for (const auto& p : view) {
                    keys.push_back(p.key());
                    best = std::max(best, static_cast<double>(p.score));
                    sum += p.score;
                    ++count;
                }
                if (!distinct.insert(keys).second) {
                    continue;
                }
                // The context this subgraph knew: commits from subgraphs within K_dep hops.
                std::size_t context = 0;
                for (const auto& c : so_far) {
                    const std::size_t from = partition.subgraph_of(c.agent).index();
                    context += distance[s][from] != Graph::unreachable && distance[s][from] <= k_dep
                                   ? 1
                                   : 0;
                }
                nn::ElectionSample sample;
                sample.features =
                    nn::election_features(std::span<const Proposal<swarm::Trajectory>>(view),
                                          context, info, actor_->latent_dim());
                if (vote.kind == VoteKind::end) {
                    sample.action = static_cast<Eigen::Index>(view.size());
                    any_end = true;
                } else {
                    const auto it = std::find_if(view.begin(), view.end(), [&](const auto& p) {
                        return p.key() == vote.key;
                    });
                    sample.action = static_cast<Eigen::Index>(it - view.begin());
                }
                const Eigen::VectorXd p = actor_->probabilities(sample.features);
                sample.old_log_prob = std::log(std::max(p(sample.action), 1e-12));
                step.samples.push_back(std::move(sample));
            }
            if (step.samples.empty()) {
                break;
            }
            step.state.resize(static_cast<Eigen::Index>(election_state_dim));
            for (std::size_t m = 0; m < physics::metric_count; ++m) {
                step.state(static_cast<Eigen::Index>(m)) = base.normalised[m];
            }
            const auto at = static_cast<Eigen::Index>(physics::metric_count);
            step.state(at) = (before.score - base.score) / onboard::delta_unit;
            step.state(at + 1) = static_cast<double>(round.round) / static_cast<double>(rounds);
            step.state(at + 2) = static_cast<double>(so_far.size()) / static_cast<double>(n);
            step.state(at + 3) = count == 0 ? 0.0 : best / onboard::delta_unit;
            step.state(at + 4) =
                count == 0 ? 0.0 : sum / static_cast<double>(count) / onboard::delta_unit;
            step.state(at + 5) = static_cast<double>(count) / static_cast<double>(3 * n);
            for (const auto& c : round.commits) {
                partial.assign(c.agent, c.candidate);
                so_far.push_back(c);
            }
            const PlanValue after = env.evaluate(partial);
            step.reward =
                round.commits.empty()
                    ? 0.0
                    : nn::election_reward(before.score, after.score, after.connectivity, lambda_c_);
            step.ended = any_end && round.commits.empty();
            before = after;
            steps.push_back(std::move(step));
        }
        (void)plan;
        if (!steps.empty()) {
            sink_->negotiations.push_back(std::move(steps));
        }
    }

    onboard::LearnedWorldModel model_;
    const nn::ElectionActor* actor_;
    RolloutPlanner planner_;
    ElectionRollouts* sink_;
    double lambda_c_;
    std::unique_ptr<onboard::StaticMap> map_;
};

//! Knobs of the PPO update.
struct ElectionTrainParams {
    nn::PpoParams ppo;  //!< clip 0.2, value 0.5, entropy 0.01
    double gae_lambda = 0.95;
    double gamma = 1.0;          //!< a negotiation is at most R steps
    std::size_t epochs = 4;      //!< passes over a batch of rollouts
    std::size_t minibatch = 64;  //!< samples per gradient step
    nn::AdamParams adam{.learning_rate = 3e-4};
    std::uint64_t seed = 0;  //!< shuffles the samples
};

//! One PPO update's numbers.
struct ElectionUpdate {
    nn::PpoLoss loss;          //!< mean over the gradient steps of the first epoch
    double mean_return = 0.0;  //!< mean return of a negotiation
    double mean_reward = 0.0;  //!< mean reward of a round
    std::size_t samples = 0;
    std::size_t negotiations = 0;
    double end_share = 0.0;  //!< share of samples whose action was End
};

//! Adam state for the actor's three networks, kept across updates.
struct ElectionOptimiser {
    std::vector<nn::Adam> adam;

    ElectionOptimiser(const nn::ElectionActor& actor, const nn::AdamParams& params) {
        adam.emplace_back(actor.proposal_head().parameter_count(), params);
        adam.emplace_back(actor.end_head().parameter_count(), params);
        adam.emplace_back(actor.critic().parameter_count(), params);
    }
};

//! Advantages and returns by GAE, then PPO epochs over the batch (file comment).
inline ElectionUpdate update_election(nn::ElectionActor& actor,
                                      ElectionOptimiser& optimiser,
                                      const ElectionRollouts& rollouts,
                                      const ElectionTrainParams& params,
                                      std::uint64_t update_index) {
    ElectionUpdate u;
    std::vector<nn::ElectionSample> batch;
    double return_sum = 0.0;
    double reward_sum = 0.0;
    std::size_t rounds = 0;
    for (const auto& negotiation : rollouts.negotiations) {
        std::vector<double> rewards;
        std::vector<double> values;
        for (const ElectionStep& s : negotiation) {
            rewards.push_back(s.reward);
            values.push_back(actor.critic().forward(s.state)(0, 0));
            reward_sum += s.reward;
            ++rounds;
        }
        values.push_back(0.0);  // terminal
        const std::vector<double> adv =
            nn::generalised_advantages(rewards, values, params.gamma, params.gae_lambda);
        return_sum += std::accumulate(rewards.begin(), rewards.end(), 0.0);
        for (std::size_t t = 0; t < negotiation.size(); ++t) {
            for (nn::ElectionSample s : negotiation[t].samples) {
                s.advantage = adv[t];
                s.value_target = adv[t] + values[t];
                s.state = negotiation[t].state;
                u.end_share += s.action == s.features.cols() ? 1.0 : 0.0;
                batch.push_back(std::move(s));
            }
        }
    }
    u.negotiations = rollouts.negotiations.size();
    u.samples = batch.size();
    if (batch.empty()) {
        return u;
    }
    u.mean_return = return_sum / static_cast<double>(u.negotiations);
    u.mean_reward = reward_sum / static_cast<double>(std::max<std::size_t>(1, rounds));
    u.end_share /= static_cast<double>(batch.size());
    // Advantages normalised over the batch: the reward scale (changes of J ~1e-3) then does not
    // set the step size.
    double mean = 0.0;
    for (const auto& s : batch) {
        mean += s.advantage;
    }
    mean /= static_cast<double>(batch.size());
    double var = 0.0;
    for (const auto& s : batch) {
        var += (s.advantage - mean) * (s.advantage - mean);
    }
    const double sd = std::sqrt(var / static_cast<double>(batch.size())) + 1e-8;
    for (auto& s : batch) {
        s.advantage = (s.advantage - mean) / sd;
    }
    std::vector<std::size_t> order(batch.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    Rng rng(derive_seed(params.seed, update_index));
    std::size_t first_epoch_steps = 0;
    for (std::size_t epoch = 0; epoch < params.epochs; ++epoch) {
        for (std::size_t i = order.size(); i > 1; --i) {
            std::swap(order[i - 1], order[rng.below(i)]);
        }
        for (std::size_t at = 0; at < order.size(); at += params.minibatch) {
            std::vector<nn::ElectionSample> mb;
            for (std::size_t k = at; k < std::min(order.size(), at + params.minibatch); ++k) {
                mb.push_back(batch[order[k]]);
            }
            nn::ElectionGradients g = actor.zero_gradients();
            const nn::PpoLoss l = actor.loss(mb, params.ppo, &g);
            if (epoch == 0) {
                u.loss.policy += l.policy;
                u.loss.entropy += l.entropy;
                u.loss.value += l.value;
                u.loss.clipped_fraction += l.clipped_fraction;
                ++first_epoch_steps;
            }
            std::vector<nn::Mlp*> nets{&actor.proposal_head(), &actor.end_head(), &actor.critic()};
            const std::vector<const nn::MlpGradients*> gs{&g.proposal, &g.end, &g.critic};
            for (std::size_t k = 0; k < nets.size(); ++k) {
                Eigen::VectorXd theta = nets[k]->parameters();
                optimiser.adam[k].step(theta, nn::Mlp::gradients_to_vector(*gs[k]));
                nets[k]->set_parameters(theta);
            }
        }
    }
    const double steps = static_cast<double>(std::max<std::size_t>(1, first_epoch_steps));
    u.loss.policy /= steps;
    u.loss.entropy /= steps;
    u.loss.value /= steps;
    u.loss.clipped_fraction /= steps;
    return u;
}

}  // namespace wonder::training

#endif  // WONDER_TRAINING_ELECTION_TRAINING_HPP
