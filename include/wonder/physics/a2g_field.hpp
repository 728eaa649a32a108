//! @file a2g_field.hpp
//! @brief Per-UAV A2G gain maps by ray tracing (line of sight, specular reflections off building
//! faces and the ground up to order 3, transmission through walls, diffraction over rooftops;
//! which of them and how far is a Propagation), their LRU cache by lattice position, and the
//! received power field of a swarm: serving UAV, RSRP, SINR and rate
//! (`eq:ground_service_metrics`).
//!
//! Propagation model (docs/radio-physics.md has the full note, propagation.hpp the switches):
//! - Direct path: Friis free-space gain (lambda / (4 pi d))^2 at 3.5 GHz, counted exactly when
//!   the segment cell -> UAV is clear. With transmission on, a blocked segment that crosses at
//!   most max_depth surfaces still delivers Friis times the P.2040 slab transmittance of every
//!   surface it crosses, at its angle (materials.hpp).
//! - Reflections, image method. A path of k bounces is a chain of faces (or the ground plane):
//!   the UAV is mirrored in the first plane, that image in the second, and so on. The part of
//!   the k-th face a receiver can see the last image through (the aperture: the face clipped by
//!   the cone from the previous image through the previous aperture) is projected from the last
//!   image onto the receiver plane; that convex polygon is scan-converted per grid row. For each
//!   candidate receiver the bounce points are found backwards and every leg (UAV -> first
//!   point, ..., last point -> receiver) is traced; a leg may cross walls while the path's depth
//!   allows. Power = Friis over the unfolded length |image - receiver| times the reflectance of
//!   each bounce at its angle and the transmittance of each crossing. Horizontal faces (roofs)
//!   reflect nothing: they send energy up, away from the receivers. Faces reflect on their
//!   outer side only (Propagation::outer_side_only). First-order faces are enumerated
//!   exhaustively; higher-order chains grow from the cone of each aperture over a bounding
//!   volume hierarchy of the faces, which rejects the faces the cone cannot reach.
//! - Ground: the plane z = ground_z, the same construction, with the scene's ground material
//!   (a half-space: Fresnel in the itu model).
//! - Diffraction: a cell whose direct segment is blocked also receives Friis over the direct
//!   distance less the Deygout loss over the rooftop edges of its vertical plane
//!   (diffraction.hpp).
//! - All contributions add in power (incoherently), as in Sionna RT's radio maps.
#ifndef WONDER_PHYSICS_A2G_FIELD_HPP
#define WONDER_PHYSICS_A2G_FIELD_HPP

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <list>
#include <memory>
#include <mutex>
#include <numbers>
#include <span>
#include <unordered_map>
#include <utility>
#include <vector>

#include <wonder/config.hpp>
#include <wonder/error.hpp>
#include <wonder/physics/diffraction.hpp>
#include <wonder/physics/embree_scene.hpp>
#include <wonder/physics/materials.hpp>
#include <wonder/physics/propagation.hpp>
#include <wonder/physics/scene.hpp>

WONDER_EXACT_FP_BEGIN

namespace wonder::physics {

//! Speed of light in vacuum, m/s.
inline constexpr double speed_of_light = 299'792'458.0;

//! Converts dBm to mW.
[[nodiscard]] inline double dbm_to_mw(double dbm) noexcept {
    return std::pow(10.0, dbm / 10.0);
}
//! Converts mW to dBm (-inf for 0).
[[nodiscard]] inline double mw_to_dbm(double mw) noexcept {
    return 10.0 * std::log10(mw);
}

//! Friis free-space power gain (lambda / (4 pi d))^2 between isotropic antennas.
[[nodiscard]] inline double free_space_gain(double distance_m, double frequency_hz) noexcept {
    const double lambda = speed_of_light / frequency_hz;
    const double r = lambda / (4.0 * std::numbers::pi * distance_m);
    return r * r;
}
//! Free-space path loss in dB, 20 log10(4 pi d f / c).
[[nodiscard]] inline double free_space_path_loss_db(double distance_m,
                                                    double frequency_hz) noexcept {
    return 20.0 * std::log10(4.0 * std::numbers::pi * distance_m * frequency_hz / speed_of_light);
}

//! A2G link parameters (`tab:params`): carrier, bandwidth, RS EIRP, receiver noise, and the
//! propagation mechanisms of the gain maps.
struct A2gParams {
    double frequency_hz = 3.5e9;           //!< A2G carrier
    double bandwidth_hz = 100e6;           //!< B^{A2G}
    double rs_eirp_dbm = 25.0;             //!< reference-signal EIRP, antenna gain absorbed
    double thermal_noise_dbm_hz = -174.0;  //!< kT at 290 K
    //! Receiver noise figure: 7 dB, a typical handset value (3GPP UE NF assumptions are 7-9 dB).
    double noise_figure_db = 7.0;
    Propagation propagation;  //!< mechanisms and bounds (propagation.hpp)

    //! Receiver noise power sigma^2 in mW: thermal noise over B plus the noise figure.
    [[nodiscard]] double noise_mw() const noexcept {
        return dbm_to_mw(thermal_noise_dbm_hz + 10.0 * std::log10(bandwidth_hz) + noise_figure_db);
    }
    //! RS EIRP in mW.
    [[nodiscard]] double eirp_mw() const noexcept { return dbm_to_mw(rs_eirp_dbm); }

    //! Throws wonder::Error on a non-physical value.
    void validate() const {
        if (!(frequency_hz > 0.0) || !std::isfinite(frequency_hz) || !(bandwidth_hz > 0.0) ||
            !std::isfinite(bandwidth_hz) || !std::isfinite(rs_eirp_dbm) ||
            !std::isfinite(noise_figure_db) || !std::isfinite(thermal_noise_dbm_hz)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "A2G parameters: frequency ",
                                 frequency_hz, " Hz, bandwidth ", bandwidth_hz, " Hz, EIRP ",
                                 rs_eirp_dbm,
                                 " dBm (need positive finite frequency and bandwidth)");
        }
        propagation.validate();
    }
};

//! The service cells of a grid in a compact order (row-major over the grid, service cells only),
//! which every gain map and field array uses: `eq:constrained_deployment_problem` averages over
//! exactly these cells.
class ServiceCells {
public:
    ServiceCells() = default;
    //! Lists the service cells of grid; receivers sit receiver_height above ground_z.
    ServiceCells(const ServiceGrid& grid, double ground_z)
        : grid_(&grid), receiver_z_(ground_z + grid.receiver_height), ground_z_(ground_z) {
        WONDER_ASSERT(grid.service.size() == grid.cell_count(), "grid service mask sized");
        compact_.assign(grid.cell_count(), -1);
        for (std::size_t i = 0; i < grid.cell_count(); ++i) {
            if (grid.service[i] != 0) {
                compact_[i] = static_cast<std::int32_t>(cells_.size());
                cells_.push_back(static_cast<std::uint32_t>(i));
            }
        }
    }
    //! Number of service cells.
    [[nodiscard]] std::size_t size() const noexcept { return cells_.size(); }
    //! Grid index of compact cell k.
    [[nodiscard]] std::size_t grid_index(std::size_t k) const noexcept { return cells_[k]; }
    //! Compact index of grid cell i, or -1 when it is not a service cell.
    [[nodiscard]] std::int32_t compact(std::size_t i) const noexcept { return compact_[i]; }
    //! Receiver position of compact cell k.
    [[nodiscard]] Vec3 receiver(std::size_t k) const noexcept {
        const std::size_t i = cells_[k];
        const auto c = grid_->cell_centre(i % grid_->nx, i / grid_->nx);
        return {c[0], c[1], receiver_z_};
    }
    //! Receiver height (absolute z).
    [[nodiscard]] double receiver_z() const noexcept { return receiver_z_; }
    //! Ground plane height.
    [[nodiscard]] double ground_z() const noexcept { return ground_z_; }
    //! The grid these cells come from.
    [[nodiscard]] const ServiceGrid& grid() const noexcept { return *grid_; }

private:
    const ServiceGrid* grid_ = nullptr;
    double receiver_z_ = 0.0;
    double ground_z_ = 0.0;
    std::vector<std::uint32_t> cells_;
    std::vector<std::int32_t> compact_;
};

//! One UAV's linear power gain G^{A2G}(x) to every service cell (compact order), for the UAV
//! at `transmitter`. Received power = EIRP * gain.
struct GainMap {
    Vec3 transmitter;
    std::vector<float> gain;

    //! Bytes held (for the cache's memory bound).
    [[nodiscard]] std::size_t bytes() const noexcept {
        return sizeof(GainMap) + gain.capacity() * sizeof(float);
    }
};

//! What one gain map is made of, when asked (GainMapBuilder::build with stats): per service
//! cell the number of paths that delivered power, and per mechanism how many such paths there
//! were. A cell with no path gets no power: the zero-power share of a map.
struct GainMapStats {
    std::vector<std::uint16_t> paths;  //!< paths per service cell (compact order)
    std::size_t direct = 0;            //!< clear direct paths (LoS cells)
    std::size_t transmitted = 0;       //!< direct paths through walls
    std::size_t diffracted = 0;        //!< rooftop-diffracted paths
    //! Reflected paths by number of bounces (index 1..3), ground and faces together.
    std::array<std::size_t, 4> reflected{};
    std::size_t chains = 0;  //!< reflection chains of 2 or more bounces that were prepared

    //! Share of cells with no path.
    [[nodiscard]] double dark_share() const noexcept {
        if (paths.empty()) {
            return 0.0;
        }
        return static_cast<double>(std::count(paths.begin(), paths.end(), 0)) /
               static_cast<double>(paths.size());
    }
};

namespace detail {

//! Which side of a face reflects: +1 the side its normal (right-hand rule) points to, -1 the
//! other, 0 both (orientation unknown).
using FaceSide = std::int8_t;

//! A building face that can reflect (non-degenerate, not horizontal, not ground), in double.
struct Reflector {
    std::array<Vec3, 3> corners;
    Vec3 normal;          //!< unit, right-hand rule over the corners
    double offset = 0.0;  //!< plane: dot(normal, p) = offset
    Material material = Material::unknown;
    FaceSide side = 0;
    std::uint32_t triangle = 0;
};

//! A building face prepared for one transmitter: its image, plane, corners and the lit region
//! (the face's perspective projection from the image onto the receiver plane), convex.
struct ImageFace {
    Vec3 image;
    Vec3 normal;
    double offset = 0.0;  // plane: dot(normal, p) = offset
    std::array<Vec3, 3> corners;
    Material material = Material::unknown;
    double gamma2 = 0.0;  // power reflectance at every angle, or < 0 when it depends on it
    std::array<std::array<double, 2>, 6> lit{};
    std::size_t lit_count = 0;
    double lit_min_y = 0.0;
    double lit_max_y = 0.0;
};

//! For each band of 4 grid rows, the indices (ascending) of the lit regions whose y-range
//! reaches one of its rows, in one array with offsets (band b: index[first[b] .. first[b + 1])).
//! A map's rows then visit only the faces and chains that can light them instead of all of
//! them, which is what a mesh of many small faces costs otherwise; the per-row test stays, so
//! the rows see the same regions in the same order as before.
struct BandLists {
    std::vector<std::uint32_t> first;
    std::vector<std::uint32_t> index;

    //! The lists of `regions` (each with lit_min_y and lit_max_y) over the rows of `grid`. One
    //! row of slack either side absorbs the rounding of the row bounds.
    template <class Region>
    void build(const std::vector<Region>& regions, const ServiceGrid& grid) {
        const std::size_t bands = (grid.ny + 3) / 4;
        first.assign(bands + 1, 0);
        const auto band_range = [&](const Region& r, std::size_t& b0, std::size_t& b1) {
            const double top = static_cast<double>(grid.ny) - 1.0;
            const double r0 = std::ceil((r.lit_min_y - grid.origin_y) / grid.cell - 0.5) - 1.0;
            const double r1 = std::floor((r.lit_max_y - grid.origin_y) / grid.cell - 0.5) + 1.0;
            if (!(r0 <= r1) || r1 < 0.0 || r0 > top) {
                return false;
            }
            b0 = static_cast<std::size_t>(std::max(0.0, r0)) / 4;
            b1 = static_cast<std::size_t>(std::min(top, r1)) / 4;
            return true;
        };
        std::size_t b0 = 0;
        std::size_t b1 = 0;
        for (const auto& r : regions) {
            if (band_range(r, b0, b1)) {
                for (std::size_t b = b0; b <= b1; ++b) {
                    ++first[b + 1];
                }
            }
        }
        for (std::size_t b = 0; b < bands; ++b) {
            first[b + 1] += first[b];
        }
        index.resize(first[bands]);
        std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
        for (std::size_t i = 0; i < regions.size(); ++i) {
            if (band_range(regions[i], b0, b1)) {
                for (std::size_t b = b0; b <= b1; ++b) {
                    index[fill[b]++] = static_cast<std::uint32_t>(i);
                }
            }
        }
    }
    //! The regions of band b.
    [[nodiscard]] std::span<const std::uint32_t> band(std::size_t b) const noexcept {
        return std::span<const std::uint32_t>(index).subspan(first[b], first[b + 1] - first[b]);
    }
};

//! Clips a convex polygon to z >= lo (keep_above) or z <= hi (!keep_above).
inline std::size_t clip_z(const std::array<Vec3, 6>& in,
                          std::size_t n,
                          double bound,
                          bool keep_above,
                          std::array<Vec3, 6>& out) noexcept {
    std::size_t m = 0;
    const auto inside = [&](const Vec3& p) {
        return keep_above ? p.z >= bound : p.z <= bound;
    };
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3& a = in[i];
        const Vec3& b = in[(i + 1) % n];
        const bool ia = inside(a);
        const bool ib = inside(b);
        if (ia && m < out.size()) {
            out[m++] = a;
        }
        if (ia != ib && m < out.size()) {
            const double s = (bound - a.z) / (b.z - a.z);
            out[m++] = a + (b - a) * s;
        }
    }
    return m;
}

