// The local observation (of a UAV's on-board view) against values computed here from the scene
// and the simulator's positions, and its locality: what a UAV outside the one-hop neighbourhood
// does is not observed.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/onboard/observation.hpp>
#include <wonder/swarm/radio_environment.hpp>

#include "onboard/fixtures.hpp"
#include "physics/fixtures.hpp"

using namespace wonder;
using namespace wonder::physics;
using namespace wonder::swarm;
using namespace wonder::onboard;
using wonder::onboard::testing::map_of;
using wonder::onboard::testing::observe;
using wonder::physics::testing::box;
using wonder::physics::testing::small_city;
using wonder::physics::testing::square_scene;
using wonder::swarm::testing::random_feasible;
using wonder::swarm::testing::small_params;

namespace {

bool linked(const RadioEnvironment& env, std::size_t a, std::size_t b) {
    const auto n = env.network().graph.neighbours(a);
    return std::find(n.begin(), n.end(), b) != n.end();
}

}  // namespace

TEST_CASE("observation features equal the scene geometry and positions computed here") {
    // One 50 m block at [180, 240] x [180, 240] in a 400 m square.
    RadioEnvironment env(
        square_scene({box(180.0, 180.0, 240.0, 240.0, 50.0, Material::concrete)}, 400.0, 4.0),
        small_params());
    const Lattice& lattice = env.lattice();
    Rng rng(derive_seed(61, 1));
    env.set_positions(random_feasible(lattice, 4, rng));
    const std::vector<Vec3> uavs = env.uav_positions(env.positions());
    const auto map = map_of(env);
    const ObservationParams params;
    const auto inside = [](double x, double y) {
        return x >= 180.0 && x < 240.0 && y >= 180.0 && y < 240.0;
    };
    for (std::size_t i = 0; i < 4; ++i) {
        CAPTURE(i);
        const LocalObservation o = observe(env, *map, i);
        const Vec3 me = uavs[i];
        for (std::size_t r = 0; r < 4; ++r) {
            for (std::size_t b = 0; b < 8; ++b) {
                const double a = 2.0 * std::numbers::pi * static_cast<double>(b) / 8.0;
                const double x = me.x + params.ring_radii[r] * std::cos(a);
                const double y = me.y + params.ring_radii[r] * std::sin(a);
                // Cells are 4 m: points within a cell of the block's edge may go either way.
                const bool near_edge = std::abs(x - 180.0) < 4.0 || std::abs(x - 240.0) < 4.0 ||
                                       std::abs(y - 180.0) < 4.0 || std::abs(y - 240.0) < 4.0;
                if (!near_edge) {
                    CAPTURE(r);
                    CAPTURE(b);
                    CHECK(o[r * 8 + b] == doctest::Approx(inside(x, y) ? 0.5 : 0.0));
                }
            }
        }
        CHECK(o[32] == doctest::Approx((me.x - 200.0) / 200.0));
        CHECK(o[33] == doctest::Approx((me.y - 200.0) / 200.0));
        CHECK(o[34] == doctest::Approx((me.z - env.scene().ground_z) / 100.0));
        const double gx = env.scene().gateway[0] - me.x;
        const double gy = env.scene().gateway[1] - me.y;
        CHECK(o[35] == doctest::Approx(gx / 350.0));
        CHECK(o[37] == doctest::Approx(std::hypot(gx, gy) / 350.0));
        CHECK(o[38] == (std::hypot(gx, gy) <= env.params().a2a.backhaul_radius ? 1.0F : 0.0F));
        CHECK(o[39] == doctest::Approx(me.x / 350.0));
        CHECK(o[40] == doctest::Approx((400.0 - me.x) / 350.0));
        for (std::size_t k = 52; k < 64; ++k) {
            CHECK(o[k] == 0.0F);  // unused slots of group 2
        }

        // Neighbours, nearest first, against the network.
        std::vector<std::pair<double, std::size_t>> near;
        for (std::size_t j = 0; j < 4; ++j) {
            if (j != i && linked(env, i, j)) {
                near.emplace_back(std::hypot(uavs[j].x - me.x, uavs[j].y - me.y), j);
            }
        }
        std::sort(near.begin(), near.end());
        CHECK(o[64] == doctest::Approx(static_cast<double>(near.size()) / 8.0));
        for (std::size_t n = 0; n < 8; ++n) {
            CAPTURE(n);
            if (n < near.size()) {
                const Vec3& p = uavs[near[n].second];
                CHECK(o[96 + 4 * n] == doctest::Approx((p.x - me.x) / 350.0));
                CHECK(o[96 + 4 * n + 1] == doctest::Approx((p.y - me.y) / 350.0));
                CHECK(o[96 + 4 * n + 2] == doctest::Approx(near[n].first / 350.0));
                CHECK(o[96 + 4 * n + 3] == 1.0F);
                CHECK(o[66 + n] ==
                      doctest::Approx(static_cast<double>(
                                          env.network().graph.neighbours(near[n].second).size()) /
                                      8.0));
            } else {
                for (std::size_t q = 0; q < 4; ++q) {
                    CHECK(o[96 + 4 * n + q] == 0.0F);
                    CHECK(o[128 + 4 * n + q] == 0.0F);
                }
            }
        }
        for (const float v : o) {
            CHECK(std::isfinite(v));
        }
    }
    CHECK_THROWS_AS((void)observe(env, *map, 4), Error);
    CHECK_THROWS_AS((void)local_observation(UavView{}), Error);
}

