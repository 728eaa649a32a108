//! @file scene.hpp
//! @brief The scene data model of the RadioDynamics simulator: buildings, their triangle mesh,
//! materials and the ground service grid (SPEC §2, `tab:params`).
//!
//! Conventions, shared by every producer (city_generator.hpp, scene_io.hpp) and consumer (the
//! Embree side):
//! - Coordinates are scene metres, x east, y north, z up. The ground is the plane z = ground_z;
//!   it is never part of the mesh (the physics side models it analytically).
//! - Building heights and ServiceGrid::roof_height are measured above ground_z.
//! - Mesh vertices are float (what Embree consumes); everything else is double.
//! - Footprints are counter-clockwise rings without the closing vertex; holes (courtyards) are
//!   clockwise. Extruded walls therefore face outwards and roofs face up.
#ifndef WONDER_PHYSICS_SCENE_HPP
#define WONDER_PHYSICS_SCENE_HPP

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

namespace wonder::physics {

// ---- Materials ------------------------------------------------------------------------------

//! Surface material of a building face or of the ground: which reflection and transmission
//! coefficients it gets (materials.hpp). The names are those of ITU-R P.2040-3 Table 3, as
//! Sionna RT's `itu_*` radio materials use them.
enum class Material : std::uint8_t {
    concrete,         ///< SPEC default for low-rise (<= 15 m) generated buildings
    glass,            ///< SPEC default for mid-rise (15-40 m) generated buildings
    metal,            ///< SPEC default for high-rise (> 40 m) generated buildings
    marble,           ///< ITU-R P.2040 "marble", used by Sionna scenes
    wood,             ///< ITU-R P.2040 "wood"
    brick,            ///< ITU-R P.2040 "brick"
    ground,           ///< ITU-R P.2040 "medium dry ground", and a ground named without a type
    plasterboard,     ///< ITU-R P.2040 "plasterboard"
    ceiling_board,    ///< ITU-R P.2040 "ceiling board"
    chipboard,        ///< ITU-R P.2040 "chipboard"
    plywood,          ///< ITU-R P.2040 "plywood"
    floorboard,       ///< ITU-R P.2040 "floorboard" (P.2040 fits it for 50-100 GHz only)
    very_dry_ground,  ///< ITU-R P.2040 "very dry ground"
    wet_ground,       ///< ITU-R P.2040 "wet ground"
    unknown,          ///< a face nobody named a material for (evaluated as concrete)
};

//! Number of Material values (unknown is the last).
inline constexpr std::size_t material_count = static_cast<std::size_t>(Material::unknown) + 1;

//! Name of a Material ("concrete", "glass", ...).
[[nodiscard]] constexpr const char* to_string(Material material) noexcept {
    switch (material) {
        case Material::concrete:
            return "concrete";
        case Material::glass:
            return "glass";
        case Material::metal:
            return "metal";
        case Material::marble:
            return "marble";
        case Material::wood:
            return "wood";
        case Material::brick:
            return "brick";
        case Material::ground:
            return "ground";
        case Material::plasterboard:
            return "plasterboard";
        case Material::ceiling_board:
            return "ceiling_board";
        case Material::chipboard:
            return "chipboard";
        case Material::plywood:
            return "plywood";
        case Material::floorboard:
            return "floorboard";
        case Material::very_dry_ground:
            return "very_dry_ground";
        case Material::wet_ground:
            return "wet_ground";
        case Material::unknown:
            return "unknown";
    }
    return "unknown";
}

//! Maps a material name as Sionna/Mitsuba or OSM write it ("itu_concrete", "itu-marble",
//! "mat-itu_glass", "Metal", "itu_very_dry_ground", "stone", ...) to a Material. Matching is
//! case-insensitive, ignores '_', '-' and spaces, and goes by keyword, so prefixes and suffixes
//! do not matter; names with no known keyword give unknown (the loaders count and report them).
[[nodiscard]] inline Material material_from_name(std::string_view name) {
    std::string key;
    key.reserve(name.size());
    for (char c : name) {
        if (c == '_' || c == '-' || c == ' ') {
            continue;
        }
        key.push_back(c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c);
    }
    const auto has = [&key](std::string_view word) {
        return key.find(word) != std::string::npos;
    };
    // The P.2040 names that contain another family's keyword come first ("plasterboard" holds
    // "plaster" and "board", "verydryground" holds "ground").
    if (has("plasterboard")) {
        return Material::plasterboard;
    }
    if (has("ceilingboard")) {
        return Material::ceiling_board;
    }
    if (has("chipboard")) {
        return Material::chipboard;
    }
    if (has("plywood")) {
        return Material::plywood;
    }
    if (has("floorboard")) {
        return Material::floorboard;
    }
    if (has("verydryground")) {
        return Material::very_dry_ground;
    }
    if (has("wetground")) {
        return Material::wet_ground;
    }
    // Then families, the first found in this order winning, so a compound name such as
    // "glass_concrete" counts as concrete; families never overlap otherwise.
    if (has("concrete") || has("cement") || has("plaster")) {
        return Material::concrete;
    }
    if (has("glass")) {
        return Material::glass;
    }
    if (has("metal") || has("steel") || has("alumin") || has("copper")) {
        return Material::metal;
    }
    if (has("marble") || has("stone") || has("granite")) {
        return Material::marble;
    }
    if (has("wood") || has("board") || has("timber")) {
        return Material::wood;
    }
    if (has("brick")) {
        return Material::brick;
    }
    if (has("ground") || has("soil") || has("earth")) {
        return Material::ground;
    }
    return Material::unknown;
}

//! Amplitude reflection coefficient |Gamma| of a material in the constant-coefficient models
//! (materials.hpp: `paper` and `scene`), the fraction of field amplitude a specular bounce
//! keeps at every angle.
//!
//! concrete 0.6, glass 0.4 and metal 0.85 are the paper's values (`tab:params`). The others are
//! chosen by us, not measured: ordered as the normal-incidence magnitudes that ITU-R P.2040
//! permittivities give at 3.5 GHz and put on the paper's scale (concrete's 0.39 -> 0.6):
//! marble 0.65, floorboard 0.5, brick 0.5, plywood 0.45, plasterboard 0.4, chipboard 0.35,
//! wood 0.3, ceiling board 0.15; grounds: wet 0.65, medium dry 0.5, very dry 0.4. unknown is
//! treated as concrete.
[[nodiscard]] constexpr double reflection_coefficient(Material material) noexcept {
    switch (material) {
        case Material::concrete:
            return 0.6;
        case Material::glass:
            return 0.4;
        case Material::metal:
            return 0.85;
        case Material::marble:
            return 0.65;
        case Material::wood:
            return 0.3;
        case Material::brick:
            return 0.5;
        case Material::ground:
            return 0.5;
        case Material::plasterboard:
            return 0.4;
        case Material::ceiling_board:
            return 0.15;
        case Material::chipboard:
            return 0.35;
        case Material::plywood:
            return 0.45;
        case Material::floorboard:
            return 0.5;
        case Material::very_dry_ground:
            return 0.4;
        case Material::wet_ground:
            return 0.65;
        case Material::unknown:
            return 0.6;
    }
    return 0.6;
}

//! Sionna RT's thickness of every material it ships (`DEFAULT_THICKNESS`, radio_material.py),
//! metres; what a face gets when its file gives no thickness.
inline constexpr double default_material_thickness = 0.1;

//! Slab thickness of each material, metres, indexed by Material.
using MaterialThickness = std::array<double, material_count>;

//! Every material default_material_thickness thick.
[[nodiscard]] constexpr MaterialThickness default_thicknesses() noexcept {
    MaterialThickness t{};
    for (auto& d : t) {
        d = default_material_thickness;
    }
    return t;
}

//! The paper's by-height rule (`tab:params`): concrete up to 15 m, glass above 15 m up to
//! 40 m, metal above 40 m.
[[nodiscard]] constexpr Material material_for_height(double height) noexcept {
    if (height <= 15.0) {
        return Material::concrete;
    }
    if (height <= 40.0) {
        return Material::glass;
    }
    return Material::metal;
}

// ---- Vectors --------------------------------------------------------------------------------

//! A point or direction in scene metres.
struct Vec3 {
    double x = 0.0;
    double y = 0.0;
    double z = 0.0;