//! The reflector of triangle t of `mesh` as material `material` reflecting on `side`, or false
//! when the triangle cannot reflect towards receivers: ground material (the ground is modelled
//! analytically), degenerate, or horizontal (a roof cannot send energy down past itself).
inline bool make_reflector(const TriangleMesh& mesh,
                           std::size_t t,
                           Material material,
                           FaceSide side,
                           Reflector& r) noexcept {
    if (mesh.triangle_material[t] == Material::ground) {
        return false;
    }
    const auto c = mesh.corners(t);
    const Vec3 n = normalized(cross(c[1] - c[0], c[2] - c[0]));
    if (norm(n) < 0.5 || std::abs(n.z) > 0.999) {
        return false;
    }
    r.corners = c;
    r.normal = n;
    r.offset = dot(n, c[0]);
    r.material = material;
    r.side = side;
    r.triangle = static_cast<std::uint32_t>(t);
    return true;
}

//! Prepares reflector r for transmitter tx, or returns false when it cannot reflect towards any
//! receiver at height rx_z: the transmitter in its plane or on its non-reflecting side, or the
//! image below the receivers. gamma2 is the constant power reflectance, or < 0 when it depends
//! on the angle (the itu model).
inline bool prepare_face(
    const Reflector& r, Vec3 tx, double rx_z, double gamma2, ImageFace& face) noexcept {
    const Vec3 n = r.normal;
    const double offset = r.offset;
    const double dist = dot(n, tx) - offset;
    if (std::abs(dist) < 1e-6 || (r.side > 0 && dist < 0.0) || (r.side < 0 && dist > 0.0)) {
        return false;
    }
    const Vec3 image = tx - n * (2.0 * dist);
    // Only face points strictly between the receiver plane and the image height can reflect
    // onto a receiver beyond the face (ray image -> face point meets z = rx_z at t > 1).
    constexpr double top_margin = 0.01;
    if (image.z <= rx_z + top_margin) {
        return false;
    }
    const auto& c = r.corners;
    std::array<Vec3, 6> poly{c[0], c[1], c[2]};
    std::array<Vec3, 6> tmp{};
    std::size_t count = clip_z(poly, 3, rx_z + 1e-6, true, tmp);
    count = clip_z(tmp, count, image.z - top_margin, false, poly);
    if (count < 3) {
        return false;
    }
    face.image = image;
    face.normal = n;
    face.offset = offset;
    face.corners = c;
    face.material = r.material;
    face.gamma2 = gamma2;
    face.lit_count = count;
    face.lit_min_y = std::numeric_limits<double>::infinity();
    face.lit_max_y = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < count; ++k) {
        const Vec3 v = poly[k];
        const double s = (rx_z - image.z) / (v.z - image.z);
        const double x = image.x + s * (v.x - image.x);
        const double y = image.y + s * (v.y - image.y);
        face.lit[k] = {x, y};
        face.lit_min_y = std::min(face.lit_min_y, y);
        face.lit_max_y = std::max(face.lit_max_y, y);
    }
    return true;
}

//! x-range of the convex polygon `lit` (count vertices) on the horizontal line y; false when it
//! misses.
template <std::size_t N>
inline bool polygon_span(const std::array<std::array<double, 2>, N>& lit,
                         std::size_t count,
                         double y,
                         double& lo,
                         double& hi) noexcept {
    lo = std::numeric_limits<double>::infinity();
    hi = -std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < count; ++k) {
        const auto& a = lit[k];
        const auto& b = lit[(k + 1) % count];
        if ((a[1] <= y && b[1] >= y) || (b[1] <= y && a[1] >= y)) {
            if (a[1] == b[1]) {
                lo = std::min({lo, a[0], b[0]});
                hi = std::max({hi, a[0], b[0]});
            } else {
                const double x = a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
                lo = std::min(lo, x);
                hi = std::max(hi, x);
            }
        }
    }
    return lo <= hi;
}

//! x-range of the convex polygon `face.lit` on the horizontal line y; false when it misses.
inline bool lit_span(const ImageFace& face, double y, double& lo, double& hi) noexcept {
    return polygon_span(face.lit, face.lit_count, y, lo, hi);
}

//! True when p (on the triangle's plane) lies inside the triangle, with a relative tolerance.
inline bool in_triangle(const std::array<Vec3, 3>& c, Vec3 n, Vec3 p) noexcept {
    const double tol = -1e-9;
    const double a0 = dot(n, cross(c[1] - c[0], p - c[0]));
    const double a1 = dot(n, cross(c[2] - c[1], p - c[1]));
    const double a2 = dot(n, cross(c[0] - c[2], p - c[2]));
    const double area = dot(n, cross(c[1] - c[0], c[2] - c[0]));
    return a0 >= tol * area && a1 >= tol * area && a2 >= tol * area;
}

// ---- Higher-order chains --------------------------------------------------------------------

//! A convex polygon in 3-D with at most 16 vertices (apertures and their clips).
struct Polygon3 {
    std::array<Vec3, 16> v{};
    std::size_t n = 0;
};

//! Clips a convex polygon to dot(normal, p) - offset >= 0.
inline void clip_plane(const Polygon3& in, Vec3 normal, double offset, Polygon3& out) noexcept {
    out.n = 0;
    for (std::size_t i = 0; i < in.n; ++i) {
        const Vec3& a = in.v[i];
        const Vec3& b = in.v[(i + 1) % in.n];
        const double da = dot(normal, a) - offset;
        const double db = dot(normal, b) - offset;
        if (da >= 0.0 && out.n < out.v.size()) {
            out.v[out.n++] = a;
        }
        if ((da >= 0.0) != (db >= 0.0) && out.n < out.v.size()) {
            out.v[out.n++] = a + (b - a) * (da / (da - db));
        }
    }
}

//! Twice the area of a planar convex polygon (the norm of its vector area).
[[nodiscard]] inline double polygon_area2(const Polygon3& p) noexcept {
    Vec3 sum{};
    for (std::size_t i = 1; i + 1 < p.n; ++i) {
        sum += cross(p.v[i] - p.v[0], p.v[i + 1] - p.v[0]);
    }
    return norm(sum);
}

//! A plane as dot(normal, p) = offset, "inside" where dot(normal, p) - offset >= 0.
struct HalfSpace {
    Vec3 normal;
    double offset = 0.0;
};

//! One bounce of a chain: the plane the wave reflects in and the image after it.
struct Bounce {
    static constexpr std::uint32_t ground = 0xFFFFFFFFU;  //!< the ground plane, not a face
    std::uint32_t reflector = ground;  //!< index into the builder's reflectors, or ground
    Vec3 normal;                       //!< unit normal of the plane
    double offset = 0.0;               //!< dot(normal, p) = offset
    Vec3 image;                        //!< the transmitter's image after this bounce
    Material material = Material::unknown;
};

//! A chain of two or three bounces ready to light receivers: its bounces and the convex region
//! of the receiver plane it lights (the last aperture projected from the last image).
struct Chain {
    std::array<Bounce, 3> bounce{};
    std::size_t order = 0;
    double gamma2 = 0.0;  //!< product of constant reflectances, or < 0 when angle-dependent
    std::array<std::array<double, 2>, 16> lit{};
    std::size_t lit_count = 0;
    double lit_min_y = 0.0;
    double lit_max_y = 0.0;
};

//! A chain while it grows: the bounces so far and the aperture (the part of the last plane the
//! last image shines through); `unbounded` for the ground as first bounce, whose aperture is
//! the whole plane.
struct Partial {
    std::array<Bounce, 3> bounce{};
    std::size_t order = 0;
    Polygon3 aperture;
    bool unbounded = false;
};

//! Axis-aligned box tests for the face hierarchy.
struct Box3 {
    Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
            std::numeric_limits<double>::infinity()};
    Vec3 hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
            -std::numeric_limits<double>::infinity()};
    void add(Vec3 p) noexcept {
        lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
        hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
    void add(const Box3& b) noexcept {
        add(b.lo);
        add(b.hi);
    }
    [[nodiscard]] bool overlaps(const Box3& b) const noexcept {
        return lo.x <= b.hi.x && b.lo.x <= hi.x && lo.y <= b.hi.y && b.lo.y <= hi.y &&
               lo.z <= b.hi.z && b.lo.z <= hi.z;
    }
    //! False when the whole box lies strictly outside the half-space.
    [[nodiscard]] bool touches(const HalfSpace& h) const noexcept {
        const Vec3 p{h.normal.x >= 0.0 ? hi.x : lo.x, h.normal.y >= 0.0 ? hi.y : lo.y,
                     h.normal.z >= 0.0 ? hi.z : lo.z};
        return dot(h.normal, p) - h.offset >= -1e-9;
    }
};

//! A bounding volume hierarchy over the reflectors (median splits, leaves of up to 4), to list
//! the faces a cone may reach without testing them all.
class ReflectorTree {
public:
    ReflectorTree() = default;
    explicit ReflectorTree(std::span<const Reflector> reflectors) {
        items_.resize(reflectors.size());
        std::vector<Box3> boxes(reflectors.size());
        std::vector<Vec3> centres(reflectors.size());
        for (std::size_t i = 0; i < reflectors.size(); ++i) {
            items_[i] = static_cast<std::uint32_t>(i);
            for (const Vec3& c : reflectors[i].corners) {
                boxes[i].add(c);
            }
            centres[i] = (boxes[i].lo + boxes[i].hi) * 0.5;
        }
        if (!items_.empty()) {
            build(0, items_.size(), boxes, centres);
        }
    }

    //! Calls visit(reflector index) for every reflector whose box overlaps `bound` and is not
    //! wholly outside any of `planes`, in a fixed order.
    template <class Visit>
    void query(const Box3& bound, std::span<const HalfSpace> planes, Visit&& visit) const {
        if (nodes_.empty()) {
            return;
        }
        std::array<std::uint32_t, 64> stack{};
        std::size_t top = 0;
        stack[top++] = 0;
        while (top > 0) {
            const Node& node = nodes_[stack[--top]];
            if (!node.box.overlaps(bound) ||
                !std::all_of(planes.begin(), planes.end(),
                             [&](const HalfSpace& h) { return node.box.touches(h); })) {
                continue;
            }
            if (node.count > 0) {
                for (std::uint32_t k = 0; k < node.count; ++k) {
                    visit(items_[node.first + k]);
                }
                continue;
            }
            // Children pushed right first, so the left subtree is visited first.
            if (top + 2 <= stack.size()) {
                stack[top++] = node.second;
                stack[top++] = node.first;
            }
        }
    }

private:
    struct Node {
        Box3 box;
        std::uint32_t first = 0;   // leaf: first item; inner: index of the left child
        std::uint32_t second = 0;  // inner: index of the right child
        std::uint32_t count = 0;   // leaf: number of items; inner: 0
    };

