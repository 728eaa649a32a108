//! @file scene_io.hpp
//! @brief Scene loaders for the geometry users actually have (SPEC §2): GeoJSON building
//! footprints (OpenStreetMap / Overpass exports), Mitsuba 3 XML + PLY scenes as Sionna RT ships
//! them, and plain PLY / Wavefront OBJ meshes.
//!
//! Every malformed, truncated or unreadable file throws wonder::Error (ErrorCode::parse_error or
//! ErrorCode::io_error) whose message starts with the file's path and says what is wrong (and
//! the line for text formats). The loaders never print; what they filled in or skipped is
//! counted in a LoadReport.
//!
//! Rules (docs/radio-scenes.md has the long version):
//! - GeoJSON coordinates are CRS84 longitude/latitude. They are projected to local metres with
//!   a tangent-plane (local ENU) projection about the centre of the lon/lat bounding box of all
//!   building vertices: x = N cos(phi0) (lon - lon0), y = M (lat - lat0), with N and M the
//!   WGS84 prime-vertical and meridional radii of curvature at phi0. The error grows with the
//!   square of the distance from the origin: about 0.2 m at 1 km north and east of it (at 50
//!   degrees latitude), so it stays below a 2 m grid cell over a city window.
//! - Building height: the `height` property (a number or a string such as "12", "12.5 m",
//!   "40 ft"), else `building:levels` or `levels` times storey_height (3.0 m), else
//!   default_height (10 m). Material: `building:material` if it names a known material, else
//!   the paper's by-height rule.
//! - Meshes: the ground is recognised geometrically, never by name: a part (Mitsuba shape or OBJ
//!   group) all of whose vertices lie within ground_tolerance of the scene's minimum z and whose
//!   xy box covers at least ground_min_fraction of the scene's xy box. Its z becomes ground_z;
//!   it and every other triangle lying flat in that plane are dropped from the mesh (the physics
//!   side models the ground analytically). Service cells and roof heights come from one
//!   downward ray per cell (rasterise_mesh).
#ifndef WONDER_RADIO_SCENE_IO_HPP
#define WONDER_RADIO_SCENE_IO_HPP

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <pugixml.hpp>

#include <wonder/error.hpp>
#include <wonder/radio/scene.hpp>

namespace wonder::radio {

//! Which input axis points up; meshes are rotated so that it becomes +z.
enum class UpAxis { z, y };

//! Options shared by the loaders.
struct LoadOptions {
    double grid_size = 700.0;      //!< service-grid edge, metres (`tab:params`)
    double cell = 2.0;             //!< grid cell, metres
    double receiver_height = 1.5;  //!< receiver height above ground, metres
    //! Grid centre; default: the projection origin (GeoJSON) or the centre of the ground plane
    //! (meshes; the mesh's xy box when no ground was found).
    std::optional<Point2> grid_centre;
    //! The gateway is the boundary service cell nearest to this point; default: the grid's
    //! south-west corner.
    std::optional<Point2> gateway_hint;
    //! GeoJSON only: keep only polygons tagged `building` or `building:part` (exports often
    //! carry parks or squares too); off by default so untagged hand-made files load.
    bool buildings_only = false;
    double storey_height = 3.0;        //!< metres per `building:levels` level
    double default_height = 10.0;      //!< height of a footprint with no usable height or levels
    UpAxis up_axis = UpAxis::z;        //!< meshes only: Sionna/Mitsuba scenes are z-up
    double ground_tolerance = 0.05;    //!< metres; see the file comment
    double ground_min_fraction = 0.2;  //!< share of the scene's xy box a ground part must cover
};

//! What a loader found, filled in and skipped.
struct LoadReport {
    std::string path;    //!< the file loaded
    std::string format;  //!< "geojson", "mitsuba", "ply" or "obj"
    // GeoJSON
    std::size_t features = 0;               //!< features in the collection
    std::size_t polygon_features = 0;       //!< features with a Polygon geometry
    std::size_t multipolygon_features = 0;  //!< features with a MultiPolygon geometry
    std::size_t skipped_features = 0;       //!< features with another or a null geometry
    std::size_t untagged_polygons = 0;      //!< polygon features without a `building` tag
    std::size_t holes = 0;                  //!< inner rings kept as courtyards
    std::size_t height_from_tag = 0;        //!< buildings whose height came from `height`
    std::size_t height_from_levels = 0;     //!< ... from `building:levels` / `levels`
    std::size_t height_default = 0;         //!< ... from default_height
    std::size_t height_unparsed = 0;        //!< `height` values present but unusable
    std::size_t material_from_tag = 0;      //!< materials from `building:material`
    std::size_t material_by_height = 0;     //!< materials from the by-height rule
    Point2 origin_lon_lat{0.0, 0.0};        //!< projection origin (lon0, lat0), degrees
    // Meshes
    std::size_t shapes = 0;             //!< Mitsuba shapes / OBJ groups read
    std::size_t skipped_shapes = 0;     //!< Mitsuba shapes of unsupported types
    std::size_t ground_shapes = 0;      //!< parts recognised as the ground
    std::size_t ground_triangles = 0;   //!< triangles dropped as lying in the ground plane
    std::size_t triangles_read = 0;     //!< triangles in the files (after fan splitting)
    std::size_t unknown_materials = 0;  //!< parts whose material name was not recognised
    bool ground_found = false;          //!< a ground part was recognised
    // Both
    std::size_t buildings = 0;      //!< entries in Scene::buildings
    std::size_t triangles = 0;      //!< triangles in Scene::mesh
    std::size_t service_cells = 0;  //!< service cells of the grid
    double max_height = 0.0;        //!< tallest roof above ground_z
};

//! A loaded scene and its report.
struct LoadedScene {
    Scene scene;        //!< the scene, ready for the physics side
    LoadReport report;  //!< counts of what was found, filled in and skipped
};

namespace detail {

//! Reads a whole file; io_error naming it when it cannot be opened or read.
inline std::string read_file(const std::filesystem::path& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
        wonder::detail::fail(ErrorCode::io_error, path.string(), ": is a directory, not a file");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        wonder::detail::fail(ErrorCode::io_error, path.string(), ": cannot open for reading");
    }
    std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) {
        wonder::detail::fail(ErrorCode::io_error, path.string(), ": read failed");
    }
    return data;
}

