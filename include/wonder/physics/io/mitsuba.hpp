//! @file mitsuba.hpp
//! @brief Mitsuba 3 XML scenes as Sionna RT ships them: `<bsdf>` materials, `<shape>`s naming
//! PLY or OBJ meshes, `to_world` transforms (load_mitsuba). Errors name the file, the line and
//! the shape.
#ifndef WONDER_PHYSICS_IO_MITSUBA_HPP
#define WONDER_PHYSICS_IO_MITSUBA_HPP

#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <pugixml.hpp>

#include <wonder/error.hpp>
#include <wonder/physics/io/load_report.hpp>
#include <wonder/physics/io/mesh_scene.hpp>
#include <wonder/physics/io/obj.hpp>
#include <wonder/physics/io/ply.hpp>
#include <wonder/physics/io/text.hpp>
#include <wonder/physics/scene.hpp>

namespace wonder::physics {

namespace detail {

//! A 4x4 affine transform, row-major, applied to column vectors as M * [x y z 1].
using Affine = std::array<double, 16>;

inline Affine affine_identity() {
    return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
}

inline Affine affine_multiply(const Affine& a, const Affine& b) {
    Affine r{};
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            double s = 0.0;
            for (int k = 0; k < 4; ++k) {
                s +=
                    a[static_cast<std::size_t>(i * 4 + k)] * b[static_cast<std::size_t>(k * 4 + j)];
            }
            r[static_cast<std::size_t>(i * 4 + j)] = s;
        }
    }
    return r;
}

//! Reads the numbers of a Mitsuba attribute list ("1 0 0 0 ..." or "1, 0, 0").
inline std::vector<double> parse_number_list(std::string text) {
    std::replace(text.begin(), text.end(), ',', ' ');
    std::vector<double> out;
    for (const auto w : split_words(text)) {
        const auto v = parse_double(w);
        if (!v) {
            return {};
        }
        out.push_back(*v);
    }
    return out;
}

//! A Mitsuba <transform name="to_world"> (matrix, translate, scale, rotate children, applied in
//! document order, each after the previous one).
inline Affine mitsuba_transform(const pugi::xml_node& node,
                                const std::string& file,
                                std::string_view text) {
    Affine m = affine_identity();
    for (const auto& child : node.children()) {
        if (child.type() != pugi::node_element) {
            continue;
        }
        const std::string tag = child.name();
        const auto line = line_of(text, child.offset_debug());
        const auto number = [&](const char* attr, double fallback) {
            const auto a = child.attribute(attr);
            if (!a) {
                return fallback;
            }
            const auto v = parse_double(a.value());
            if (!v) {
                wonder::detail::fail(ErrorCode::parse_error, file, ":", line, ": <", tag, "> ",
                                     attr, "=\"", a.value(), "\" is not a number");
            }
            return *v;
        };
        Affine step = affine_identity();
        if (tag == "matrix") {
            const auto values = parse_number_list(child.attribute("value").value());
            if (values.size() != 16) {
                wonder::detail::fail(ErrorCode::parse_error, file, ":", line,
                                     ": <matrix> needs 16 numbers, has ", values.size());
            }
            std::copy(values.begin(), values.end(), step.begin());
        } else if (tag == "translate") {
            step[3] = number("x", 0.0);
            step[7] = number("y", 0.0);
            step[11] = number("z", 0.0);
        } else if (tag == "scale") {
            const double all = number("value", 1.0);
            step[0] = number("x", all);
            step[5] = number("y", all);
            step[10] = number("z", all);
        } else if (tag == "rotate") {
            Vec3 axis = normalized({number("x", 0.0), number("y", 0.0), number("z", 0.0)});
            if (norm(axis) == 0.0) {
                wonder::detail::fail(ErrorCode::parse_error, file, ":", line,
                                     ": <rotate> needs a non-zero axis");
            }
            const double angle = number("angle", 0.0) * 3.14159265358979323846 / 180.0;
            const double c = std::cos(angle);
            const double s = std::sin(angle);
            const double t = 1.0 - c;
            step = {t * axis.x * axis.x + c,
                    t * axis.x * axis.y - s * axis.z,
                    t * axis.x * axis.z + s * axis.y,
                    0.0,
                    t * axis.x * axis.y + s * axis.z,
                    t * axis.y * axis.y + c,
                    t * axis.y * axis.z - s * axis.x,
                    0.0,
                    t * axis.x * axis.z - s * axis.y,
                    t * axis.y * axis.z + s * axis.x,
                    t * axis.z * axis.z + c,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    1.0};
        } else {
            wonder::detail::fail(ErrorCode::parse_error, file, ":", line,
                                 ": unsupported transform element <", tag, ">");
        }
        m = affine_multiply(step, m);
    }
    return m;
}

