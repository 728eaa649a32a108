//! @file observation.hpp
//! @brief The local observation o_i of a UAV (SPEC §3, `subsec:radio_aware_world_model`): what
//! UAV i can know on board, as 5 groups of 32 features, for the learned world model's input.
//!
//! It is a function of the UAV's UavView alone: the building geometry of its static map, its
//! own position, the gateway, and its one-hop neighbours' positions and neighbour counts (what
//! they tell it over one link). It reads no radio field and nothing of UAVs outside the one-hop
//! neighbourhood (tested: moving a non-neighbour changes nothing).
//!
//! Groups (scales in ObservationParams; unused slots are 0):
//! 1. geometry: roof heights / height_scale at 4 rings x 8 bearings around the UAV;
//! 2. own position: x, y in the window (-1..1), altitude / height_scale, gateway offset
//!    dx, dy and distance / range_scale, root flag (within the backhaul radius), distances to
//!    the 4 window edges / range_scale, then per ring the share of samples on a roof and the
//!    ring's highest roof / height_scale (8), and the mean roof of all samples;
//! 3. one-hop topology: degree / max_neighbours, share of neighbours that are roots, then for
//!    the max_neighbours nearest neighbours their degree / max_neighbours and their root flag;
//! 4. neighbours' relative positions: for the nearest max_neighbours, dx, dy, distance /
//!    range_scale and a presence flag;
//! 5. geometry around neighbours: for the nearest max_neighbours, the roof heights /
//!    height_scale 20 m north, east, south and west of them.
//! Neighbours are ordered by distance, then index (a fixed order).
#ifndef WONDER_ONBOARD_OBSERVATION_HPP
#define WONDER_ONBOARD_OBSERVATION_HPP

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <utility>
#include <vector>

#include <wonder/core/ids.hpp>
#include <wonder/error.hpp>
#include <wonder/onboard/uav_view.hpp>
#include <wonder/physics/scene.hpp>

namespace wonder::onboard {

inline constexpr std::size_t observation_group_size = 32;
inline constexpr std::size_t observation_groups = 5;
inline constexpr std::size_t observation_size = observation_group_size * observation_groups;

//! The scales and sampling pattern of the observation.
struct ObservationParams {
    double height_scale = 100.0;  //!< metres per unit of height features
    double range_scale = 350.0;   //!< metres per unit of distance features (half the window)
    std::array<double, 4> ring_radii{15.0, 40.0, 80.0, 150.0};  //!< group 1 rings, metres
    double neighbour_probe = 20.0;  //!< group 5: distance of the 4 probes from a neighbour
};

//! One observation vector (observation_size floats, groups in order).
using LocalObservation = std::array<float, observation_size>;

//! The local observation of the UAV whose view this is.
[[nodiscard]] inline LocalObservation local_observation(const UavView& view,
                                                        const ObservationParams& params = {}) {
    if (view.map == nullptr) {
        wonder::detail::fail(ErrorCode::invalid_argument, "observation of a view without a map");
    }
    if (!(params.height_scale > 0.0) || !(params.range_scale > 0.0)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "observation scales ",
                             params.height_scale, ", ", params.range_scale, " (need > 0)");
    }
    using physics::Vec3;
    constexpr std::size_t max_neighbours = 8;
    const StaticMap& map = *view.map;
    const physics::Scene& scene = map.scene();
    const swarm::Lattice& lattice = map.lattice();
    const Vec3 me = lattice.position(view.point);
    const auto height = [&](double x, double y) {
        return static_cast<float>(scene.height_at(x, y) / params.height_scale);
    };
    const auto range = [&](double d) {
        return static_cast<float>(d / params.range_scale);
    };
    const double root_radius = map.params().a2a.backhaul_radius;
    const auto is_root = [&](const Vec3& p) {
        return std::hypot(p.x - scene.gateway[0], p.y - scene.gateway[1]) <= root_radius;
    };
    LocalObservation o{};
    const auto group = [&](std::size_t g) {
        return o.begin() + static_cast<std::ptrdiff_t>(g * observation_group_size);
    };