//! Parses a whole string_view as a finite double (leading/trailing spaces not allowed).
inline std::optional<double> parse_double(std::string_view text) {
    if (text.empty()) {
        return std::nullopt;
    }
    // std::from_chars rejects a leading '+'; accept it as the number formats we read allow it.
    if (text.front() == '+') {
        text.remove_prefix(1);
    }
    double value = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
        return std::nullopt;
    }
    return value;
}

//! Parses a whole string_view as a signed 64-bit integer.
inline std::optional<std::int64_t> parse_int(std::string_view text) {
    if (!text.empty() && text.front() == '+') {
        text.remove_prefix(1);
    }
    std::int64_t value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || ec != std::errc() || end != text.data() + text.size()) {
        return std::nullopt;
    }
    return value;
}

//! Splits on ASCII whitespace.
inline std::vector<std::string_view> split_words(std::string_view line) {
    std::vector<std::string_view> words;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) {
            ++i;
        }
        const std::size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') {
            ++i;
        }
        if (i > start) {
            words.push_back(line.substr(start, i - start));
        }
    }
    return words;
}

//! Splits text into lines ('\n', with '\r' removed by split_words) and calls visit(line, n)
//! with 1-based line numbers.
template <class Visit>
void for_each_line(std::string_view text, Visit&& visit) {
    std::size_t line_no = 1;
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t end = text.find('\n', start);
        if (end == std::string_view::npos) {
            end = text.size();
        }
        visit(text.substr(start, end - start), line_no);
        ++line_no;
        start = end + 1;
    }
}

//! A height value as OSM writes it: "12", "12.5 m", "12m", "12,5", "40 ft", "40'"; metres out.
inline std::optional<double> parse_osm_length(std::string text) {
    std::replace(text.begin(), text.end(), ',', '.');
    std::string_view v = text;
    while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) {
        v.remove_prefix(1);
    }
    while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) {
        v.remove_suffix(1);
    }
    double scale = 1.0;
    const auto strip = [&v](std::string_view suffix) {
        if (v.size() >= suffix.size() && v.substr(v.size() - suffix.size()) == suffix) {
            v.remove_suffix(suffix.size());
            while (!v.empty() && v.back() == ' ') {
                v.remove_suffix(1);
            }
            return true;
        }
        return false;
    };
    if (strip("ft") || strip("'")) {
        scale = 0.3048;
    } else {
        strip("m");
    }
    const auto value = parse_double(v);
    if (!value) {
        return std::nullopt;
    }
    return *value * scale;
}

// ---- Mesh post-processing shared by PLY / OBJ / Mitsuba --------------------------------------

//! One named part of a mesh scene (a Mitsuba shape, an OBJ group) before ground removal.
struct MeshPart {
    std::string name;
    TriangleMesh mesh;
};

//! Rotates y-up input to z-up: (x, y, z) -> (x, -z, y), which keeps the frame right-handed.
inline void apply_up_axis(TriangleMesh& mesh, UpAxis up) {
    if (up == UpAxis::z) {
        return;
    }
    for (auto& v : mesh.vertices) {
        v = {v[0], -v[2], v[1]};
    }
}

//! Finds and removes the ground, builds the grid and fills the report (see the file comment).
inline Scene finish_mesh_scene(std::string name,
                               std::vector<MeshPart> parts,
                               const LoadOptions& options,
                               LoadReport& report) {
    Bounds3 all;
    for (const auto& part : parts) {
        // After transforms and the float conversion a coordinate may have overflowed; refuse
        // anything beyond 10 000 km, which no city needs and the grid code cannot index.
        for (const auto& v : part.mesh.vertices) {
            for (const float c : v) {
                if (!std::isfinite(c) || std::abs(c) > 1.0e7F) {
                    wonder::detail::fail(ErrorCode::parse_error, report.path, ": shape '",
                                         part.name, "' has a vertex coordinate ", c,
                                         " outside +-1e7 m");
                }
            }
        }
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
        b.material = kept.triangle_material.front();
        buildings.push_back(std::move(b));
        mesh.append(kept);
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
        mesh = std::move(compact);
    }
    const Bounds3 box = report.ground_found ? ground_box : all;
    const Point2 centre = options.grid_centre.value_or(
        Point2{0.5 * (box.min.x + box.max.x), 0.5 * (box.min.y + box.max.y)});
    ServiceGrid grid =
        make_grid(centre[0], centre[1], options.grid_size, options.cell, options.receiver_height);
    const Point2 hint = options.gateway_hint.value_or(Point2{grid.origin_x, grid.origin_y});
    scene = scene_from_mesh(scene.name, std::move(mesh), std::move(grid), hint, ground_z,
                            std::move(buildings));
    scene.gateway = boundary_gateway(scene.grid, hint);
    report.buildings = scene.buildings.size();
    report.triangles = scene.mesh.size();
    report.service_cells = scene.grid.service_count();
    report.max_height = scene.max_height();
    return scene;
}

// ---- PLY --------------------------------------------------------------------------------------

//! A PLY scalar type.
enum class PlyType { i8, u8, i16, u16, i32, u32, f32, f64 };

