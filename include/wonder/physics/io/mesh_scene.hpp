//! @file mesh_scene.hpp
//! @brief What the mesh loaders (PLY, OBJ, Mitsuba) share once a file is read and placed
//! (mesh_frame.hpp): geometric ground detection and removal, the height limit, the service
//! grid and roof raster from downward rays (rasterise_mesh), the service and gateway checks,
//! by-height materials for faces with none.
//!
//! The ground is recognised geometrically, never by name: a part (Mitsuba shape or OBJ group)
//! all of whose vertices lie within ground_tolerance of the scene's minimum z and whose xy box
//! covers at least ground_min_fraction of the scene's xy box. Its z becomes ground_z; it and
//! every other triangle lying flat in that plane are dropped from the mesh (the physics side
//! models the ground analytically).
#ifndef WONDER_PHYSICS_IO_MESH_SCENE_HPP
#define WONDER_PHYSICS_IO_MESH_SCENE_HPP

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <wonder/error.hpp>
#include <wonder/physics/io/load_report.hpp>
#include <wonder/physics/io/mesh_frame.hpp>
#include <wonder/physics/io/scene_checks.hpp>
#include <wonder/physics/scene.hpp>

namespace wonder::physics {

namespace detail {

//! Finds and removes the ground, builds the grid, checks heights, service cells and the
//! gateway, and fills the report (see the file comment). The parts have been placed
//! (place_parts): their meshes are complete, z-up and recentred.
inline Scene finish_mesh_scene(std::string name,
                               std::vector<MeshPart> parts,
                               const LoadOptions& options,
                               LoadReport& report) {
    Bounds3 all;
    for (const auto& part : parts) {
        all.add(part.mesh.bounds());
        report.triangles_read += part.mesh.size();
    }
    if (all.empty()) {
        wonder::detail::fail(ErrorCode::parse_error, report.path, ": the scene has no triangles");
    }
    const double zmin = all.min.z;
    const double tol = options.ground_tolerance;
    const double scene_area = (all.max.x - all.min.x) * (all.max.y - all.min.y);
    Bounds3 ground_box;
    std::vector<std::uint8_t> is_ground(parts.size(), 0);
    for (std::size_t i = 0; i < parts.size(); ++i) {
        const Bounds3 b = parts[i].mesh.bounds();
        if (b.empty()) {
            continue;
        }
        const double area = (b.max.x - b.min.x) * (b.max.y - b.min.y);
        if (b.max.z <= zmin + tol && area >= options.ground_min_fraction * scene_area &&
            area > 0.0) {
            is_ground[i] = 1;
            ground_box.add(b);
            ++report.ground_shapes;
        }
    }
    report.ground_found = report.ground_shapes > 0;
    const double ground_z = zmin;
    Scene scene;
    scene.name = std::move(name);
    // The ground plane answers with the material of the first ground part, when it names one.
    Material ground_material = Material::ground;
    for (std::size_t i = 0; i < parts.size(); ++i) {
        if (is_ground[i] != 0 && !parts[i].material_filled &&
            !parts[i].mesh.triangle_material.empty() &&
            parts[i].mesh.triangle_material.front() != Material::unknown) {
            ground_material = parts[i].mesh.triangle_material.front();
            break;
        }
    }
    TriangleMesh mesh;
    std::vector<Building> buildings;
    for (std::size_t i = 0; i < parts.size(); ++i) {
        if (is_ground[i] != 0) {
            report.ground_triangles += parts[i].mesh.size();
            continue;
        }
        TriangleMesh kept;
        kept.vertices = parts[i].mesh.vertices;
        for (std::size_t t = 0; t < parts[i].mesh.size(); ++t) {
            const auto c = parts[i].mesh.corners(t);
            const bool flat_on_ground = std::all_of(
                c.begin(), c.end(), [&](const Vec3& v) { return std::abs(v.z - ground_z) <= tol; });
            if (flat_on_ground) {
                ++report.ground_triangles;
                continue;
            }
            const auto& tri = parts[i].mesh.triangles[t];
            kept.add_triangle(tri[0], tri[1], tri[2], parts[i].mesh.triangle_material[t]);
        }
        if (kept.empty()) {
            continue;
        }
        Building b;
        b.name = parts[i].name;
        b.height = kept.bounds().max.z - ground_z;
        if (b.height > max_building_height) {
            wonder::detail::fail(ErrorCode::invalid_input, report.path, ": ",
                                 part_label(report.format), " '", b.name, "' rises ", b.height,
                                 " m above the ground (z = ", ground_z,
                                 " m); heights above 1000 m mean wrong units or a wrong up axis "
                                 "(read ",
                                 to_string(report.up_axis), "-up: ", report.up_axis_source, ")");
        }
        b.material = kept.triangle_material.front();
        buildings.push_back(std::move(b));
        const std::size_t first = mesh.size();
        mesh.append(kept);
        mesh.set_building(first, static_cast<std::uint32_t>(buildings.size() - 1));
    }
    // Drop unused vertices so the mesh handed to Embree is compact.
    {
        std::vector<std::uint32_t> remap(mesh.vertices.size(),
                                         std::numeric_limits<std::uint32_t>::max());
        TriangleMesh compact;
        for (std::size_t t = 0; t < mesh.size(); ++t) {
            std::array<std::uint32_t, 3> tri{};
            for (std::size_t k = 0; k < 3; ++k) {
                const auto v = mesh.triangles[t][k];
                if (remap[v] == std::numeric_limits<std::uint32_t>::max()) {
                    remap[v] = static_cast<std::uint32_t>(compact.vertices.size());
                    compact.vertices.push_back(mesh.vertices[v]);
                }
                tri[k] = remap[v];
            }
            compact.add_triangle(tri[0], tri[1], tri[2], mesh.triangle_material[t]);
        }
        compact.triangle_building = std::move(mesh.triangle_building);
        mesh = std::move(compact);
    }
    const Bounds3 box = report.ground_found ? ground_box : all;
    // Options name points in the file's frame; the scene is recentred by the offset.
    const Vec3 offset = report.recentre_offset;
    const auto to_scene = [&offset](Point2 p) {
        return Point2{p[0] - offset.x, p[1] - offset.y};
    };
    const Point2 centre =
        options.grid_centre ? to_scene(*options.grid_centre)
                            : Point2{0.5 * (box.min.x + box.max.x), 0.5 * (box.min.y + box.max.y)};
    ServiceGrid grid =
        make_grid(centre[0], centre[1], options.grid_size, options.cell, options.receiver_height);
    const Point2 hint = options.gateway_hint ? to_scene(*options.gateway_hint)
                                             : Point2{grid.origin_x, grid.origin_y};
    scene = scene_from_mesh(scene.name, std::move(mesh), std::move(grid), hint, ground_z,
                            std::move(buildings));
    scene.ground_material = ground_material;
    scene.gateway = boundary_gateway(scene.grid, hint);
    report.buildings = scene.buildings.size();
    report.triangles = scene.mesh.size();
    report.service_cells = scene.grid.service_count();
    report.max_height = scene.max_height();
    report.ground_z = ground_z;
    require_serviceable(scene, report.path);
    note_padding(report, scene.grid, all);
    note_gateway(report, scene);
    return scene;
}

//! Gives by-height materials to faces that named no known material (plain meshes carry none);
//! returns how many parts had such faces.
inline std::size_t fill_unknown_materials(std::vector<MeshPart>& parts) {
    std::size_t filled = 0;
    double zmin = std::numeric_limits<double>::infinity();
    for (const auto& p : parts) {
        zmin = std::min(zmin, p.mesh.bounds().min.z);
    }
    for (auto& p : parts) {
        const Material by_height = material_for_height(p.mesh.bounds().max.z - zmin);
        bool any = false;
        for (auto& m : p.mesh.triangle_material) {
            if (m == Material::unknown) {
                m = by_height;
                any = true;
            }
        }
        filled += any ? 1 : 0;
        p.material_filled = p.material_filled || any;
    }
    return filled;
}

//! Material names a file used that name no known material, with how many parts used each.
using UnknownMaterialNames = std::map<std::string, std::size_t>;

//! One warning per unknown material name of `names`: the faces that named it took the height
//! rule (fill_unknown_materials) instead of silently becoming concrete.
inline void warn_unknown_materials(LoadReport& report,
                                   const UnknownMaterialNames& names,
                                   const char* part_kind) {
    for (const auto& [name, count] : names) {
        report.warnings.push_back(
            report.path + ": " +
            (name.empty() ? std::string("no material named")
                          : "material '" + name + "' is not an ITU-R P.2040 name") +
            " (" + std::to_string(count) + " " + part_kind + (count == 1 ? "" : "s") +
            "); its faces take the height rule (concrete <= 15 m, glass <= 40 m, metal above)");
    }
}

}  // namespace detail

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_IO_MESH_SCENE_HPP
