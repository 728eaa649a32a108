// StaticMap's link table against the link model it caches: every pair of a random sample of
// lattice points, near and far, with the table's row over the whole lattice (the default range
// covers this small city) and over a window (a margin that shortens the range to 36 m).
#include <cstddef>
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/onboard/static_map.hpp>
#include <wonder/physics/a2a_link.hpp>
#include <wonder/swarm/mobility.hpp>

#include "onboard/fixtures.hpp"

using namespace wonder;
using namespace wonder::onboard;
using wonder::onboard::testing::small_scene;

TEST_CASE("link_up equals the link model for pairs of lattice points, near and far") {
    for (const double margin : {20.0, 40.0}) {
        CAPTURE(margin);
        StaticMapParams params;
        params.a2a.margin_db = margin;
        const StaticMap map(small_scene(4), params);
        const swarm::Lattice& lattice = map.lattice();
        const double range = physics::a2a_max_range(params.a2a);
        const std::uint64_t seed = derive_seed(76, static_cast<std::uint64_t>(margin));
        CAPTURE(seed);
        Rng rng(seed);
        std::vector<swarm::LatticePoint> points;
        for (int k = 0; k < 60; ++k) {
            points.push_back({static_cast<std::int32_t>(rng() % lattice.nx()),
                              static_cast<std::int32_t>(rng() % lattice.ny())});
        }
        // Neighbours of the first points, so that short links (the ones that close at 36 m)
        // are among the pairs.
        for (int k = 0; k < 10; ++k) {
            const auto p = points[static_cast<std::size_t>(k)];
            points.push_back({std::min(p.ix + 1, lattice.nx() - 1), p.iy});
            points.push_back({p.ix, std::min(p.iy + 2, lattice.ny() - 1)});
        }
        std::size_t up = 0;
        std::size_t far = 0;
        std::vector<physics::Crossing> scratch;
        for (int pass = 0; pass < 2; ++pass) {  // the second pass reads the table
            for (const auto& a : points) {
                for (const auto& b : points) {
                    const physics::Vec3 pa = lattice.position(a);
                    const physics::Vec3 pb = lattice.position(b);
                    const bool model =
                        physics::a2a_link_budget(map.tracer(), pa, pb, params.a2a, scratch).up;
                    CAPTURE(a.ix);
                    CAPTURE(a.iy);
                    CAPTURE(b.ix);
                    CAPTURE(b.iy);
                    REQUIRE(map.link_up(a, b) == model);
                    up += model ? 1 : 0;
                    far += physics::norm(pb - pa) > range ? 1 : 0;
                }
            }
        }
        CHECK(up > points.size() * 2);  // more than the pairs of a point with itself
        if (margin > 30.0) {
            CHECK(far > 0);
        }
    }
}