inline std::optional<PlyType> ply_type(std::string_view name) {
    if (name == "char" || name == "int8") {
        return PlyType::i8;
    }
    if (name == "uchar" || name == "uint8") {
        return PlyType::u8;
    }
    if (name == "short" || name == "int16") {
        return PlyType::i16;
    }
    if (name == "ushort" || name == "uint16") {
        return PlyType::u16;
    }
    if (name == "int" || name == "int32") {
        return PlyType::i32;
    }
    if (name == "uint" || name == "uint32") {
        return PlyType::u32;
    }
    if (name == "float" || name == "float32") {
        return PlyType::f32;
    }
    if (name == "double" || name == "float64") {
        return PlyType::f64;
    }
    return std::nullopt;
}

inline std::size_t ply_size(PlyType t) noexcept {
    switch (t) {
        case PlyType::i8:
        case PlyType::u8:
            return 1;
        case PlyType::i16:
        case PlyType::u16:
            return 2;
        case PlyType::i32:
        case PlyType::u32:
        case PlyType::f32:
            return 4;
        case PlyType::f64:
            return 8;
    }
    return 1;
}

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::f32;
    bool is_list = false;
    PlyType count_type = PlyType::u8;
};

struct PlyElement {
    std::string name;
    std::size_t count = 0;
    std::vector<PlyProperty> properties;
};

//! Reads binary PLY scalars with bounds checks; a read past the end reports truncation.
class PlyBinaryReader {
public:
    PlyBinaryReader(std::string_view data, std::size_t pos, bool big_endian, std::string path)
        : data_(data), pos_(pos), big_endian_(big_endian), path_(std::move(path)) {}

    double read(PlyType t, const char* what, std::size_t item) {
        const std::size_t n = ply_size(t);
        if (data_.size() - pos_ < n) {
            wonder::detail::fail(ErrorCode::parse_error, path_,
                                 ": truncated binary PLY: data ends in ", what, " ", item,
                                 " (byte ", pos_, " of ", data_.size(), ")");
        }
        unsigned char bytes[8];
        std::memcpy(bytes, data_.data() + pos_, n);
        pos_ += n;
        if (big_endian_ != (std::endian::native == std::endian::big)) {
            std::reverse(bytes, bytes + n);
        }
        switch (t) {
            case PlyType::i8: {
                std::int8_t v;
                std::memcpy(&v, bytes, 1);
                return v;
            }
            case PlyType::u8:
                return bytes[0];
            case PlyType::i16: {
                std::int16_t v;
                std::memcpy(&v, bytes, 2);
                return v;
            }
            case PlyType::u16: {
                std::uint16_t v;
                std::memcpy(&v, bytes, 2);
                return v;
            }
            case PlyType::i32: {
                std::int32_t v;
                std::memcpy(&v, bytes, 4);
                return v;
            }
            case PlyType::u32: {
                std::uint32_t v;
                std::memcpy(&v, bytes, 4);
                return v;
            }
            case PlyType::f32: {
                float v;
                std::memcpy(&v, bytes, 4);
                return v;
            }
            case PlyType::f64: {
                double v;
                std::memcpy(&v, bytes, 8);
                return v;
            }
        }
        return 0.0;
    }

    [[nodiscard]] std::size_t remaining() const noexcept { return data_.size() - pos_; }

private:
    std::string_view data_;
    std::size_t pos_;
    bool big_endian_;
    std::string path_;
};

//! Reads the next whitespace-separated ASCII PLY token, tracking line numbers.
class PlyAsciiReader {
public:
    PlyAsciiReader(std::string_view data, std::size_t pos, std::size_t line, std::string path)
        : data_(data), pos_(pos), line_(line), path_(std::move(path)) {}

    double read(PlyType t, const char* what, std::size_t item) {
        while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_])) != 0) {
            if (data_[pos_] == '\n') {
                ++line_;
            }
            ++pos_;
        }
        if (pos_ >= data_.size()) {
            wonder::detail::fail(ErrorCode::parse_error, path_, ":", line_,
                                 ": truncated ASCII PLY: file ends in ", what, " ", item);
        }
        const std::size_t start = pos_;
        while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_])) == 0) {
            ++pos_;
        }
        const auto token = data_.substr(start, pos_ - start);
        const auto value = parse_double(token);
        const bool integral = t != PlyType::f32 && t != PlyType::f64;
        if (!value || (integral && *value != std::floor(*value))) {
            wonder::detail::fail(ErrorCode::parse_error, path_, ":", line_, ": '", token,
                                 "' is not a valid ", integral ? "integer" : "number", " in ", what,
                                 " ", item);
        }
        return *value;
    }

    [[nodiscard]] std::size_t remaining() const noexcept { return data_.size() - pos_; }

private:
    std::string_view data_;
    std::size_t pos_;
    std::size_t line_;
    std::string path_;
};

