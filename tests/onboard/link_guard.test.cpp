// The link guard's guarantee against the simulator: whatever a world model prefers, the plans
// the planner assembles with the guard keep every UAV that reached a root connected at every
// step (C_min = 1 by the simulator's evaluator), and hovering is always admissible. The same
// holds when the UAVs decide one after the other in any order (random, and leaf-first), each
// taking an admissible candidate under the plans decided before it; and the rule admits every
// move that the routing-tree rule (written out below as a reference) admits, and exactly those
// while no neighbour has decided.
#include <algorithm>
#include <cstdint>
#include <numeric>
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

//! The earlier rule, kept as a reference: the routing tree stays intact (a root stays within
//! the backhaul radius, the parent link and every child link hold at every step, each
//! neighbour on its plan when it has one, else where it is).
std::vector<std::uint8_t> tree_rule(const UavView& view,
                                    std::span<const Trajectory> candidates,
                                    std::span<const Commit<Trajectory>> context) {
    const StaticMap& map = *view.map;
    std::vector<std::uint8_t> out(candidates.size(), 1);
    if (view.hops == unreachable) {
        return out;
    }
    std::vector<std::vector<LatticePoint>> partners;
    for (const NeighbourState& n : view.neighbours) {
        if (n.id == view.parent || n.parent == view.id) {
            const Trajectory* plan = nullptr;
            for (const auto& c : context) {
                plan = c.agent == n.id ? &c.trajectory : plan;
            }
            partners.push_back(planned_positions(map, n.point, plan));
        }
    }
    for (std::size_t k = 0; k < candidates.size(); ++k) {
        const auto path = map.lattice().follow(view.point, candidates[k]);
        bool ok = path.has_value();
        for (std::size_t s = 0; ok && s < path->size(); ++s) {
            ok = !view.root() || map.is_root((*path)[s]);
            for (const auto& partner : partners) {
                ok = ok && map.link_up((*path)[s], partner[s]);
            }
        }
        out[k] = ok ? 1 : 0;
    }
    return out;
}

//! A connected swarm of 8 that starts at the gateway, in the 500 m city of the tests below.
std::vector<LatticePoint> chain_from_gateway(const RadioEnvironment& env, Rng& rng) {
    std::vector<LatticePoint> points;
    points.push_back(env.lattice().nearest(env.scene().gateway[0], env.scene().gateway[1]));
    while (points.size() < 8) {
        const LatticePoint last = points[rng.below(points.size())];
        const LatticePoint p{last.ix + static_cast<std::int32_t>(rng.below(13)) - 6,
                             last.iy + static_cast<std::int32_t>(rng.below(13)) - 6};
        if (env.lattice().feasible(p) &&
            std::find(points.begin(), points.end(), p) == points.end()) {
            points.push_back(p);
        }
    }
    return points;
}

RadioEnvironment relay_city() {
    // A 40 m backhaul radius: most UAVs depend on relays, so links matter.
    RadioEnvironmentParams params = small_params();
    params.a2a.backhaul_radius = 40.0;
    physics::CityParams city;
    city.size = 500.0;
    city.cell = 5.0;
    return RadioEnvironment(physics::generate_city(4, city), params);
}

}  // namespace

TEST_CASE("UAVs deciding one after the other, in any order, keep C = 1 at every step") {
    RadioEnvironment env = relay_city();
    const auto map = map_of(env);
    std::size_t states = 0;
    std::size_t moves = 0;
    std::size_t tree_admitted = 0;
    std::size_t admitted = 0;
    for (std::uint64_t trial = 0; trial < 40; ++trial) {
        const std::uint64_t seed = derive_seed(97, trial);
        CAPTURE(seed);
        Rng rng(seed);
        env.set_positions(chain_from_gateway(env, rng));
        if (env.network().connectivity < 1.0) {
            continue;
        }
        ++states;
        const OnboardEnvironment on = onboard_at(env, *map);
        std::vector<std::size_t> order(on.agent_count());
        std::iota(order.begin(), order.end(), std::size_t{0});
        for (std::size_t i = order.size(); i > 1; --i) {
            std::swap(order[i - 1], order[rng.below(i)]);
        }
        if (trial % 2 == 1) {
            // Leaf-first: every UAV decides before the UAVs it could lean on.
            std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
                return on.view(agent_at(a)).hops > on.view(agent_at(b)).hops;
            });
        }
        std::vector<Commit<Trajectory>> decided;
        JointPlan plan(on.agent_count());
        std::vector<std::uint8_t> ok;
        for (const std::size_t i : order) {
            const AgentId a = agent_at(i);
            const auto& candidates = on.candidates(a);
            admissible_candidates(on.view(a), candidates, decided, ok);
            const auto tree = tree_rule(on.view(a), candidates, decided);
            const bool none_decided = std::none_of(
                decided.begin(), decided.end(),
                [&](const auto& c) { return on.view(a).neighbour(c.agent) != nullptr; });
            if (none_decided) {
                CHECK(ok == tree);  // with no decided anchor the rule is the tree rule
            }
            for (std::size_t k = 0; k < candidates.size(); ++k) {
                CHECK((tree[k] == 0 || ok[k] == 1));  // never stricter than the tree rule
                tree_admitted += tree[k];
                admitted += ok[k];
            }
            REQUIRE(ok[on.hover_candidate(a)->index()] == 1);
            // The admissible candidate that goes furthest in a seeded random direction.
            const double ax = rng.uniform() - 0.5;
            const double ay = rng.uniform() - 0.5;
            std::size_t best = on.hover_candidate(a)->index();
            double best_value = 0.0;
            for (std::size_t k = 0; k < candidates.size(); ++k) {
                const auto d = candidates[k].displacement();
                const double v = ax * d[0] + ay * d[1];
                if (ok[k] == 1 && v > best_value) {
                    best = k;
                    best_value = v;
                }
            }
            const CandidateIndex choice{static_cast<CandidateIndex::rep_type>(best)};
            plan.assign(a, choice);
            decided.push_back({a, choice, candidates[best], 0, 0.0F});
            moves += best == on.hover_candidate(a)->index() ? 0 : 1;
        }
        CHECK(env.evaluate(plan).connectivity == 1.0);
    }
    MESSAGE("states ", states, ", moves ", moves, ", admitted ", admitted, " (tree rule ",
            tree_admitted, ")");
    CHECK(states >= 15);
    CHECK(moves > 0);
    CHECK(admitted > tree_admitted);  // the anchors admit moves the tree rule refused
}

TEST_CASE("with the guard, planned steps keep every connected UAV connected") {
    RadioEnvironment env = relay_city();
    const auto map = map_of(env);
    std::size_t unguarded_breaks = 0;
    std::size_t guarded_plans = 0;
    std::size_t moved = 0;
    for (std::uint64_t trial = 0; trial < 30; ++trial) {
        const std::uint64_t seed = derive_seed(73, trial);
        CAPTURE(seed);
        Rng rng(seed);
        // A chain that starts near the gateway, so the swarm starts connected.
        env.set_positions(chain_from_gateway(env, rng));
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
