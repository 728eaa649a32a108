// The deployable MAPPO planner against a brute-force reading of the same actor: each UAV's
// choice is the argmax of the logits of its candidates' on-board inputs (written column by
// column with DeploymentInput, the empty context), its log-probability that of the softmax;
// sampling is keyed by (seed, UAV) and so repeats; an actor of the wrong width is refused.
#include <cmath>
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/mappo_actor.hpp>
#include <wonder/onboard/deployment_input.hpp>
#include <wonder/onboard/mappo_planner.hpp>
#include <wonder/swarm/radio_environment.hpp>

#include "onboard/fixtures.hpp"

using namespace wonder;
using namespace wonder::onboard;
using wonder::onboard::testing::map_of;
using wonder::onboard::testing::onboard_at;
using wonder::onboard::testing::random_feasible;
using wonder::onboard::testing::small_params;
using wonder::onboard::testing::small_scene;

namespace {

// An actor whose output layer is of order one (the 0.01 initial gain makes every logit nearly
// equal, and the argmax would test little).
nn::MappoActor lively_actor(std::uint64_t seed) {
    nn::MappoActor actor(deployment_input_size, seed);
    nn::MappoMlpParameters p = actor.network().params();
    p.output.weight *= 100.0;
    return nn::MappoActor(nn::MappoMlp(actor.network().shape(), p));
}

// UAV i's inputs written one candidate at a time.
Eigen::MatrixXd inputs_by_hand(const OnboardEnvironment& on, AgentId a) {
    const UavView& uav = on.view(a);
    const DeploymentInput input(uav, {});
    const auto& candidates = on.candidates(a);
    Eigen::MatrixXd x(static_cast<Eigen::Index>(deployment_input_size),
                      static_cast<Eigen::Index>(candidates.size()));
    std::vector<float> column(deployment_input_size);
    for (std::size_t c = 0; c < candidates.size(); ++c) {
        const auto d = candidates[c].displacement();
        input.write(candidates[c], {uav.point.ix + d[0], uav.point.iy + d[1]}, column);
        for (std::size_t f = 0; f < column.size(); ++f) {
            x(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(c)) = column[f];
        }
    }
    return x;
}

}  // namespace

TEST_CASE("MAPPO planner takes each UAV's most probable candidate from its own inputs") {
    const std::uint64_t seed = derive_seed(83, 1);
    CAPTURE(seed);
    swarm::RadioEnvironment env(small_scene(3), small_params());
    const auto map = map_of(env);
    const nn::MappoActor actor = lively_actor(seed);
    MappoPlanner planner(actor);
    Rng rng(seed);
    std::size_t moved = 0;
    for (int trial = 0; trial < 4; ++trial) {
        env.set_positions(random_feasible(env.lattice(), 6, rng));
        const OnboardEnvironment on = onboard_at(env, *map);
        const OnboardPlan plan = planner.plan(on, 0);
        CHECK(plan.negotiation.commits.empty());
        CHECK(plan.total_bits() == 0);
        REQUIRE(planner.last_decisions().size() == on.agent_count());
        for (std::size_t i = 0; i < on.agent_count(); ++i) {
            const AgentId a = agent_at(i);
            const Eigen::MatrixXd x = inputs_by_hand(on, a);
            const Eigen::VectorXd logits = actor.network().forward(x).row(0).transpose();
            Eigen::Index best = 0;
            for (Eigen::Index k = 1; k < logits.size(); ++k) {
                if (logits(k) > logits(best)) {
                    best = k;  // the first of equals
                }
            }
            REQUIRE(plan.plan.choice(a).has_value());
            CHECK(static_cast<Eigen::Index>(plan.plan.choice(a)->index()) == best);
            const MappoDecisionRecord& d = planner.last_decisions()[i];
            CHECK(d.agent == a);
            CHECK(d.action == best);
            CHECK(d.features == x);
            double z = 0.0;
            for (Eigen::Index k = 0; k < logits.size(); ++k) {
                z += std::exp(logits(k) - logits(best));
            }
            CHECK(d.log_prob == doctest::Approx(-std::log(z)));
            CHECK(d.observation == local_observation(on.view(a)));
            moved += plan.plan.choice(a) != on.hover_candidate(a) ? 1 : 0;
        }
    }
    CHECK(moved > 0);
}

TEST_CASE("MAPPO planner samples from the policy keyed by seed and UAV") {
    const std::uint64_t seed = derive_seed(83, 2);
    CAPTURE(seed);
    swarm::RadioEnvironment env(small_scene(3), small_params());
    const auto map = map_of(env);
    Rng rng(seed);
    env.set_positions(random_feasible(env.lattice(), 6, rng));
    const OnboardEnvironment on = onboard_at(env, *map);
    const nn::MappoActor actor(deployment_input_size, seed);  // near-uniform: draws differ
    MappoPlanner a(actor, true);
    MappoPlanner b(actor, true);
    std::size_t differ = 0;
    for (std::uint64_t s = 0; s < 4; ++s) {
        const OnboardPlan pa = a.plan(on, derive_seed(seed, s));
        const OnboardPlan pb = b.plan(on, derive_seed(seed, s));
        CHECK(pa.plan == pb.plan);
        differ += pa.plan == a.plan(on, derive_seed(seed, s + 100)).plan ? 0 : 1;
        for (std::size_t i = 0; i < on.agent_count(); ++i) {
            const MappoDecisionRecord& d = b.last_decisions()[i];
            const nn::Categorical pi = actor.policy(d.features);
            CHECK(d.log_prob == doctest::Approx(pi.log_probabilities(d.action)));
            Rng draw(derive_seed(derive_seed(seed, s), i));
            CHECK(d.action == nn::MappoActor::draw(pi.probabilities, draw.uniform()));
        }
    }
    CHECK(differ > 0);
    const nn::MappoActor narrow(10, 1);
    CHECK_THROWS_WITH_AS(MappoPlanner{narrow}, doctest::Contains("takes 10 features"), Error);
}
