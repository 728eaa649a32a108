// The on-board swarm against the simulator it shadows: the same feasible sets and A2A graph,
// routing hop counts equal to breadth-first distances computed here, parents one hop nearer,
// and views that hold neighbours only.
#include <algorithm>
#include <cstdint>
#include <deque>
#include <limits>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/onboard/onboard_environment.hpp>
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

TEST_CASE("the on-board swarm has the simulator's candidates, links and connectivity") {
    RadioEnvironment env(small_scene(3), small_params());
    const auto map = map_of(env);
    const std::uint64_t seed = derive_seed(72, 1);
    CAPTURE(seed);
    Rng rng(seed);
    std::size_t unreachable_seen = 0;
    std::size_t relayed_seen = 0;
    for (int trial = 0; trial < 12; ++trial) {
        env.set_positions(random_feasible(env.lattice(), 1 + rng.below(9), rng));
        const OnboardEnvironment on = onboard_at(env, *map);
        const std::size_t n = env.agent_count();
        REQUIRE(on.agent_count() == n);
        // Breadth-first hop counts from the simulator's roots over its graph, computed here.
        const A2aNetwork& net = env.network();
        std::vector<std::uint32_t> hops(n, unreachable);
        std::deque<std::size_t> queue;
        for (std::size_t i = 0; i < n; ++i) {
            if (net.root[i] != 0) {
                hops[i] = 0;
                queue.push_back(i);
            }
        }
        while (!queue.empty()) {
            const std::size_t i = queue.front();
            queue.pop_front();
            for (const auto j : net.graph.neighbours(i)) {
                if (hops[j] == unreachable) {
                    hops[j] = hops[i] + 1;
                    queue.push_back(j);
                }
            }
        }
        for (std::size_t i = 0; i < n; ++i) {
            CAPTURE(trial);
            CAPTURE(i);
            const AgentId a = agent_at(i);
            CHECK(on.candidates(a) == env.candidates(a));
            CHECK(on.neighbours(a) == env.neighbours(a));
            CHECK(on.hover_candidate(a) == env.hover_candidate(a));
            const UavView& v = on.view(a);
            CHECK(on.observe(a) == &v);
            CHECK(v.hops == hops[i]);
            CHECK((v.hops != unreachable) == (net.connected[i] != 0));
            unreachable_seen += v.hops == unreachable ? 1 : 0;
            relayed_seen += v.hops != unreachable && v.hops > 0 ? 1 : 0;
            if (v.hops == 0 || v.hops == unreachable) {
                CHECK_FALSE(v.parent.has_value());
            } else {
                REQUIRE(v.parent.has_value());
                CHECK(hops[v.parent->index()] + 1 == v.hops);
                // The lowest id among the neighbours one hop nearer.
                for (const AgentId j : env.neighbours(a)) {
                    if (hops[j.index()] + 1 == v.hops) {
                        CHECK(*v.parent <= j);
                    }
                }
            }
            REQUIRE(v.neighbours.size() == env.neighbours(a).size());
            for (std::size_t k = 0; k < v.neighbours.size(); ++k) {
                const NeighbourState& s = v.neighbours[k];
                CHECK(s.id == env.neighbours(a)[k]);
                CHECK(s.point == env.positions()[s.id.index()]);
                CHECK(s.hops == hops[s.id.index()]);
                CHECK(s.degree == env.neighbours(s.id).size());
            }
            for (const AgentId c : v.children()) {
                CHECK(on.view(c).parent == a);
            }
        }
    }
    CHECK(relayed_seen > 0);  // the trials had relayed UAVs
    (void)unreachable_seen;
}

TEST_CASE("a position off the lattice is refused by name") {
    RadioEnvironment env(small_scene(3), small_params());
    const auto map = map_of(env);
    CHECK_THROWS_WITH_AS(OnboardEnvironment(*map, {LatticePoint{-3, 2}}),
                         doctest::Contains("off the lattice"), Error);
}