    friend constexpr Vec3 operator+(Vec3 a, Vec3 b) noexcept {
        return {a.x + b.x, a.y + b.y, a.z + b.z};
    }
    friend constexpr Vec3 operator-(Vec3 a, Vec3 b) noexcept {
        return {a.x - b.x, a.y - b.y, a.z - b.z};
    }
    friend constexpr Vec3 operator-(Vec3 a) noexcept { return {-a.x, -a.y, -a.z}; }
    friend constexpr Vec3 operator*(Vec3 a, double s) noexcept {
        return {a.x * s, a.y * s, a.z * s};
    }
    friend constexpr Vec3 operator*(double s, Vec3 a) noexcept { return a * s; }
    friend constexpr Vec3 operator/(Vec3 a, double s) noexcept {
        return {a.x / s, a.y / s, a.z / s};
    }
    friend constexpr bool operator==(Vec3 a, Vec3 b) noexcept = default;
    constexpr Vec3& operator+=(Vec3 b) noexcept { return *this = *this + b; }
    constexpr Vec3& operator-=(Vec3 b) noexcept { return *this = *this - b; }
};

//! Dot product.
[[nodiscard]] constexpr double dot(Vec3 a, Vec3 b) noexcept {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
//! Cross product (right-handed).
[[nodiscard]] constexpr Vec3 cross(Vec3 a, Vec3 b) noexcept {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
//! Euclidean length.
[[nodiscard]] inline double norm(Vec3 a) noexcept {
    return std::sqrt(dot(a, a));
}
//! Unit vector along a; the zero vector stays zero.
[[nodiscard]] inline Vec3 normalized(Vec3 a) noexcept {
    const double n = norm(a);
    return n > 0.0 ? a / n : a;
}
//! Horizontal (xy) distance between two points.
[[nodiscard]] inline double horizontal_distance(Vec3 a, Vec3 b) noexcept {
    return std::hypot(a.x - b.x, a.y - b.y);
}

//! Axis-aligned box; an empty box has min > max.
struct Bounds3 {
    Vec3 min{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
             std::numeric_limits<double>::infinity()};
    Vec3 max{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
             -std::numeric_limits<double>::infinity()};

    //! True when nothing was added.
    [[nodiscard]] bool empty() const noexcept { return min.x > max.x; }
    //! Grows the box to contain p.
    void add(Vec3 p) noexcept {
        min = {std::min(min.x, p.x), std::min(min.y, p.y), std::min(min.z, p.z)};
        max = {std::max(max.x, p.x), std::max(max.y, p.y), std::max(max.z, p.z)};
    }
    //! Grows the box to contain b.
    void add(const Bounds3& b) noexcept {
        if (!b.empty()) {
            add(b.min);
            add(b.max);
        }
    }
};

//! A 2-D point (x, y) in scene metres; footprints are rings of these.
using Point2 = std::array<double, 2>;
//! A ring of 2-D points, not closed (the last vertex is not a copy of the first).
using Ring = std::vector<Point2>;

// ---- Mesh -----------------------------------------------------------------------------------

//! All building surfaces as one indexed triangle list (no ground plane), ready for Embree.
struct TriangleMesh {
    std::vector<std::array<float, 3>> vertices;           //!< scene metres, z up
    std::vector<std::array<std::uint32_t, 3>> triangles;  //!< indices into vertices
    std::vector<Material> triangle_material;              //!< one per triangle
    //! Index into Scene::buildings of each triangle's building (no_building where none), when
    //! the producer knows it (extruded footprints, mesh parts); empty when nobody does. The
    //! paper's material model gives a face the height rule of its building through it.
    std::vector<std::uint32_t> triangle_building;

    //! The triangle_building entry of a triangle that belongs to no known building.
    static constexpr std::uint32_t no_building = 0xFFFFFFFFU;

    //! Number of triangles.
    [[nodiscard]] std::size_t size() const noexcept { return triangles.size(); }
    //! True when there are no triangles.
    [[nodiscard]] bool empty() const noexcept { return triangles.empty(); }
    //! Vertex i as a Vec3.
    [[nodiscard]] Vec3 vertex(std::size_t i) const noexcept {
        const auto& v = vertices[i];
        return {v[0], v[1], v[2]};
    }
    //! The three corners of triangle t.
    [[nodiscard]] std::array<Vec3, 3> corners(std::size_t t) const noexcept {
        const auto& tri = triangles[t];
        return {vertex(tri[0]), vertex(tri[1]), vertex(tri[2])};
    }
    //! Appends a vertex and returns its index.
    std::uint32_t add_vertex(Vec3 p) {
        vertices.push_back(
            {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)});
        return static_cast<std::uint32_t>(vertices.size() - 1);
    }
    //! Appends a triangle of existing vertices.
    void add_triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, Material material) {
        WONDER_ASSERT(a < vertices.size() && b < vertices.size() && c < vertices.size(),
                      "triangle index within the vertex array");
        triangles.push_back({a, b, c});
        triangle_material.push_back(material);
    }
    //! Appends another mesh (indices are shifted). Building indices are kept where both
    //! meshes have them (a mesh without them contributes no_building entries).
    void append(const TriangleMesh& other) {
        const auto offset = static_cast<std::uint32_t>(vertices.size());
        const bool buildings = triangle_building.size() == triangles.size() &&
                               (!triangle_building.empty() || !other.triangle_building.empty());
        vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
        for (std::size_t t = 0; t < other.triangles.size(); ++t) {
            const auto& tri = other.triangles[t];
            triangles.push_back({tri[0] + offset, tri[1] + offset, tri[2] + offset});
            triangle_material.push_back(other.triangle_material[t]);
            if (buildings) {
                triangle_building.push_back(other.triangle_building.size() == other.size()
                                                ? other.triangle_building[t]
                                                : no_building);
            }
        }
    }
    //! Records that triangles [first, size()) belong to building `index`, filling earlier
    //! triangles without an entry with no_building.
    void set_building(std::size_t first, std::uint32_t index) {
        triangle_building.resize(first, no_building);
        triangle_building.resize(triangles.size(), index);
    }
    //! Bounding box of the vertices that triangles use (unused vertices are ignored).
    [[nodiscard]] Bounds3 bounds() const noexcept {
        Bounds3 box;
        for (const auto& tri : triangles) {
            for (const auto i : tri) {
                box.add(vertex(i));
            }
        }
        return box;
    }
    //! Geometric normal of triangle t (right-hand rule over its vertex order), unit length.
    [[nodiscard]] Vec3 normal(std::size_t t) const noexcept {
        const auto c = corners(t);
        return normalized(cross(c[1] - c[0], c[2] - c[0]));
    }
};

// ---- Buildings ------------------------------------------------------------------------------

//! One building: a prism over a footprint, or (mesh-only scenes) just its height and material.
struct Building {
    Ring footprint;       //!< counter-clockwise, not closed; empty for mesh-only scenes
    double height = 0.0;  //!< roof height above ground_z, metres
    Material material = Material::concrete;  //!< material of walls and roof
    std::vector<Ring> holes;                 //!< inner courtyards, clockwise; usually empty
    std::string name;                        //!< optional label (OSM id, Mitsuba shape id)
};

//! Twice the signed area of a ring (positive when counter-clockwise).
[[nodiscard]] inline double signed_area(const Ring& ring) noexcept {
    double twice = 0.0;
    for (std::size_t i = 0, n = ring.size(); i < n; ++i) {
        const auto& a = ring[i];
        const auto& b = ring[(i + 1) % n];
        twice += a[0] * b[1] - b[0] * a[1];
    }
    return 0.5 * twice;
}

//! Even-odd point-in-polygon test of (x, y) against a ring (the crossing-number rule; points
//! exactly on an edge may fall either way).
[[nodiscard]] inline bool point_in_ring(const Ring& ring, double x, double y) noexcept {
    bool inside = false;
    for (std::size_t i = 0, n = ring.size(), j = n - 1; i < n; j = i++) {
        const auto& a = ring[i];
        const auto& b = ring[j];
        if ((a[1] > y) != (b[1] > y)) {
            const double cross_x = a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if (x < cross_x) {
                inside = !inside;
            }
        }
    }
    return inside;
}

//! True when (x, y) lies inside the footprint and outside all its holes.
[[nodiscard]] inline bool point_in_footprint(const Building& building,
                                             double x,
                                             double y) noexcept {
    if (!point_in_ring(building.footprint, x, y)) {
        return false;
    }
    return std::none_of(building.holes.begin(), building.holes.end(),
                        [x, y](const Ring& hole) { return point_in_ring(hole, x, y); });
}

//! 2-D bounding box {min_x, min_y, max_x, max_y} of a ring; an empty ring gives an empty box.
[[nodiscard]] inline std::array<double, 4> ring_bounds(const Ring& ring) noexcept {
    constexpr double inf = std::numeric_limits<double>::infinity();
    std::array<double, 4> box{inf, inf, -inf, -inf};
    for (const auto& p : ring) {
        box = {std::min(box[0], p[0]), std::min(box[1], p[1]), std::max(box[2], p[0]),
               std::max(box[3], p[1])};
    }
    return box;
}

// ---- Service grid ---------------------------------------------------------------------------

//! The ground grid of receivers (`tab:params`: 350 x 350 cells of 2 m over 700 m x 700 m).
//! Cell (ix, iy) covers [origin_x + ix*cell, origin_x + (ix+1)*cell) in x and likewise in y.
struct ServiceGrid {
    double origin_x = 0.0;              //!< x of the grid's lower-left corner (not a cell centre)
    double origin_y = 0.0;              //!< y of the grid's lower-left corner
    double cell = 2.0;                  //!< cell edge, metres
    std::size_t nx = 350;               //!< cells along x
    std::size_t ny = 350;               //!< cells along y
    double receiver_height = 1.5;       //!< ground receivers' height above ground_z, metres
    std::vector<std::uint8_t> service;  //!< 1 = service cell (outside buildings); iy*nx+ix
    std::vector<float> roof_height;     //!< tallest roof above the cell centre, 0 where none