    std::uint32_t build(std::size_t lo,
                        std::size_t hi,
                        const std::vector<Box3>& boxes,
                        const std::vector<Vec3>& centres) {
        const auto index = static_cast<std::uint32_t>(nodes_.size());
        nodes_.push_back({});
        Box3 box;
        for (std::size_t i = lo; i < hi; ++i) {
            box.add(boxes[items_[i]]);
        }
        nodes_[index].box = box;
        if (hi - lo <= 4) {
            nodes_[index].first = static_cast<std::uint32_t>(lo);
            nodes_[index].count = static_cast<std::uint32_t>(hi - lo);
            return index;
        }
        const Vec3 extent = box.hi - box.lo;
        const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0
                         : extent.y >= extent.z                       ? 1
                                                                      : 2;
        const auto key = [&](std::uint32_t i) {
            return axis == 0 ? centres[i].x : axis == 1 ? centres[i].y : centres[i].z;
        };
        const std::size_t mid = lo + (hi - lo) / 2;
        std::nth_element(items_.begin() + static_cast<std::ptrdiff_t>(lo),
                         items_.begin() + static_cast<std::ptrdiff_t>(mid),
                         items_.begin() + static_cast<std::ptrdiff_t>(hi),
                         [&](std::uint32_t a, std::uint32_t b) {
                             return key(a) < key(b) || (key(a) == key(b) && a < b);
                         });
        const std::uint32_t left = build(lo, mid, boxes, centres);
        const std::uint32_t right = build(mid, hi, boxes, centres);
        nodes_[index].first = left;
        nodes_[index].second = right;
        nodes_[index].count = 0;
        return index;
    }

    std::vector<Node> nodes_;
    std::vector<std::uint32_t> items_;
};

// ---- Leg tracing ----------------------------------------------------------------------------

//! Traces the legs of paths in 16-segment packets: occlusion when no crossing is allowed,
//! otherwise the crossings of each leg up to its budget, with the transmittance they cost.
class LegTracer {
public:
    LegTracer(const EmbreeScene& tracer,
              std::span<const Material> surfaces,
              const SurfaceResponse& response,
              double interior_loss_db_per_m) noexcept
        : tracer_(&tracer),
          surfaces_(surfaces),
          response_(&response),
          interior_(interior_loss_db_per_m) {}

    //! For n <= 16 segments and their crossing budgets: clear[k] = 1 when segment k crosses at
    //! most budget[k] surfaces, crossings[k] how many, factor[k] their transmittance product
    //! (1 with none; the interior loss between an entry and the next exit included).
    void trace(std::span<const Segment> segments,
               std::span<const std::uint8_t> budget,
               std::array<std::uint8_t, 16>& clear,
               std::array<std::uint8_t, 16>& crossings,
               std::array<double, 16>& factor) const noexcept {
        const std::size_t n = segments.size();
        bool any_budget = false;
        for (std::size_t k = 0; k < n; ++k) {
            any_budget = any_budget || budget[k] > 0;
        }
        static constexpr std::array<std::uint8_t, 16> all_on{1, 1, 1, 1, 1, 1, 1, 1,
                                                             1, 1, 1, 1, 1, 1, 1, 1};
        if (!any_budget) {
            std::array<std::uint8_t, 16> blocked{};
            tracer_->occluded16(segments, all_on, blocked);
            for (std::size_t k = 0; k < n; ++k) {
                clear[k] = blocked[k] == 0 ? 1 : 0;
                crossings[k] = 0;
                factor[k] = 1.0;
            }
            return;
        }
        std::array<CrossingHits, 16> hits{};
        tracer_->crossings16(segments, all_on, budget, hits);
        for (std::size_t k = 0; k < n; ++k) {
            crossings[k] = hits[k].count;
            clear[k] = hits[k].count <= budget[k] ? 1 : 0;
            factor[k] =
                clear[k] != 0 && hits[k].count > 0 ? transmission(segments[k], hits[k]) : 1.0;
        }
    }

    //! Transmittance product of the crossings of one segment (all recorded: count <= capacity).
    [[nodiscard]] double transmission(const Segment& s, const CrossingHits& h) const noexcept {
        const Vec3 d = s.to - s.from;
        const double length = norm(d);
        const Vec3 u = d / length;
        double f = 1.0;
        const std::size_t n = std::min<std::size_t>(h.count, CrossingHits::capacity);
        for (std::size_t k = 0; k < n; ++k) {
            const std::uint32_t t = h.triangle[k];
            const Material m = t < surfaces_.size() ? surfaces_[t] : Material::unknown;
            f *= response_->transmittance(m, std::abs(dot(u, tracer_->normal(t))));
        }
        if (interior_ > 0.0 && n > 0) {
            // At most `capacity` values: an insertion sort (std::sort trips GCC 12's bounds
            // analysis on a fixed-size array).
            std::array<float, CrossingHits::capacity> t{};
            for (std::size_t k = 0; k < n; ++k) {
                std::size_t j = k;
                for (; j > 0 && t[j - 1] > h.t[k]; --j) {
                    t[j] = t[j - 1];
                }
                t[j] = h.t[k];
            }
            double inside = 0.0;
            for (std::size_t k = 0; k < n; k += 2) {
                const double end = k + 1 < n ? static_cast<double>(t[k + 1]) : 1.0;
                inside += (end - static_cast<double>(t[k])) * length;
            }
            f *= std::pow(10.0, -interior_ * inside / 10.0);
        }
        return f;
    }

private:
    const EmbreeScene* tracer_;
    std::span<const Material> surfaces_;
    const SurfaceResponse* response_;
    double interior_;
};

//! Counts of delivered paths by kind, kept per band and summed into GainMapStats.
struct PathCounts {
    std::size_t direct = 0;
    std::size_t transmitted = 0;
    std::size_t diffracted = 0;
    std::array<std::size_t, 4> reflected{};
};

//! A reflected path waiting for its legs: the points tx, bounce points..., rx, the cell slot it
//! adds to, its gain so far and the crossings it may still take.
struct PathCandidate {
    std::array<Vec3, 5> point{};
    std::uint8_t legs = 0;    // number of legs (bounces + 1)
    std::uint8_t leg = 0;     // next leg to trace
    std::uint8_t budget = 0;  // crossings still allowed
    std::size_t slot = 0;
    double gain = 0.0;
};

//! The legs of reflected paths, traced as 16-segment packets in a pipeline of stages (stage j
//! traces leg j of the candidates that survived the stages before): clear candidates add their
//! gain to the band's accumulator. Candidates keep their order through every stage, so the sums
//! do not depend on packet boundaries. Most candidates fail the first leg, so few later legs
//! are traced.
class PathPipeline {
public:
    PathPipeline(const LegTracer& tracer,
                 std::vector<double>& acc,
                 std::vector<std::uint16_t>* paths,
                 PathCounts& counts) noexcept
        : tracer_(&tracer), acc_(&acc), paths_(paths), counts_(&counts) {}
    PathPipeline(const PathPipeline&) = delete;
    PathPipeline& operator=(const PathPipeline&) = delete;
    ~PathPipeline() { finish(); }

    //! Queues one candidate (its first leg next).
    void push(const PathCandidate& c) noexcept { enqueue(0, c); }
    //! Traces everything still queued.
    void finish() noexcept {
        for (std::size_t j = 0; j < stages; ++j) {
            flush(j);
        }
    }

private:
    static constexpr std::size_t stages = 4;
    struct Stage {
        std::array<PathCandidate, 16> item{};
        std::size_t n = 0;
    };

    void enqueue(std::size_t j, const PathCandidate& c) noexcept {
        Stage& s = stage_[j];
        s.item[s.n++] = c;
        if (s.n == 16) {
            flush(j);
        }
    }

    void flush(std::size_t j) noexcept {
        Stage& s = stage_[j];
        if (s.n == 0) {
            return;
        }
        const std::size_t n = s.n;
        s.n = 0;
        std::array<PathCandidate, 16> batch;
        std::copy_n(s.item.begin(), n, batch.begin());
        std::array<Segment, 16> segs{};
        std::array<std::uint8_t, 16> budget{};
        for (std::size_t k = 0; k < n; ++k) {
            segs[k] = {batch[k].point[batch[k].leg], batch[k].point[batch[k].leg + 1]};
            budget[k] = batch[k].budget;
        }
        std::array<std::uint8_t, 16> clear{};
        std::array<std::uint8_t, 16> crossings{};
        std::array<double, 16> factor{};
        tracer_->trace(std::span(segs.data(), n), budget, clear, crossings, factor);
        for (std::size_t k = 0; k < n; ++k) {
            if (clear[k] == 0) {
                continue;
            }
            PathCandidate c = batch[k];
            if (crossings[k] > 0) {
                c.gain *= factor[k];
                c.budget = static_cast<std::uint8_t>(c.budget - crossings[k]);
            }
            ++c.leg;
            if (c.leg == c.legs) {
                (*acc_)[c.slot] += c.gain;
                if (c.gain > 0.0) {  // a crossing of metal may have taken it all
                    if (paths_ != nullptr) {
                        ++(*paths_)[c.slot];
                    }
                    ++counts_->reflected[std::min<std::size_t>(c.legs - 1U, 3)];
                }
            } else {
                enqueue(j + 1, c);
            }
        }
    }

    const LegTracer* tracer_;
    std::vector<double>* acc_;
    std::vector<std::uint16_t>* paths_;
    PathCounts* counts_;
    std::array<Stage, stages> stage_{};
};

//! The outer side of every triangle of a mesh (FaceSide), from the parity of the surfaces a
//! nearly vertical ray crosses above a point just off each side of the triangle's centre: an
//! odd count means inside a closed solid. +1 or -1 when exactly one side is outside, 0 (both
//! sides reflect) when the test cannot tell, as for open surfaces.
inline std::vector<FaceSide> outer_sides(const TriangleMesh& mesh, const EmbreeScene& tracer) {
    std::vector<FaceSide> side(mesh.size(), 0);
    if (mesh.empty()) {
        return side;
    }
    const double top = mesh.bounds().max.z + 1.0;
    // Tilted off the vertical so the ray does not run along vertical walls or through edges.
    const Vec3 up = normalized(Vec3{0.0123, 0.0217, 1.0});
    // Surfaces met from p upwards, hits closer than 1 mm counting once (a shared edge).
    const auto inside = [&](Vec3 p) {
        const double length = (top - p.z) / up.z;
        std::size_t count = 0;
        double t = 1e-6;
        for (int guard = 0; guard < 4096 && t < length; ++guard) {
            const auto hit = tracer.closest_hit(p, up, t, length);
            if (!hit) {
                break;
            }
            ++count;
            t = hit->t + 1e-3;
        }
        return count % 2 == 1;
    };
    for (std::size_t t = 0; t < mesh.size(); ++t) {
        const auto c = mesh.corners(t);
        const Vec3 n = normalized(cross(c[1] - c[0], c[2] - c[0]));
        if (norm(n) < 0.5) {
            continue;
        }
        const Vec3 centre = (c[0] + c[1] + c[2]) / 3.0;
        constexpr double offset = 0.01;  // metres off the face, well inside any real building
        const bool plus_inside = inside(centre + n * offset);
        const bool minus_inside = inside(centre - n * offset);
        if (plus_inside != minus_inside) {
            side[t] = plus_inside ? -1 : 1;
        }
    }
    return side;
}

}  // namespace detail

//! Builds gain maps by ray tracing over one scene (`eq:ground_service_metrics`, G^{A2G}) with
//! the mechanisms of A2gParams::propagation. Holds references to the scene, its Embree scene
//! and a thread pool, which must outlive it. Each map is built in parallel over bands of 4
//! grid rows; every band writes only its own cells and sums contributions in a fixed order, so
//! maps do not depend on the thread count.
class GainMapBuilder {
public:
    GainMapBuilder(const Scene& scene,
                   const EmbreeScene& tracer,
                   const ServiceCells& cells,
                   ThreadPool& pool,
                   A2gParams params = {})
        : scene_(&scene),
          tracer_(&tracer),
          cells_(&cells),
          pool_(&pool),
          params_(params),
          response_(params.propagation.materials, params.frequency_hz, scene.thickness) {
        params_.validate();
        WONDER_ASSERT(&cells.grid() == &scene.grid, "service cells of this scene's grid");
        const Propagation& p = params_.propagation;
        const TriangleMesh& mesh = scene.mesh;
        // The material every face answers with: the paper's model gives each face the height
        // rule of its building (or of its own top where the mesh does not say which).
        surfaces_.resize(mesh.size());
        const bool per_building = mesh.triangle_building.size() == mesh.size();
        for (std::size_t t = 0; t < mesh.size(); ++t) {
            Material m = mesh.triangle_material[t];
            if (p.materials == MaterialModel::paper && m != Material::ground) {
                const std::uint32_t b =
                    per_building ? mesh.triangle_building[t] : TriangleMesh::no_building;
                double height = 0.0;
                if (b < scene.buildings.size()) {
                    height = scene.buildings[b].height;
                } else {
                    const auto c = mesh.corners(t);
                    height = std::max({c[0].z, c[1].z, c[2].z}) - scene.ground_z;
                }
                m = material_for_height(height);
            }
            surfaces_[t] = m;
        }
        std::vector<detail::FaceSide> sides(mesh.size(), 0);
        if (p.outer_side_only) {
            if (scene.has_footprints()) {
                // Extruded prisms face outwards by construction (scene.hpp).
                std::fill(sides.begin(), sides.end(), detail::FaceSide{1});
            } else if (p.parity_sides) {
                sides = detail::outer_sides(mesh, tracer);
            }
        }
        if (p.wall_reflections) {
            detail::Reflector r;
            for (std::size_t t = 0; t < mesh.size(); ++t) {
                if (detail::make_reflector(mesh, t, surfaces_[t], sides[t], r)) {
                    reflectors_.push_back(r);
                }
            }
            if (p.reflections() >= 2) {
                tree_ = detail::ReflectorTree(reflectors_);
            }
        }
        top_z_ = mesh.empty() ? scene.ground_z : mesh.bounds().max.z + 1.0;
        scene_box_.add(Vec3{scene.grid.origin_x, scene.grid.origin_y, scene.ground_z});
        scene_box_.add(Vec3{scene.grid.origin_x + scene.grid.width(),
                            scene.grid.origin_y + scene.grid.depth(), top_z_});
        if (!mesh.empty()) {
            const Bounds3 b = mesh.bounds();
            scene_box_.add(b.min);
            scene_box_.add(b.max);
        }
    }

