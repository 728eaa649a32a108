// Shared by the tests of wonder::learned: a small procedural city and random placements.
#ifndef WONDER_TESTS_LEARNED_FIXTURES_HPP
#define WONDER_TESTS_LEARNED_FIXTURES_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <wonder/core/rng.hpp>
#include <wonder/radio/city_generator.hpp>
#include <wonder/radio/mobility.hpp>
#include <wonder/radio/radio_environment.hpp>

namespace wonder::learned::testing {

//! A 300 m procedural city with 5 m cells (small, so gain maps are cheap).
inline radio::Scene small_scene(std::uint64_t seed = 3) {
    radio::CityParams p;
    p.size = 300.0;
    p.cell = 5.0;
    return radio::generate_city(seed, p);
}

inline radio::RadioEnvironmentParams small_params() {
    radio::RadioEnvironmentParams p;
    p.threads = 2;
    p.cache_bytes = std::size_t{64} << 20U;
    return p;
}

inline std::vector<radio::LatticePoint> random_feasible(const radio::Lattice& lattice,
                                                        std::size_t n,
                                                        Rng& rng) {
    std::vector<radio::LatticePoint> out;
    while (out.size() < n) {
        const radio::LatticePoint p{static_cast<std::int32_t>(rng.below(lattice.nx())),
                                    static_cast<std::int32_t>(rng.below(lattice.ny()))};
        if (lattice.feasible(p) && std::find(out.begin(), out.end(), p) == out.end()) {
            out.push_back(p);
        }
    }
    return out;
}

}  // namespace wonder::learned::testing

#endif  // WONDER_TESTS_LEARNED_FIXTURES_HPP
