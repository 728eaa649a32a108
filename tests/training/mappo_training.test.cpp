// MAPPO training: PPO on a synthetic batch whose better candidate is known raises its
// probability; rollouts of the sampling planner in an episode give well-formed steps (one per
// decision state, the critic's concatenated state, rewards equal to the evaluated change of J);
// a trainer saved and resumed continues bit for bit.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/swarm/episode.hpp>
#include <wonder/training/mappo_training.hpp>

#include "onboard/fixtures.hpp"

using namespace wonder;
using namespace wonder::training;
using wonder::onboard::testing::small_params;
using wonder::onboard::testing::small_scene;

namespace {

std::string bytes_of(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Rollout episodes of the sampling planner: `count` of them, 4 UAVs, 10 learned steps (two
// decision states at H = 5).
MappoRollouts rollouts_of(const MappoTrainer& trainer, std::uint64_t seed, std::size_t count) {
    MappoRollouts out;
    for (std::size_t e = 0; e < count; ++e) {
        swarm::RadioEnvironment env(small_scene(3), small_params());
        std::vector<MappoStep> steps;
        MappoRolloutMethod method(trainer.actor(), trainer.critic(), steps);
        swarm::EpisodeConfig config;
        config.uavs = 4;
        config.warmup_steps = 5;
        config.method_steps = 10;
        config.seed = derive_seed(seed, e);
        (void)swarm::run_episode(env, method, config, "rollout");
        out.episodes.push_back(std::move(steps));
    }
    return out;
}

}  // namespace

TEST_CASE("MAPPO update raises the probability of the candidate that pays") {
    const std::uint64_t seed = 97;
    CAPTURE(seed);
    MappoTrainer trainer(2, seed);
    Rng rng(seed);
    // Three candidates told apart by one feature; candidate 1 pays 1, the others 0.
    Eigen::MatrixXd x = Eigen::MatrixXd::Zero(onboard::deployment_input_size, 3);
    for (Eigen::Index k = 0; k < 3; ++k) {
        x(0, k) = static_cast<double>(k);
        x(1, k) = 1.0;
    }
    const double p0 = trainer.actor().policy(x).probabilities(1);
    for (int it = 0; it < 5; ++it) {
        MappoRollouts batch;
        for (int n = 0; n < 16; ++n) {
            const nn::Categorical pi = trainer.actor().policy(x);
            const Eigen::Index a = nn::MappoActor::draw(pi.probabilities, rng.uniform());
            MappoStep step;
            step.decisions.push_back({x, a, pi.log_probabilities(a), 0.0});
            step.state = Eigen::VectorXd::Zero(2 * onboard::observation_size);
            step.reward = a == 1 ? 1.0 : 0.0;
            batch.episodes.push_back({step});
        }
        const MappoUpdate u = trainer.update(batch);
        CHECK(u.decisions == 16);
        CHECK(std::isfinite(u.value_loss));
    }
    CHECK(trainer.updates() == 5);
    CHECK(trainer.actor().policy(x).probabilities(1) > p0 + 0.05);
    CHECK(trainer.value_norm().debiasing_term() > 0.0);
}

TEST_CASE("MAPPO rollouts: one step per decision state, the team's change of J as reward") {
    const std::uint64_t seed = derive_seed(97, 2);
    CAPTURE(seed);
    const MappoTrainer trainer(4, seed);
    const MappoRollouts r = rollouts_of(trainer, seed, 1);
    REQUIRE(r.episodes.size() == 1);
    REQUIRE(r.episodes[0].size() == 2);
    for (const MappoStep& s : r.episodes[0]) {
        CHECK(s.state.size() == static_cast<Eigen::Index>(4 * onboard::observation_size));
        CHECK(s.decisions.size() <= 4);
        CHECK(!s.decisions.empty());
        CHECK(std::isfinite(s.reward));
        for (const nn::MappoDecision& d : s.decisions) {
            REQUIRE(d.action < d.features.cols());
            CHECK(d.old_log_prob ==
                  doctest::Approx(trainer.actor().policy(d.features).log_probabilities(d.action)));
        }
    }
    // The reward is J of the joint plan minus J now: replay the first decision state.
    swarm::RadioEnvironment env(small_scene(3), small_params());
    std::vector<MappoStep> steps;
    MappoRolloutMethod method(trainer.actor(), trainer.critic(), steps);
    swarm::EpisodeConfig config;
    config.uavs = 4;
    config.warmup_steps = 5;
    config.method_steps = 5;
    config.seed = derive_seed(seed, 0);
    const auto result = swarm::run_episode(env, method, config, "rollout");
    REQUIRE(steps.size() == 1);
    CHECK(steps[0].reward == r.episodes[0][0].reward);
    CHECK(steps[0].state == r.episodes[0][0].state);
    (void)result;
}

TEST_CASE("a MAPPO trainer saved and resumed continues bit for bit") {
    const std::uint64_t seed = derive_seed(97, 3);
    CAPTURE(seed);
    MappoTrainer whole(4, seed);
    const MappoRollouts first = rollouts_of(whole, seed, 1);
    (void)whole.update(first);
    const auto dir = std::filesystem::temp_directory_path();
    const auto path = dir / "wonder-mappo-checkpoint.wnn";
    whole.save(path, {{"seed", std::to_string(seed)}});
    MappoTrainer resumed = MappoTrainer::resume(path);
    CHECK(resumed.updates() == 1);
    CHECK(resumed.value_norm().running_mean() == whole.value_norm().running_mean());
    const MappoRollouts second = rollouts_of(whole, derive_seed(seed, 1), 1);
    const MappoRollouts again = rollouts_of(resumed, derive_seed(seed, 1), 1);
    REQUIRE(second.episodes[0].size() == again.episodes[0].size());
    CHECK(second.episodes[0][0].reward == again.episodes[0][0].reward);
    (void)whole.update(second);
    (void)resumed.update(again);
    CHECK(whole.actor().network().parameters() == resumed.actor().network().parameters());
    CHECK(whole.critic().network().parameters() == resumed.critic().network().parameters());
    const auto a = dir / "wonder-mappo-a.wnn";
    const auto b = dir / "wonder-mappo-b.wnn";
    whole.save(a, {});
    resumed.save(b, {});
    CHECK(bytes_of(a) == bytes_of(b));
    // The file is a MAPPO bundle the method loads.
    const harness::MappoBundle bundle = harness::load_mappo_bundle(a);
    CHECK(bundle.actor->network().parameters() == whole.actor().network().parameters());
    // Not a checkpoint: a MAPPO file without the trainer's state.
    harness::save_mappo_bundle(b, whole.actor(), &whole.critic(), {});
    CHECK_THROWS_WITH_AS((void)MappoTrainer::resume(b),
                         doctest::Contains("has no \"mappo adam steps\""), Error);
    for (const auto& p : {path, a, b}) {
        std::filesystem::remove(p);
    }
}