    //! Row-major index of cell (ix, iy).
    [[nodiscard]] std::size_t index(std::size_t ix, std::size_t iy) const noexcept {
        WONDER_ASSERT(ix < nx && iy < ny, "cell inside the grid");
        return iy * nx + ix;
    }
    //! Number of cells.
    [[nodiscard]] std::size_t cell_count() const noexcept { return nx * ny; }
    //! Centre (x, y) of cell (ix, iy).
    [[nodiscard]] Point2 cell_centre(std::size_t ix, std::size_t iy) const noexcept {
        return {origin_x + (static_cast<double>(ix) + 0.5) * cell,
                origin_y + (static_cast<double>(iy) + 0.5) * cell};
    }
    //! Extent along x (nx * cell).
    [[nodiscard]] double width() const noexcept { return static_cast<double>(nx) * cell; }
    //! Extent along y (ny * cell).
    [[nodiscard]] double depth() const noexcept { return static_cast<double>(ny) * cell; }
    //! Centre of the whole grid.
    [[nodiscard]] Point2 centre() const noexcept {
        return {origin_x + 0.5 * width(), origin_y + 0.5 * depth()};
    }
    //! True when (x, y) lies in the grid's half-open extent.
    [[nodiscard]] bool contains(double x, double y) const noexcept {
        return x >= origin_x && y >= origin_y && x < origin_x + width() && y < origin_y + depth();
    }
    //! The cell holding (x, y), or nothing outside the grid.
    [[nodiscard]] std::optional<std::array<std::size_t, 2>> cell_of(double x,
                                                                    double y) const noexcept {
        if (!contains(x, y)) {
            return std::nullopt;
        }
        const auto ix = std::min(nx - 1, static_cast<std::size_t>((x - origin_x) / cell));
        const auto iy = std::min(ny - 1, static_cast<std::size_t>((y - origin_y) / cell));
        return std::array<std::size_t, 2>{ix, iy};
    }
    //! True when cell (ix, iy) is a service cell.
    [[nodiscard]] bool is_service(std::size_t ix, std::size_t iy) const noexcept {
        return service[index(ix, iy)] != 0;
    }
    //! Number of service cells.
    [[nodiscard]] std::size_t service_count() const noexcept {
        return static_cast<std::size_t>(std::count(service.begin(), service.end(), 1));
    }
    //! Sizes service (all 1) and roof_height (all 0) to nx * ny.
    void reset() {
        service.assign(nx * ny, 1);
        roof_height.assign(nx * ny, 0.0F);
    }
};

//! A square grid of `size` metres centred on (centre_x, centre_y); size/cell is rounded to the
//! nearest whole number of cells. Throws wonder::Error on a non-positive or non-finite value.
[[nodiscard]] inline ServiceGrid make_grid(double centre_x,
                                           double centre_y,
                                           double size = 700.0,
                                           double cell = 2.0,
                                           double receiver_height = 1.5) {
    if (!std::isfinite(centre_x) || !std::isfinite(centre_y)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "grid centre (", centre_x, ", ", centre_y,
                             ") is not finite");
    }
    if (!(size > 0.0) || !(cell > 0.0) || !std::isfinite(size) || !std::isfinite(cell) ||
        size / cell > 1.0e5) {
        wonder::detail::fail(ErrorCode::invalid_argument, "grid size ", size, " m with cell ", cell,
                             " m is not a positive, finite grid of at most 1e5 cells a side");
    }
    if (!(receiver_height >= 0.0) || !std::isfinite(receiver_height)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "receiver height ", receiver_height,
                             " m must be finite and >= 0");
    }
    ServiceGrid grid;
    grid.cell = cell;
    grid.nx = grid.ny =
        std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(size / cell)));
    grid.origin_x = centre_x - 0.5 * grid.width();
    grid.origin_y = centre_y - 0.5 * grid.depth();
    grid.receiver_height = receiver_height;
    grid.reset();
    return grid;
}