template <class Reader>
void read_ply_body(Reader& reader,
                   const std::vector<PlyElement>& elements,
                   const std::string& path,
                   TriangleMesh& mesh,
                   Material material) {
    for (const auto& element : elements) {
        const bool is_vertex = element.name == "vertex";
        const bool is_face = element.name == "face";
        // Indices of x, y, z / vertex_indices among the properties.
        std::array<int, 3> xyz{-1, -1, -1};
        int indices = -1;
        for (std::size_t p = 0; p < element.properties.size(); ++p) {
            const auto& prop = element.properties[p];
            if (is_vertex && !prop.is_list) {
                if (prop.name == "x") {
                    xyz[0] = static_cast<int>(p);
                } else if (prop.name == "y") {
                    xyz[1] = static_cast<int>(p);
                } else if (prop.name == "z") {
                    xyz[2] = static_cast<int>(p);
                }
            }
            if (is_face && prop.is_list &&
                (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
                indices = static_cast<int>(p);
            }
        }
        if (is_vertex && (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)) {
            wonder::detail::fail(ErrorCode::parse_error, path,
                                 ": PLY vertex element lacks an x, y or z property");
        }
        if (is_face && indices < 0) {
            wonder::detail::fail(ErrorCode::parse_error, path,
                                 ": PLY face element lacks a vertex_indices list");
        }
        if (is_vertex && element.count <= reader.remaining()) {
            mesh.vertices.reserve(element.count);
        }
        std::vector<double> face;
        for (std::size_t item = 0; item < element.count; ++item) {
            std::array<double, 3> v{};
            for (std::size_t p = 0; p < element.properties.size(); ++p) {
                const auto& prop = element.properties[p];
                if (prop.is_list) {
                    const double n =
                        reader.read(prop.count_type, "the list length of element", item);
                    if (n < 0 || n > 1e6 || n != std::floor(n)) {
                        wonder::detail::fail(ErrorCode::parse_error, path, ": PLY ", element.name,
                                             " ", item, " has an invalid list length ", n);
                    }
                    face.clear();
                    for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k) {
                        face.push_back(reader.read(prop.type, is_face ? "face" : "element", item));
                    }
                    if (is_face && static_cast<int>(p) == indices) {
                        if (face.size() < 3) {
                            wonder::detail::fail(ErrorCode::parse_error, path, ": PLY face ", item,
                                                 " has ", face.size(),
                                                 " vertices; a face needs at least 3");
                        }
                        for (const double index : face) {
                            if (index < 0 || index >= static_cast<double>(mesh.vertices.size()) ||
                                index != std::floor(index)) {
                                wonder::detail::fail(ErrorCode::parse_error, path, ": PLY face ",
                                                     item, " names vertex ", index,
                                                     " but there are ", mesh.vertices.size(),
                                                     " vertices");
                            }
                        }
                        // Polygons are split as a fan, fine for the convex faces meshes use.
                        for (std::size_t k = 1; k + 1 < face.size(); ++k) {
                            mesh.add_triangle(static_cast<std::uint32_t>(face[0]),
                                              static_cast<std::uint32_t>(face[k]),
                                              static_cast<std::uint32_t>(face[k + 1]), material);
                        }
                    }
                } else {
                    const double value =
                        reader.read(prop.type, is_vertex ? "vertex" : "element", item);
                    for (std::size_t k = 0; k < 3; ++k) {
                        if (is_vertex && static_cast<int>(p) == xyz[k]) {
                            v[k] = value;
                        }
                    }
                }
            }
            if (is_vertex) {
                if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
                    wonder::detail::fail(ErrorCode::parse_error, path, ": PLY vertex ", item,
                                         " has a non-finite coordinate");
                }
                mesh.add_vertex({v[0], v[1], v[2]});
            }
        }
    }
}

}  // namespace detail

//! Reads one PLY mesh (ASCII, binary little or big endian; vertex x/y/z of any scalar type;
//! faces as a `vertex_indices` or `vertex_index` list, polygons split as fans; other elements
//! and properties skipped), every triangle getting `material`. Throws wonder::Error naming the
//! file on a bad header, a truncated body, a face index out of range or a non-finite vertex.
[[nodiscard]] inline TriangleMesh read_ply(const std::filesystem::path& path,
                                           Material material = Material::unknown) {
    const std::string data = detail::read_file(path);
    const std::string name = path.string();
    // Header: lines up to "end_header".
    std::size_t pos = 0;
    std::size_t line_no = 0;
    bool ascii = false;
    bool big_endian = false;
    bool have_format = false;
    std::vector<detail::PlyElement> elements;
    bool ended = false;
    while (!ended) {
        if (pos >= data.size()) {
            wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                 ": PLY header has no end_header line");
        }
        std::size_t end = data.find('\n', pos);
        if (end == std::string::npos) {
            end = data.size();
        }
        ++line_no;
        const std::string_view line(data.data() + pos, end - pos);
        pos = std::min(end + 1, data.size());
        const auto words = detail::split_words(line);
        if (line_no == 1) {
            if (words.size() != 1 || words[0] != "ply") {
                wonder::detail::fail(ErrorCode::parse_error, name,
                                     ":1: not a PLY file (first line is not 'ply')");
            }
            continue;
        }
        if (words.empty() || words[0] == "comment" || words[0] == "obj_info") {
            continue;
        }
        if (words[0] == "format") {
            if (words.size() < 2) {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": PLY format line names no format");
            }
            if (words[1] == "ascii") {
                ascii = true;
            } else if (words[1] == "binary_little_endian") {
                big_endian = false;
            } else if (words[1] == "binary_big_endian") {
                big_endian = true;
            } else {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": unknown PLY format '", words[1], "'");
            }
            have_format = true;
        } else if (words[0] == "element") {
            const auto count = words.size() == 3 ? detail::parse_int(words[2]) : std::nullopt;
            if (!count || *count < 0) {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": PLY element line must be 'element <name> <count>'");
            }
            elements.push_back({std::string(words[1]), static_cast<std::size_t>(*count), {}});
        } else if (words[0] == "property") {
            if (elements.empty()) {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": PLY property before any element");
            }
            detail::PlyProperty prop;
            if (words.size() == 5 && words[1] == "list") {
                const auto count_type = detail::ply_type(words[2]);
                const auto item_type = detail::ply_type(words[3]);
                if (!count_type || !item_type) {
                    wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                         ": unknown PLY list types '", words[2], " ", words[3],
                                         "'");
                }
                prop = {std::string(words[4]), *item_type, true, *count_type};
            } else if (words.size() == 3) {
                const auto type = detail::ply_type(words[1]);
                if (!type) {
                    wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                         ": unknown PLY property type '", words[1], "'");
                }
                prop = {std::string(words[2]), *type, false, detail::PlyType::u8};
            } else {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": malformed PLY property line");
            }
            elements.back().properties.push_back(std::move(prop));
        } else if (words[0] == "end_header") {
            ended = true;
        } else {
            wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                 ": unexpected PLY header keyword '", words[0], "'");
        }
    }
    if (!have_format) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": PLY header has no format line");
    }
    const bool has_vertex = std::any_of(elements.begin(), elements.end(),
                                        [](const auto& e) { return e.name == "vertex"; });
    if (!has_vertex) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": PLY file has no vertex element");
    }
    // Faces must come after the vertices they index (what every writer does).
    for (std::size_t i = 0; i < elements.size(); ++i) {
        if (elements[i].name == "face") {
            const bool after =
                std::any_of(elements.begin(), elements.begin() + static_cast<std::ptrdiff_t>(i),
                            [](const auto& e) { return e.name == "vertex"; });
            if (!after) {
                wonder::detail::fail(ErrorCode::parse_error, name,
                                     ": PLY face element precedes the vertex element");
            }
        }
    }
    TriangleMesh mesh;
    if (ascii) {
        detail::PlyAsciiReader reader(data, pos, line_no + 1, name);
        detail::read_ply_body(reader, elements, name, mesh, material);
    } else {
        // Refuse counts that cannot fit the file before reserving memory for them.
        std::size_t minimum = 0;
        for (const auto& e : elements) {
            std::size_t per = 0;
            for (const auto& p : e.properties) {
                per += detail::ply_size(p.is_list ? p.count_type : p.type);
            }
            if (per > 0 && e.count > (data.size() - pos) / per + 1) {
                wonder::detail::fail(
                    ErrorCode::parse_error, name, ": truncated binary PLY: ", e.count, " ", e.name,
                    " elements cannot fit in the ", data.size() - pos, " bytes after the header");
            }
            minimum += per * e.count;
        }
        if (minimum > data.size() - pos) {
            wonder::detail::fail(ErrorCode::parse_error, name,
                                 ": truncated binary PLY: needs at least ", minimum,
                                 " bytes after the header, has ", data.size() - pos);
        }
        detail::PlyBinaryReader reader(data, pos, big_endian, name);
        detail::read_ply_body(reader, elements, name, mesh, material);
    }
    return mesh;
}

