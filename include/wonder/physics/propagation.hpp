//! @file propagation.hpp
//! @brief Which propagation mechanisms the A2G gain maps trace, and how far
//! (`eq:ground_service_metrics`, G^{A2G}): line of sight, specular reflections off building
//! faces and the ground up to order 3, transmission through walls (ITU-R P.2040 slabs),
//! diffraction over rooftop edges (ITU-R P.526, Deygout), and the material model.
//!
//! Depth. As in Sionna RT, `max_depth` bounds the interactions of one path: every reflection
//! and every wall crossing counts one. A street cell reached through one building (in by a wall,
//! out by another) uses two, so with the default depth of 3 it may also take one reflection;
//! a path through two buildings (four crossings) is not traced. The interior of a building is
//! air, as in Sionna RT (its surfaces are thin slabs), plus `interior_loss_db_per_m` per metre
//! between an entry and the next exit (0 by default). The diffracted path is separate: up to
//! `diffraction_edges` rooftop edges over the direct path of a cell whose direct path is blocked,
//! no reflection or crossing on it.
//!
//! Presets (docs/radio-physics.md has the reasoning and the measurements):
//! - sionna_rt(): Sionna RT v1.2's radio-map defaults as far as they apply here: max_depth 3
//!   with up to three reflections, LoS, specular reflection, refraction on, diffraction off;
//! - defaults(): depth 3 and transmission as Sionna, one reflection per path, and diffraction
//!   on. Diffraction so that no service cell is without a path (`sec:experiments` reports a
//!   5th-percentile rate that is small but not zero); one reflection because second and third
//!   orders multiply the cost of a gain map by about 2 and 8 on the generated city and by 5 on
//!   the Sionna etoile mesh (its 13 000 small faces give 50 000 second-order chains per UAV),
//!   which breaks the time budget of an episode, while moving the field little (measured in
//!   docs/radio-physics.md);
//! - first_order(): what every number before issue 10 was measured with: LoS and first-order
//!   reflections off faces and the ground, nothing else.
#ifndef WONDER_PHYSICS_PROPAGATION_HPP
#define WONDER_PHYSICS_PROPAGATION_HPP

#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>

#include <wonder/error.hpp>
#include <wonder/physics/materials.hpp>

namespace wonder::physics {

//! The mechanisms of the A2G field and their bounds (file comment).
struct Propagation {
    bool los = true;                //!< the direct path, when it meets no surface
    bool ground_reflection = true;  //!< specular reflections off the ground plane
    bool wall_reflections = true;   //!< specular reflections off building faces
    int reflection_order = 1;       //!< most reflections on one path (1..3)
    bool transmission = true;       //!< paths through walls (P.2040 slab, `Material` thickness)
    int max_depth = 3;              //!< most interactions (reflections + crossings) on a path
    double interior_loss_db_per_m = 0.0;  //!< extra loss inside a building, dB per metre
    bool diffraction = true;              //!< P.526 diffraction over rooftop edges
    int diffraction_edges = 3;            //!< Deygout edges (1..3)
    bool deygout_correction = true;       //!< P.526's empirical T and C terms (diffraction.hpp)
    MaterialModel materials = MaterialModel::scene;  //!< coefficients (materials.hpp)
    //! Reflect off the outer side of building faces only (the side away from the solid); a
    //! wave that enters a building goes straight through it (`transmission`). Extruded scenes
    //! know their outer sides; for loaded meshes they are found once per scene by the parity of
    //! crossings of a vertical ray (GainMapBuilder). Off: every face reflects on both sides,
    //! which for a closed mesh gives the same map without transmission (tested) at about twice
    //! the work.
    bool outer_side_only = true;
    //! With outer_side_only, how a loaded mesh's outer sides are found: by parity (on), or not
    //! at all (off: its faces reflect on both sides, as before issue 10). Extruded scenes always
    //! know theirs.
    bool parity_sides = true;

