// Labels from real negotiation rounds: the recording method decides exactly as wonder-oracle,
// and every recorded situation's metric changes equal a direct evaluation of the plans.
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/swarm/episode.hpp>
#include <wonder/swarm/methods.hpp>
#include <wonder/training/data_generation.hpp>
#include <wonder/training/labelling.hpp>

#include "onboard/fixtures.hpp"

using namespace wonder;
using namespace wonder::swarm;
using namespace wonder::training;
using wonder::onboard::testing::small_params;
using wonder::onboard::testing::small_scene;

TEST_CASE("labelling episodes decide as wonder-oracle and record exact metric changes") {
    EpisodeConfig config;
    config.uavs = 5;
    config.warmup_steps = 5;
    config.method_steps = 10;
    config.seed = 3;
    MethodOptions options;
    // The reference episode of wonder-oracle.
    RadioEnvironment env(small_scene(3), small_params());
    const EpisodeResult reference =
        run_episode(env, builtin_methods(), "wonder-oracle", config, options);
    // The labelling episode through the library's generator.
    const SampleSet set = generate_samples(small_scene(3), small_params(), config, options,
                                           {"train", 3, 3, "test-fingerprint"});
    CHECK(set.uavs == 5);
    CHECK(set.fingerprint == "test-fingerprint");
    REQUIRE(set.situations.size() > 5);
    // Same decisions: replay the labelling method and compare every state.
    RadioEnvironment replay_env(small_scene(3), small_params());
    LabelSink sink;
    LabellingOracleMethod method(options.negotiation, sink);
    const EpisodeResult replay = run_episode(replay_env, method, config, "labelling");
    REQUIRE(replay.steps.size() == reference.steps.size());
    for (std::size_t t = 0; t < replay.steps.size(); ++t) {
        CAPTURE(t);
        CHECK(replay.steps[t].positions == reference.steps[t].positions);
    }
    // Exact labels: re-evaluate some situations with the simulator.
    RadioEnvironment check_env(small_scene(3), small_params());
    std::size_t checked = 0;
    std::size_t with_context = 0;
    for (std::size_t s = 0; s < set.situations.size(); s += 3) {
        const Situation& x = set.situations[s];
        check_env.set_positions(x.positions);
        JointPlan plan(x.positions.size());
        for (const auto& c : x.context) {
            plan.assign(c.agent, c.candidate);
            CHECK(check_env.candidates(c.agent)[c.candidate.index()] == c.trajectory);
        }
        with_context += x.context.empty() ? 0 : 1;
        const PlanValue before = check_env.evaluate(plan);
        REQUIRE(x.delta_mu.size() == check_env.candidates(x.agent).size());
        for (std::size_t k = 0; k < x.delta_mu.size(); k += 10) {
            const PlanValue after = check_env.evaluate(
                plan.with(x.agent, CandidateIndex{static_cast<std::uint32_t>(k)}));
            for (std::size_t m = 0; m < physics::metric_count; ++m) {
                CHECK(x.delta_mu[k][m] ==
                      doctest::Approx(after.metrics[m] - before.metrics[m]).epsilon(1e-5));
            }
        }
        ++checked;
    }
    CHECK(checked > 2);
    CHECK(with_context > 0);  // later rounds carry the commits of earlier ones
}