    //! The parameters in use.
    [[nodiscard]] const A2gParams& params() const noexcept { return params_; }
    //! The service cells the maps are over.
    [[nodiscard]] const ServiceCells& cells() const noexcept { return *cells_; }
    //! The coefficients faces and the ground answer with.
    [[nodiscard]] const SurfaceResponse& response() const noexcept { return response_; }
    //! The material each triangle answers with under the material model.
    [[nodiscard]] std::span<const Material> surfaces() const noexcept { return surfaces_; }

    //! The gain map of a UAV at tx. Throws wonder::Error when tx is not finite or less than 1 m
    //! above the receivers.
    [[nodiscard]] GainMap build(Vec3 tx) const { return build_map(tx, nullptr); }
    //! The gain map of a UAV at tx, and what it is made of in `stats`.
    [[nodiscard]] GainMap build(Vec3 tx, GainMapStats& stats) const {
        return build_map(tx, &stats);
    }

private:
    [[nodiscard]] GainMap build_map(Vec3 tx, GainMapStats* stats) const {
        if (!std::isfinite(tx.x) || !std::isfinite(tx.y) || !std::isfinite(tx.z)) {
            wonder::detail::fail(ErrorCode::invalid_input, "UAV position (", tx.x, ", ", tx.y, ", ",
                                 tx.z, ") is not finite");
        }
        const double rx_z = cells_->receiver_z();
        // At least 1 m above the receivers: Friis is a far-field law, and it keeps every gain
        // inside the fixed-point range of RadioField (detail::fixed_gain).
        if (!(tx.z >= rx_z + 1.0)) {
            wonder::detail::fail(ErrorCode::invalid_input, "UAV height ", tx.z,
                                 " m is not at least 1 m above the receivers at ", rx_z, " m");
        }
        const Propagation& p = params_.propagation;
        const ServiceGrid& grid = scene_->grid;
        GainMap map;
        map.transmitter = tx;
        map.gain.assign(cells_->size(), 0.0F);
        if (stats != nullptr) {
            *stats = GainMapStats{};
            stats->paths.assign(cells_->size(), 0);
        }

        std::vector<detail::ImageFace> faces;
        if (p.wall_reflections && p.reflections() >= 1) {
            detail::ImageFace face;
            for (const auto& r : reflectors_) {
                if (detail::prepare_face(r, tx, rx_z, constant_reflectance(r.material), face)) {
                    faces.push_back(face);
                }
            }
        }
        const std::vector<detail::Chain> chains =
            p.reflections() >= 2 ? grow_chains(tx) : std::vector<detail::Chain>{};
        if (stats != nullptr) {
            stats->chains = chains.size();
        }
        detail::BandLists face_bands;
        face_bands.build(faces, grid);
        detail::BandLists chain_bands;
        chain_bands.build(chains, grid);
        const double gz = cells_->ground_z();
        const Vec3 ground_image{tx.x, tx.y, 2.0 * gz - tx.z};
        const detail::LegTracer legs(*tracer_, surfaces_, response_, p.interior_loss_db_per_m);
        RadialProfile radial;
        if (p.diffraction) {
            radial.build(grid, gz, tx.x, tx.y,
                         [this](std::size_t n, const std::function<void(std::size_t)>& body) {
                             pool_->parallel_for(n, body);
                         });
        }
        std::mutex counts_mutex;
        detail::PathCounts total_counts;
        const std::size_t bands = (grid.ny + 3) / 4;
        pool_->parallel_for(bands, [&](std::size_t band) {
            thread_local std::vector<double> acc;  // this band's gains, summed in a fixed order
            thread_local std::vector<std::uint16_t> paths;
            const std::size_t y0 = band * 4;
            const std::size_t y1 = std::min(grid.ny, y0 + 4);
            acc.assign((y1 - y0) * grid.nx, 0.0);
            if (stats != nullptr) {
                paths.assign(acc.size(), 0);
            }
            detail::PathCounts counts;
            const auto slot = [&](std::size_t ix, std::size_t iy) {
                return (iy - y0) * grid.nx + ix;
            };
            direct_and_ground(tx, ground_image, legs, radial, y0, y1, acc,
                              stats != nullptr ? &paths : nullptr, counts, slot);
            if (!faces.empty() || !chains.empty()) {
                detail::PathPipeline pipeline(legs, acc, stats != nullptr ? &paths : nullptr,
                                              counts);
                reflections(tx, faces, face_bands.band(band), chains, chain_bands.band(band), y0,
                            y1, pipeline, slot);
            }
            for (std::size_t iy = y0; iy < y1; ++iy) {
                for (std::size_t ix = 0; ix < grid.nx; ++ix) {
                    const std::int32_t k = cells_->compact(grid.index(ix, iy));
                    if (k >= 0) {
                        map.gain[static_cast<std::size_t>(k)] =
                            static_cast<float>(acc[slot(ix, iy)]);
                        if (stats != nullptr) {
                            stats->paths[static_cast<std::size_t>(k)] = paths[slot(ix, iy)];
                        }
                    }
                }
            }
            if (stats != nullptr) {
                const std::lock_guard lock(counts_mutex);
                total_counts.direct += counts.direct;
                total_counts.transmitted += counts.transmitted;
                total_counts.diffracted += counts.diffracted;
                for (std::size_t k = 0; k < counts.reflected.size(); ++k) {
                    total_counts.reflected[k] += counts.reflected[k];
                }
            }
        });
        if (stats != nullptr) {
            stats->direct = total_counts.direct;
            stats->transmitted = total_counts.transmitted;
            stats->diffracted = total_counts.diffracted;
            stats->reflected = total_counts.reflected;
        }
        return map;
    }

    //! Power reflectance of a face material when it does not depend on the angle, else -1.
    [[nodiscard]] double constant_reflectance(Material m) const noexcept {
        return response_.model() == MaterialModel::itu ? -1.0 : response_.reflectance(m, 1.0);
    }

    template <class Slot>
    void direct_and_ground(Vec3 tx,
                           Vec3 ground_image,
                           const detail::LegTracer& legs,
                           const RadialProfile& radial,
                           std::size_t y0,
                           std::size_t y1,
                           std::vector<double>& acc,
                           std::vector<std::uint16_t>* paths,
                           detail::PathCounts& counts,
                           const Slot& slot) const {
        const Propagation& p = params_.propagation;
        const ServiceGrid& grid = scene_->grid;
        const double rx_z = cells_->receiver_z();
        const double gz = cells_->ground_z();
        const double f = params_.frequency_hz;
        const double lambda = speed_of_light / f;
        const bool ground = p.ground_reflection && p.reflections() >= 1;
        const auto direct_budget = static_cast<std::uint8_t>(
            std::min<int>(p.crossing_budget(0), CrossingHits::capacity - 1));
        const auto ground_budget = static_cast<std::uint8_t>(
            std::min<int>(p.crossing_budget(1), CrossingHits::capacity - 1));
        const bool constant_ground = response_.model() != MaterialModel::itu;
        const double g2_constant =
            constant_ground ? response_.half_space_reflectance(scene_->ground_material, 1.0) : 0.0;
        std::array<Segment, 16> direct{};
        std::array<Segment, 16> leg1{};
        std::array<Segment, 16> leg2{};
        std::array<std::uint8_t, 16> active{};
        std::array<std::uint8_t, 16> blocked{};
        std::array<std::uint8_t, 16> blocked1{};
        std::array<std::uint8_t, 16> blocked2{};
        std::array<CrossingHits, 16> hits{};
        std::array<CrossingHits, 16> hits1{};
        std::array<CrossingHits, 16> hits2{};
        std::array<std::uint8_t, 16> limit{};
        std::array<std::array<std::size_t, 2>, 16> at{};
        thread_local std::vector<PlanePoint> edges;
        // Fraction of the way from the ground image to a receiver at which the unfolded path
        // meets the ground: the same for every receiver since all sit at rx_z.
        const double s_ground = (gz - ground_image.z) / (rx_z - ground_image.z);
        for (std::size_t x0 = 0; x0 < grid.nx; x0 += 4) {
            std::size_t k = 0;
            bool any = false;
            for (std::size_t iy = y0; iy < y0 + 4; ++iy) {
                for (std::size_t ix = x0; ix < x0 + 4; ++ix, ++k) {
                    active[k] = 0;
                    if (iy >= y1 || ix >= grid.nx || !grid.is_service(ix, iy)) {
                        continue;
                    }
                    const auto c = grid.cell_centre(ix, iy);
                    const Vec3 rx{c[0], c[1], rx_z};
                    direct[k] = {rx, tx};
                    const Vec3 q = ground_image + (rx - ground_image) * s_ground;
                    leg1[k] = {tx, q};
                    leg2[k] = {q, rx};
                    at[k] = {ix, iy};
                    active[k] = 1;
                    any = true;
                }
            }
            if (!any) {
                continue;
            }
            const bool need_direct = p.los || direct_budget > 0 || p.diffraction;
            if (need_direct) {
                if (direct_budget > 0) {
                    limit.fill(direct_budget);
                    tracer_->crossings16(direct, active, limit, hits);
                    for (std::size_t j = 0; j < 16; ++j) {
                        blocked[j] = hits[j].count > 0 ? 1 : 0;
                    }
                } else {
                    tracer_->occluded16(direct, active, blocked);
                }
            }
            if (ground) {
                if (ground_budget > 0) {
                    limit.fill(ground_budget);
                    tracer_->crossings16(leg1, active, limit, hits1);
                    for (std::size_t j = 0; j < 16; ++j) {
                        blocked1[j] = hits1[j].count > ground_budget ? 1 : 0;
                        limit[j] = static_cast<std::uint8_t>(
                            blocked1[j] != 0 ? 0 : ground_budget - hits1[j].count);
                    }
                    tracer_->crossings16(leg2, active, limit, hits2);
                    for (std::size_t j = 0; j < 16; ++j) {
                        blocked2[j] = hits2[j].count > limit[j] ? 1 : 0;
                    }
                } else {
                    tracer_->occluded16(leg1, active, blocked1);
                    tracer_->occluded16(leg2, active, blocked2);
                }
            }
            for (std::size_t j = 0; j < 16; ++j) {
                if (active[j] == 0) {
                    continue;
                }
                const Vec3 rx = direct[j].from;
                std::uint16_t delivered = 0;
                double g = 0.0;
                if (need_direct && blocked[j] == 0) {
                    if (p.los) {
                        g += free_space_gain(norm(tx - rx), f);
                        ++delivered;
                        ++counts.direct;
                    }
                } else if (need_direct) {
                    if (direct_budget > 0 && hits[j].count <= direct_budget) {
                        const double term = free_space_gain(norm(tx - rx), f) *
                                            legs.transmission(direct[j], hits[j]);
                        if (term > 0.0) {  // metal lets nothing through
                            g += term;
                            ++delivered;
                            ++counts.transmitted;
                        }
                    }
                    if (p.diffraction) {
                        const double term = diffracted(tx, rx, lambda, radial, edges);
                        if (term > 0.0) {
                            g += term;
                            ++delivered;
                            ++counts.diffracted;
                        }
                    }
                }
                if (ground && blocked1[j] == 0 && blocked2[j] == 0) {
                    double g2 = g2_constant;
                    const double unfolded = norm(ground_image - rx);
                    if (!constant_ground) {
                        const double cos_theta = (rx.z - ground_image.z) / unfolded;
                        g2 = response_.half_space_reflectance(scene_->ground_material, cos_theta);
                    }
                    double term = g2 * free_space_gain(unfolded, f);
                    if (ground_budget > 0) {
                        if (hits1[j].count > 0) {
                            term *= legs.transmission(leg1[j], hits1[j]);
                        }
                        if (hits2[j].count > 0) {
                            term *= legs.transmission(leg2[j], hits2[j]);
                        }
                    }
                    if (term > 0.0) {
                        g += term;
                        ++delivered;
                        ++counts.reflected[1];
                    }
                }
                const std::size_t s = slot(at[j][0], at[j][1]);
                acc[s] += g;
                if (paths != nullptr) {
                    (*paths)[s] = static_cast<std::uint16_t>((*paths)[s] + delivered);
                }
            }
        }
    }