namespace detail {

//! OBJ parts: one per `o`/`g` group; `usemtl` sets the material of the faces that follow.
inline std::vector<MeshPart> read_obj_parts(const std::filesystem::path& path) {
    const std::string data = read_file(path);
    const std::string name = path.string();
    std::vector<std::array<float, 3>> vertices;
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
            std::array<float, 3> v{};
            for (std::size_t k = 0; k < 3; ++k) {
                const auto value = parse_double(words[k + 1]);
                if (!value) {
                    wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no, ": '",
                                         words[k + 1], "' is not a finite number");
                }
                v[k] = static_cast<float>(*value);
            }
            vertices.push_back(v);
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
            for (std::size_t k = 1; k + 1 < idx.size(); ++k) {
                faces.push_back(
                    {parts.size() - 1, {idx[0], idx[k], idx[k + 1]}, material, line_no});
            }
        } else if (words[0] == "usemtl") {
            const std::string mtl = words.size() > 1 ? std::string(words[1]) : std::string();
            material = material_from_name(mtl);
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
        part.mesh.vertices = vertices;
    }
    for (const auto& f : faces) {
        for (const auto i : f.v) {
            if (i >= static_cast<std::int64_t>(vertices.size())) {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", f.line,
                                     ": face names vertex ", i + 1, " but the file has ",
                                     vertices.size(), " vertices");
            }
        }
        parts[f.part].mesh.add_triangle(static_cast<std::uint32_t>(f.v[0]),
                                        static_cast<std::uint32_t>(f.v[1]),
                                        static_cast<std::uint32_t>(f.v[2]), f.material);
    }
    std::erase_if(parts, [](const MeshPart& p) { return p.mesh.empty(); });
    if (parts.empty()) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": OBJ file has no faces");
    }
    return parts;
}

//! Drops the vertices a part does not use (OBJ parts start with the file's whole vertex list).
inline void compact_part(MeshPart& part) {
    std::vector<std::uint32_t> remap(part.mesh.vertices.size(),
                                     std::numeric_limits<std::uint32_t>::max());
    TriangleMesh out;
    for (std::size_t t = 0; t < part.mesh.size(); ++t) {
        std::array<std::uint32_t, 3> tri{};
        for (std::size_t k = 0; k < 3; ++k) {
            const auto v = part.mesh.triangles[t][k];
            if (remap[v] == std::numeric_limits<std::uint32_t>::max()) {
                remap[v] = static_cast<std::uint32_t>(out.vertices.size());
                out.vertices.push_back(part.mesh.vertices[v]);
            }
            tri[k] = remap[v];
        }
        out.add_triangle(tri[0], tri[1], tri[2], part.mesh.triangle_material[t]);
    }
    part.mesh = std::move(out);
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
    }
    return filled;
}

//! 1-based line of a byte offset into text.
inline std::size_t line_of(std::string_view text, std::ptrdiff_t offset) {
    const auto end = static_cast<std::size_t>(
        std::clamp<std::ptrdiff_t>(offset, 0, static_cast<std::ptrdiff_t>(text.size())));
    return 1 + static_cast<std::size_t>(
                   std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
}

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

inline void apply_affine(TriangleMesh& mesh, const Affine& m) {
    for (auto& v : mesh.vertices) {
        const double x = v[0];
        const double y = v[1];
        const double z = v[2];
        v = {static_cast<float>(m[0] * x + m[1] * y + m[2] * z + m[3]),
             static_cast<float>(m[4] * x + m[5] * y + m[6] * z + m[7]),
             static_cast<float>(m[8] * x + m[9] * y + m[10] * z + m[11])};
    }
}

//! Material of a Mitsuba bsdf: its <string name="type"> (searched in nested bsdfs too, as in
//! twosided wrappers), else its id.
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

}  // namespace detail

