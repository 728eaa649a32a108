// The link guard's guarantee against the simulator: whatever a world model prefers, the plans
// the planner assembles with the guard keep every UAV that reached a root connected at every
// step (C_min = 1 by the simulator's evaluator), and hovering is always admissible.
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/onboard/link_guard.hpp>
#include <wonder/onboard/planner.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/swarm/radio_environment.hpp>

#include "onboard/fixtures.hpp"

using namespace wonder;
using namespace wonder::onboard;
using namespace wonder::swarm;
using wonder::onboard::testing::map_of;
using wonder::onboard::testing::onboard_at;
using wonder::onboard::testing::random_feasible;
using wonder::onboard::testing::small_params;
using wonder::onboard::testing::small_scene;

namespace {

//! Scores that favour going far, in a seeded random direction per UAV: the kind of preference
//! that breaks links when nothing checks them.
struct Restless {
    std::uint64_t seed = 0;
    [[nodiscard]] std::size_t latent_dim() const { return 2; }
    void score(const AgentView<OnboardEnvironment>& view,
               std::span<const Commit<Trajectory>> context,
               CandidateScores& out) const {
        out.reset(view.candidates.size(), 2, 0);
        Rng rng(derive_seed(seed, view.agent.index(), context.size()));
        const double ax = rng.uniform() - 0.5;
        const double ay = rng.uniform() - 0.5;
        for (std::size_t k = 0; k < view.candidates.size(); ++k) {
            const auto d = view.candidates[k].displacement();
            out.score(k) =
                static_cast<float>(ax * d[0] + ay * d[1] + 0.01 * (d[0] * d[0] + d[1] * d[1]));
            out.latent(k)[0] = static_cast<float>(d[0]);
            out.latent(k)[1] = static_cast<float>(d[1]);
        }
    }
};

}  // namespace

TEST_CASE("with the guard, planned steps keep every connected UAV connected") {
    // A 40 m backhaul radius: most UAVs depend on relays, so links matter.
    RadioEnvironmentParams params = small_params();
    params.a2a.backhaul_radius = 40.0;
    physics::CityParams city;
    city.size = 500.0;
    city.cell = 5.0;
    RadioEnvironment env(physics::generate_city(4, city), params);
    const auto map = map_of(env);
    std::size_t unguarded_breaks = 0;
    std::size_t guarded_plans = 0;
    std::size_t moved = 0;
    for (std::uint64_t trial = 0; trial < 30; ++trial) {
        const std::uint64_t seed = derive_seed(73, trial);
        CAPTURE(seed);
        Rng rng(seed);
        // Place a chain that starts near the gateway, so the swarm starts connected.
        std::vector<LatticePoint> points;
        const LatticePoint g =
            env.lattice().nearest(env.scene().gateway[0], env.scene().gateway[1]);
        points.push_back(g);
        while (points.size() < 8) {
            const LatticePoint last = points[rng.below(points.size())];
            const LatticePoint p{last.ix + static_cast<std::int32_t>(rng.below(13)) - 6,
                                 last.iy + static_cast<std::int32_t>(rng.below(13)) - 6};
            if (env.lattice().feasible(p) &&
                std::find(points.begin(), points.end(), p) == points.end()) {
                points.push_back(p);
            }
        }
        env.set_positions(points);
        if (env.network().connectivity < 1.0) {
            continue;
        }
        const OnboardEnvironment on = onboard_at(env, *map);
        const Restless model{seed};
        PlannerOptions options;
        OnboardPlanner<Restless, reference::GreedyPolicy> guarded(model, {}, options);
        options.guard = false;
        OnboardPlanner<Restless, reference::GreedyPolicy> unguarded(model, {}, options);
        const OnboardPlan plan = guarded.plan(on, seed);
        const PlanValue v = env.evaluate(plan.plan);
        CHECK(v.connectivity == 1.0);
        ++guarded_plans;
        moved += plan.fallback_moves + plan.negotiation.commits.size();
        const OnboardPlan loose = unguarded.plan(on, seed);
        unguarded_breaks += env.evaluate(loose.plan).connectivity < 1.0 ? 1 : 0;
        // Hovering is admissible for everyone, under any context of the plan.
        std::vector<std::uint8_t> ok;
        for (std::size_t i = 0; i < on.agent_count(); ++i) {
            const AgentId a = agent_at(i);
            admissible_candidates(on.view(a), on.candidates(a), plan.negotiation.commits, ok);
            CHECK(ok[on.hover_candidate(a)->index()] == 1);
        }
    }
    MESSAGE("guarded plans ", guarded_plans, ", moves ", moved, ", unguarded breaks ",
            unguarded_breaks);
    CHECK(guarded_plans >= 10);
    CHECK(moved > 0);             // the guard does not simply freeze the swarm
    CHECK(unguarded_breaks > 0);  // without it the same preferences cut links
}

TEST_CASE("a root that would leave the backhaul radius is refused") {
    RadioEnvironment env(small_scene(3), small_params());
    const auto map = map_of(env);
    const LatticePoint g = env.lattice().nearest(env.scene().gateway[0], env.scene().gateway[1]);
    env.set_positions({g});
    const OnboardEnvironment on = onboard_at(env, *map);
    const UavView& v = on.view(AgentId{0});
    REQUIRE(v.root());
    std::vector<std::uint8_t> ok;
    admissible_candidates(v, on.candidates(AgentId{0}), {}, ok);
    for (std::size_t k = 0; k < ok.size(); ++k) {
        const auto path = env.lattice().follow(g, on.candidates(AgentId{0})[k]);
        REQUIRE(path.has_value());
        bool stays = true;
        for (const LatticePoint& p : *path) {
            stays = stays && map->is_root(p);
        }
        CHECK((ok[k] == 1) == stays);
    }
}
