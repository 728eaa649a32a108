// Stage 1 on a small city: labelled situations from a labelling episode become samples whose
// features are the on-board deployment inputs, the pretraining lowers the objective and raises
// the per-UAV recall, the quality measures equal values computed here, and the trained model
// negotiates on board.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/onboard/world_model.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/training/data_generation.hpp>
#include <wonder/training/world_model_training.hpp>

#include "onboard/fixtures.hpp"

using namespace wonder;
using namespace wonder::onboard;
using namespace wonder::training;
using wonder::onboard::testing::map_of;
using wonder::onboard::testing::onboard_at;
using wonder::onboard::testing::small_params;
using wonder::onboard::testing::small_scene;

TEST_CASE("spearman equals the closed form on small cases") {
    const std::vector<double> a{1, 2, 3, 4, 5};
    CHECK(spearman(a, std::vector<double>{2, 4, 6, 8, 10}) == doctest::Approx(1.0));
    CHECK(spearman(a, std::vector<double>{5, 4, 3, 2, 1}) == doctest::Approx(-1.0));
    // 1 - 6 sum d^2 / (n (n^2 - 1)) with d = (0, 0, 1, -1, 0): 1 - 12/120 = 0.9.
    CHECK(spearman(a, std::vector<double>{1, 2, 4, 3, 5}) == doctest::Approx(0.9));
    // Ties take the average rank: (1, 2.5, 2.5, 4) against (1, 2, 3, 4).
    const double r = spearman(std::vector<double>{1, 2, 2, 3}, std::vector<double>{1, 2, 3, 4});
    CHECK(r == doctest::Approx(4.5 / std::sqrt(4.5 * 5.0)));
    CHECK(spearman(a, std::vector<double>{3, 3, 3, 3, 3}) == 0.0);
}

TEST_CASE("stage 1: situations to samples, pretraining, recall, negotiating on board") {
    const std::uint64_t seed = derive_seed(67, 2);
    CAPTURE(seed);
    swarm::EpisodeConfig config;
    config.uavs = 5;
    config.warmup_steps = 5;
    config.method_steps = 10;
    const SampleSet set = generate_samples(small_scene(), small_params(), config,
                                           swarm::MethodOptions{}, {"train", 3, 0, "f"});
    swarm::RadioEnvironment env(small_scene(), small_params());
    const auto map = map_of(env);
    WorldModelSamples samples;
    append_situations(*map, set, samples);
    REQUIRE(samples.groups == set.situations.size());
    // Features of the first situation equal the deployment input written directly.
    {
        const Situation& x = set.situations.front();
        const OnboardEnvironment on(*map, x.positions);
        std::vector<Commit<swarm::Trajectory>> context;
        for (const auto& c : x.context) {
            context.push_back({c.agent, c.candidate, c.trajectory, 1, 0.0F});
        }
        const DeploymentInput input(on.view(x.agent), context);
        std::vector<float> column(deployment_input_size);
        input.write(on.candidates(x.agent)[4], on.endpoints(x.agent)[4], column);
        CHECK(std::equal(column.begin(), column.end(),
                         samples.features.begin() + 4 * deployment_input_size));
        CHECK(samples.delta_mu[4 * 7 + 0] == doctest::Approx(x.delta_mu[4][0] / delta_unit));
    }

    nn::JepaWorldModel model(
        nn::JepaShape{.feature_dim = deployment_input_size, .latent_dim = 16, .hidden = 32}, seed);
    std::vector<std::uint32_t> all(samples.groups);
    std::iota(all.begin(), all.end(), 0U);
    const auto& w = physics::MetricParams{}.weights;
    const std::vector<double> weights(w.begin(), w.end());
    const WorldModelQuality before = world_model_quality(model, samples, all, weights);
    WorldModelTrainParams params;
    params.epochs = 40;
    params.groups_per_batch = 6;
    params.adam.learning_rate = 3e-3;
    params.seed = seed;
    std::size_t calls = 0;
    const std::vector<double> curve =
        train_world_model(model, samples, params, [&](std::size_t, const nn::JepaLoss& l) {
            CHECK(std::isfinite(l.total()));
            ++calls;
        });
    CHECK(calls == 40);
    CHECK(curve.back() < 0.5 * curve.front());
    const WorldModelQuality after = world_model_quality(model, samples, all, weights);
    CAPTURE(before.recall[2]);
    CAPTURE(after.recall[2]);
    CHECK(after.recall[2] > before.recall[2]);
    CHECK(after.spearman_pooled > before.spearman_pooled);
    CHECK(after.score_mae < before.score_mae);
    // recall@k is non-decreasing in k and recall@61 would be 1.
    for (std::size_t k = 1; k < after.recall.size(); ++k) {
        CHECK(after.recall[k] >= after.recall[k - 1]);
    }
    // The per-UAV recall@1 computed here: the predicted best is the true best.
    {
        const nn::JepaBatch b = samples.batch(all);
        const Eigen::MatrixXd p = model.predict(b.features);
        const Eigen::Map<const Eigen::VectorXd> wv(weights.data(), 7);
        std::size_t hits = 0;
        for (std::uint32_t g = 0; g < samples.groups; ++g) {
            double best_true = -1e300;
            double best_pred = -1e300;
            long arg_true = -1;
            long arg_pred = -1;
            for (std::size_t c = 0; c < b.group.size(); ++c) {
                if (b.group[c] != g) {
                    continue;
                }
                const auto col = static_cast<Eigen::Index>(c);
                if (wv.dot(b.delta_mu.col(col)) > best_true) {
                    best_true = wv.dot(b.delta_mu.col(col));
                    arg_true = static_cast<long>(c);
                }
                if (wv.dot(p.col(col)) > best_pred) {
                    best_pred = wv.dot(p.col(col));
                    arg_pred = static_cast<long>(c);
                }
            }
            hits += arg_true == arg_pred ? 1 : 0;
        }
        CHECK(after.recall[0] ==
              doctest::Approx(static_cast<double>(hits) / static_cast<double>(samples.groups)));
    }
    MESSAGE("objective " << curve.front() << " -> " << curve.back() << ", recall@3 "
                         << before.recall[2] << " -> " << after.recall[2]);

    // The trained model negotiates on board.
    env.set_positions(set.situations.front().positions);
    const OnboardEnvironment on = onboard_at(env, *map);
    const LearnedWorldModel world(model);
    const auto result = negotiate(on, world, reference::GreedyPolicy{}, NegotiationParams{});
    CHECK(result.plan.agent_count() == env.agent_count());
    CHECK(result.rounds_run >= 1);
}