    //! Gain of the rooftop-diffracted path from tx to rx (direct segment blocked): Friis over
    //! the direct distance less the Deygout loss over the roof edges of the vertical plane.
    [[nodiscard]] double diffracted(Vec3 tx,
                                    Vec3 rx,
                                    double lambda,
                                    const RadialProfile& radial,
                                    std::vector<PlanePoint>& edges) const {
        const Propagation& p = params_.propagation;
        const double horizontal = std::hypot(tx.x - rx.x, tx.y - rx.y);
        const double distance = norm(tx - rx);
        // Where the path runs this far above the roofs no edge can reach nu > -0.78, on the
        // whole path or any sub-path towards the UAV (an edge a height g below a path of length
        // L has |nu| >= g cos(slope) sqrt(8 / (lambda L))).
        const double slope_cos = std::max(horizontal / distance, 1e-3);
        const double clearance = 0.78 * std::sqrt(lambda * distance / 8.0) / slope_cos + 0.01;
        radial.edges(rx.x, rx.y, rx.z, tx.z, clearance, edges);
        DeygoutParams dp;
        dp.max_edges = p.diffraction_edges;
        dp.correction = p.deygout_correction;
        dp.min_principal_nu = 0.0;  // the direct segment is blocked: at least the shadow edge
        const DiffractionLoss loss =
            deygout_loss(edges, {0.0, rx.z}, {horizontal, tx.z}, lambda, dp);
        return free_space_gain(distance, params_.frequency_hz) *
               std::pow(10.0, -loss.loss_db / 10.0);
    }

    template <class Slot>
    void reflections(Vec3 tx,
                     const std::vector<detail::ImageFace>& faces,
                     std::span<const std::uint32_t> band_faces,
                     const std::vector<detail::Chain>& chains,
                     std::span<const std::uint32_t> band_chains,
                     std::size_t y0,
                     std::size_t y1,
                     detail::PathPipeline& pipeline,
                     const Slot& slot) const {
        const ServiceGrid& grid = scene_->grid;
        const double rx_z = cells_->receiver_z();
        const Propagation& p = params_.propagation;
        // Friis over the unfolded path without a square root: (lambda / 4 pi)^2 / |d|^2.
        const double lambda = speed_of_light / params_.frequency_hz;
        const double friis_k =
            (lambda / (4.0 * std::numbers::pi)) * (lambda / (4.0 * std::numbers::pi));
        const auto budget1 = static_cast<std::uint8_t>(
            std::min<int>(p.crossing_budget(1), CrossingHits::capacity - 1));
        const auto span_of = [&](double lo, double hi, std::size_t& ix0, std::size_t& ix1) {
            const double first = std::ceil((lo - grid.origin_x) / grid.cell - 0.5);
            const double last = std::floor((hi - grid.origin_x) / grid.cell - 0.5);
            if (last < 0.0 || first > static_cast<double>(grid.nx) - 1.0) {
                return false;
            }
            ix0 = static_cast<std::size_t>(std::max(0.0, first));
            ix1 = static_cast<std::size_t>(std::min(static_cast<double>(grid.nx) - 1.0, last));
            return true;
        };
        for (std::size_t iy = y0; iy < y1; ++iy) {
            const double y = grid.origin_y + (static_cast<double>(iy) + 0.5) * grid.cell;
            for (const std::uint32_t f : band_faces) {
                const auto& face = faces[f];
                if (y < face.lit_min_y || y > face.lit_max_y) {
                    continue;
                }
                double lo = 0.0;
                double hi = 0.0;
                if (!detail::lit_span(face, y, lo, hi)) {
                    continue;
                }
                std::size_t ix0 = 0;
                std::size_t ix1 = 0;
                if (!span_of(lo, hi, ix0, ix1)) {
                    continue;
                }
                const double plane = face.offset - dot(face.normal, face.image);
                for (std::size_t ix = ix0; ix <= ix1; ++ix) {
                    if (!grid.is_service(ix, iy)) {
                        continue;
                    }
                    const Vec3 rx{grid.origin_x + (static_cast<double>(ix) + 0.5) * grid.cell, y,
                                  rx_z};
                    const Vec3 d = rx - face.image;
                    const double denom = dot(face.normal, d);
                    if (std::abs(denom) < 1e-12) {
                        continue;
                    }
                    const double s = plane / denom;
                    if (!(s > 0.0 && s < 1.0)) {
                        continue;
                    }
                    // The span is the exact projection of the clipped triangle, so q lies in the
                    // triangle up to rounding on its edges; no separate inside test is needed.
                    const Vec3 q = face.image + d * s;
                    const double d2 = dot(d, d);
                    const double gamma2 =
                        face.gamma2 >= 0.0
                            ? face.gamma2
                            : response_.reflectance(face.material, std::abs(denom) / std::sqrt(d2));
                    detail::PathCandidate c;
                    c.point[0] = tx;
                    c.point[1] = q;
                    c.point[2] = rx;
                    c.legs = 2;
                    c.budget = budget1;
                    c.slot = slot(ix, iy);
                    c.gain = gamma2 * friis_k / d2;
                    pipeline.push(c);
                }
            }
            for (const std::uint32_t index : band_chains) {
                const auto& chain = chains[index];
                if (y < chain.lit_min_y || y > chain.lit_max_y) {
                    continue;
                }
                double lo = 0.0;
                double hi = 0.0;
                if (!detail::polygon_span(chain.lit, chain.lit_count, y, lo, hi)) {
                    continue;
                }
                std::size_t ix0 = 0;
                std::size_t ix1 = 0;
                if (!span_of(lo, hi, ix0, ix1)) {
                    continue;
                }
                for (std::size_t ix = ix0; ix <= ix1; ++ix) {
                    if (!grid.is_service(ix, iy)) {
                        continue;
                    }
                    const Vec3 rx{grid.origin_x + (static_cast<double>(ix) + 0.5) * grid.cell, y,
                                  rx_z};
                    detail::PathCandidate c;
                    if (chain_candidate(tx, rx, chain, friis_k, c)) {
                        c.slot = slot(ix, iy);
                        pipeline.push(c);
                    }
                }
            }
        }
        pipeline.finish();
    }

    //! The path of `chain` from tx to rx: bounce points found backwards from the receiver (each
    //! on its plane, between the image before it and the next point), the gain over the
    //! unfolded length with each bounce's reflectance. False when a point falls off its segment
    //! (rounding at the edge of the lit region).
    [[nodiscard]] bool chain_candidate(Vec3 tx,
                                       Vec3 rx,
                                       const detail::Chain& chain,
                                       double friis_k,
                                       detail::PathCandidate& c) const noexcept {
        const std::size_t k = chain.order;
        c.point[0] = tx;
        c.point[k + 1] = rx;
        Vec3 next = rx;
        for (std::size_t i = k; i-- > 0;) {
            const detail::Bounce& b = chain.bounce[i];
            const Vec3 from = b.image;  // image after bounce i: the segment image -> next
            const Vec3 d = next - from;
            const double denom = dot(b.normal, d);
            if (std::abs(denom) < 1e-12) {
                return false;
            }
            const double s = (b.offset - dot(b.normal, from)) / denom;
            if (!(s > 0.0 && s < 1.0)) {
                return false;
            }
            next = from + d * s;
            c.point[i + 1] = next;
        }
        const Vec3 d = rx - chain.bounce[k - 1].image;
        double gain = friis_k / dot(d, d);
        if (chain.gamma2 >= 0.0) {
            gain *= chain.gamma2;
        } else {
            for (std::size_t i = 0; i < k; ++i) {
                const detail::Bounce& b = chain.bounce[i];
                const Vec3 in = c.point[i + 1] - c.point[i];
                const double cos_theta = std::abs(dot(b.normal, in)) / norm(in);
                gain *= b.reflector == detail::Bounce::ground
                            ? response_.half_space_reflectance(b.material, cos_theta)
                            : response_.reflectance(b.material, cos_theta);
            }
        }
        c.legs = static_cast<std::uint8_t>(k + 1);
        c.leg = 0;
        c.budget = static_cast<std::uint8_t>(std::min<int>(
            params_.propagation.crossing_budget(static_cast<int>(k)), CrossingHits::capacity - 1));
        c.gain = gain;
        return true;
    }

    //! Every chain of two or three bounces (faces and the ground) that lights part of the
    //! receiver plane, for a transmitter at tx (file comment): grown bounce by bounce from the
    //! first-order apertures, each next face found in the cone of the current aperture.
    [[nodiscard]] std::vector<detail::Chain> grow_chains(Vec3 tx) const {
        using detail::Bounce;
        using detail::Partial;
        const Propagation& p = params_.propagation;
        const double gz = cells_->ground_z();
        std::vector<Partial> current;
        // First bounces: every face the transmitter sees the reflecting side of, and the ground.
        for (std::uint32_t i = 0; i < reflectors_.size(); ++i) {
            const detail::Reflector& r = reflectors_[i];
            const double dist = dot(r.normal, tx) - r.offset;
            if (std::abs(dist) < 1e-6 || (r.side > 0 && dist < 0.0) || (r.side < 0 && dist > 0.0)) {
                continue;
            }
            Partial c;
            c.order = 1;
            c.bounce[0] = {i, r.normal, r.offset, tx - r.normal * (2.0 * dist), r.material};
            c.aperture.n = 3;
            std::copy(r.corners.begin(), r.corners.end(), c.aperture.v.begin());
            current.push_back(c);
        }
        if (p.ground_reflection && tx.z > gz) {
            Partial c;
            c.order = 1;
            c.bounce[0] = {Bounce::ground, Vec3{0.0, 0.0, 1.0}, gz,
                           Vec3{tx.x, tx.y, 2.0 * gz - tx.z}, scene_->ground_material};
            c.unbounded = true;
            current.push_back(c);
        }
        std::vector<detail::Chain> out;
        const int last_order = p.reflections();
        for (int order = 2; order <= last_order; ++order) {
            std::vector<Partial> next;
            for (const Partial& c : current) {
                extend(c, order < last_order, next, out);
            }
            current = std::move(next);
        }
        return out;
    }

