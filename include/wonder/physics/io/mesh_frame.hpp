//! @file mesh_frame.hpp
//! @brief The frame of a mesh file before it becomes a scene (wonder::physics::detail): parts
//! read in double precision, coordinate checks that name the file and the part, the up axis
//! (given, or detected for y-up files such as Blender's default OBJ export), and recentring of
//! geo-referenced coordinates in double before the float conversion that Embree needs.
//!
//! - Up axis. LoadOptions::up_axis given: it is used, and a warning is added when the file
//!   looks like the other axis is up. Not given: the file is read z-up (Sionna, Mitsuba exports
//!   for radio) unless it shows y-up evidence: no ground part lies flat at the lowest z, and
//!   either a ground part lies flat at the lowest y (and at least as large a share of vertices
//!   lies at the lowest y as at the lowest z), or at least 25 % of the vertices lie at the
//!   lowest y and at least twice the share that lies at the lowest z (wall bases of buildings
//!   standing on flat ground gather at the lowest coordinate of the up axis; along a horizontal
//!   axis only the outermost walls do). A ground part is the one of mesh_scene.hpp: flat within
//!   ground_tolerance at the lowest coordinate, covering ground_min_fraction of the other two
//!   axes' box. Choosing y-up adds a warning; nothing weaker than that evidence moves a file.
//! - Geocentric input. A local frame's heights stay within a few km; a file whose data is
//!   centred more than 100 km along the up axis is refused as geocentric (ECEF-like), whose
//!   up direction is no coordinate axis.
//! - Recentring. When any horizontal coordinate reaches 65 536 m (2^16, where float spacing
//!   reaches 1/128 m; UTM eastings and northings are 1e5 to 1e7 m), the centre of the data's xy
//!   box, rounded to whole metres, is subtracted in double before the float conversion and
//!   reported (LoadReport::recentre_offset): scene = file - offset. Smaller coordinates are
//!   kept as they are, so scenes near their origin keep the file's coordinates.
#ifndef WONDER_PHYSICS_IO_MESH_FRAME_HPP
#define WONDER_PHYSICS_IO_MESH_FRAME_HPP

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <wonder/config.hpp>
#include <wonder/error.hpp>
#include <wonder/physics/io/load_report.hpp>
#include <wonder/physics/scene.hpp>

namespace wonder::physics {

//! Horizontal coordinates from this magnitude on are recentred before the float conversion
//! (2^16 m: float spacing there is 1/128 m).
inline constexpr double recentre_threshold = 65536.0;
//! Data centred further than this along the up axis is refused as geocentric, metres.
inline constexpr double max_up_coordinate = 1.0e5;
//! File coordinates beyond this are refused, naming the part: no frame on Earth reaches them
//! (UTM northings stay below 1e7 m), metres.
inline constexpr double max_file_coordinate = 1.0e8;
//! Scene coordinates (after recentring) beyond this are refused: no city needs them and float
//! spacing there is a metre, metres.
inline constexpr double max_scene_coordinate = 1.0e7;

namespace detail {

//! One named part of a mesh file (a Mitsuba shape, an OBJ group, a whole PLY) as read.
//!
//! Before place_parts, `points` holds the file's vertices in double and mesh.triangles index
//! them (mesh.vertices is empty); place_parts moves them, rotated, recentred and converted to
//! float, into mesh.vertices, after which `points` is empty and mesh is a complete TriangleMesh.
struct MeshPart {
    std::string name;              //!< the part's name in the file
    std::vector<Vec3> points;      //!< vertices in file coordinates until place_parts
    TriangleMesh mesh;             //!< triangles and materials; vertices after place_parts
    bool material_filled = false;  //!< fill_unknown_materials gave it the height rule