//! Loads a Mitsuba 3 XML scene (Sionna RT layout): top-level `<bsdf id=...>` materials and
//! `<shape type="ply|obj">` elements naming a mesh file (relative to the XML) and referencing a
//! bsdf (`<ref id=...>` or a nested `<bsdf>`), with an optional `<transform name="to_world">`.
//! Shapes of other types (rectangle, sphere, ...) are skipped and counted. Throws wonder::Error
//! on malformed XML (with the line), a shape with no filename, a reference to an undefined
//! bsdf, or a missing/malformed mesh file (naming it and the shape).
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
    std::map<std::string, Material> bsdfs;
    for (const auto& bsdf : scene.children("bsdf")) {
        bsdfs[bsdf.attribute("id").value()] = detail::mitsuba_material(bsdf);
    }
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
            material = found->second;
        } else if (const auto nested = shape.child("bsdf")) {
            material = detail::mitsuba_material(nested);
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
        part.name = id;
        if (type == "ply") {
            part.mesh = read_ply(mesh_path, material);
        } else {
            auto obj_parts = detail::read_obj_parts(mesh_path);
            for (auto& p : obj_parts) {
                detail::compact_part(p);
                for (auto& m : p.mesh.triangle_material) {
                    m = material;
                }
                part.mesh.append(p.mesh);
            }
        }
        if (const auto transform = shape.find_child_by_attribute("transform", "name", "to_world")) {
            detail::apply_affine(part.mesh,
                                 detail::mitsuba_transform(transform, report.path, text));
        }
        detail::apply_up_axis(part.mesh, options.up_axis);
        ++report.shapes;
        parts.push_back(std::move(part));
    }
    if (parts.empty()) {
        wonder::detail::fail(ErrorCode::parse_error, report.path,
                             ": the scene has no ply or obj shapes");
    }
    out.scene = detail::finish_mesh_scene(path.stem().string(), std::move(parts), options, report);
    return out;
}

//! Loads one PLY file as a scene (the whole file is one part; materials by height).
[[nodiscard]] inline LoadedScene load_ply(const std::filesystem::path& path,
                                          const LoadOptions& options = {}) {
    LoadedScene out;
    out.report.path = path.string();
    out.report.format = "ply";
    detail::MeshPart part;
    part.name = path.stem().string();
    part.mesh = read_ply(path, Material::unknown);
    detail::apply_up_axis(part.mesh, options.up_axis);
    out.report.shapes = 1;
    std::vector<detail::MeshPart> parts;
    parts.push_back(std::move(part));
    out.report.unknown_materials = detail::fill_unknown_materials(parts);
    out.scene =
        detail::finish_mesh_scene(path.stem().string(), std::move(parts), options, out.report);
    return out;
}

//! Loads a Wavefront OBJ file (`v` and `f` lines, `o`/`g` groups as parts, `usemtl` naming the
//! material by keyword; faces with no known material get the by-height rule of their part).
//! Throws wonder::Error with the line on a malformed number or a bad vertex reference.
[[nodiscard]] inline LoadedScene load_obj(const std::filesystem::path& path,
                                          const LoadOptions& options = {}) {
    LoadedScene out;
    out.report.path = path.string();
    out.report.format = "obj";
    auto parts = detail::read_obj_parts(path);
    for (auto& p : parts) {
        detail::compact_part(p);
        detail::apply_up_axis(p.mesh, options.up_axis);
    }
    out.report.shapes = parts.size();
    out.report.unknown_materials = detail::fill_unknown_materials(parts);
    out.scene =
        detail::finish_mesh_scene(path.stem().string(), std::move(parts), options, out.report);
    return out;
}

namespace detail {

//! Longitude/latitude position of GeoJSON, validated.
inline Point2 geojson_position(const nlohmann::json& p, const std::string& where) {
    if (!p.is_array() || p.size() < 2 || !p[0].is_number() || !p[1].is_number()) {
        wonder::detail::fail(ErrorCode::parse_error, where,
                             ": a position must be an array [longitude, latitude]");
    }
    const double lon = p[0].get<double>();
    const double lat = p[1].get<double>();
    if (!std::isfinite(lon) || !std::isfinite(lat) || lon < -180.0 || lon > 180.0 || lat < -90.0 ||
        lat > 90.0) {
        wonder::detail::fail(ErrorCode::parse_error, where, ": position [", lon, ", ", lat,
                             "] is not a CRS84 longitude/latitude");
    }
    return {lon, lat};
}

//! One GeoJSON polygon (array of linear rings) as lon/lat rings, validated.
inline std::vector<Ring> geojson_polygon(const nlohmann::json& rings, const std::string& where) {
    if (!rings.is_array() || rings.empty()) {
        wonder::detail::fail(ErrorCode::parse_error, where,
                             ": polygon coordinates must be a non-empty array of rings");
    }
    std::vector<Ring> out;
    for (std::size_t r = 0; r < rings.size(); ++r) {
        const auto& ring = rings[r];
        const std::string ring_where = where + " ring " + std::to_string(r);
        if (!ring.is_array()) {
            wonder::detail::fail(ErrorCode::parse_error, ring_where, ": a ring must be an array");
        }
        Ring points;
        for (const auto& p : ring) {
            points.push_back(geojson_position(p, ring_where));
        }
        // GeoJSON rings are closed (first == last) and need 4 positions; tolerate an unclosed
        // ring but never fewer than 3 distinct corners.
        if (points.size() >= 2 && points.front() == points.back()) {
            points.pop_back();
        }
        points.erase(std::unique(points.begin(), points.end()), points.end());
        if (points.size() < 3) {
            wonder::detail::fail(ErrorCode::parse_error, ring_where, ": has ", ring.size(),
                                 " positions; a polygon ring needs at least 3 distinct corners");
        }
        out.push_back(std::move(points));
    }
    return out;
}

//! Number from a JSON number or numeric string (OSM tags are often strings).
inline std::optional<double> json_length(const nlohmann::json& v) {
    if (v.is_number()) {
        const double d = v.get<double>();
        return std::isfinite(d) ? std::optional<double>(d) : std::nullopt;
    }
    if (v.is_string()) {
        return parse_osm_length(v.get<std::string>());
    }
    return std::nullopt;
}

}  // namespace detail