    //! Extends partial chain c by one bounce, off every face its cone reaches and off the
    //! ground; lit results go to `out`, and (when `keep`) every result to `next` for further
    //! growth.
    void extend(const detail::Partial& c,
                bool keep,
                std::vector<detail::Partial>& next,
                std::vector<detail::Chain>& out) const {
        using detail::Bounce;
        using detail::HalfSpace;
        using detail::Polygon3;
        const Propagation& p = params_.propagation;
        const double gz = cells_->ground_z();
        const Bounce& last = c.bounce[c.order - 1];
        const Vec3 image = last.image;
        // The cone beyond the aperture: beyond its plane (the side away from the image), inside
        // the planes through the image and each aperture edge.
        std::array<HalfSpace, 17> planes{};
        std::size_t plane_count = 0;
        const double image_side = dot(last.normal, image) - last.offset;
        const double beyond = image_side > 0.0 ? -1.0 : 1.0;
        planes[plane_count++] = {last.normal * beyond, last.offset * beyond + 1e-6};
        detail::Box3 bound = scene_box_;
        if (!c.unbounded) {
            Vec3 centre{};
            for (std::size_t i = 0; i < c.aperture.n; ++i) {
                centre += c.aperture.v[i];
            }
            centre = centre / static_cast<double>(c.aperture.n);
            for (std::size_t i = 0; i < c.aperture.n; ++i) {
                const Vec3 a = c.aperture.v[i] - image;
                const Vec3 b = c.aperture.v[(i + 1) % c.aperture.n] - image;
                Vec3 n = cross(a, b);
                const double len = norm(n);
                if (!(len > 0.0)) {
                    continue;
                }
                n = n / len;
                if (dot(n, centre - image) < 0.0) {
                    n = -n;
                }
                planes[plane_count++] = {n, dot(n, image)};
            }
            bound = cone_bound(image, c.aperture);
        }
        const auto add = [&](const Bounce& b, const Polygon3& aperture, bool unbounded) {
            detail::Partial grown = c;
            grown.bounce[c.order] = b;
            grown.order = c.order + 1;
            grown.aperture = aperture;
            grown.unbounded = unbounded;
            detail::Chain chain;
            if (light(grown, chain)) {
                out.push_back(chain);
            }
            if (keep) {
                next.push_back(grown);
            }
        };
        if (p.wall_reflections) {
            tree_.query(bound, std::span(planes.data(), plane_count), [&](std::uint32_t i) {
                if (i == last.reflector) {
                    return;
                }
                const detail::Reflector& r = reflectors_[i];
                const double dist = dot(r.normal, image) - r.offset;
                if (std::abs(dist) < 1e-6 || (r.side > 0 && dist < 0.0) ||
                    (r.side < 0 && dist > 0.0)) {
                    return;
                }
                Polygon3 a;
                Polygon3 b;
                a.n = 3;
                std::copy(r.corners.begin(), r.corners.end(), a.v.begin());
                for (std::size_t k = 0; k < plane_count && a.n >= 3; ++k) {
                    detail::clip_plane(a, planes[k].normal, planes[k].offset, b);
                    std::swap(a, b);
                }
                if (a.n < 3 || detail::polygon_area2(a) < 1e-6) {
                    return;
                }
                add({i, r.normal, r.offset, image - r.normal * (2.0 * dist), r.material}, a, false);
            });
        }
        if (p.ground_reflection && last.reflector != Bounce::ground && !c.unbounded &&
            image.z > gz) {
            // The ground lit through the aperture: its central projection from the image onto
            // z = ground_z, of the aperture's part below the image (rays going down).
            Polygon3 below;
            detail::clip_plane(c.aperture, {0.0, 0.0, -1.0}, -(image.z - 1e-3), below);
            Polygon3 ground;
            ground.n = 0;
            for (std::size_t i = 0; i < below.n; ++i) {
                const Vec3 w = below.v[i];
                const double s = (gz - image.z) / (w.z - image.z);
                ground.v[ground.n++] = image + (w - image) * s;
            }
            if (ground.n >= 3 && detail::polygon_area2(ground) > 1e-6) {
                add({Bounce::ground, Vec3{0.0, 0.0, 1.0}, gz,
                     Vec3{image.x, image.y, 2.0 * gz - image.z}, scene_->ground_material},
                    ground, false);
            }
        }
    }

    //! A conservative box around the part of the cone from `image` through `aperture` that lies
    //! above the ground and below the tallest roof: the aperture and where the rays through its
    //! corners leave that slab, when they all leave through the same plane; the scene's box
    //! otherwise.
    [[nodiscard]] detail::Box3 cone_bound(Vec3 image, const detail::Polygon3& aperture) const {
        const double gz = cells_->ground_z();
        detail::Box3 box;
        int exit_plane = 0;  // -1 ground, +1 top
        for (std::size_t i = 0; i < aperture.n; ++i) {
            const Vec3 w = aperture.v[i];
            const Vec3 u = w - image;
            box.add(w);
            int plane = 0;
            double s = 0.0;
            if (u.z < -1e-9) {
                plane = -1;
                s = (gz - w.z) / u.z;
            } else if (u.z > 1e-9) {
                plane = 1;
                s = (top_z_ - w.z) / u.z;
            } else {
                return scene_box_;
            }
            if (exit_plane != 0 && plane != exit_plane) {
                return scene_box_;
            }
            exit_plane = plane;
            box.add(w + u * std::max(0.0, s));
        }
        detail::Box3 clipped;
        clipped.lo = {std::max(box.lo.x, scene_box_.lo.x), std::max(box.lo.y, scene_box_.lo.y),
                      std::max(box.lo.z, scene_box_.lo.z)};
        clipped.hi = {std::min(box.hi.x, scene_box_.hi.x), std::min(box.hi.y, scene_box_.hi.y),
                      std::min(box.hi.z, scene_box_.hi.z)};
        return clipped;
    }

    //! Fills `chain` from partial `c` with the region of the receiver plane it lights: the last
    //! aperture's part strictly between the receiver height and the last image's height,
    //! projected from the image. False when that region is empty.
    [[nodiscard]] bool light(const detail::Partial& c, detail::Chain& chain) const {
        const double rx_z = cells_->receiver_z();
        const detail::Bounce& last = c.bounce[c.order - 1];
        const Vec3 image = last.image;
        constexpr double margin = 0.01;
        if (std::abs(image.z - rx_z) <= margin || c.unbounded) {
            return false;
        }
        const double up = image.z > rx_z ? 1.0 : -1.0;
        detail::Polygon3 a;
        detail::Polygon3 b;
        // Keep rx_z < z < image.z (image above) or image.z < z < rx_z (image below).
        detail::clip_plane(c.aperture, {0.0, 0.0, up}, up * (rx_z + up * 1e-6), a);
        detail::clip_plane(a, {0.0, 0.0, -up}, -up * (image.z - up * margin), b);
        if (b.n < 3) {
            return false;
        }
        chain.bounce = c.bounce;
        chain.order = c.order;
        chain.lit_count = b.n;
        chain.lit_min_y = std::numeric_limits<double>::infinity();
        chain.lit_max_y = -std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < b.n; ++k) {
            const Vec3 v = b.v[k];
            const double s = (rx_z - image.z) / (v.z - image.z);
            const double x = image.x + s * (v.x - image.x);
            const double y = image.y + s * (v.y - image.y);
            chain.lit[k] = {x, y};
            chain.lit_min_y = std::min(chain.lit_min_y, y);
            chain.lit_max_y = std::max(chain.lit_max_y, y);
        }
        const ServiceGrid& grid = scene_->grid;
        if (chain.lit_max_y < grid.origin_y || chain.lit_min_y > grid.origin_y + grid.depth()) {
            return false;
        }
        chain.gamma2 = 1.0;
        for (std::size_t i = 0; i < c.order; ++i) {
            const detail::Bounce& bounce = c.bounce[i];
            const double g = response_.model() == MaterialModel::itu
                                 ? -1.0
                                 : (bounce.reflector == detail::Bounce::ground
                                        ? response_.half_space_reflectance(bounce.material, 1.0)
                                        : response_.reflectance(bounce.material, 1.0));
            if (g < 0.0) {
                chain.gamma2 = -1.0;
                break;
            }
            chain.gamma2 *= g;
        }
        return true;
    }

    const Scene* scene_;
    const EmbreeScene* tracer_;
    const ServiceCells* cells_;
    ThreadPool* pool_;
    A2gParams params_;
    SurfaceResponse response_;
    std::vector<Material> surfaces_;
    std::vector<detail::Reflector> reflectors_;
    detail::ReflectorTree tree_;
    detail::Box3 scene_box_;
    double top_z_ = 0.0;
};

// ---- Cache ----------------------------------------------------------------------------------

//! Integer key of a quantised UAV position.
struct PositionKey {
    std::int64_t x = 0;
    std::int64_t y = 0;
    std::int64_t z = 0;
    friend bool operator==(const PositionKey&, const PositionKey&) = default;
};

//! Hash of a PositionKey.
struct PositionKeyHash {
    std::size_t operator()(const PositionKey& k) const noexcept {
        std::uint64_t h = 0x9E3779B97F4A7C15ULL;
        for (const std::int64_t v : {k.x, k.y, k.z}) {
            h ^= static_cast<std::uint64_t>(v) + 0x9E3779B97F4A7C15ULL + (h << 6U) + (h >> 2U);
        }
        return static_cast<std::size_t>(h);
    }
};

//! Gain maps cached by lattice position under a memory bound, least recently used out first.
//! Positions are quantised to `quantum` metres relative to (origin_x, origin_y, 0), and a map is
//! always built at the quantised point, so one key always gives the same map. Not thread-safe:
//! one owner calls get(); each build is itself parallel.
class GainMapCache {
public:
    //! `max_bytes` bounds the maps held (at least one map is always kept).
    GainMapCache(const GainMapBuilder& builder,
                 std::size_t max_bytes,
                 double origin_x = 0.0,
                 double origin_y = 0.0,
                 double quantum = 1.0)
        : builder_(&builder),
          max_bytes_(max_bytes),
          origin_x_(origin_x),
          origin_y_(origin_y),
          quantum_(quantum) {
        if (!(quantum > 0.0) || !std::isfinite(quantum)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "gain-map cache quantum ", quantum,
                                 " m must be positive");
        }
    }

    //! The key of a position.
    [[nodiscard]] PositionKey key(Vec3 p) const {
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
            wonder::detail::fail(ErrorCode::invalid_input, "UAV position (", p.x, ", ", p.y, ", ",
                                 p.z, ") is not finite");
        }
        return {std::llround((p.x - origin_x_) / quantum_),
                std::llround((p.y - origin_y_) / quantum_), std::llround(p.z / quantum_)};
    }
    //! The point a key stands for.
    [[nodiscard]] Vec3 point(const PositionKey& k) const noexcept {
        return {origin_x_ + static_cast<double>(k.x) * quantum_,
                origin_y_ + static_cast<double>(k.y) * quantum_,
                static_cast<double>(k.z) * quantum_};
    }

    //! The gain map at p (quantised), building it on a miss.
    [[nodiscard]] std::shared_ptr<const GainMap> get(Vec3 p) {
        const PositionKey k = key(p);
        if (const auto it = index_.find(k); it != index_.end()) {
            ++hits_;
            order_.splice(order_.begin(), order_, it->second);
            return it->second->second;
        }
        ++misses_;
        auto map = std::make_shared<const GainMap>(builder_->build(point(k)));
        bytes_ += map->bytes();
        order_.emplace_front(k, map);
        index_[k] = order_.begin();
        while (bytes_ > max_bytes_ && order_.size() > 1) {
            const auto& victim = order_.back();
            bytes_ -= victim.second->bytes();
            index_.erase(victim.first);
            order_.pop_back();
        }
        return map;
    }

    //! True when p's map is held.
    [[nodiscard]] bool contains(Vec3 p) const { return index_.contains(key(p)); }
    //! Lookups answered from the cache.
    [[nodiscard]] std::size_t hits() const noexcept { return hits_; }
    //! Lookups that built a map.
    [[nodiscard]] std::size_t misses() const noexcept { return misses_; }
    //! Maps held.
    [[nodiscard]] std::size_t size() const noexcept { return order_.size(); }
    //! Bytes held by the maps.
    [[nodiscard]] std::size_t bytes() const noexcept { return bytes_; }
    //! Drops every map.
    void clear() {
        order_.clear();
        index_.clear();
        bytes_ = 0;
    }

private:
    using Entry = std::pair<PositionKey, std::shared_ptr<const GainMap>>;
    const GainMapBuilder* builder_;
    std::size_t max_bytes_;
    double origin_x_;
    double origin_y_;
    double quantum_;
    std::list<Entry> order_;
    std::unordered_map<PositionKey, std::list<Entry>::iterator, PositionKeyHash> index_;
    std::size_t bytes_ = 0;
    std::size_t hits_ = 0;
    std::size_t misses_ = 0;
};

// ---- Field ----------------------------------------------------------------------------------