// ---- Vertical-ray index over a mesh ---------------------------------------------------------

//! Answers "what is the highest surface above (x, y)?" for a triangle mesh: a downward ray from
//! above the scene, on the CPU, so that loading a scene needs no Embree device.
//!
//! The acceleration is a uniform 2-D grid of bins over the mesh's xy bounds; each triangle is
//! listed in every bin its xy box overlaps. A vertical ray meets a triangle exactly when (x, y)
//! lies in the triangle's xy projection, so the test is a 2-D barycentric one (with a small
//! tolerance so rays through shared edges are not lost) followed by interpolating z. Vertical
//! triangles (walls) project to segments and are skipped: a downward ray grazing a wall would
//! hit the roof edge anyway.
class VerticalRayIndex {
public:
    //! Indexes every triangle of mesh; bin edge about `bin` metres (clamped to at most 1024
    //! bins a side, and coarsened further if huge triangles would need more than
    //! max_references bin entries). A mesh with non-finite coordinates gives an empty index.
    explicit VerticalRayIndex(const TriangleMesh& mesh, double bin = 8.0) : mesh_(&mesh) {
        const Bounds3 box = mesh.bounds();
        const double span = std::max(box.max.x - box.min.x, box.max.y - box.min.y);
        if (box.empty() || !std::isfinite(span) || !std::isfinite(bin)) {
            return;
        }
        min_x_ = box.min.x;
        min_y_ = box.min.y;
        bin_ = std::max({bin, span / 1024.0, 1e-3});
        std::vector<std::uint8_t> usable(mesh.size(), 0);
        for (std::size_t t = 0; t < mesh.size(); ++t) {
            const auto c = mesh.corners(t);
            const double area2 =
                (c[1].x - c[0].x) * (c[2].y - c[0].y) - (c[2].x - c[0].x) * (c[1].y - c[0].y);
            usable[t] = std::abs(area2) < 1e-9 ? 0 : 1;
        }
        const auto for_each_bin = [this](const std::array<Vec3, 3>& c, auto&& visit) {
            const auto bx0 = bin_index(std::min({c[0].x, c[1].x, c[2].x}) - min_x_, bins_x_);
            const auto bx1 = bin_index(std::max({c[0].x, c[1].x, c[2].x}) - min_x_, bins_x_);
            const auto by0 = bin_index(std::min({c[0].y, c[1].y, c[2].y}) - min_y_, bins_y_);
            const auto by1 = bin_index(std::max({c[0].y, c[1].y, c[2].y}) - min_y_, bins_y_);
            for (std::size_t by = by0; by <= by1; ++by) {
                for (std::size_t bx = bx0; bx <= bx1; ++bx) {
                    visit(by * bins_x_ + bx);
                }
            }
        };
        // Size the bins so that the reference list stays bounded, whatever the triangles.
        for (;;) {
            bins_x_ = static_cast<std::size_t>((box.max.x - box.min.x) / bin_) + 1;
            bins_y_ = static_cast<std::size_t>((box.max.y - box.min.y) / bin_) + 1;
            std::size_t total = 0;
            for (std::size_t t = 0; t < mesh.size() && total <= max_references; ++t) {
                if (usable[t] != 0) {
                    const auto c = mesh.corners(t);
                    const auto nx =
                        bin_index(std::max({c[0].x, c[1].x, c[2].x}) - min_x_, bins_x_) -
                        bin_index(std::min({c[0].x, c[1].x, c[2].x}) - min_x_, bins_x_) + 1;
                    const auto ny =
                        bin_index(std::max({c[0].y, c[1].y, c[2].y}) - min_y_, bins_y_) -
                        bin_index(std::min({c[0].y, c[1].y, c[2].y}) - min_y_, bins_y_) + 1;
                    total += nx * ny;
                }
            }
            if (total <= max_references || (bins_x_ == 1 && bins_y_ == 1)) {
                break;
            }
            bin_ *= 2.0;
        }
        // Two passes (count, then fill) give a compact CSR layout.
        std::vector<std::uint32_t> counts(bins_x_ * bins_y_ + 1, 0);
        for (std::size_t t = 0; t < mesh.size(); ++t) {
            if (usable[t] != 0) {
                for_each_bin(mesh.corners(t), [&counts](std::size_t b) { ++counts[b + 1]; });
            }
        }
        for (std::size_t b = 1; b < counts.size(); ++b) {
            counts[b] += counts[b - 1];
        }
        offsets_ = counts;
        items_.resize(offsets_.back());
        for (std::size_t t = 0; t < mesh.size(); ++t) {
            if (usable[t] != 0) {
                for_each_bin(mesh.corners(t), [this, &counts, t](std::size_t b) {
                    items_[counts[b]++] = static_cast<std::uint32_t>(t);
                });
            }
        }
    }

    //! Cap on bin entries (triangle references) before the bins are coarsened.
    static constexpr std::size_t max_references = std::size_t{1} << 25U;

    //! Height z of the highest triangle over (x, y), or nothing when the vertical line through
    //! (x, y) meets no (non-vertical) triangle.
    [[nodiscard]] std::optional<double> top_z(double x, double y) const noexcept {
        if (items_.empty()) {
            return std::nullopt;
        }
        const double fx = x - min_x_;
        const double fy = y - min_y_;
        if (fx < -bin_ || fy < -bin_ || fx > static_cast<double>(bins_x_ + 1) * bin_ ||
            fy > static_cast<double>(bins_y_ + 1) * bin_) {
            return std::nullopt;
        }
        const auto b = bin_index(fy, bins_y_) * bins_x_ + bin_index(fx, bins_x_);
        std::optional<double> best;
        for (std::uint32_t k = offsets_[b]; k < offsets_[b + 1]; ++k) {
            const auto z = hit_z(items_[k], x, y);
            if (z && (!best || *z > *best)) {
                best = z;
            }
        }
        return best;
    }