//! Loads GeoJSON building footprints from text (see the file comment for projection, height and
//! material rules); `source` names the text in error messages. Polygon and MultiPolygon
//! features become buildings (inner rings become holes; each polygon of a MultiPolygon is its
//! own building); features with other or null geometry are skipped and counted. Throws
//! wonder::Error (parse_error) on text that is not JSON, a document that is not a Feature or
//! FeatureCollection, an unsupported CRS, a ring of fewer than 3 corners, or positions that are
//! not longitude/latitude.
[[nodiscard]] inline LoadedScene load_geojson_text(std::string_view text,
                                                   const std::string& source,
                                                   const LoadOptions& options = {}) {
    LoadedScene out;
    LoadReport& report = out.report;
    report.path = source;
    report.format = "geojson";
    if (!(options.storey_height > 0.0) || !(options.default_height > 0.0)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "storey height ", options.storey_height,
                             " m and default height ", options.default_height, " m must be > 0");
    }
    nlohmann::json doc;
    try {
        doc = nlohmann::json::parse(text.begin(), text.end());
    } catch (const nlohmann::json::exception& e) {
        wonder::detail::fail(ErrorCode::parse_error, source, ": not valid JSON: ", e.what());
    }
    try {
        if (!doc.is_object() || !doc.contains("type") || !doc["type"].is_string()) {
            wonder::detail::fail(ErrorCode::parse_error, source,
                                 ": not GeoJSON (top level is not an object with a \"type\")");
        }
        if (doc.contains("crs") && doc["crs"].is_object()) {
            const auto& crs = doc["crs"];
            std::string crs_name;
            if (crs.contains("properties") && crs["properties"].is_object() &&
                crs["properties"].contains("name") && crs["properties"]["name"].is_string()) {
                crs_name = crs["properties"]["name"].get<std::string>();
            }
            if (crs_name.find("CRS84") == std::string::npos &&
                crs_name.find("4326") == std::string::npos) {
                wonder::detail::fail(ErrorCode::parse_error, source, ": unsupported CRS '",
                                     crs_name, "'; only CRS84 / EPSG:4326 longitude-latitude");
            }
        }
        std::vector<const nlohmann::json*> features;
        const std::string type = doc["type"].get<std::string>();
        if (type == "FeatureCollection") {
            if (!doc.contains("features") || !doc["features"].is_array()) {
                wonder::detail::fail(ErrorCode::parse_error, source,
                                     ": FeatureCollection has no \"features\" array");
            }
            for (const auto& f : doc["features"]) {
                features.push_back(&f);
            }
        } else if (type == "Feature") {
            features.push_back(&doc);
        } else {
            wonder::detail::fail(ErrorCode::parse_error, source, ": GeoJSON type '", type,
                                 "' is neither FeatureCollection nor Feature");
        }
        report.features = features.size();
        // First pass: lon/lat polygons; second: project about their bounding-box centre.
        struct Raw {
            std::vector<Ring> rings;
            const nlohmann::json* properties;
            std::string name;
        };
        std::vector<Raw> raws;
        for (std::size_t i = 0; i < features.size(); ++i) {
            const auto& f = *features[i];
            const std::string where = source + ": feature " + std::to_string(i);
            if (!f.is_object()) {
                wonder::detail::fail(ErrorCode::parse_error, where,
                                     ": a feature must be an object");
            }
            if (!f.contains("geometry") || f["geometry"].is_null()) {
                ++report.skipped_features;
                continue;
            }
            const auto& g = f["geometry"];
            if (!g.is_object() || !g.contains("type") || !g["type"].is_string()) {
                wonder::detail::fail(ErrorCode::parse_error, where,
                                     ": geometry is not an object with a \"type\"");
            }
            const std::string gtype = g["type"].get<std::string>();
            if (gtype != "Polygon" && gtype != "MultiPolygon") {
                ++report.skipped_features;
                continue;
            }
            if (!g.contains("coordinates")) {
                wonder::detail::fail(ErrorCode::parse_error, where, ": ", gtype,
                                     " has no \"coordinates\"");
            }
            const nlohmann::json* props = f.contains("properties") && f["properties"].is_object()
                                              ? &f["properties"]
                                              : nullptr;
            std::string name = "feature-" + std::to_string(i);
            if (props != nullptr) {
                for (const char* key : {"@id", "id", "name"}) {
                    if (props->contains(key) && (*props)[key].is_string()) {
                        name = (*props)[key].get<std::string>();
                        break;
                    }
                }
            }
            const auto tagged = [props](const char* key) {
                return props != nullptr && props->contains(key) && !(*props)[key].is_null() &&
                       !((*props)[key].is_string() && (*props)[key].get<std::string>() == "no");
            };
            if (!tagged("building") && !tagged("building:part")) {
                ++report.untagged_polygons;
                if (options.buildings_only) {
                    ++report.skipped_features;
                    continue;
                }
            }
            if (gtype == "Polygon") {
                ++report.polygon_features;
                raws.push_back({detail::geojson_polygon(g["coordinates"], where), props, name});
            } else {
                ++report.multipolygon_features;
                const auto& polys = g["coordinates"];
                if (!polys.is_array()) {
                    wonder::detail::fail(ErrorCode::parse_error, where,
                                         ": MultiPolygon coordinates must be an array of polygons");
                }
                for (std::size_t k = 0; k < polys.size(); ++k) {
                    raws.push_back(
                        {detail::geojson_polygon(polys[k], where + " polygon " + std::to_string(k)),
                         props, name + "#" + std::to_string(k)});
                }
            }
        }
        constexpr double inf = std::numeric_limits<double>::infinity();
        double lon_lo = inf;
        double lon_hi = -inf;
        double lat_lo = inf;
        double lat_hi = -inf;
        for (const auto& r : raws) {
            for (const auto& p : r.rings.front()) {
                lon_lo = std::min(lon_lo, p[0]);
                lon_hi = std::max(lon_hi, p[0]);
                lat_lo = std::min(lat_lo, p[1]);
                lat_hi = std::max(lat_hi, p[1]);
            }
        }
        const double lon0 = raws.empty() ? 0.0 : 0.5 * (lon_lo + lon_hi);
        const double lat0 = raws.empty() ? 0.0 : 0.5 * (lat_lo + lat_hi);
        report.origin_lon_lat = {lon0, lat0};
        // WGS84 radii of curvature at lat0.
        constexpr double pi = 3.14159265358979323846;
        constexpr double a = 6378137.0;
        constexpr double e2 = 6.69437999014e-3;
        const double phi = lat0 * pi / 180.0;
        const double w = 1.0 - e2 * std::sin(phi) * std::sin(phi);
        const double prime_vertical = a / std::sqrt(w);
        const double meridional = a * (1.0 - e2) / (w * std::sqrt(w));
        const auto project = [&](const Point2& p) {
            return Point2{prime_vertical * std::cos(phi) * (p[0] - lon0) * pi / 180.0,
                          meridional * (p[1] - lat0) * pi / 180.0};
        };
        std::vector<Building> buildings;
        for (const auto& r : raws) {
            Building b;
            b.name = r.name;
            for (const auto& p : r.rings.front()) {
                b.footprint.push_back(project(p));
            }
            for (std::size_t h = 1; h < r.rings.size(); ++h) {
                Ring hole;
                for (const auto& p : r.rings[h]) {
                    hole.push_back(project(p));
                }
                if (std::abs(signed_area(hole)) > 0.0) {
                    b.holes.push_back(std::move(hole));
                    ++report.holes;
                }
            }
            if (!(std::abs(signed_area(b.footprint)) > 1e-6)) {
                wonder::detail::fail(ErrorCode::parse_error, source, ": building ", r.name,
                                     " has a footprint of zero area");
            }
            const auto tag = [&](const char* key) -> const nlohmann::json* {
                if (r.properties == nullptr || !r.properties->contains(key)) {
                    return nullptr;
                }
                const auto& v = (*r.properties)[key];
                return v.is_null() ? nullptr : &v;
            };
            // 0 means "not known yet"; every rule below only accepts positive heights.
            double height = 0.0;
            if (const auto* h = tag("height")) {
                const auto value = detail::json_length(*h);
                if (value && *value > 0.0) {
                    height = *value;
                    ++report.height_from_tag;
                } else {
                    ++report.height_unparsed;
                }
            }
            if (height == 0.0) {
                for (const char* key : {"building:levels", "levels"}) {
                    if (const auto* l = tag(key)) {
                        const auto levels = detail::json_length(*l);
                        if (levels && *levels > 0.0) {
                            height = *levels * options.storey_height;
                            ++report.height_from_levels;
                            break;
                        }
                    }
                }
            }
            if (height == 0.0) {
                height = options.default_height;
                ++report.height_default;
            }
            b.height = height;
            b.material = Material::unknown;
            if (const auto* m = tag("building:material"); m != nullptr && m->is_string()) {
                b.material = material_from_name(m->get<std::string>());
            }
            if (b.material == Material::unknown) {
                b.material = material_for_height(b.height);
                ++report.material_by_height;
            } else {
                ++report.material_from_tag;
            }
            buildings.push_back(std::move(b));
        }
        const Point2 centre = options.grid_centre.value_or(Point2{0.0, 0.0});
        ServiceGrid grid = make_grid(centre[0], centre[1], options.grid_size, options.cell,
                                     options.receiver_height);
        const Point2 hint = options.gateway_hint.value_or(Point2{grid.origin_x, grid.origin_y});
        std::string scene_name = std::filesystem::path(source).stem().string();
        out.scene = scene_from_buildings(std::move(scene_name), std::move(buildings),
                                         std::move(grid), hint);
        out.scene.gateway = boundary_gateway(out.scene.grid, hint);
    } catch (const nlohmann::json::exception& e) {
        wonder::detail::fail(ErrorCode::parse_error, source,
                             ": unexpected GeoJSON structure: ", e.what());
    }
    report.buildings = out.scene.buildings.size();
    report.triangles = out.scene.mesh.size();
    report.service_cells = out.scene.grid.service_count();
    report.max_height = out.scene.max_height();
    return out;
}

