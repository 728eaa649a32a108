// The visibility layer against independent references: the bit count against a bit-by-bit
// loop, and a lattice point's rings against one scalar occlusion ray per ground sample and the
// ring edges applied by hand.
#include <cmath>
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/onboard/visibility.hpp>

#include "onboard/fixtures.hpp"

using namespace wonder;
using namespace wonder::onboard;

TEST_CASE("bit_count counts the set bits of a word") {
    const std::uint64_t seed = derive_seed(75, 1);
    CAPTURE(seed);
    Rng rng(seed);
    std::vector<std::uint64_t> words{0, ~std::uint64_t{0}, std::uint64_t{1} << 63, 1};
    for (int i = 0; i < 200; ++i) {
        words.push_back(rng() & rng());  // sparse words as well as dense ones
        words.push_back(rng());
    }
    std::size_t total = 0;
    for (const std::uint64_t w : words) {
        CAPTURE(w);
        std::size_t loop = 0;
        for (int b = 0; b < 64; ++b) {
            loop += (w >> b) & 1U;
        }
        CHECK(bit_count(w) == loop);
        total += loop;
    }
    CHECK(count_bits(words) == total);
}

TEST_CASE("a lattice point's rings hold exactly the samples it sees, by distance") {
    const std::uint64_t seed = derive_seed(75, 2);
    CAPTURE(seed);
    swarm::RadioEnvironment env(testing::small_scene(5), testing::small_params());
    const auto map = testing::map_of(env);
    const VisibilityLayer& layer = map->visibility();
    const auto samples = layer.samples();
    REQUIRE(samples.size() > 10);
    Rng rng(seed);
    const auto points = testing::random_feasible(env.lattice(), 4, rng);
    for (const swarm::LatticePoint p : points) {
        CAPTURE(p.ix);
        CAPTURE(p.iy);
        const auto& e = layer.at(p);
        const physics::Vec3 uav = env.lattice().position(p);
        std::vector<std::uint32_t> in_ring(visibility_rings, 0);
        std::size_t seen = 0;
        for (std::size_t s = 0; s < samples.size(); ++s) {
            const double d = std::hypot(samples[s].x - uav.x, samples[s].y - uav.y);
            std::size_t ring = 0;
            for (const double edge : layer.params().ring_edges) {
                ring += d >= edge ? 1 : 0;
            }
            ++in_ring[ring];
            const bool visible = !map->tracer().occluded({uav, samples[s]});
            const bool bit = ((e.visible[ring][s / 64] >> (s % 64)) & 1U) != 0;
            CHECK(bit == visible);
            CHECK((((e.all[s / 64] >> (s % 64)) & 1U) != 0) == visible);
            seen += visible ? 1 : 0;
        }
        for (std::size_t r = 0; r < visibility_rings; ++r) {
            CHECK(e.in_ring[r] == in_ring[r]);
        }
        CHECK(count_bits(e.all) == seen);
    }
}