    //! Number of indexed (non-vertical) triangle references, for tests.
    [[nodiscard]] std::size_t reference_count() const noexcept { return items_.size(); }

private:
    [[nodiscard]] std::size_t bin_index(double offset, std::size_t count) const noexcept {
        if (!(offset > 0.0)) {
            return 0;
        }
        return std::min(count - 1, static_cast<std::size_t>(offset / bin_));
    }

    [[nodiscard]] std::optional<double> hit_z(std::uint32_t t, double x, double y) const noexcept {
        const auto c = mesh_->corners(t);
        const double d =
            (c[1].y - c[2].y) * (c[0].x - c[2].x) + (c[2].x - c[1].x) * (c[0].y - c[2].y);
        const double w0 = ((c[1].y - c[2].y) * (x - c[2].x) + (c[2].x - c[1].x) * (y - c[2].y)) / d;
        const double w1 = ((c[2].y - c[0].y) * (x - c[2].x) + (c[0].x - c[2].x) * (y - c[2].y)) / d;
        const double w2 = 1.0 - w0 - w1;
        constexpr double tolerance = 1e-7;
        if (w0 < -tolerance || w1 < -tolerance || w2 < -tolerance) {
            return std::nullopt;
        }
        return w0 * c[0].z + w1 * c[1].z + w2 * c[2].z;
    }

    const TriangleMesh* mesh_;
    double min_x_ = 0.0;
    double min_y_ = 0.0;
    double bin_ = 1.0;
    std::size_t bins_x_ = 0;
    std::size_t bins_y_ = 0;
    std::vector<std::uint32_t> offsets_;
    std::vector<std::uint32_t> items_;
};

//! Moller-Trumbore ray/triangle test: the distance t >= 0 along `direction` (any length; t is
//! in units of it) at which origin + t*direction hits triangle (a, b, c), or nothing.
[[nodiscard]] inline std::optional<double> ray_triangle(
    Vec3 origin, Vec3 direction, Vec3 a, Vec3 b, Vec3 c) noexcept {
    const Vec3 e1 = b - a;
    const Vec3 e2 = c - a;
    const Vec3 p = cross(direction, e2);
    const double det = dot(e1, p);
    if (std::abs(det) < 1e-12) {
        return std::nullopt;
    }
    const double inv = 1.0 / det;
    const Vec3 s = origin - a;
    const double u = dot(s, p) * inv;
    if (u < 0.0 || u > 1.0) {
        return std::nullopt;
    }
    const Vec3 q = cross(s, e1);
    const double v = dot(direction, q) * inv;
    if (v < 0.0 || u + v > 1.0) {
        return std::nullopt;
    }
    const double t = dot(e2, q) * inv;
    if (t < 0.0) {
        return std::nullopt;
    }
    return t;
}

// ---- Scene ----------------------------------------------------------------------------------

//! A complete scene: buildings, their mesh, the service grid and the backhaul gateway.
struct Scene {
    std::string name;                 //!< label for reports ("city-42", "etoile", ...)
    std::vector<Building> buildings;  //!< footprints + heights (or mesh-only entries)
    TriangleMesh mesh;                //!< every building surface; no ground plane
    ServiceGrid grid;                 //!< receivers and the building raster
    Point2 gateway{0.0, 0.0};         //!< fixed backhaul gateway (x, y), on the grid boundary
    double ground_z = 0.0;            //!< height of the ground plane
    //! Material of the ground plane: P.2040 medium dry ground unless the file names the
    //! material of the part recognised as ground (etoile: concrete).
    Material ground_material = Material::ground;
    //! Slab thickness per material, metres (Sionna's 0.1 m unless the file gives one).
    MaterialThickness thickness = default_thicknesses();

    //! True when every building has a footprint, so point queries are exact polygon tests.
    [[nodiscard]] bool has_footprints() const noexcept {
        return !buildings.empty() &&
               std::all_of(buildings.begin(), buildings.end(),
                           [](const Building& b) { return b.footprint.size() >= 3; });
    }

    //! Roof height above ground_z at (x, y); 0 on streets. Exact (polygon test) when the scene
    //! has footprints; otherwise the grid's roof_height of the cell holding (x, y), 0 outside
    //! the grid.
    [[nodiscard]] double height_at(double x, double y) const noexcept {
        if (has_footprints()) {
            double top = 0.0;
            for (const auto& b : buildings) {
                if (b.height <= top) {
                    continue;
                }
                const auto box = ring_bounds(b.footprint);
                if (x < box[0] || x > box[2] || y < box[1] || y > box[3]) {
                    continue;
                }
                if (point_in_footprint(b, x, y)) {
                    top = b.height;
                }
            }
            return top;
        }
        const auto c = grid.cell_of(x, y);
        if (!c || grid.roof_height.size() != grid.cell_count()) {
            return 0.0;
        }
        return grid.roof_height[grid.index((*c)[0], (*c)[1])];
    }

    //! True when the point (x, y, z) is inside a building (ground_z <= z < ground_z + roof).
    [[nodiscard]] bool inside_building(double x, double y, double z) const noexcept {
        if (z < ground_z) {
            return false;
        }
        return z - ground_z < height_at(x, y);
    }

    //! Bounding box of mesh and grid (the grid contributes z from ground_z up).
    [[nodiscard]] Bounds3 bounds() const noexcept {
        Bounds3 box = mesh.bounds();
        box.add(Vec3{grid.origin_x, grid.origin_y, ground_z});
        box.add(Vec3{grid.origin_x + grid.width(), grid.origin_y + grid.depth(), ground_z});
        return box;
    }

    //! Tallest roof above ground_z (buildings' heights and the mesh's top).
    [[nodiscard]] double max_height() const noexcept {
        double top = 0.0;
        for (const auto& b : buildings) {
            top = std::max(top, b.height);
        }
        if (!mesh.empty()) {
            top = std::max(top, mesh.bounds().max.z - ground_z);
        }
        return top;
    }
};

// ---- Building a scene -----------------------------------------------------------------------