    //! Sionna RT v1.2 radio-map defaults as far as they apply (file comment).
    [[nodiscard]] static Propagation sionna_rt() {
        Propagation p;
        p.reflection_order = 3;
        p.diffraction = false;
        return p;
    }
    //! The default of wonder: depth 3 and transmission as Sionna RT, one reflection per path,
    //! diffraction over rooftops on (file comment).
    [[nodiscard]] static Propagation defaults() { return Propagation{}; }
    //! LoS and first-order reflections off faces and the ground: the field of every number
    //! measured before issue 10 (tests check it reproduces those maps). Loaded meshes reflect
    //! on both sides of every face, as they did: on closed meshes that is the outer-side map
    //! (tested), but on meshes that are not closed (Sionna's etoile: 612 of 13 096 faces have
    //! no decidable outer side, and some solids overlap) parity culling changes 1-3 % of the
    //! cells. Extruded scenes are culled, as they were (the same map, tested).
    [[nodiscard]] static Propagation first_order() {
        Propagation p;
        p.reflection_order = 1;
        p.max_depth = 1;
        p.transmission = false;
        p.diffraction = false;
        p.parity_sides = false;
        return p;
    }

    //! A preset by name: "default", "sionna" or "first-order"; throws wonder::Error otherwise.
    [[nodiscard]] static Propagation from_name(std::string_view name) {
        if (name == "default") {
            return defaults();
        }
        if (name == "sionna") {
            return sionna_rt();
        }
        if (name == "first-order") {
            return first_order();
        }
        wonder::detail::fail(ErrorCode::invalid_argument, "unknown propagation preset '", name,
                             "' (expected default, sionna or first-order)");
    }

    //! Throws wonder::Error on an order or depth out of range or a bad interior loss.
    void validate() const {
        if (reflection_order < 1 || reflection_order > 3) {
            wonder::detail::fail(ErrorCode::invalid_argument, "reflection order ", reflection_order,
                                 " must be 1, 2 or 3");
        }
        if (max_depth < 0 || max_depth > 6) {
            wonder::detail::fail(ErrorCode::invalid_argument, "max depth ", max_depth,
                                 " must be between 0 and 6");
        }
        if (diffraction_edges < 1 || diffraction_edges > 3) {
            wonder::detail::fail(ErrorCode::invalid_argument, "diffraction edges ",
                                 diffraction_edges, " must be 1, 2 or 3");
        }
        if (!(interior_loss_db_per_m >= 0.0) || !std::isfinite(interior_loss_db_per_m)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "interior loss ",
                                 interior_loss_db_per_m, " dB/m must be finite and >= 0");
        }
    }

    //! Most reflections a path may take: bounded by the order and the depth.
    [[nodiscard]] int reflections() const noexcept {
        return (wall_reflections || ground_reflection) ? std::min(reflection_order, max_depth) : 0;
    }
    //! Wall crossings a path with `bounces` reflections may still take.
    [[nodiscard]] int crossing_budget(int bounces) const noexcept {
        return transmission ? std::max(0, max_depth - bounces) : 0;
    }

    //! One line naming every mechanism and bound, for reports.
    [[nodiscard]] std::string summary() const {
        std::string s = los ? "LoS" : "no LoS";
        if (wall_reflections || ground_reflection) {
            s += std::string(", reflections (") + (wall_reflections ? "faces" : "") +
                 (wall_reflections && ground_reflection ? " + " : "") +
                 (ground_reflection ? "ground" : "") + ") to order " +
                 std::to_string(reflections());
        }
        if (transmission) {
            s += ", transmission";
        }
        s += ", max depth " + std::to_string(max_depth);
        if (diffraction) {
            s += ", rooftop diffraction (" + std::to_string(diffraction_edges) + " edges" +
                 (deygout_correction ? ", P.526 correction)" : ")");
        }
        s += std::string(", materials ") + to_string(materials);
        return s;
    }
};

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_PROPAGATION_HPP
