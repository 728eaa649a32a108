// A2A path loss against the TR 36.777 / 38.901 formulas evaluated here, blockage by a building,
// reciprocity, roots and gateway connectivity on hand-built swarms.
#include <cmath>
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/physics/a2a_link.hpp>

#include "physics/fixtures.hpp"

using namespace wonder;
using namespace wonder::physics;
using wonder::physics::testing::box;
using wonder::physics::testing::small_city;
using wonder::physics::testing::square_scene;

namespace {
double lg(double x) {
    return std::log(x) / std::log(10.0);
}
}  // namespace

TEST_CASE("LoS and NLoS path loss equal the formulas at several distances") {
    const double f_ghz = 3.5;
    for (const double d : {10.0, 35.0, 100.0, 250.0, 600.0, 1500.0}) {
        CAPTURE(d);
        // UMa-AV LoS (TR 36.777 Table B-2) = TR 38.901 UMa PL1.
        const double los = 28.0 + 22.0 * lg(d) + 20.0 * lg(f_ghz);
        // UMa-AV NLoS for h_UT = 70 m, floored at LoS.
        const double nlos_raw = -17.5 + (46.0 - 7.0 * lg(70.0)) * lg(d) +
                                20.0 * lg(40.0 * 3.14159265358979323846 * f_ghz / 3.0);
        const double nlos = std::max(los, nlos_raw);
        CHECK(a2a_los_path_loss_db(d, 3.5e9) == doctest::Approx(los).epsilon(1e-12));
        CHECK(a2a_nlos_path_loss_db(d, 3.5e9, 70.0) == doctest::Approx(nlos).epsilon(1e-12));
        CHECK(a2a_nlos_path_loss_db(d, 3.5e9, 70.0) >= a2a_los_path_loss_db(d, 3.5e9));
    }
    // Spot values worked by hand: d = 100 m -> LoS 28 + 44 + 10.881 = 82.881 dB;
    // NLoS 25.822 + 2 * 33.084 = 91.99 dB.
    CHECK(a2a_los_path_loss_db(100.0, 3.5e9) == doctest::Approx(82.881).epsilon(1e-4));
    CHECK(a2a_nlos_path_loss_db(100.0, 3.5e9, 70.0) == doctest::Approx(91.990).epsilon(1e-4));
    // Lower aerial heights lose more in NLoS (the 7 log10 h term).
    CHECK(a2a_nlos_path_loss_db(300.0, 3.5e9, 30.0) > a2a_nlos_path_loss_db(300.0, 3.5e9, 70.0));
    // 38.901 Table 7.4.3-1 at 3.5 GHz.
    CHECK(penetration_loss_db(Material::concrete, 3.5e9) == doctest::Approx(19.0));
    CHECK(penetration_loss_db(Material::glass, 3.5e9) == doctest::Approx(24.05));
    CHECK(penetration_loss_db(Material::wood, 3.5e9) == doctest::Approx(5.27));
}

TEST_CASE("a2a_max_range is where the LoS budget closes: up just inside, down just outside") {
    // Defaults: budget 23 + 0 - 20 (margin) + 90 = 93 dB = 28 + 22 lg d + 20 lg 3.5
    // -> lg d = (93 - 28 - 10.8814) / 22 = 2.45994, d = 288.4 m.
    const A2aParams p;
    const double range = a2a_max_range(p);
    CHECK(range == doctest::Approx(288.4).epsilon(1e-3));
    CHECK(a2a_los_path_loss_db(range, p.frequency_hz) == doctest::Approx(93.0).epsilon(1e-12));
    const Scene open_scene = square_scene({});
    const EmbreeScene open(open_scene.mesh);
    const Vec3 a{0, 50, 70};
    CHECK(a2a_link_budget(open, a, {range * (1.0 - 1e-6), 50, 70}, p).up);
    CHECK_FALSE(a2a_link_budget(open, a, {range * (1.0 + 1e-6), 50, 70}, p).up);
    // Without the margin: lg d = (113 - 38.8814) / 22, d = 2339 m (the margin comment's 2.3 km).
    A2aParams bare = p;
    bare.margin_db = 0.0;
    CHECK(a2a_max_range(bare) == doctest::Approx(2339.0).epsilon(1e-3));
    // A budget below the 1 m loss reaches nothing.
    A2aParams deaf = p;
    deaf.margin_db = 80.0;
    CHECK(a2a_max_range(deaf) == 0.0);
}

