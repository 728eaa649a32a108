// Shared by the tests of wonder::onboard, wonder::harness and wonder::training: a small
// procedural city, the radio tests' small parameters and random placements, and the static map
// and on-board views that go with a simulator (the simulator is the tests' reference: what the
// on-board code computes is checked against what the simulator says).
#ifndef WONDER_TESTS_ONBOARD_FIXTURES_HPP
#define WONDER_TESTS_ONBOARD_FIXTURES_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <wonder/core/rng.hpp>
#include <wonder/onboard/observation.hpp>
#include <wonder/onboard/onboard_environment.hpp>
#include <wonder/onboard/static_map.hpp>
#include <wonder/physics/city_generator.hpp>
#include <wonder/swarm/mobility.hpp>
#include <wonder/swarm/radio_environment.hpp>

#include "swarm/fixtures.hpp"

namespace wonder::onboard::testing {

//! A 300 m procedural city with 5 m cells (small, so gain maps are cheap).
inline physics::Scene small_scene(std::uint64_t seed = 3) {
    physics::CityParams p;
    p.size = 300.0;
    p.cell = 5.0;
    return physics::generate_city(seed, p);
}

using swarm::testing::random_feasible;
using swarm::testing::small_params;

//! The static map of a simulator's scene with its link and mobility parameters.
inline std::unique_ptr<StaticMap> map_of(const swarm::RadioEnvironment& env) {
    StaticMapParams p;
    p.a2a = env.params().a2a;
    p.mobility = env.params().mobility;
    return std::make_unique<StaticMap>(env.scene(), p);
}

//! The on-board swarm at the simulator's positions.
inline OnboardEnvironment onboard_at(const swarm::RadioEnvironment& env, const StaticMap& map) {
    return OnboardEnvironment(
        map, std::vector<swarm::LatticePoint>(env.positions().begin(), env.positions().end()));
}

//! UAV i's local observation at the simulator's state.
inline LocalObservation observe(const swarm::RadioEnvironment& env,
                                const StaticMap& map,
                                std::size_t i) {
    return local_observation(onboard_at(env, map).view(agent_at(i)));
}

}  // namespace wonder::onboard::testing

#endif  // WONDER_TESTS_ONBOARD_FIXTURES_HPP