TEST_CASE("a UAV outside the one-hop neighbourhood is not observed") {
    // A 700 m city: UAVs 0-4 in the south-west quarter, UAV 5 moving in the north-east one,
    // where it is rarely linked to them. Cases where it touches UAV 0 or a neighbour of UAV 0
    // (before or after its move) are skipped.
    RadioEnvironment env(small_city(3, 700.0, 5.0), small_params());
    const auto map = map_of(env);
    const Lattice& lattice = env.lattice();
    const std::uint64_t seed = derive_seed(61, 2);
    CAPTURE(seed);
    Rng rng(seed);
    const auto in_quarter = [&](bool north_east) {
        for (;;) {
            const auto half_x = static_cast<std::uint64_t>(lattice.nx() / 2);
            const auto half_y = static_cast<std::uint64_t>(lattice.ny() / 2);
            const LatticePoint p{
                static_cast<std::int32_t>(rng.below(half_x) + (north_east ? half_x : 0)),
                static_cast<std::int32_t>(rng.below(half_y) + (north_east ? half_y : 0))};
            if (lattice.feasible(p)) {
                return p;
            }
        }
    };
    const auto apart = [&] {
        if (linked(env, 0, 5)) {
            return false;
        }
        for (const auto j : env.network().graph.neighbours(0)) {
            if (linked(env, j, 5)) {
                return false;
            }
        }
        return true;
    };
    std::size_t checked = 0;
    for (int attempt = 0; attempt < 60 && checked < 8; ++attempt) {
        std::vector<LatticePoint> points;
        while (points.size() < 5) {
            const LatticePoint p = in_quarter(false);
            if (std::find(points.begin(), points.end(), p) == points.end()) {
                points.push_back(p);
            }
        }
        points.push_back(in_quarter(true));
        env.set_positions(points);
        if (!apart()) {
            continue;
        }
        const LocalObservation before = observe(env, *map, 0);
        const auto n0 = env.network().graph.neighbours(0);
        const std::vector<std::uint32_t> before_neighbours(n0.begin(), n0.end());
        points[5] = in_quarter(true);
        env.set_positions(points);
        const auto n1 = env.network().graph.neighbours(0);
        if (!apart() || std::vector<std::uint32_t>(n1.begin(), n1.end()) != before_neighbours) {
            continue;
        }
        CHECK(observe(env, *map, 0) == before);
        ++checked;
    }
    CHECK(checked >= 5);
}