TEST_CASE("a tower between two UAVs cuts the link, and without it the link is up") {
    // Tower x in [45, 55], 120 m tall; UAVs at 70 m, 80 m apart across it.
    const Scene blocked_scene = square_scene({box(45, 30, 55, 70, 120, Material::concrete)});
    const EmbreeScene blocked(blocked_scene.mesh);
    const Scene open_scene = square_scene({});
    const EmbreeScene open(open_scene.mesh);
    A2aParams p;
    p.margin_db = 0.0;  // the formulas alone; the margin is checked separately below
    const Vec3 a{10, 50, 70};
    const Vec3 b{90, 50, 70};
    const LinkBudget clear = a2a_link_budget(open, a, b, p);
    CHECK(clear.los);
    CHECK(clear.crossings == 0);
    CHECK(clear.path_loss_db == doctest::Approx(a2a_los_path_loss_db(80.0, 3.5e9)));
    CHECK(clear.rx_power_dbm == doctest::Approx(23.0 - a2a_los_path_loss_db(80.0, 3.5e9)));
    CHECK(clear.up);
    const LinkBudget cut = a2a_link_budget(blocked, a, b, p);
    CHECK_FALSE(cut.los);
    CHECK(cut.crossings == 2);
    // Two concrete walls and 10 m indoors.
    CHECK(cut.penetration_db == doctest::Approx(2 * 19.0 + 0.5 * 10.0).epsilon(1e-6));
    CHECK(cut.rx_power_dbm ==
          doctest::Approx(23.0 - a2a_nlos_path_loss_db(80.0, 3.5e9, 70.0) - 43.0).epsilon(1e-6));
    CHECK_FALSE(cut.up);
    // Without penetration loss the same geometry is only NLoS, and 80 m NLoS still closes.
    A2aParams soft = p;
    soft.penetration = false;
    CHECK(a2a_link_budget(blocked, a, b, soft).up);
    // The default margin comes straight off the received power.
    const A2aParams defaults;
    CHECK(a2a_link_budget(open, a, b, defaults).rx_power_dbm ==
          doctest::Approx(clear.rx_power_dbm - defaults.margin_db));
}

TEST_CASE("links are reciprocal in a city") {
    const std::uint64_t seed = 4;
    CAPTURE(seed);
    const Scene scene = small_city(seed);
    const EmbreeScene tracer(scene.mesh);
    const A2aParams p;
    Rng rng(derive_seed(seed, 2));
    std::size_t nlos = 0;
    for (int k = 0; k < 300; ++k) {
        const Vec3 a{rng.uniform() * 240, rng.uniform() * 240, 70.0};
        const Vec3 b{rng.uniform() * 240, rng.uniform() * 240, 70.0};
        const LinkBudget ab = a2a_link_budget(tracer, a, b, p);
        const LinkBudget ba = a2a_link_budget(tracer, b, a, p);
        CHECK(ab.rx_power_dbm == ba.rx_power_dbm);
        CHECK(ab.up == ba.up);
        CHECK(ab.crossings == ba.crossings);
        nlos += ab.los ? 0U : 1U;
    }
    CHECK(nlos > 0);
    LinkCache cache(tracer, p);
    std::vector<Vec3> swarm;
    for (int k = 0; k < 12; ++k) {
        swarm.push_back({rng.uniform() * 240, rng.uniform() * 240, 70.0});
    }
    const A2aNetwork net = cache.network(swarm, scene.gateway);
    for (std::size_t i = 0; i < swarm.size(); ++i) {
        for (std::size_t j = 0; j < swarm.size(); ++j) {
            CHECK(net.graph.adjacent(i, j) == net.graph.adjacent(j, i));
        }
    }
}

TEST_CASE("roots and gateway connectivity follow the graph") {
    const Scene scene = square_scene({}, 400.0, 8.0);
    const EmbreeScene tracer(scene.mesh);
    A2aParams p;
    // A stricter threshold shrinks the LoS range to about 101 m so distance alone cuts links:
    // 23 - (28 + 22 log10 d + 10.88) >= -60  <=>  d <= 101.3 m.
    p.threshold_dbm = -60.0;
    p.margin_db = 0.0;
    p.backhaul_radius = 50.0;
    LinkCache cache(tracer, p);
    const Point2 gw{0.0, 0.0};
    // 0 is a root; 1, 2 chain out at 90 m steps; 3 sits 150 m beyond 2; 4 is a lone root.
    const std::vector<Vec3> swarm{
        {30, 0, 70}, {120, 0, 70}, {210, 0, 70}, {360, 0, 70}, {0, 40, 70}};
    const A2aNetwork net = cache.network(swarm, gw);
    CHECK(net.root == std::vector<std::uint8_t>{1, 0, 0, 0, 1});
    CHECK(net.graph.adjacent(0, 1));
    CHECK(net.graph.adjacent(1, 2));
    CHECK_FALSE(net.graph.adjacent(2, 3));
    CHECK(net.connected == std::vector<std::uint8_t>{1, 1, 1, 0, 1});
    CHECK(net.connectivity == doctest::Approx(0.8));
    CHECK(cache.network({}, gw).connectivity == 1.0);
    const std::vector<Vec3> nobody_home{{300, 300, 70}};
    CHECK(cache.network(nobody_home, gw).connectivity == 0.0);
    A2aParams bad;
    bad.h_eff = -1;
    CHECK_THROWS_AS(LinkCache(tracer, bad), wonder::Error);
    const std::vector<Vec3> nan_swarm{{std::nan(""), 0, 70}, {1, 1, 70}};
    CHECK_THROWS_AS((void)cache.network(nan_swarm, gw), wonder::Error);
}
