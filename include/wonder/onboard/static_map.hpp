//! @file static_map.hpp
//! @brief StaticMap: what every UAV carries before take-off, the shared static scene prior of
//! the deployment boundary (SPEC §3): the building geometry and materials, the service region,
//! the gateway and its backhaul radius, the flight lattice, the A2A link model over the map (the
//! paper's LoS test over Omega, `eq:a2a_geometry_pathloss`) and the geometric visibility layer.
//!
//! It holds its own copy of the scene and builds its own ray tracer from it, so nothing here can
//! reach the simulator's radio field or its plan evaluator: a deployable method sees the world
//! through a StaticMap and the UavView of its own state (uav_view.hpp), and the layering rule
//! keeps onboard/ from including the headers that define the field (README "What is where").
//! Not thread-safe (the link and visibility caches fill as they are used).
#ifndef WONDER_ONBOARD_STATIC_MAP_HPP
#define WONDER_ONBOARD_STATIC_MAP_HPP

#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>

#include <wonder/onboard/visibility.hpp>
#include <wonder/physics/a2a_link.hpp>
#include <wonder/physics/embree_scene.hpp>
#include <wonder/physics/scene.hpp>
#include <wonder/swarm/mobility.hpp>

namespace wonder::onboard {

//! The static knowledge's parameters: the radio link model and flight rules a UAV is built
//! with. Defaults are `tab:params`, as in the simulator.
struct StaticMapParams {
    physics::A2aParams a2a;
    swarm::MobilityParams mobility;
    VisibilityParams visibility;
};

//! The static scene prior (file comment).
class StaticMap {
public:
    explicit StaticMap(physics::Scene scene, StaticMapParams params = {})
        : scene_(std::move(scene)), params_(params), serial_(next_serial()) {
        params_.a2a.validate();
        params_.mobility.validate();
        params_.visibility.validate();
        tracer_ = std::make_unique<physics::EmbreeScene>(scene_.mesh);
        lattice_ = std::make_unique<swarm::Lattice>(scene_, params_.mobility);
        links_ = std::make_unique<physics::LinkCache>(*tracer_, params_.a2a);
        visibility_ =
            std::make_unique<VisibilityLayer>(scene_, *tracer_, *lattice_, params_.visibility);
    }

    StaticMap(const StaticMap&) = delete;
    StaticMap& operator=(const StaticMap&) = delete;

    [[nodiscard]] const physics::Scene& scene() const noexcept { return scene_; }
    [[nodiscard]] const StaticMapParams& params() const noexcept { return params_; }
    //! A number no other StaticMap of this process has had: what caches keyed by map use, since
    //! a new map may be built at the address of one destroyed.
    [[nodiscard]] std::uint64_t serial() const noexcept { return serial_; }
    [[nodiscard]] const swarm::Lattice& lattice() const noexcept { return *lattice_; }
    [[nodiscard]] const physics::EmbreeScene& tracer() const noexcept { return *tracer_; }
    [[nodiscard]] const VisibilityLayer& visibility() const noexcept { return *visibility_; }
    //! The A2A link model (a cache of link budgets; fills as used).
    [[nodiscard]] physics::LinkCache& links() const noexcept { return *links_; }

    //! Whether the two-way A2A link between UAVs at lattice points a and b is up.
    [[nodiscard]] bool link_up(swarm::LatticePoint a, swarm::LatticePoint b) const {
        return links_->budget(lattice_->position(a), lattice_->position(b)).up;
    }
    //! Whether a UAV at lattice point p has direct backhaul access (`eq:backhaul_root_set`).
    [[nodiscard]] bool is_root(swarm::LatticePoint p) const noexcept {
        const physics::Vec3 q = lattice_->position(p);
        return std::hypot(q.x - scene_.gateway[0], q.y - scene_.gateway[1]) <=
               params_.a2a.backhaul_radius;
    }

private:
    static std::uint64_t next_serial() noexcept {
        static std::atomic<std::uint64_t> counter{0};
        return ++counter;
    }
    physics::Scene scene_;
    StaticMapParams params_;
    std::unique_ptr<physics::EmbreeScene> tracer_;
    std::unique_ptr<swarm::Lattice> lattice_;
    std::unique_ptr<physics::LinkCache> links_;
    std::unique_ptr<VisibilityLayer> visibility_;
    std::uint64_t serial_;
};

}  // namespace wonder::onboard

#endif  // WONDER_ONBOARD_STATIC_MAP_HPP
