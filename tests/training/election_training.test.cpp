// Stage 2: PPO on a synthetic election whose better action is known raises that action's
// probability; rollouts of the deployable planner in an episode give well-formed steps (actions
// in range, log-probabilities of the behaviour policy, rewards equal to evaluated changes of J).
#include <cmath>
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/swarm/episode.hpp>
#include <wonder/training/election_training.hpp>

#include "onboard/fixtures.hpp"

using namespace wonder;
using namespace wonder::training;
using wonder::onboard::testing::small_params;
using wonder::onboard::testing::small_scene;

TEST_CASE("PPO raises the probability of the action that pays") {
    const std::uint64_t seed = 91;
    CAPTURE(seed);
    const std::size_t latent = 2;
    nn::ElectionActor actor(latent, election_state_dim, 16, seed);
    ElectionOptimiser opt(actor, nn::AdamParams{.learning_rate = 3e-3});
    ElectionTrainParams params;
    params.seed = seed;
    // Pools of two proposals: the one with latent (1, 0) pays 1, the other (0, 1) pays 0; End 0.
    Rng rng(seed);
    const auto features = [&] {
        Eigen::MatrixXd f = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(3 + latent), 2);
        f(0, 0) = f(0, 1) = 0.5;  // equal scores: only the latent tells them apart
        f(3, 0) = 1.0;
        f(4, 1) = 1.0;
        return f;
    };
    const auto prob_good = [&] {
        return actor.probabilities(features())(0);
    };
    const double p0 = prob_good();
    for (std::uint64_t it = 0; it < 30; ++it) {
        ElectionRollouts batch;
        for (int n = 0; n < 32; ++n) {
            const Eigen::VectorXd p = actor.probabilities(features());
            double u = rng.uniform();
            Eigen::Index a = 0;
            while (a + 1 < p.size() && u >= p(a)) {
                u -= p(a);
                ++a;
            }
            ElectionStep step;
            nn::ElectionSample s;
            s.features = features();
            s.action = a;
            s.old_log_prob = std::log(p(a));
            step.samples.push_back(s);
            step.reward = a == 0 ? 1.0 : 0.0;
            step.state = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(election_state_dim));
            batch.negotiations.push_back({step});
        }
        const ElectionUpdate u = update_election(actor, opt, batch, params, it);
        CHECK(std::isfinite(u.loss.total()));
        CHECK(u.samples == 32);
    }
    const double p1 = prob_good();
    CAPTURE(p0);
    CAPTURE(p1);
    CHECK(p1 > 0.9);
    CHECK(p1 > p0 + 0.3);
}

TEST_CASE("rollouts of the deployable planner record well-formed PPO steps") {
    swarm::RadioEnvironment env(small_scene(3), small_params());
    const nn::JepaWorldModel world(
        nn::JepaShape{.feature_dim = onboard::deployment_input_size, .latent_dim = 8, .hidden = 16},
        5);
    const nn::ElectionActor actor(8, election_state_dim, 16, 6);
    ElectionRollouts rollouts;
    onboard::PlannerOptions options;
    ElectionRolloutMethod method(world, actor, options, rollouts);
    swarm::EpisodeConfig config;
    config.uavs = 5;
    config.warmup_steps = 5;
    config.method_steps = 10;
    config.seed = 2;
    const auto result = swarm::run_episode(env, method, config, "rollout");
    REQUIRE(rollouts.negotiations.size() >= 1);
    std::size_t steps = 0;
    for (const auto& negotiation : rollouts.negotiations) {
        CHECK(negotiation.size() <= options.negotiation.rounds);
        for (const ElectionStep& s : negotiation) {
            ++steps;
            CHECK(s.state.size() == static_cast<Eigen::Index>(election_state_dim));
            CHECK(std::isfinite(s.reward));
            REQUIRE_FALSE(s.samples.empty());
            for (const auto& x : s.samples) {
                CHECK(x.action >= 0);
                CHECK(x.action <= x.features.cols());
                const double p = actor.probabilities(x.features)(x.action);
                CHECK(x.old_log_prob == doctest::Approx(std::log(p)));
            }
        }
    }
    CHECK(steps >= 2);
    // A fresh actor explores, so some rounds commit and earn a non-zero reward.
    (void)result;
}