//! Applies m to a part's points, in double (a to_world translation may geo-reference them).
inline void apply_affine(MeshPart& part, const Affine& m) {
    for (auto& v : part.points) {
        const double x = v.x;
        const double y = v.y;
        const double z = v.z;
        v = {m[0] * x + m[1] * y + m[2] * z + m[3], m[4] * x + m[5] * y + m[6] * z + m[7],
             m[8] * x + m[9] * y + m[10] * z + m[11]};
    }
}

//! Material of a Mitsuba bsdf: its <string name="type"> (searched in nested bsdfs too, as in
//! twosided wrappers), else its id; unknown when neither names a known material.
inline Material mitsuba_material(const pugi::xml_node& bsdf) {
    const auto type = bsdf.find_node([](const pugi::xml_node& n) {
        return std::strcmp(n.name(), "string") == 0 &&
               std::strcmp(n.attribute("name").value(), "type") == 0;
    });
    if (type) {
        const Material m = material_from_name(type.attribute("value").value());
        if (m != Material::unknown) {
            return m;
        }
    }
    return material_from_name(bsdf.attribute("id").value());
}

//! A bsdf's name for reports: its type string when it has one, else its id.
inline std::string mitsuba_material_name(const pugi::xml_node& bsdf) {
    const auto type = bsdf.find_node([](const pugi::xml_node& n) {
        return std::strcmp(n.name(), "string") == 0 &&
               std::strcmp(n.attribute("name").value(), "type") == 0;
    });
    std::string name = bsdf.attribute("id").value();
    if (type) {
        name += std::string(name.empty() ? "" : " ") + "(type '" + type.attribute("value").value() +
                "')";
    }
    return name;
}

//! The slab thickness a bsdf gives (<float name="thickness">, Sionna RT's radio materials),
//! searched in nested bsdfs too; nothing when it gives none. Throws wonder::Error naming the
//! file and line on a value that is not a positive finite number.
inline std::optional<double> mitsuba_thickness(const pugi::xml_node& bsdf,
                                               const std::string& file,
                                               std::string_view text) {
    const auto node = bsdf.find_node([](const pugi::xml_node& n) {
        return std::strcmp(n.name(), "float") == 0 &&
               std::strcmp(n.attribute("name").value(), "thickness") == 0;
    });
    if (!node) {
        return std::nullopt;
    }
    const auto v = parse_double(node.attribute("value").value());
    if (!v || !(*v > 0.0)) {
        wonder::detail::fail(ErrorCode::parse_error, file, ":", line_of(text, node.offset_debug()),
                             ": bsdf '", bsdf.attribute("id").value(), "' thickness \"",
                             node.attribute("value").value(), "\" is not a positive number");
    }
    return *v;
}

}  // namespace detail