    // 1. geometry around the UAV, and the per-ring summaries of group 2.
    std::array<float, 4> ring_share{};
    std::array<float, 4> ring_top{};
    float mean_roof = 0.0F;
    for (std::size_t r = 0; r < 4; ++r) {
        for (std::size_t b = 0; b < 8; ++b) {
            const double angle = 2.0 * std::numbers::pi * static_cast<double>(b) / 8.0;
            const float h = height(me.x + params.ring_radii[r] * std::cos(angle),
                                   me.y + params.ring_radii[r] * std::sin(angle));
            group(0)[static_cast<std::ptrdiff_t>(r * 8 + b)] = h;
            ring_share[r] += h > 0.0F ? 1.0F / 8.0F : 0.0F;
            ring_top[r] = std::max(ring_top[r], h);
            mean_roof += h / 32.0F;
        }
    }

    // 2. own position.
    const physics::ServiceGrid& grid = scene.grid;
    const auto centre = grid.centre();
    const double half_w = 0.5 * grid.width();
    const double half_d = 0.5 * grid.depth();
    auto own = group(1);
    own[0] = static_cast<float>((me.x - centre[0]) / half_w);
    own[1] = static_cast<float>((me.y - centre[1]) / half_d);
    own[2] = static_cast<float>((me.z - scene.ground_z) / params.height_scale);
    own[3] = range(scene.gateway[0] - me.x);
    own[4] = range(scene.gateway[1] - me.y);
    own[5] = range(std::hypot(scene.gateway[0] - me.x, scene.gateway[1] - me.y));
    own[6] = is_root(me) ? 1.0F : 0.0F;
    own[7] = range(me.x - grid.origin_x);
    own[8] = range(grid.origin_x + grid.width() - me.x);
    own[9] = range(me.y - grid.origin_y);
    own[10] = range(grid.origin_y + grid.depth() - me.y);
    for (std::size_t r = 0; r < 4; ++r) {
        own[static_cast<std::ptrdiff_t>(11 + r)] = ring_share[r];
        own[static_cast<std::ptrdiff_t>(15 + r)] = ring_top[r];
    }
    own[19] = mean_roof;

    // Neighbours, nearest first.
    std::vector<std::pair<double, std::size_t>> near;
    near.reserve(view.neighbours.size());
    for (std::size_t n = 0; n < view.neighbours.size(); ++n) {
        const Vec3 p = lattice.position(view.neighbours[n].point);
        near.emplace_back(std::hypot(p.x - me.x, p.y - me.y), n);
    }
    std::sort(near.begin(), near.end());
    const std::size_t shown = std::min(max_neighbours, near.size());
    const auto neighbour_at = [&](std::size_t n) {
        return lattice.position(view.neighbours[n].point);
    };

    // 3. one-hop topology.
    auto topo = group(2);
    topo[0] = static_cast<float>(static_cast<double>(view.neighbours.size()) / max_neighbours);
    std::size_t root_neighbours = 0;
    for (const auto& [d, n] : near) {
        root_neighbours += is_root(neighbour_at(n)) ? 1U : 0U;
    }
    topo[1] = view.neighbours.empty()
                  ? 0.0F
                  : static_cast<float>(static_cast<double>(root_neighbours) /
                                       static_cast<double>(view.neighbours.size()));
    for (std::size_t k = 0; k < shown; ++k) {
        const std::size_t n = near[k].second;
        topo[static_cast<std::ptrdiff_t>(2 + k)] =
            static_cast<float>(static_cast<double>(view.neighbours[n].degree) / max_neighbours);
        topo[static_cast<std::ptrdiff_t>(10 + k)] = is_root(neighbour_at(n)) ? 1.0F : 0.0F;
    }

    // 4. neighbours' relative positions; 5. geometry around them.
    auto rel = group(3);
    auto around = group(4);
    for (std::size_t k = 0; k < shown; ++k) {
        const Vec3 p = neighbour_at(near[k].second);
        const auto at = static_cast<std::ptrdiff_t>(4 * k);
        rel[at] = range(p.x - me.x);
        rel[at + 1] = range(p.y - me.y);
        rel[at + 2] = range(near[k].first);
        rel[at + 3] = 1.0F;
        const double q = params.neighbour_probe;
        around[at] = height(p.x, p.y + q);
        around[at + 1] = height(p.x + q, p.y);
        around[at + 2] = height(p.x, p.y - q);
        around[at + 3] = height(p.x - q, p.y);
    }
    return o;
}

}  // namespace wonder::onboard

#endif  // WONDER_ONBOARD_OBSERVATION_HPP
