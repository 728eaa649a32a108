// Shared by the tests of wonder::learned: a small procedural city, and the radio tests' small
// parameters and random placements.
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

#include "radio/environment_fixtures.hpp"

namespace wonder::learned::testing {

//! A 300 m procedural city with 5 m cells (small, so gain maps are cheap).
inline radio::Scene small_scene(std::uint64_t seed = 3) {
    radio::CityParams p;
    p.size = 300.0;
    p.cell = 5.0;
    return radio::generate_city(seed, p);
}

using radio::testing::random_feasible;
using radio::testing::small_params;

}  // namespace wonder::learned::testing

#endif  // WONDER_TESTS_LEARNED_FIXTURES_HPP