    //! Appends a vertex in file coordinates and returns its index.
    std::uint32_t add_point(Vec3 p) {
        points.push_back(p);
        return static_cast<std::uint32_t>(points.size() - 1);
    }
    //! Appends a triangle of points; the caller has checked the indices against points.
    void add_triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, Material material) {
        WONDER_ASSERT(a < points.size() && b < points.size() && c < points.size(),
                      "triangle index within the part's points");
        mesh.triangles.push_back({a, b, c});
        mesh.triangle_material.push_back(material);
    }
};

//! What a part is called in messages of a format: Mitsuba shapes, OBJ groups, PLY meshes.
inline const char* part_label(std::string_view format) noexcept {
    if (format == "mitsuba") {
        return "shape";
    }
    if (format == "obj") {
        return "group";
    }
    return "mesh";
}

//! Appends part `from` (points and triangles) to `into`, both before place_parts.
inline void append_part(MeshPart& into, const MeshPart& from) {
    const auto offset = static_cast<std::uint32_t>(into.points.size());
    into.points.insert(into.points.end(), from.points.begin(), from.points.end());
    for (std::size_t t = 0; t < from.mesh.size(); ++t) {
        const auto& tri = from.mesh.triangles[t];
        into.add_triangle(tri[0] + offset, tri[1] + offset, tri[2] + offset,
                          from.mesh.triangle_material[t]);
    }
}

//! Drops the points a part does not use (OBJ parts start with the file's whole vertex list).
inline void compact_part(MeshPart& part) {
    std::vector<std::uint32_t> remap(part.points.size(), std::numeric_limits<std::uint32_t>::max());
    std::vector<Vec3> kept;
    for (auto& tri : part.mesh.triangles) {
        for (auto& v : tri) {
            if (remap[v] == std::numeric_limits<std::uint32_t>::max()) {
                remap[v] = static_cast<std::uint32_t>(kept.size());
                kept.push_back(part.points[v]);
            }
            v = remap[v];
        }
    }
    part.points = std::move(kept);
}

//! Coordinate `axis` (0 x, 1 y, 2 z) of a point.
[[nodiscard]] constexpr double coordinate(const Vec3& p, int axis) noexcept {
    return axis == 0 ? p.x : (axis == 1 ? p.y : p.z);
}

//! How strongly the parts look like `up` (1 = y, 2 = z) is their up axis (see the file comment).
struct UpAxisEvidence {
    std::optional<std::string> ground_part;  //!< a part lying flat at the lowest coordinate
    double base_share = 0.0;                 //!< share of points at the lowest coordinate
};

inline UpAxisEvidence up_axis_evidence(const std::vector<MeshPart>& parts,
                                       int up,
                                       const LoadOptions& options) {
    const int h0 = 0;
    const int h1 = up == 2 ? 1 : 2;
    constexpr double inf = std::numeric_limits<double>::infinity();
    struct Box {
        double lo_up = inf, hi_up = -inf, lo0 = inf, hi0 = -inf, lo1 = inf, hi1 = -inf;
        void add(const Vec3& p, int up, int h0, int h1) {
            lo_up = std::min(lo_up, coordinate(p, up));
            hi_up = std::max(hi_up, coordinate(p, up));
            lo0 = std::min(lo0, coordinate(p, h0));
            hi0 = std::max(hi0, coordinate(p, h0));
            lo1 = std::min(lo1, coordinate(p, h1));
            hi1 = std::max(hi1, coordinate(p, h1));
        }
        [[nodiscard]] double area() const { return (hi0 - lo0) * (hi1 - lo1); }
    };
    Box all;
    std::size_t points = 0;
    for (const auto& part : parts) {
        for (const auto& p : part.points) {
            all.add(p, up, h0, h1);
        }
        points += part.points.size();
    }
    UpAxisEvidence evidence;
    if (points == 0) {
        return evidence;
    }
    const double tol = options.ground_tolerance;
    std::size_t at_base = 0;
    for (const auto& part : parts) {
        Box b;
        for (const auto& p : part.points) {
            b.add(p, up, h0, h1);
            at_base += coordinate(p, up) <= all.lo_up + tol ? 1 : 0;
        }
        if (!evidence.ground_part && !part.points.empty() && b.hi_up <= all.lo_up + tol &&
            b.area() > 0.0 && b.area() >= options.ground_min_fraction * all.area()) {
            evidence.ground_part = part.name;
        }
    }
    evidence.base_share = static_cast<double>(at_base) / static_cast<double>(points);
    return evidence;
}

//! True when `a` shows the evidence of the file comment for its axis against `b`'s.
inline bool looks_up(const UpAxisEvidence& a, const UpAxisEvidence& b) {
    if (b.ground_part) {
        return false;
    }
    // A ground part must also gather at least the other axis' share of vertices at its level,
    // so that a lone south-facing wall of a z-up file is no y-up ground.
    return (a.ground_part.has_value() && a.base_share >= b.base_share) ||
           (a.base_share >= 0.25 && a.base_share >= 2.0 * b.base_share);
}

//! Why an axis looks up, for the report.
inline std::string describe(const UpAxisEvidence& e, const UpAxisEvidence& other, char axis) {
    std::ostringstream out;
    if (e.ground_part) {
        out << "'" << *e.ground_part << "' lies flat at the lowest " << axis;
    } else {
        out << static_cast<int>(std::lround(100.0 * e.base_share))
            << " % of the vertices lie at the lowest " << axis << " against "
            << static_cast<int>(std::lround(100.0 * other.base_share)) << " % at the lowest "
            << (axis == 'z' ? 'y' : 'z');
    }
    return out.str();
}

//! Chooses the up axis (see the file comment) and records it, and any doubt, in the report.
inline UpAxis choose_up_axis(const std::vector<MeshPart>& parts,
                             const LoadOptions& options,
                             LoadReport& report) {
    const UpAxisEvidence z = up_axis_evidence(parts, 2, options);
    const UpAxisEvidence y = up_axis_evidence(parts, 1, options);
    const bool y_like = looks_up(y, z);
    const bool z_like = looks_up(z, y);
    if (options.up_axis) {
        report.up_axis = *options.up_axis;
        report.up_axis_source = "given";
        if (*options.up_axis == UpAxis::z && y_like) {
            report.warnings.push_back(report.path + ": loaded z-up as asked, but it looks y-up (" +
                                      describe(y, z, 'y') + "); buildings may lie on their side");
        } else if (*options.up_axis == UpAxis::y && z_like) {
            report.warnings.push_back(report.path + ": loaded y-up as asked, but it looks z-up (" +
                                      describe(z, y, 'z') + "); buildings may lie on their side");
        }
        return *options.up_axis;
    }
    if (y_like) {
        report.up_axis = UpAxis::y;
        report.up_axis_source = "detected: " + describe(y, z, 'y');
        report.warnings.push_back(report.path + ": loaded y-up, as Blender's OBJ export writes (" +
                                  describe(y, z, 'y') + "); set the up axis to z if that is wrong");
        return UpAxis::y;
    }
    report.up_axis = UpAxis::z;
    report.up_axis_source =
        z_like ? "detected: " + describe(z, y, 'z') : std::string("default (no sign of y-up)");
    return UpAxis::z;
}

//! Rotates y-up points to z-up: (x, y, z) -> (x, -z, y), which keeps the frame right-handed.
inline void apply_up_axis(std::vector<Vec3>& points, UpAxis up) {
    if (up == UpAxis::z) {
        return;
    }
    for (auto& v : points) {
        v = {v.x, -v.z, v.y};
    }
}

//! Validates the parts' points (naming the file and the part), chooses and applies the up
//! axis, refuses geocentric data, recentres large coordinates and converts to float (see the
//! file comment). Fills report.up_axis, up_axis_source, recentre_offset and warnings.
inline void place_parts(std::vector<MeshPart>& parts,
                        const LoadOptions& options,
                        LoadReport& report) {
    const char* label = part_label(report.format);
    for (const auto& part : parts) {
        for (std::size_t k = 0; k < part.points.size(); ++k) {
            const Vec3& p = part.points[k];
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
                wonder::detail::fail(ErrorCode::parse_error, report.path, ": ", label, " '",
                                     part.name, "' vertex ", k, " (", p.x, ", ", p.y, ", ", p.z,
                                     ") is not finite");
            }
            if (std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) > max_file_coordinate) {
                wonder::detail::fail(ErrorCode::parse_error, report.path, ": ", label, " '",
                                     part.name, "' vertex ", k, " (", p.x, ", ", p.y, ", ", p.z,
                                     ") lies beyond +-1e8 m, which no frame on Earth reaches");
            }
        }
    }
    const UpAxis up = choose_up_axis(parts, options, report);
    Bounds3 box;
    for (auto& part : parts) {
        apply_up_axis(part.points, up);
        for (const auto& p : part.points) {
            box.add(p);
        }
    }
    if (box.empty()) {
        return;
    }
    const double up_centre = 0.5 * (box.min.z + box.max.z);
    if (std::abs(up_centre) > max_up_coordinate) {
        wonder::detail::fail(ErrorCode::invalid_input, report.path,
                             ": the data is centred at height z = ", up_centre,
                             " m; a local frame's heights stay within a few km, so this looks "
                             "like geocentric (ECEF) coordinates, whose up direction is no "
                             "coordinate axis; convert the mesh to a local east-north-up frame "
                             "(e.g. UTM easting and northing with heights as z)");
    }
    const double reach = std::max(
        {std::abs(box.min.x), std::abs(box.max.x), std::abs(box.min.y), std::abs(box.max.y)});
    Vec3 offset{0.0, 0.0, 0.0};
    if (reach >= recentre_threshold) {
        offset = {std::round(0.5 * (box.min.x + box.max.x)),
                  std::round(0.5 * (box.min.y + box.max.y)), 0.0};
    }
    report.recentre_offset = offset;
    // The part reaching furthest from the offset, so that a message names the likely culprit.
    double furthest = 0.0;
    std::size_t culprit = 0;
    for (std::size_t i = 0; i < parts.size(); ++i) {
        for (const auto& p : parts[i].points) {
            const Vec3 q = p - offset;
            const double d = std::max({std::abs(q.x), std::abs(q.y), std::abs(q.z)});
            if (d > furthest) {
                furthest = d;
                culprit = i;
            }
        }
    }
    if (furthest > max_scene_coordinate) {
        wonder::detail::fail(ErrorCode::parse_error, report.path, ": the data spans x [", box.min.x,
                             ", ", box.max.x, "], y [", box.min.y, ", ", box.max.y, "], z [",
                             box.min.z, ", ", box.max.z, "] m, reaching ", furthest,
                             " m from the scene's origin (", label, " '", parts[culprit].name,
                             "'), beyond the +-1e7 m a scene may span");
    }
    for (auto& part : parts) {
        part.mesh.vertices.clear();
        part.mesh.vertices.reserve(part.points.size());
        for (const auto& p : part.points) {
            part.mesh.add_vertex(p - offset);
        }
        part.points.clear();
        part.points.shrink_to_fit();
    }
}

}  // namespace detail

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_IO_MESH_FRAME_HPP