namespace detail {

//! Gains as fixed-point integers in units of 2^-72. Integer addition is associative, so a total
//! kept by adding and subtracting these is bit-identical to summing them afresh: the incremental
//! field then equals full recomputation exactly, even in cells where the total cancels to 0.
//! Float gains of 2^-48 and above (received power above about -120 dBm at 25 dBm EIRP, well
//! under the -87 dBm noise floor) convert exactly; smaller ones are truncated, by less than
//! 1e-19 mW. The largest gain representable in a sum, 2^-9, is a receiver 15 cm from the
//! antenna.
inline constexpr double fixed_gain_scale = 0x1p72;

[[nodiscard]] inline std::int64_t fixed_gain(float gain) noexcept {
    WONDER_ASSERT(gain >= 0.0F && gain < 0x1p-12F, "A2G gain within the fixed-point range");
    return static_cast<std::int64_t>(static_cast<double>(gain) * fixed_gain_scale);
}

//! The combination of cells [first, cells) one at a time: what compose_pass computes, in the
//! plainest form. (The baseline clone: on vectors wider than the hardware GCC 12 turns the
//! comparisons and selects of compose_pass into scalar code slower than this loop.)
template <bool WithServer>
[[gnu::always_inline]] inline void compose_scalar(const float* const* gains,
                                                  std::size_t maps,
                                                  std::size_t first,
                                                  std::size_t cells,
                                                  double eirp_mw,
                                                  double* serving,
                                                  double* total,
                                                  std::int64_t* total_q,
                                                  std::uint16_t* server) noexcept {
    for (std::size_t c = first; c < cells; ++c) {
        double best = 0.0;
        std::int64_t sum = 0;
        std::uint16_t who = 0;
        for (std::size_t i = 0; i < maps; ++i) {
            const float g = gains[i][c];
            const double p = eirp_mw * static_cast<double>(g);
            sum += fixed_gain(g);
            if (p > best) {
                best = p;
                who = static_cast<std::uint16_t>(i);
            }
        }
        serving[c] = best;
        total[c] = eirp_mw * static_cast<double>(sum) / fixed_gain_scale;
        if constexpr (WithServer) {
            total_q[c] = sum;
            server[c] = who;
        }
    }
}

//! Combines gain maps into serving power, total power (and optionally its fixed-point sum and
//! the serving UAV) for cells [0, cells): per cell the maximum of eirp * g over the maps (the
//! first of equals wins) and the fixed-point sum of the gains; total_q and server are written
//! when server is not null. 8 cells at a time in vector
//! lanes; max and integer sums do not depend on the order, so every clone gives the numbers of
//! the scalar loop exactly.
template <bool WithServer>
[[gnu::always_inline]] inline void compose_pass(const float* const* gains,
                                                std::size_t maps,
                                                std::size_t cells,
                                                double eirp_mw,
                                                double* serving,
                                                double* total,
                                                std::int64_t* total_q,
                                                std::uint16_t* server) noexcept {
    using Powers = double __attribute__((vector_size(64)));
    using Sums = std::int64_t __attribute__((vector_size(64)));
    using Floats = float __attribute__((vector_size(32)));
    using Words = std::uint32_t __attribute__((vector_size(32)));
    using WordMask = std::int32_t __attribute__((vector_size(32)));
    WordMask out_of_range{};  // fixed_gain's range check, once per pass instead of once per gain
    std::size_t c = 0;
    for (; c + 8 <= cells; c += 8) {
        Powers best{};
        Sums sum{};
        Sums who{};
        if constexpr (WithServer) {
            for (std::size_t i = 0; i < maps; ++i) {
                Floats g;
                std::memcpy(&g, gains[i] + c, sizeof(g));
                const Powers gd = __builtin_convertvector(g, Powers);
                // Negative or >= 2^-12: as unsigned bits, at least those of 2^-12.
                out_of_range |= __builtin_bit_cast(Words, g) >= 0x39800000U;
                const Powers p = gd * eirp_mw;
                const Sums better = p > best;
                best = better ? p : best;
                who = (better & static_cast<std::int64_t>(i)) | (~better & who);
                sum += __builtin_convertvector(gd * fixed_gain_scale, Sums);
            }
        } else {
            // Without the serving UAV the loop can stay in single precision: the maximum of
            // eirp * g is eirp times the maximum of g (the product is monotone in g), and
            // g * 2^72 is exact in float (a power-of-two scaling within range), so both give
            // the numbers of the loop above with half its operations.
            Floats best_gain{};
            for (std::size_t i = 0; i < maps; ++i) {
                Floats g;
                std::memcpy(&g, gains[i] + c, sizeof(g));
                out_of_range |= __builtin_bit_cast(Words, g) >= 0x39800000U;
                best_gain = g > best_gain ? g : best_gain;
                sum += __builtin_convertvector(g * static_cast<float>(fixed_gain_scale), Sums);
            }
            best = __builtin_convertvector(best_gain, Powers) * eirp_mw;
        }
        const Powers t = eirp_mw * __builtin_convertvector(sum, Powers) / fixed_gain_scale;
        std::memcpy(serving + c, &best, sizeof(best));
        std::memcpy(total + c, &t, sizeof(t));
        if constexpr (WithServer) {
            std::memcpy(total_q + c, &sum, sizeof(sum));
            for (std::size_t j = 0; j < 8; ++j) {
                server[c + j] = static_cast<std::uint16_t>(who[j]);
            }
        }
    }
    for (std::size_t j = 0; j < 8; ++j) {
        WONDER_ASSERT(out_of_range[j] == 0, "A2G gain within the fixed-point range");
    }
    compose_scalar<WithServer>(gains, maps, c, cells, eirp_mw, serving, total, total_q, server);
}

// Clones of compose_pass: AVX-512 with DQ has the float/double <-> int64 conversions in vector
// form; AVX2 has its own clone below (compose_pass_narrow), older CPUs run the scalar loop.
[[gnu::target("avx512f,avx512dq")]] WONDER_NO_FP_CONTRACT inline void compose_pass_avx512(
    const float* const* gains,
    std::size_t maps,
    std::size_t cells,
    double eirp_mw,
    double* serving,
    double* total,
    std::int64_t* total_q,
    std::uint16_t* server) noexcept {
    if (server != nullptr) {
        compose_pass<true>(gains, maps, cells, eirp_mw, serving, total, total_q, server);
    } else {
        compose_pass<false>(gains, maps, cells, eirp_mw, serving, total, total_q, server);
    }
}
WONDER_NO_FP_CONTRACT inline void compose_pass_baseline(const float* const* gains,
                                                        std::size_t maps,
                                                        std::size_t cells,
                                                        double eirp_mw,
                                                        double* serving,
                                                        double* total,
                                                        std::int64_t* total_q,
                                                        std::uint16_t* server) noexcept {
    if (server != nullptr) {
        compose_scalar<true>(gains, maps, 0, cells, eirp_mw, serving, total, total_q, server);
    } else {
        compose_scalar<false>(gains, maps, 0, cells, eirp_mw, serving, total, total_q, server);
    }
}
using GainBits4 = std::uint64_t __attribute__((vector_size(32)));
using FixedSums4 = std::int64_t __attribute__((vector_size(32)));

//! Adds fixed_gain of 4 floats (given as their bits, widened) to `sum` with integer operations
//! only, for CPUs without a vector float -> int64 conversion: a normal float m 2^(e - 150) (m the
//! 24-bit significand, e the biased exponent) times 2^72 is m 2^(e - 78), so the truncated
//! product is m shifted left by e - 78 or right by 78 - e. Zeros and subnormals shift right by
//! at least 63, which gives 0, as the conversion does (their products are below 2^-54). (By
//! reference: vectors passed by value would change the calling convention between clones.)
[[gnu::always_inline]] inline void add_fixed_gains(const GainBits4& bits,
                                                   FixedSums4& sum) noexcept {
    using S = FixedSums4;
    const S e = __builtin_bit_cast(S, (bits >> 23U) & 0xFFU);
    const GainBits4 m = (bits & 0x7FFFFFU) | 0x800000U;
    const S up = e - 78;
    const S down = 78 - e;
    const GainBits4 left = m << __builtin_bit_cast(GainBits4, up > 0 ? up : S{});
    const GainBits4 right = m >> __builtin_bit_cast(GainBits4, down < 63 ? down : S{} + 63);
    sum += __builtin_bit_cast(S, up >= 0 ? left : right);
}

//! compose_pass on AVX2 at its native width: the maximum and the serving UAV in 8 float lanes,
//! the fixed-point sums in two vectors of 4 int64 (add_fixed_gains), and the int64 ->
//! double conversion of the total per cell. Same numbers as compose_pass.
template <bool WithServer>
[[gnu::always_inline]] inline void compose_pass_narrow(const float* const* gains,
                                                       std::size_t maps,
                                                       std::size_t cells,
                                                       double eirp_mw,
                                                       double* serving,
                                                       double* total,
                                                       std::int64_t* total_q,
                                                       std::uint16_t* server) noexcept {
    using Floats = float __attribute__((vector_size(32)));
    using Words = std::uint32_t __attribute__((vector_size(32)));
    using Ints = std::int32_t __attribute__((vector_size(32)));
    using HalfWords = std::uint32_t __attribute__((vector_size(16)));
    using Sums = FixedSums4;
    using HalfFloats = float __attribute__((vector_size(16)));
    using Powers = double __attribute__((vector_size(32)));
    Ints out_of_range{};
    std::size_t c = 0;
    for (; c + 8 <= cells; c += 8) {
        Floats best{};
        Ints who{};
        Sums sum_lo{};
        Sums sum_hi{};
        for (std::size_t i = 0; i < maps; ++i) {
            Floats g;
            std::memcpy(&g, gains[i] + c, sizeof(g));
            const Words bits = __builtin_bit_cast(Words, g);
            out_of_range |= bits >= 0x39800000U;  // negative or >= 2^-12
            const Ints better = g > best;
            best = better ? g : best;
            if constexpr (WithServer) {
                who = better ? Ints{} + static_cast<std::int32_t>(i) : who;
            }
            // The halves loaded again from memory (cheaper than extracting them from g).
            HalfWords lo;
            HalfWords hi;
            std::memcpy(&lo, gains[i] + c, sizeof(lo));
            std::memcpy(&hi, gains[i] + c + 4, sizeof(hi));
            add_fixed_gains(__builtin_convertvector(lo, GainBits4), sum_lo);
            add_fixed_gains(__builtin_convertvector(hi, GainBits4), sum_hi);
        }
        const HalfFloats best_lo{best[0], best[1], best[2], best[3]};
        const HalfFloats best_hi{best[4], best[5], best[6], best[7]};
        const Powers s_lo = __builtin_convertvector(best_lo, Powers) * eirp_mw;
        const Powers s_hi = __builtin_convertvector(best_hi, Powers) * eirp_mw;
        std::memcpy(serving + c, &s_lo, sizeof(s_lo));
        std::memcpy(serving + c + 4, &s_hi, sizeof(s_hi));
        for (std::size_t j = 0; j < 4; ++j) {
            total[c + j] = eirp_mw * static_cast<double>(sum_lo[j]) / fixed_gain_scale;
            total[c + 4 + j] = eirp_mw * static_cast<double>(sum_hi[j]) / fixed_gain_scale;
        }
        if constexpr (WithServer) {
            std::memcpy(total_q + c, &sum_lo, sizeof(sum_lo));
            std::memcpy(total_q + c + 4, &sum_hi, sizeof(sum_hi));
            for (std::size_t j = 0; j < 8; ++j) {
                server[c + j] = static_cast<std::uint16_t>(who[j]);
            }
        }
    }
    for (std::size_t j = 0; j < 8; ++j) {
        WONDER_ASSERT(out_of_range[j] == 0, "A2G gain within the fixed-point range");
    }
    compose_scalar<WithServer>(gains, maps, c, cells, eirp_mw, serving, total, total_q, server);
}

[[gnu::target("avx2")]] WONDER_NO_FP_CONTRACT inline void compose_pass_avx2(
    const float* const* gains,
    std::size_t maps,
    std::size_t cells,
    double eirp_mw,
    double* serving,
    double* total,
    std::int64_t* total_q,
    std::uint16_t* server) noexcept {
    if (server != nullptr) {
        compose_pass_narrow<true>(gains, maps, cells, eirp_mw, serving, total, total_q, server);
    } else {
        compose_pass_narrow<false>(gains, maps, cells, eirp_mw, serving, total, total_q, server);
    }
}

//! compose_pass for the CPU this runs on.
inline void compose_dispatch(std::span<const float* const> gains,
                             std::size_t cells,
                             double eirp_mw,
                             double* serving,
                             double* total,
                             std::int64_t* total_q,
                             std::uint16_t* server) noexcept {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq")) {
        compose_pass_avx512(gains.data(), gains.size(), cells, eirp_mw, serving, total, total_q,
                            server);
    } else if (__builtin_cpu_supports("avx2")) {
        compose_pass_avx2(gains.data(), gains.size(), cells, eirp_mw, serving, total, total_q,
                          server);
    } else {
        compose_pass_baseline(gains.data(), gains.size(), cells, eirp_mw, serving, total, total_q,
                              server);
    }
}