//! Loads a Mitsuba 3 XML scene (Sionna RT layout): top-level `<bsdf id=...>` materials and
//! `<shape type="ply|obj">` elements naming a mesh file (relative to the XML) and referencing a
//! bsdf (`<ref id=...>` or a nested `<bsdf>`), with an optional `<transform name="to_world">`.
//! Shapes of other types (rectangle, sphere, ...) are skipped and counted. The up axis is given
//! or detected over the whole scene after the transforms, and large coordinates are recentred
//! (mesh_frame.hpp). Throws wonder::Error on malformed XML (with the line), a shape with no
//! filename, a reference to an undefined bsdf, a missing/malformed mesh file (naming it and
//! the shape), and the checks of mesh_frame.hpp and mesh_scene.hpp (naming the shape).
[[nodiscard]] inline LoadedScene load_mitsuba(const std::filesystem::path& path,
                                              const LoadOptions& options = {}) {
    LoadedScene out;
    LoadReport& report = out.report;
    report.path = path.string();
    report.format = "mitsuba";
    const std::string text = detail::read_file(path);
    pugi::xml_document doc;
    const pugi::xml_parse_result parsed = doc.load_buffer(text.data(), text.size());
    if (!parsed) {
        wonder::detail::fail(ErrorCode::parse_error, report.path, ":",
                             detail::line_of(text, parsed.offset),
                             ": malformed XML: ", parsed.description());
    }
    const pugi::xml_node scene = doc.child("scene");
    if (!scene) {
        wonder::detail::fail(ErrorCode::parse_error, report.path,
                             ": not a Mitsuba scene (no <scene> root element)");
    }
    // Each bsdf: its material, its name for reports and its thickness, if it gives one.
    struct Bsdf {
        Material material = Material::unknown;
        std::string name;
        std::optional<double> thickness;
    };
    std::map<std::string, Bsdf> bsdfs;
    for (const auto& bsdf : scene.children("bsdf")) {
        bsdfs[bsdf.attribute("id").value()] = {detail::mitsuba_material(bsdf),
                                               detail::mitsuba_material_name(bsdf),
                                               detail::mitsuba_thickness(bsdf, report.path, text)};
    }
    detail::UnknownMaterialNames unknown;
    // Thickness per material as the file gives it, and the bsdf that gave it first.
    std::map<Material, std::pair<double, std::string>> thickness;
    const auto use_bsdf = [&](const Bsdf& b) {
        if (b.material == Material::unknown) {
            ++unknown[b.name];
        } else if (b.thickness) {
            const auto [it, inserted] =
                thickness.emplace(b.material, std::pair{*b.thickness, b.name});
            if (!inserted && it->second.first != *b.thickness) {
                report.warnings.push_back(
                    report.path + ": bsdf " + b.name + " gives " + to_string(b.material) +
                    " a thickness of " + std::to_string(*b.thickness) + " m, but bsdf " +
                    it->second.second + " gave " + std::to_string(it->second.first) + " m; every " +
                    to_string(b.material) + " face uses the first");
            }
        }
    };
    std::vector<detail::MeshPart> parts;
    const auto base = path.parent_path();
    for (const auto& shape : scene.children("shape")) {
        const auto line = detail::line_of(text, shape.offset_debug());
        const std::string type = shape.attribute("type").value();
        const std::string id = shape.attribute("id").value();
        if (type != "ply" && type != "obj") {
            ++report.skipped_shapes;
            continue;
        }
        const auto filename = shape.find_child_by_attribute("string", "name", "filename");
        if (!filename || std::string_view(filename.attribute("value").value()).empty()) {
            wonder::detail::fail(ErrorCode::parse_error, report.path, ":", line, ": shape '", id,
                                 "' has no <string name=\"filename\">");
        }
        Material material = Material::unknown;
        if (const auto ref = shape.child("ref")) {
            const auto found = bsdfs.find(ref.attribute("id").value());
            if (found == bsdfs.end()) {
                wonder::detail::fail(ErrorCode::parse_error, report.path, ":", line, ": shape '",
                                     id, "' references undefined bsdf '",
                                     ref.attribute("id").value(), "'");
            }
            material = found->second.material;
            use_bsdf(found->second);
        } else if (const auto nested = shape.child("bsdf")) {
            const Bsdf b{detail::mitsuba_material(nested), detail::mitsuba_material_name(nested),
                         detail::mitsuba_thickness(nested, report.path, text)};
            material = b.material;
            use_bsdf(b);
        } else {
            ++unknown[""];
        }
        if (material == Material::unknown) {
            ++report.unknown_materials;
        }
        const std::filesystem::path mesh_path = base / filename.attribute("value").value();
        std::error_code ec;
        if (!std::filesystem::exists(mesh_path, ec)) {
            wonder::detail::fail(ErrorCode::io_error, report.path, ":", line, ": shape '", id,
                                 "' names mesh file ", mesh_path.string(),
                                 ", which does not exist");
        }
        detail::MeshPart part;
        if (type == "ply") {
            part = detail::read_ply_part(mesh_path, material);
        } else {
            auto obj_parts = detail::read_obj_parts(mesh_path);
            for (auto& p : obj_parts) {
                detail::compact_part(p);
                for (auto& m : p.mesh.triangle_material) {
                    m = material;
                }
                detail::append_part(part, p);
            }
        }
        part.name = id;
        if (const auto transform = shape.find_child_by_attribute("transform", "name", "to_world")) {
            detail::apply_affine(part, detail::mitsuba_transform(transform, report.path, text));
        }
        ++report.shapes;
        parts.push_back(std::move(part));
    }
    if (parts.empty()) {
        wonder::detail::fail(ErrorCode::parse_error, report.path,
                             ": the scene has no ply or obj shapes");
    }
    detail::place_parts(parts, options, report);
    // Shapes whose bsdf names no known material take the height rule, with a warning, rather
    // than silently becoming concrete.
    (void)detail::fill_unknown_materials(parts);
    detail::warn_unknown_materials(report, unknown, "shape");
    out.scene = detail::finish_mesh_scene(path.stem().string(), std::move(parts), options, report);
    for (const auto& [material, value] : thickness) {
        out.scene.thickness[static_cast<std::size_t>(material)] = value.first;
    }
    return out;
}

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_IO_MITSUBA_HPP
