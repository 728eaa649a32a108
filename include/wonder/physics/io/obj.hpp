//! @file obj.hpp
//! @brief Wavefront OBJ meshes: `v` and `f` lines, `o`/`g` groups as parts, `usemtl` naming
//! the material by keyword (load_obj). Errors name the file and the line.
#ifndef WONDER_PHYSICS_IO_OBJ_HPP
#define WONDER_PHYSICS_IO_OBJ_HPP

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <wonder/error.hpp>
#include <wonder/physics/io/load_report.hpp>
#include <wonder/physics/io/mesh_scene.hpp>
#include <wonder/physics/io/text.hpp>
#include <wonder/physics/scene.hpp>

namespace wonder::physics {

namespace detail {

//! OBJ parts: one per `o`/`g` group; `usemtl` sets the material of the faces that follow.
//! `usemtl` names that name no known material are counted in `unknown` (per name, the parts
//! with faces under it) when given.
inline std::vector<MeshPart> read_obj_parts(const std::filesystem::path& path,
                                            UnknownMaterialNames* unknown = nullptr) {
    const std::string data = read_file(path);
    const std::string name = path.string();
    std::vector<Vec3> vertices;  // double: geo-referenced files are recentred before float
    std::vector<MeshPart> parts(1);
    parts[0].name = path.stem().string();
    // Faces reference global vertex indices; parts copy the global vertex list at the end.
    struct Face {
        std::size_t part;
        std::array<std::int64_t, 3> v;
        Material material;
        std::size_t line;
    };
    std::vector<Face> faces;
    Material material = Material::unknown;
    std::string material_name;
    bool named = false;  // a usemtl statement was seen
    // (part, name) pairs already counted in `unknown`.
    std::vector<std::pair<std::size_t, std::string>> counted;
    std::size_t faces_in_part = 0;
    for_each_line(data, [&](std::string_view line, std::size_t line_no) {
        const auto hash = line.find('#');
        if (hash != std::string_view::npos) {
            line = line.substr(0, hash);
        }
        const auto words = split_words(line);
        if (words.empty()) {
            return;
        }
        if (words[0] == "v") {
            if (words.size() < 4) {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": vertex needs 3 coordinates");
            }
            std::array<double, 3> v{};
            for (std::size_t k = 0; k < 3; ++k) {
                const auto value = parse_double(words[k + 1]);
                if (!value) {
                    wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no, ": '",
                                         words[k + 1], "' is not a finite number");
                }
                v[k] = *value;
            }
            vertices.push_back({v[0], v[1], v[2]});
        } else if (words[0] == "f") {
            if (words.size() < 4) {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": face needs at least 3 vertices");
            }
            std::vector<std::int64_t> idx;
            for (std::size_t k = 1; k < words.size(); ++k) {
                const auto slash = words[k].find('/');
                const auto value = parse_int(words[k].substr(0, slash));
                if (!value || *value == 0) {
                    wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no, ": '",
                                         words[k], "' is not a valid vertex reference");
                }
                // Negative references count back from the last vertex read so far.
                const std::int64_t i =
                    *value > 0 ? *value - 1 : static_cast<std::int64_t>(vertices.size()) + *value;
                if (i < 0) {
                    wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no, ": vertex ",
                                         words[k], " refers before the first vertex");
                }
                idx.push_back(i);
            }
            ++faces_in_part;
            if (unknown != nullptr && named && material == Material::unknown) {
                const std::pair<std::size_t, std::string> key{parts.size() - 1, material_name};
                if (std::find(counted.begin(), counted.end(), key) == counted.end()) {
                    counted.push_back(key);
                    ++(*unknown)[material_name];
                }
            }
            for (std::size_t k = 1; k + 1 < idx.size(); ++k) {
                faces.push_back(
                    {parts.size() - 1, {idx[0], idx[k], idx[k + 1]}, material, line_no});
            }
        } else if (words[0] == "usemtl") {
            const std::string mtl = words.size() > 1 ? std::string(words[1]) : std::string();
            material = material_from_name(mtl);
            material_name = mtl;
            named = true;
        } else if (words[0] == "o" || words[0] == "g") {
            MeshPart part;
            part.name = words.size() > 1 ? std::string(words[1]) : std::string();
            if (faces_in_part == 0) {
                parts.back().name = part.name;
            } else {
                parts.push_back(std::move(part));
                faces_in_part = 0;
            }
        }
        // vn, vt, s, mtllib, l, p and unknown statements carry nothing we model.
    });
    for (auto& part : parts) {
        part.points = vertices;
    }
    for (const auto& f : faces) {
        for (const auto i : f.v) {
            if (i >= static_cast<std::int64_t>(vertices.size())) {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", f.line,
                                     ": face names vertex ", i + 1, " but the file has ",
                                     vertices.size(), " vertices");
            }
        }
        parts[f.part].add_triangle(static_cast<std::uint32_t>(f.v[0]),
                                   static_cast<std::uint32_t>(f.v[1]),
                                   static_cast<std::uint32_t>(f.v[2]), f.material);
    }
    std::erase_if(parts, [](const MeshPart& p) { return p.mesh.empty(); });
    if (parts.empty()) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": OBJ file has no faces");
    }
    return parts;
}

}  // namespace detail

//! Loads a Wavefront OBJ file (`v` and `f` lines, `o`/`g` groups as parts, `usemtl` naming the
//! material by keyword; faces with no known material get the by-height rule of their part).
//! The up axis is given or detected and large coordinates are recentred (mesh_frame.hpp).
//! Throws wonder::Error with the line on a malformed number or a bad vertex reference, and
//! naming the file and the group for the checks of mesh_frame.hpp and mesh_scene.hpp.
[[nodiscard]] inline LoadedScene load_obj(const std::filesystem::path& path,
                                          const LoadOptions& options = {}) {
    LoadedScene out;
    out.report.path = path.string();
    out.report.format = "obj";
    detail::UnknownMaterialNames unknown;
    auto parts = detail::read_obj_parts(path, &unknown);
    for (auto& p : parts) {
        detail::compact_part(p);
    }
    detail::place_parts(parts, options, out.report);
    out.report.shapes = parts.size();
    out.report.unknown_materials = detail::fill_unknown_materials(parts);
    detail::warn_unknown_materials(out.report, unknown, "group");
    out.scene =
        detail::finish_mesh_scene(path.stem().string(), std::move(parts), options, out.report);
    return out;
}

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_IO_OBJ_HPP