//! The block pass of RadioField::preview_replace_blocks for whole blocks of 8 cells
//! [0, 8 * full_blocks): lists the blocks where the moved UAV's new gains `fresh` or its current
//! gains gains[uav] are nonzero in `blocks` and returns their count; writes total and serving
//! power there. Where the moved UAV served a cell and now serves it more weakly, the block's
//! serving power is rescanned over every UAV, as preview_replace does cell by cell.
[[gnu::always_inline]] inline std::size_t preview_blocks_pass(const float* fresh,
                                                              const float* const* gains,
                                                              std::size_t maps,
                                                              const std::int64_t* total_q,
                                                              const double* serving_base,
                                                              const std::uint16_t* server,
                                                              std::size_t uav,
                                                              double eirp_mw,
                                                              std::size_t full_blocks,
                                                              double* serving,
                                                              double* total,
                                                              std::uint32_t* blocks) noexcept {
    using Powers = double __attribute__((vector_size(64)));
    using Sums = std::int64_t __attribute__((vector_size(64)));
    using Floats = float __attribute__((vector_size(32)));
    using Words = std::uint32_t __attribute__((vector_size(32)));
    const float* old = gains[uav];
    std::size_t listed = 0;
    for (std::size_t b = 0; b < full_blocks; ++b) {
        const std::size_t c = b * 8;
        Floats gf;
        Floats go;
        std::memcpy(&gf, fresh + c, sizeof(gf));
        std::memcpy(&go, old + c, sizeof(go));
        const Words any = __builtin_bit_cast(Words, gf) | __builtin_bit_cast(Words, go);
        std::uint32_t nonzero = 0;
        for (std::size_t j = 0; j < 8; ++j) {
            nonzero |= any[j];
        }
        if (nonzero == 0) {
            continue;  // both gains are +0 in every cell: the block keeps its power
        }
        blocks[listed++] = static_cast<std::uint32_t>(b);
        const Powers f = __builtin_convertvector(gf, Powers);
        const Powers o = __builtin_convertvector(go, Powers);
        Sums q;
        std::memcpy(&q, total_q + c, sizeof(q));
        q += __builtin_convertvector(f * fixed_gain_scale, Sums) -
             __builtin_convertvector(o * fixed_gain_scale, Sums);
        const Powers t = eirp_mw * __builtin_convertvector(q, Powers) / fixed_gain_scale;
        std::memcpy(total + c, &t, sizeof(t));
        Powers base;
        std::memcpy(&base, serving_base + c, sizeof(base));
        const Powers p = eirp_mw * f;
        const Sums stronger = p > base;
        Powers out = stronger ? p : base;
        Sums served{};
        for (std::size_t j = 0; j < 8; ++j) {
            served[j] = server[c + j] == uav ? -1 : 0;
        }
        const Sums rescan = served & ~stronger;
        std::int64_t any_rescan = 0;
        for (std::size_t j = 0; j < 8; ++j) {
            any_rescan |= rescan[j];
        }
        if (any_rescan != 0) {
            Powers best{};
            for (std::size_t i = 0; i < maps; ++i) {
                Powers qi = p;
                if (i != uav) {
                    Floats g;
                    std::memcpy(&g, gains[i] + c, sizeof(g));
                    qi = eirp_mw * __builtin_convertvector(g, Powers);
                }
                best = qi > best ? qi : best;
            }
            out = rescan ? best : out;
        }
        std::memcpy(serving + c, &out, sizeof(out));
    }
    return listed;
}

[[gnu::target("avx512f,avx512dq")]] WONDER_NO_FP_CONTRACT inline std::size_t preview_blocks_avx512(
    const float* fresh,
    const float* const* gains,
    std::size_t maps,
    const std::int64_t* total_q,
    const double* serving_base,
    const std::uint16_t* server,
    std::size_t uav,
    double eirp_mw,
    std::size_t full_blocks,
    double* serving,
    double* total,
    std::uint32_t* blocks) noexcept {
    return preview_blocks_pass(fresh, gains, maps, total_q, serving_base, server, uav, eirp_mw,
                               full_blocks, serving, total, blocks);
}

}  // namespace detail

//! The swarm's received power field over the service cells (`eq:ground_service_metrics`):
//! per cell the serving (strongest) UAV, its power P_{i*}(x) and the total power of all UAVs,
//! in mW. Interference is total - serving. Supports full recomputation (assign) and the
//! incremental "one UAV moved" update (replace); both give bit-identical fields (the serving
//! power is a max, the total a fixed-point sum, see detail::fixed_gain).
class RadioField {
public:
    //! Cells per block of preview_replace_blocks (IncrementalMetrics::block must match).
    static constexpr std::size_t preview_block = 8;

    RadioField() = default;
    //! An empty field over `cells` service cells with RS EIRP eirp_mw per UAV.
    RadioField(std::size_t cells, double eirp_mw) : eirp_mw_(eirp_mw) {
        serving_.assign(cells, 0.0);
        total_.assign(cells, 0.0);
        total_q_.assign(cells, 0);
        server_.assign(cells, 0);
    }

    //! Full recomputation from every UAV's gain map (UAV i = maps[i]).
    void assign(std::vector<std::shared_ptr<const GainMap>> maps) {
        for (const auto& m : maps) {
            WONDER_ASSERT(m && m->gain.size() == serving_.size(), "gain map over these cells");
        }
        maps_ = std::move(maps);
        std::vector<const float*> gains;
        gains.reserve(maps_.size());
        for (const auto& m : maps_) {
            gains.push_back(m->gain.data());
        }
        detail::compose_dispatch(gains, serving_.size(), eirp_mw_, serving_.data(), total_.data(),
                                 total_q_.data(), server_.data());
    }

    //! Incremental update: UAV `uav` now has gain map `map`; O(cells), plus an O(N) rescan of
    //! the cells it served and no longer serves as strongly.
    void replace(std::size_t uav, std::shared_ptr<const GainMap> map) {
        WONDER_ASSERT(uav < maps_.size(), "UAV index within the field");
        WONDER_ASSERT(map && map->gain.size() == serving_.size(), "gain map over these cells");
        const auto old = std::exchange(maps_[uav], std::move(map));
        const auto& fresh = *maps_[uav];
        for (std::size_t c = 0; c < serving_.size(); ++c) {
            total_q_[c] += detail::fixed_gain(fresh.gain[c]) - detail::fixed_gain(old->gain[c]);
            total_[c] = to_mw(total_q_[c]);
            update_server(c, uav, eirp_mw_ * static_cast<double>(fresh.gain[c]));
        }
    }

    //! Writes the field that replace(uav, map) would give into (serving, total) without
    //! changing this field: the evaluator's path for "base plan with one UAV moved".
    void preview_replace(std::size_t uav,
                         const GainMap& map,
                         std::vector<double>& serving,
                         std::vector<double>& total) const {
        WONDER_ASSERT(uav < maps_.size(), "UAV index within the field");
        WONDER_ASSERT(map.gain.size() == serving_.size(), "gain map over these cells");
        serving.resize(serving_.size());
        total.resize(total_.size());
        const auto& old = *maps_[uav];
        for (std::size_t c = 0; c < serving_.size(); ++c) {
            total[c] = to_mw(total_q_[c] + detail::fixed_gain(map.gain[c]) -
                             detail::fixed_gain(old.gain[c]));
            serving[c] = preview_serving(c, uav, eirp_mw_ * static_cast<double>(map.gain[c]));
        }
    }

    //! preview_replace restricted to where it can differ from this field: lists in `blocks`
    //! (ascending) the blocks of 8 cells (cell c in block c / 8) where UAV uav's current map or
    //! `map` is nonzero, and writes the previewed serving and total power of those blocks only;
    //! other entries of serving and total are left as they are. Same numbers as
    //! preview_replace where written. With IncrementalMetrics this is the one-UAV-moved path.
    void preview_replace_blocks(std::size_t uav,
                                const GainMap& map,
                                std::vector<double>& serving,
                                std::vector<double>& total,
                                std::vector<std::uint32_t>& blocks) const {
        WONDER_ASSERT(uav < maps_.size(), "UAV index within the field");
        WONDER_ASSERT(map.gain.size() == serving_.size(), "gain map over these cells");
        constexpr std::size_t block = preview_block;
        const std::size_t n = serving_.size();
        serving.resize(n);
        total.resize(n);
        blocks.clear();
        const float* fresh = map.gain.data();
        const float* old = maps_[uav]->gain.data();
        std::size_t c0 = 0;
        __builtin_cpu_init();
        if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq")) {
            std::array<const float*, 64> small{};
            std::vector<const float*> large;
            const float* const* gains = small.data();
            if (maps_.size() <= small.size()) {
                for (std::size_t i = 0; i < maps_.size(); ++i) {
                    small[i] = maps_[i]->gain.data();
                }
            } else {
                for (const auto& m : maps_) {
                    large.push_back(m->gain.data());
                }
                gains = large.data();
            }
            const std::size_t full = n / block;
            blocks.resize(full + 1);
            blocks.resize(detail::preview_blocks_avx512(
                fresh, gains, maps_.size(), total_q_.data(), serving_.data(), server_.data(), uav,
                eirp_mw_, full, serving.data(), total.data(), blocks.data()));
            c0 = full * block;
        }
        for (; c0 < n; c0 += block) {
            const std::size_t end = std::min(n, c0 + block);
            std::uint32_t any = 0;
            for (std::size_t c = c0; c < end; ++c) {
                any |=
                    std::bit_cast<std::uint32_t>(fresh[c]) | std::bit_cast<std::uint32_t>(old[c]);
            }
            if (any == 0) {
                continue;  // both gains are +0 in every cell: the block keeps its power
            }
            blocks.push_back(static_cast<std::uint32_t>(c0 / block));
            for (std::size_t c = c0; c < end; ++c) {
                total[c] =
                    to_mw(total_q_[c] + detail::fixed_gain(fresh[c]) - detail::fixed_gain(old[c]));
                serving[c] = preview_serving(c, uav, eirp_mw_ * static_cast<double>(fresh[c]));
            }
        }
    }

    //! Full recomputation into (serving, total) from any set of maps, without a RadioField:
    //! the evaluator's path for plans that move several UAVs. Same numbers as assign().
    static void compose(std::span<const GainMap* const> maps,
                        double eirp_mw,
                        std::vector<double>& serving,
                        std::vector<double>& total) {
        const std::size_t cells = maps.empty() ? serving.size() : maps.front()->gain.size();
        serving.resize(cells);
        total.resize(cells);
        // At most a few dozen maps: a small vector of pointers, not worth a scratch argument.
        std::vector<const float*> gains;
        gains.reserve(maps.size());
        for (const GainMap* m : maps) {
            WONDER_ASSERT(m->gain.size() == cells, "gain maps over the same cells");
            gains.push_back(m->gain.data());
        }
        detail::compose_dispatch(gains, cells, eirp_mw, serving.data(), total.data(), nullptr,
                                 nullptr);
    }

    //! Number of service cells.
    [[nodiscard]] std::size_t size() const noexcept { return serving_.size(); }
    //! Number of UAVs.
    [[nodiscard]] std::size_t uav_count() const noexcept { return maps_.size(); }
    //! Serving power P_{i*}(x) per cell, mW.
    [[nodiscard]] std::span<const double> serving() const noexcept { return serving_; }
    //! Total received power per cell, mW (serving + interference).
    [[nodiscard]] std::span<const double> total() const noexcept { return total_; }
    //! Serving UAV per cell (lowest index among equals; 0 where no UAV reaches the cell).
    [[nodiscard]] std::span<const std::uint16_t> server() const noexcept { return server_; }
    //! UAV i's gain map.
    [[nodiscard]] const GainMap& map(std::size_t i) const noexcept { return *maps_[i]; }

private:
    [[nodiscard]] double to_mw(std::int64_t q) const noexcept {
        return eirp_mw_ * static_cast<double>(q) / detail::fixed_gain_scale;
    }

    //! Serving power of cell c when UAV uav's power there becomes p.
    [[nodiscard]] double preview_serving(std::size_t c, std::size_t uav, double p) const noexcept {
        if (server_[c] != uav) {
            return std::max(serving_[c], p);
        }
        if (p > serving_[c]) {
            return p;
        }
        double best = 0.0;
        for (std::size_t i = 0; i < maps_.size(); ++i) {
            const double q = i == uav ? p : eirp_mw_ * static_cast<double>(maps_[i]->gain[c]);
            best = std::max(best, q);
        }
        return best;
    }

    void update_server(std::size_t c, std::size_t uav, double p) {
        if (server_[c] == uav) {
            if (p > serving_[c]) {
                serving_[c] = p;
                return;
            }
            double best = 0.0;
            std::uint16_t who = 0;
            for (std::size_t i = 0; i < maps_.size(); ++i) {
                const double q = eirp_mw_ * static_cast<double>(maps_[i]->gain[c]);
                if (q > best) {
                    best = q;
                    who = static_cast<std::uint16_t>(i);
                }
            }
            serving_[c] = best;
            server_[c] = who;
        } else if (p > serving_[c] || (p == serving_[c] && p > 0.0 && uav < server_[c])) {
            serving_[c] = p;
            server_[c] = static_cast<std::uint16_t>(uav);
        }
    }

    double eirp_mw_ = 0.0;
    std::vector<std::shared_ptr<const GainMap>> maps_;
    std::vector<double> serving_;
    std::vector<double> total_;
    std::vector<std::int64_t> total_q_;
    std::vector<std::uint16_t> server_;
};

}  // namespace wonder::physics

WONDER_EXACT_FP_END

#endif  // WONDER_PHYSICS_A2G_FIELD_HPP
