// The diagnostic on-board oracle: its scores are the simulator's exact change of J for the
// UAV's candidates under the context (checked against evaluating each plan by hand), and the
// deployable planner with those scores keeps C = 1 in episodes while reporting that it
// evaluated plans.
#include <cstdint>
#include <string_view>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/harness/onboard_oracle.hpp>
#include <wonder/swarm/episode.hpp>

#include "onboard/fixtures.hpp"

using namespace wonder;
using namespace wonder::harness;
using wonder::onboard::testing::map_of;
using wonder::onboard::testing::onboard_at;
using wonder::onboard::testing::random_feasible;
using wonder::onboard::testing::small_params;
using wonder::onboard::testing::small_scene;

TEST_CASE("the on-board oracle scores each candidate by the exact change of J") {
    const std::uint64_t seed = 41;
    CAPTURE(seed);
    swarm::RadioEnvironment env(small_scene(3), small_params());
    Rng rng(seed);
    env.set_positions(random_feasible(env.lattice(), 5, rng));
    const auto map = map_of(env);
    const onboard::OnboardEnvironment onboard = onboard_at(env, *map);
    const OnboardOracleModel model(env);
    // Context: UAV 0 committed its last candidate.
    const AgentId first = agent_at(0);
    const auto& c0 = env.candidates(first);
    REQUIRE(!c0.empty());
    const CandidateIndex last{static_cast<CandidateIndex::rep_type>(c0.size() - 1)};
    const std::vector<Commit<swarm::Trajectory>> context{{first, last, c0.back(), 0, 0.0F}};
    for (std::size_t i = 1; i < env.agent_count(); ++i) {
        CAPTURE(i);
        const AgentId agent = agent_at(i);
        CandidateScores scores;
        model.score(onboard::agent_view(onboard, agent), context, scores);
        REQUIRE(scores.size() == env.candidates(agent).size());
        JointPlan plan(env.agent_count());
        plan.assign(first, last);
        const double before = env.evaluate(plan).score;
        for (std::size_t k = 0; k < scores.size(); ++k) {
            plan.assign(agent, CandidateIndex{static_cast<CandidateIndex::rep_type>(k)});
            const double expected = env.evaluate(plan).score - before;
            CHECK(scores.score(k) == doctest::Approx(expected).epsilon(1e-5));
        }
    }
    CHECK(model.evaluations() > 0);
}

TEST_CASE("the on-board oracle methods run episodes, and the guarded one keeps C = 1") {
    swarm::MethodRegistry registry = swarm::builtin_methods();
    add_onboard_oracle_methods(registry);
    swarm::EpisodeConfig config;
    config.uavs = 5;
    config.warmup_steps = 5;
    config.method_steps = 10;
    config.seed = 2;
    for (const char* name : {"wonder-oracle-onboard", "wonder-oracle-onboard-unguarded"}) {
        CAPTURE(name);
        swarm::RadioEnvironment env(small_scene(3), small_params());
        const auto result = swarm::run_episode(env, registry, name, config);
        std::size_t decisions = 0;
        for (const auto& s : result.steps) {
            if (s.decision) {
                ++decisions;
                CHECK(s.stats.negotiated);
                CHECK(s.stats.evaluations > 0);  // not a deployable decision
            }
            if (s.phase == swarm::EpisodePhase::method &&
                std::string_view(name) == "wonder-oracle-onboard") {
                CHECK(s.connectivity == 1.0);
            }
        }
        CHECK(decisions > 0);
    }
}