namespace detail {

//! Checks a building for use as a prism; throws wonder::Error naming it otherwise.
inline void validate_building(const Building& b, std::size_t index) {
    // A stream, not string concatenation: GCC 12 gives a false -Wrestrict for "#" + string.
    const auto name = [&]() {
        if (!b.name.empty()) {
            return b.name;
        }
        std::ostringstream label;
        label << '#' << index;
        return label.str();
    };
    if (!(b.height > 0.0) || !std::isfinite(b.height)) {
        wonder::detail::fail(ErrorCode::invalid_input, "building ", name(), " has height ",
                             b.height, " m; it must be finite and > 0");
    }
    if (b.footprint.empty()) {
        return;
    }
    if (b.footprint.size() < 3) {
        wonder::detail::fail(ErrorCode::invalid_input, "building ", name(), " footprint has ",
                             b.footprint.size(), " vertices; a polygon needs at least 3");
    }
    const auto check_finite = [&](const Ring& ring) {
        for (const auto& p : ring) {
            if (!std::isfinite(p[0]) || !std::isfinite(p[1])) {
                wonder::detail::fail(ErrorCode::invalid_input, "building ", name(),
                                     " has a non-finite footprint vertex");
            }
        }
    };
    check_finite(b.footprint);
    for (const auto& h : b.holes) {
        check_finite(h);
    }
    if (!(std::abs(signed_area(b.footprint)) > 0.0)) {
        wonder::detail::fail(ErrorCode::invalid_input, "building ", name(),
                             " footprint has zero area");
    }
}

//! Removes a closing duplicate and consecutive duplicates, and orients the ring
//! counter-clockwise (ccw = true) or clockwise.
inline void normalise_ring(Ring& ring, bool ccw) {
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
    while (ring.size() > 1 && ring.front() == ring.back()) {
        ring.pop_back();
    }
    if ((signed_area(ring) > 0.0) != ccw) {
        std::reverse(ring.begin(), ring.end());
    }
}

inline double cross2(const Point2& o, const Point2& a, const Point2& b) noexcept {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

inline bool segments_cross(const Point2& a,
                           const Point2& b,
                           const Point2& c,
                           const Point2& d) noexcept {
    // Proper crossings only: shared endpoints and touching do not count.
    const double d1 = cross2(c, d, a);
    const double d2 = cross2(c, d, b);
    const double d3 = cross2(a, b, c);
    const double d4 = cross2(a, b, d);
    return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

//! Merges holes into the outer ring with zero-width bridges (each hole joined to the nearest
//! vertex it can see), giving one simple-ish ring that ear clipping can triangulate.
inline Ring bridge_holes(const Ring& outer, const std::vector<Ring>& holes) {
    Ring merged = outer;
    std::vector<const Ring*> order;
    for (const auto& h : holes) {
        if (h.size() >= 3) {
            order.push_back(&h);
        }
    }
    // Rightmost holes first, as in the usual construction: bridges then never cross later ones.
    std::sort(order.begin(), order.end(),
              [](const Ring* a, const Ring* b) { return ring_bounds(*a)[2] > ring_bounds(*b)[2]; });
    for (std::size_t k = 0; k < order.size(); ++k) {
        const Ring& hole = *order[k];
        std::size_t hv = 0;
        for (std::size_t i = 1; i < hole.size(); ++i) {
            if (hole[i][0] > hole[hv][0]) {
                hv = i;
            }
        }
        const Point2 h = hole[hv];
        std::size_t best = merged.size();
        double best_d = std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < merged.size(); ++i) {
            const double d = std::hypot(merged[i][0] - h[0], merged[i][1] - h[1]);
            if (d >= best_d) {
                continue;
            }
            bool visible = true;
            const auto blocks = [&](const Ring& ring) {
                for (std::size_t e = 0; e < ring.size() && visible; ++e) {
                    if (segments_cross(h, merged[i], ring[e], ring[(e + 1) % ring.size()])) {
                        visible = false;
                    }
                }
            };
            blocks(merged);
            blocks(hole);
            for (std::size_t j = k + 1; j < order.size() && visible; ++j) {
                blocks(*order[j]);
            }
            if (visible) {
                best = i;
                best_d = d;
            }
        }
        if (best == merged.size()) {
            continue;  // no visible vertex: a degenerate hole; leave it out of the roof
        }
        Ring spliced(merged.begin(), merged.begin() + static_cast<std::ptrdiff_t>(best) + 1);
        for (std::size_t i = 0; i <= hole.size(); ++i) {
            spliced.push_back(hole[(hv + i) % hole.size()]);
        }
        spliced.insert(spliced.end(), merged.begin() + static_cast<std::ptrdiff_t>(best),
                       merged.end());
        merged = std::move(spliced);
    }
    return merged;
}

}  // namespace detail

//! Triangulates a counter-clockwise polygon with clockwise holes by ear clipping (after bridging
//! the holes into the outer ring). Returns index triples into the returned point list, which the
//! caller extrudes; triangles are counter-clockwise. Degenerate input (collinear runs, slight
//! self-touching in OSM data) never loops forever: when no ear is found the flattest convex
//! corner is clipped.
[[nodiscard]] inline std::pair<Ring, std::vector<std::array<std::uint32_t, 3>>> triangulate_polygon(
    const Ring& outer, const std::vector<Ring>& holes = {}) {
    Ring points = detail::bridge_holes(outer, holes);
    std::vector<std::array<std::uint32_t, 3>> out;
    std::vector<std::uint32_t> left(points.size());
    for (std::size_t i = 0; i < left.size(); ++i) {
        left[i] = static_cast<std::uint32_t>(i);
    }
    const auto is_ear = [&](std::size_t k) {
        const std::size_t n = left.size();
        const auto& a = points[left[(k + n - 1) % n]];
        const auto& b = points[left[k]];
        const auto& c = points[left[(k + 1) % n]];
        if (detail::cross2(a, b, c) <= 0.0) {
            return false;
        }
        for (std::size_t j = 0; j < n; ++j) {
            const auto& p = points[left[j]];
            if (p == a || p == b || p == c) {
                continue;  // bridge duplicates coincide with corners
            }
            if (detail::cross2(a, b, p) >= 0.0 && detail::cross2(b, c, p) >= 0.0 &&
                detail::cross2(c, a, p) >= 0.0) {
                return false;
            }
        }
        return true;
    };
    // The search resumes where the last ear was cut: neighbours of a cut ear are the likeliest
    // new ears, which keeps the whole triangulation near O(n^2) instead of O(n^3).
    std::size_t cursor = 0;
    while (left.size() > 3) {
        const std::size_t n = left.size();
        std::size_t pick = n;
        for (std::size_t k = 0; k < n; ++k) {
            const std::size_t candidate = (cursor + k) % n;
            if (is_ear(candidate)) {
                pick = candidate;
                break;
            }
        }
        if (pick == n) {
            // No proper ear (numerically degenerate ring): clip the corner with the largest
            // convex turn, or any corner, so the loop always shrinks.
            double best = -std::numeric_limits<double>::infinity();
            for (std::size_t k = 0; k < n; ++k) {
                const double turn = detail::cross2(points[left[(k + n - 1) % n]], points[left[k]],
                                                   points[left[(k + 1) % n]]);
                if (turn > best) {
                    best = turn;
                    pick = k;
                }
            }
        }
        const std::uint32_t a = left[(pick + n - 1) % n];
        const std::uint32_t b = left[pick];
        const std::uint32_t c = left[(pick + 1) % n];
        if (detail::cross2(points[a], points[b], points[c]) > 0.0) {
            out.push_back({a, b, c});
        }
        left.erase(left.begin() + static_cast<std::ptrdiff_t>(pick));
        cursor = pick == 0 ? 0 : pick - 1;
    }
    if (left.size() == 3 &&
        detail::cross2(points[left[0]], points[left[1]], points[left[2]]) > 0.0) {
        out.push_back({left[0], left[1], left[2]});
    }
    return {std::move(points), std::move(out)};
}

//! Extrudes footprint buildings into prisms: one quad (two triangles) per wall edge from ground_z
//! to ground_z + height, facing outwards, and a triangulated roof facing up. Buildings without a
//! footprint contribute nothing. Rings are normalised (outer counter-clockwise, holes clockwise)
//! in a copy first, so any orientation is accepted.
[[nodiscard]] inline TriangleMesh extrude_buildings(const std::vector<Building>& buildings,
                                                    double ground_z = 0.0) {
    TriangleMesh mesh;
    for (std::size_t index = 0; index < buildings.size(); ++index) {
        const Building& original = buildings[index];
        if (original.footprint.size() < 3) {
            continue;
        }
        const std::size_t first = mesh.size();
        Building b = original;
        detail::normalise_ring(b.footprint, true);
        for (auto& h : b.holes) {
            detail::normalise_ring(h, false);
        }
        const double top = ground_z + b.height;
        const auto walls = [&](const Ring& ring) {
            for (std::size_t i = 0, n = ring.size(); i < n; ++i) {
                const auto& p = ring[i];
                const auto& q = ring[(i + 1) % n];
                const auto a0 = mesh.add_vertex({p[0], p[1], ground_z});
                const auto b0 = mesh.add_vertex({q[0], q[1], ground_z});
                const auto b1 = mesh.add_vertex({q[0], q[1], top});
                const auto a1 = mesh.add_vertex({p[0], p[1], top});
                mesh.add_triangle(a0, b0, b1, b.material);
                mesh.add_triangle(a0, b1, a1, b.material);
            }
        };
        walls(b.footprint);
        for (const auto& h : b.holes) {
            if (h.size() >= 3) {
                walls(h);
            }
        }
        const auto [points, tris] = triangulate_polygon(b.footprint, b.holes);
        const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
        for (const auto& p : points) {
            mesh.add_vertex({p[0], p[1], top});
        }
        for (const auto& t : tris) {
            mesh.add_triangle(base + t[0], base + t[1], base + t[2], b.material);
        }
        mesh.set_building(first, static_cast<std::uint32_t>(index));
    }
    return mesh;
}

//! Fills grid.service and grid.roof_height from footprints: a cell is a building cell when its
//! centre lies inside a footprint (and outside its holes); roof_height is the tallest such
//! building.
inline void rasterise_footprints(ServiceGrid& grid, const std::vector<Building>& buildings) {
    grid.reset();
    for (const auto& b : buildings) {
        if (b.footprint.size() < 3) {
            continue;
        }
        const auto box = ring_bounds(b.footprint);
        const auto lo = [&](double v, double origin, std::size_t n) {
            const double f = std::ceil((v - origin) / grid.cell - 0.5);
            return static_cast<std::size_t>(std::clamp(f, 0.0, static_cast<double>(n)));
        };
        const auto hi = [&](double v, double origin, std::size_t n) {
            const double f = std::floor((v - origin) / grid.cell - 0.5) + 1.0;
            return static_cast<std::size_t>(std::clamp(f, 0.0, static_cast<double>(n)));
        };
        const std::size_t x0 = lo(box[0], grid.origin_x, grid.nx);
        const std::size_t x1 = hi(box[2], grid.origin_x, grid.nx);
        const std::size_t y0 = lo(box[1], grid.origin_y, grid.ny);
        const std::size_t y1 = hi(box[3], grid.origin_y, grid.ny);
        for (std::size_t iy = y0; iy < y1; ++iy) {
            for (std::size_t ix = x0; ix < x1; ++ix) {
                const auto c = grid.cell_centre(ix, iy);
                if (point_in_footprint(b, c[0], c[1])) {
                    const auto i = grid.index(ix, iy);
                    grid.service[i] = 0;
                    grid.roof_height[i] =
                        std::max(grid.roof_height[i], static_cast<float>(b.height));
                }
            }
        }
    }
}

//! Structures lower than this above the ground (kerbs, pavements, slabs in real meshes) count as
//! ground when a grid is derived from a mesh, so they do not remove service cells.
inline constexpr double min_obstacle_height = 0.5;

//! Fills grid.service and grid.roof_height from a mesh: one downward ray per cell centre
//! (VerticalRayIndex); a cell whose highest surface is more than min_obstacle_height above
//! ground_z is a building cell with that roof height.
inline void rasterise_mesh(ServiceGrid& grid, const TriangleMesh& mesh, double ground_z = 0.0) {
    grid.reset();
    const VerticalRayIndex index(mesh, std::max(4.0 * grid.cell, 4.0));
    for (std::size_t iy = 0; iy < grid.ny; ++iy) {
        for (std::size_t ix = 0; ix < grid.nx; ++ix) {
            const auto c = grid.cell_centre(ix, iy);
            const auto z = index.top_z(c[0], c[1]);
            if (z && *z - ground_z > min_obstacle_height) {
                const auto i = grid.index(ix, iy);
                grid.service[i] = 0;
                grid.roof_height[i] = static_cast<float>(*z - ground_z);
            }
        }
    }
}

//! The service cell centre on the grid's outer ring of cells nearest to `preferred`; the grid
//! centre when the boundary has no service cell.
[[nodiscard]] inline Point2 boundary_gateway(const ServiceGrid& grid, Point2 preferred) {
    Point2 best = grid.centre();
    double best_d = std::numeric_limits<double>::infinity();
    const auto consider = [&](std::size_t ix, std::size_t iy) {
        if (grid.service.size() == grid.cell_count() && !grid.is_service(ix, iy)) {
            return;
        }
        const auto c = grid.cell_centre(ix, iy);
        const double d = std::hypot(c[0] - preferred[0], c[1] - preferred[1]);
        if (d < best_d) {
            best_d = d;
            best = c;
        }
    };
    for (std::size_t ix = 0; ix < grid.nx; ++ix) {
        consider(ix, 0);
        consider(ix, grid.ny - 1);
    }
    for (std::size_t iy = 0; iy < grid.ny; ++iy) {
        consider(0, iy);
        consider(grid.nx - 1, iy);
    }
    return best;
}

//! Refuses a scene that cannot be served: wonder::Error (invalid_input) starting with `source`
//! when the grid has no service cell, or when the gateway's cell is not one (boundary_gateway
//! falls back to the grid centre when no boundary cell is a service cell). Either would run
//! an episode whose metrics measure nothing.
inline void require_serviceable(const Scene& scene, std::string_view source) {
    const ServiceGrid& g = scene.grid;
    if (g.service.size() != g.cell_count() || g.service_count() == 0) {
        wonder::detail::fail(ErrorCode::invalid_input, source, ": no service cell in the ",
                             g.width(), " m x ", g.depth(), " m window centred at (", g.centre()[0],
                             ", ", g.centre()[1],
                             "): every cell centre lies inside a building; move or enlarge the "
                             "window");
    }
    const auto cell = g.cell_of(scene.gateway[0], scene.gateway[1]);
    if (!cell || !g.is_service((*cell)[0], (*cell)[1])) {
        wonder::detail::fail(ErrorCode::invalid_input, source, ": the gateway (", scene.gateway[0],
                             ", ", scene.gateway[1],
                             ") lies inside a building or off the grid: no cell on the boundary "
                             "of the window centred at (",
                             g.centre()[0], ", ", g.centre()[1],
                             ") is a service cell; move or enlarge the window");
    }
}

//! Builds a scene from footprint buildings: validates them (wonder::Error naming the building
//! otherwise), normalises ring orientation, extrudes the mesh and rasterises `grid` (its size
//! and origin are kept; service/roof_height are recomputed).
[[nodiscard]] inline Scene scene_from_buildings(std::string name,
                                                std::vector<Building> buildings,
                                                ServiceGrid grid,
                                                Point2 gateway,
                                                double ground_z = 0.0) {
    for (std::size_t i = 0; i < buildings.size(); ++i) {
        detail::validate_building(buildings[i], i);
        if (!buildings[i].footprint.empty()) {
            detail::normalise_ring(buildings[i].footprint, true);
            for (auto& h : buildings[i].holes) {
                detail::normalise_ring(h, false);
            }
        }
    }
    Scene scene;
    scene.name = std::move(name);
    scene.ground_z = ground_z;
    scene.mesh = extrude_buildings(buildings, ground_z);
    scene.buildings = std::move(buildings);
    scene.grid = std::move(grid);
    rasterise_footprints(scene.grid, scene.buildings);
    scene.gateway = gateway;
    return scene;
}

//! Builds a scene from a mesh alone (buildings may list mesh-only entries for reporting): the
//! grid is derived by a downward ray per cell. Throws wonder::Error on a triangle index out of
//! range or a material list of the wrong length.
[[nodiscard]] inline Scene scene_from_mesh(std::string name,
                                           TriangleMesh mesh,
                                           ServiceGrid grid,
                                           Point2 gateway,
                                           double ground_z = 0.0,
                                           std::vector<Building> buildings = {}) {
    if (mesh.triangle_material.size() != mesh.triangles.size()) {
        wonder::detail::fail(ErrorCode::invalid_input, "mesh has ", mesh.triangles.size(),
                             " triangles but ", mesh.triangle_material.size(), " materials");
    }
    for (const auto& t : mesh.triangles) {
        for (const auto i : t) {
            if (i >= mesh.vertices.size()) {
                wonder::detail::fail(ErrorCode::invalid_input, "mesh triangle names vertex ", i,
                                     " of ", mesh.vertices.size());
            }
        }
    }
    Scene scene;
    scene.name = std::move(name);
    scene.ground_z = ground_z;
    scene.mesh = std::move(mesh);
    scene.buildings = std::move(buildings);
    scene.grid = std::move(grid);
    rasterise_mesh(scene.grid, scene.mesh, ground_z);
    scene.gateway = gateway;
    return scene;
}

//! Re-centres a scene on a size x size window (same cell size and receiver height): keeps the
//! buildings and mesh triangles whose xy bounds touch the window grown by `margin` metres (so
//! reflections and blockage just outside the window stay), re-rasterises the grid (from
//! footprints when the scene has them, from the mesh otherwise) and moves the gateway to the
//! service cell on the new boundary nearest to the old gateway. Throws wonder::Error naming
//! the scene and the window when the window cannot be served (require_serviceable).
[[nodiscard]] inline Scene window(const Scene& scene,
                                  double centre_x,
                                  double centre_y,
                                  double size = 700.0,
                                  double margin = 50.0) {
    if (!(margin >= 0.0) || !std::isfinite(margin)) {
        wonder::detail::fail(ErrorCode::invalid_argument, "window margin ", margin,
                             " m must be finite and >= 0");
    }
    Scene out;
    out.name = scene.name;
    out.ground_z = scene.ground_z;
    out.ground_material = scene.ground_material;
    out.thickness = scene.thickness;
    out.grid = make_grid(centre_x, centre_y, size, scene.grid.cell, scene.grid.receiver_height);
    const double lo_x = out.grid.origin_x - margin;
    const double lo_y = out.grid.origin_y - margin;
    const double hi_x = out.grid.origin_x + out.grid.width() + margin;
    const double hi_y = out.grid.origin_y + out.grid.depth() + margin;
    const bool footprints = scene.has_footprints();
    std::vector<std::uint32_t> building_remap(scene.buildings.size(), TriangleMesh::no_building);
    for (std::size_t i = 0; i < scene.buildings.size(); ++i) {
        const auto& b = scene.buildings[i];
        bool keep = b.footprint.empty();
        if (!keep) {
            const auto box = ring_bounds(b.footprint);
            keep = box[2] >= lo_x && box[0] <= hi_x && box[3] >= lo_y && box[1] <= hi_y;
        }
        if (keep) {
            building_remap[i] = static_cast<std::uint32_t>(out.buildings.size());
            out.buildings.push_back(b);
        }
    }
    const bool building_index = scene.mesh.triangle_building.size() == scene.mesh.size() &&
                                !scene.mesh.triangle_building.empty();
    std::vector<std::uint32_t> remap(scene.mesh.vertices.size(),
                                     std::numeric_limits<std::uint32_t>::max());
    for (std::size_t t = 0; t < scene.mesh.size(); ++t) {
        const auto c = scene.mesh.corners(t);
        const double tx0 = std::min({c[0].x, c[1].x, c[2].x});
        const double tx1 = std::max({c[0].x, c[1].x, c[2].x});
        const double ty0 = std::min({c[0].y, c[1].y, c[2].y});
        const double ty1 = std::max({c[0].y, c[1].y, c[2].y});
        if (tx1 < lo_x || tx0 > hi_x || ty1 < lo_y || ty0 > hi_y) {
            continue;
        }
        std::array<std::uint32_t, 3> tri{};
        for (std::size_t k = 0; k < 3; ++k) {
            const auto v = scene.mesh.triangles[t][k];
            if (remap[v] == std::numeric_limits<std::uint32_t>::max()) {
                remap[v] = static_cast<std::uint32_t>(out.mesh.vertices.size());
                out.mesh.vertices.push_back(scene.mesh.vertices[v]);
            }
            tri[k] = remap[v];
        }
        out.mesh.add_triangle(tri[0], tri[1], tri[2], scene.mesh.triangle_material[t]);
        if (building_index) {
            const std::uint32_t b = scene.mesh.triangle_building[t];
            out.mesh.triangle_building.push_back(
                b < building_remap.size() ? building_remap[b] : TriangleMesh::no_building);
        }
    }
    if (footprints) {
        rasterise_footprints(out.grid, out.buildings);
    } else {
        rasterise_mesh(out.grid, out.mesh, out.ground_z);
    }
    out.gateway = boundary_gateway(out.grid, scene.gateway);
    std::ostringstream source;
    source << "scene '" << scene.name << "', window at (" << centre_x << ", " << centre_y << ")";
    require_serviceable(out, source.str());
    return out;
}

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_SCENE_HPP