//! Loads a GeoJSON file of building footprints (see load_geojson_text).
[[nodiscard]] inline LoadedScene load_geojson(const std::filesystem::path& path,
                                              const LoadOptions& options = {}) {
    const std::string text = detail::read_file(path);
    return load_geojson_text(text, path.string(), options);
}

//! Loads a scene by file extension: .geojson/.json, .xml (Mitsuba), .ply, .obj.
[[nodiscard]] inline LoadedScene load_scene(const std::filesystem::path& path,
                                            const LoadOptions& options = {}) {
    std::string ext = path.extension().string();
    for (char& c : ext) {
        if (c >= 'A' && c <= 'Z') {
            c = static_cast<char>(c - 'A' + 'a');
        }
    }
    if (ext == ".geojson" || ext == ".json") {
        return load_geojson(path, options);
    }
    if (ext == ".xml") {
        return load_mitsuba(path, options);
    }
    if (ext == ".ply") {
        return load_ply(path, options);
    }
    if (ext == ".obj") {
        return load_obj(path, options);
    }
    wonder::detail::fail(ErrorCode::invalid_argument, path.string(), ": unknown scene format '",
                         ext, "' (expected .geojson, .json, .xml, .ply or .obj)");
}

}  // namespace wonder::radio

#endif  // WONDER_RADIO_SCENE_IO_HPP
