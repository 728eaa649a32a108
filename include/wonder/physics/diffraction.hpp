//! @file diffraction.hpp
//! @brief Diffraction over building edges in the vertical plane of a path, after ITU-R P.526:
//! the single knife-edge loss J(nu), the Deygout construction for up to three edges with its
//! empirical correction, and the edge profile of a path read from the grid's roof raster. The
//! gain maps add the diffracted path to a cell whose direct path is blocked
//! (`eq:ground_service_metrics`, G^{A2G}; docs/radio-physics.md).
//!
//! Geometry. A path runs in the vertical plane through its two ends; a point of that plane is
//! (s, z): s the horizontal distance from the first end, z the height. An edge at height h above
//! the straight line between two ends (negative below) has nu = h sqrt((2 / lambda)(1/d1 +
//! 1/d2)) (P.526 eq. 26). P.526 measures h vertically and d1, d2 horizontally, which assumes a
//! nearly horizontal path; air-to-ground paths climb steeply, so here h is the distance of the
//! edge from the line measured perpendicular to it and d1, d2 are the distances from the two
//! ends to the foot of that perpendicular (rotation-invariant; the same numbers as P.526's for a
//! level path).
//!
//! Deygout (P.526, method for a general path limited to three edges): the principal edge p is
//! the point of largest nu between the ends, L_p = J(nu_p); the sub-paths end-to-p and p-to-end
//! each contribute their own largest-nu point, L_t and L_r; the excess loss is
//! L = L_p + T (L_t + L_r + C), T = 1 - exp(-L_p / 6), C = 10 + 0.04 D (D the path length in
//! km), and L = 0 when nu_p <= -0.78. T makes the correction vanish with the principal loss, so
//! L is continuous in every edge height. With the correction switched off L = L_p + L_t + L_r,
//! Deygout's original construction; with one edge allowed, L = J(nu_p).
#ifndef WONDER_PHYSICS_DIFFRACTION_HPP
#define WONDER_PHYSICS_DIFFRACTION_HPP

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <vector>

#include <wonder/physics/scene.hpp>

namespace wonder::physics {

//! Knife-edge diffraction loss J(nu) in dB (P.526 eq. 31): 6.9 + 20 log10(sqrt((nu - 0.1)^2 +
//! 1) + nu - 0.1) for nu > -0.78, and 0 below, where the approximation meets 0 dB.
[[nodiscard]] inline double knife_edge_loss_db(double nu) noexcept {
    if (!(nu > -0.78)) {
        return 0.0;
    }
    const double v = nu - 0.1;
    return 6.9 + 20.0 * std::log10(std::sqrt(v * v + 1.0) + v);
}

//! A point of a path's vertical plane: horizontal distance s from the first end, height z.
struct PlanePoint {
    double s = 0.0;
    double z = 0.0;
};

//! The Fresnel-Kirchhoff parameter nu of `edge` for the path a -> b (file comment: h
//! perpendicular to the line, d1 and d2 along it). Edges beyond either end along the line get
//! -infinity: they cannot obstruct.
[[nodiscard]] inline double fresnel_nu(PlanePoint a,
                                       PlanePoint b,
                                       PlanePoint edge,
                                       double wavelength_m) noexcept {
    const double ds = b.s - a.s;
    const double dz = b.z - a.z;
    const double length = std::sqrt(ds * ds + dz * dz);
    if (!(length > 0.0)) {
        return -std::numeric_limits<double>::infinity();
    }
    const double es = edge.s - a.s;
    const double ez = edge.z - a.z;
    const double along = (es * ds + ez * dz) / length;   // foot of the perpendicular
    const double height = (ds * ez - dz * es) / length;  // > 0: above the line
    const double d1 = along;
    const double d2 = length - along;
    if (!(d1 > 0.0) || !(d2 > 0.0)) {
        return -std::numeric_limits<double>::infinity();
    }
    return height * std::sqrt((2.0 / wavelength_m) * (1.0 / d1 + 1.0 / d2));
}

//! Knobs of the Deygout construction.
struct DeygoutParams {
    int max_edges = 3;       //!< 1 (principal edge only), 2 (and the stronger secondary) or 3
    bool correction = true;  //!< P.526's T and C terms (file comment)
    //! Principal edge of a path known to be blocked: nu is at least this (0: the geometric
    //! shadow boundary, J = 6.03 dB), so a blocked path never gets less than that loss when
    //! the edge profile misses the obstacle (a corner clipped between raster cells).
    double min_principal_nu = -std::numeric_limits<double>::infinity();
};

//! Result of a diffraction loss evaluation.
struct DiffractionLoss {
    double loss_db = 0.0;  //!< excess loss over free space along the direct distance
    int edges = 0;         //!< edges with nu > -0.78 that contributed
};

namespace detail {

//! Index of the point of largest nu strictly inside (a, b) in `edges`, or npos.
inline std::size_t principal_edge(std::span<const PlanePoint> edges,
                                  PlanePoint a,
                                  PlanePoint b,
                                  double wavelength_m,
                                  double& nu_out) noexcept {
    std::size_t best = static_cast<std::size_t>(-1);
    double best_nu = -std::numeric_limits<double>::infinity();
    const double lo = std::min(a.s, b.s);
    const double hi = std::max(a.s, b.s);
    for (std::size_t i = 0; i < edges.size(); ++i) {
        if (!(edges[i].s > lo && edges[i].s < hi)) {
            continue;
        }
        const double nu = fresnel_nu(a, b, edges[i], wavelength_m);
        if (nu > best_nu) {
            best_nu = nu;
            best = i;
        }
    }
    nu_out = best_nu;
    return best;
}

}  // namespace detail

//! Excess diffraction loss of the path a -> b over the candidate edges `edges` (any order), by
//! the Deygout construction of the file comment. `path_length_m` is D for the correction.
[[nodiscard]] inline DiffractionLoss deygout_loss(std::span<const PlanePoint> edges,
                                                  PlanePoint a,
                                                  PlanePoint b,
                                                  double wavelength_m,
                                                  const DeygoutParams& params = {}) noexcept {
    DiffractionLoss out;
    double nu_p = -std::numeric_limits<double>::infinity();
    const std::size_t p = detail::principal_edge(edges, a, b, wavelength_m, nu_p);
    nu_p = std::max(nu_p, params.min_principal_nu);
    if (!(nu_p > -0.78)) {
        return out;
    }
    const double l_p = knife_edge_loss_db(nu_p);
    out.edges = 1;
    double l_t = 0.0;
    double l_r = 0.0;
    if (params.max_edges > 1 && p != static_cast<std::size_t>(-1)) {
        double nu_t = -std::numeric_limits<double>::infinity();
        double nu_r = -std::numeric_limits<double>::infinity();
        (void)detail::principal_edge(edges, a, edges[p], wavelength_m, nu_t);
        (void)detail::principal_edge(edges, edges[p], b, wavelength_m, nu_r);
        l_t = knife_edge_loss_db(nu_t);
        l_r = knife_edge_loss_db(nu_r);
        if (params.max_edges == 2) {
            // Only the stronger secondary edge is kept.
            (l_t >= l_r ? l_r : l_t) = 0.0;
        }
        out.edges += (l_t > 0.0 ? 1 : 0) + (l_r > 0.0 ? 1 : 0);
    }
    if (params.correction) {
        const double d_km = std::hypot(b.s - a.s, b.z - a.z) / 1000.0;
        const double t = 1.0 - std::exp(-l_p / 6.0);
        out.loss_db = l_p + t * (l_t + l_r + 10.0 + 0.04 * d_km);
    } else {
        out.loss_db = l_p + l_t + l_r;
    }
    return out;
}

//! The rooftop edges of every path from one transmitter, read from the grid's roof raster
//! (ServiceGrid::roof_height) along radials.
//!
//! The candidate edges of a path are every step of the roof height along its horizontal line,
//! at the grid line where it happens, with the height of the higher side (ground_z + roof). A
//! flat roof thus gives its two edges and no points in between, so one building is at most two
//! knife edges. All paths of a gain map end at the same transmitter, so the raster is walked
//! once per map, along radials from the transmitter spaced at most half a cell apart where
//! they leave the grid (Amanatides-Woo traversal), and a receiver's path takes the steps of
//! the radial nearest to it, placed where its own line crosses the same grid lines. That is
//! exactly the walk along the receiver's own line wherever the two lines cross the same cells;
//! they differ only where a grid vertex lies between them (a building corner within a quarter
//! cell of the path). An edge more than `clearance` below the path cannot reach nu > -0.78 on
//! it or on any sub-path towards an edge above it (which runs higher still) and is not listed.
class RadialProfile {
public:
    RadialProfile() = default;

    //! The radials of transmitter (tx_x, tx_y) over `grid` (which must outlive this), the ground
    //! at ground_z; built in parallel with `run(count, body)` (a parallel_for; body(i) writes
    //! only radial i's part).
    template <class ParallelFor>
    void build(
        const ServiceGrid& grid, double ground_z, double tx_x, double tx_y, ParallelFor&& run) {
        grid_ = &grid;
        ground_z_ = ground_z;
        tx_x_ = tx_x;
        tx_y_ = tx_y;
        radials_ = 0;
        if (grid.roof_height.size() != grid.cell_count() || grid.cell_count() == 0 ||
            !std::isfinite(tx_x) || !std::isfinite(tx_y)) {
            return;
        }
        // The farthest grid corner sets the count: half a cell apart there.
        double reach = 0.0;
        for (const double cx : {grid.origin_x, grid.origin_x + grid.width()}) {
            for (const double cy : {grid.origin_y, grid.origin_y + grid.depth()}) {
                reach = std::max(reach, std::hypot(cx - tx_x, cy - tx_y));
            }
        }
        radials_ = std::max<std::size_t>(
            64, static_cast<std::size_t>(
                    std::ceil(2.0 * std::numbers::pi * reach / (0.5 * grid.cell))));
        per_radial_.assign(radials_, {});
        run(radials_, [this](std::size_t b) { walk(b, per_radial_[b]); });
        start_.assign(radials_ + 1, 0);
        for (std::size_t b = 0; b < radials_; ++b) {
            start_[b + 1] = start_[b] + static_cast<std::uint32_t>(per_radial_[b].size());
        }
        steps_.resize(start_.back());
        for (std::size_t b = 0; b < radials_; ++b) {
            std::copy(per_radial_[b].begin(), per_radial_[b].end(), steps_.begin() + start_[b]);
        }
    }

    //! The candidate edges (s from the receiver, height) of the path from the receiver (x, y,
    //! z) to the transmitter at height tx_z that lie less than `clearance` metres below it;
    //! `out` is cleared first.
    void edges(double x,
               double y,
               double z,
               double tx_z,
               double clearance,
               std::vector<PlanePoint>& out) const {
        out.clear();
        if (radials_ == 0) {
            return;
        }
        const double dx = x - tx_x_;
        const double dy = y - tx_y_;
        const double reach = std::hypot(dx, dy);
        if (!(reach > 0.0)) {
            return;
        }
        double angle = std::atan2(dy, dx);
        if (angle < 0.0) {
            angle += 2.0 * std::numbers::pi;
        }
        const auto b = static_cast<std::size_t>(std::lround(angle / (2.0 * std::numbers::pi) *
                                                            static_cast<double>(radials_))) %
                       radials_;
        const double ux = dx / reach;
        const double uy = dy / reach;
        const double rise = (tx_z - z) / reach;  // height gained per metre towards the UAV
        const ServiceGrid& g = *grid_;
        for (std::uint32_t k = start_[b]; k < start_[b + 1]; ++k) {
            const Step& step = steps_[k];
            if (!(step.r < reach)) {
                break;  // radials list their steps outwards
            }
            // Where this path crosses the step's grid line.
            const double u = step.vertical ? ux : uy;
            if (std::abs(u) < 1e-12) {
                continue;
            }
            const double line = step.vertical
                                    ? g.origin_x + static_cast<double>(step.line) * g.cell - tx_x_
                                    : g.origin_y + static_cast<double>(step.line) * g.cell - tx_y_;
            const double r = line / u;
            if (!(r > 0.0 && r < reach)) {
                continue;
            }
            const double s = reach - r;
            const double top = static_cast<double>(step.z);
            if (top > z + rise * s - clearance) {
                out.push_back({s, top});
            }
        }
    }

    //! Number of radials of the last build.
    [[nodiscard]] std::size_t radials() const noexcept { return radials_; }

private:
    // A step of the roof height on a radial: at distance r from the transmitter, on the grid
    // line x = origin_x + line * cell (vertical) or y = origin_y + line * cell, height z.
    struct Step {
        float r = 0.0F;
        float z = 0.0F;
        std::uint32_t line = 0;
        bool vertical = false;
    };

    void walk(std::size_t b, std::vector<Step>& out) const {
        const ServiceGrid& g = *grid_;
        const double angle =
            2.0 * std::numbers::pi * static_cast<double>(b) / static_cast<double>(radials_);
        const double ux = std::cos(angle);
        const double uy = std::sin(angle);
        constexpr double inf = std::numeric_limits<double>::infinity();
        const auto nx = static_cast<std::ptrdiff_t>(g.nx);
        const auto ny = static_cast<std::ptrdiff_t>(g.ny);
        // In cell units; a transmitter outside the grid starts where the radial enters it.
        double fx = (tx_x_ - g.origin_x) / g.cell;
        double fy = (tx_y_ - g.origin_y) / g.cell;
        double start = 0.0;  // metres from the transmitter to the first cell
        if (!(fx >= 0.0 && fy >= 0.0 && fx < static_cast<double>(g.nx) &&
              fy < static_cast<double>(g.ny))) {
            double lo = 0.0;
            double hi = inf;
            const auto slab = [&](double f, double u, double size) {
                if (std::abs(u) < 1e-15) {
                    return f >= 0.0 && f < size;
                }
                double a = (0.0 - f) / u;
                double c = (size - f) / u;
                if (a > c) {
                    std::swap(a, c);
                }
                lo = std::max(lo, a);
                hi = std::min(hi, c);
                return lo < hi;
            };
            if (!slab(fx, ux, static_cast<double>(g.nx)) ||
                !slab(fy, uy, static_cast<double>(g.ny))) {
                return;
            }
            const double t = lo + 1e-9 * (1.0 + lo);
            fx += ux * t;
            fy += uy * t;
            start = t * g.cell;
        }
        auto ix = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(fx), 0, nx - 1);
        auto iy = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(fy), 0, ny - 1);
        const std::ptrdiff_t step_x = ux > 0.0 ? 1 : -1;
        const std::ptrdiff_t step_y = uy > 0.0 ? 1 : -1;
        const double delta_x = std::abs(ux) > 1e-15 ? g.cell / std::abs(ux) : inf;
        const double delta_y = std::abs(uy) > 1e-15 ? g.cell / std::abs(uy) : inf;
        double next_x =
            std::abs(ux) > 1e-15
                ? start + ((static_cast<double>(ix) + (ux > 0.0 ? 1.0 : 0.0)) - fx) * g.cell / ux
                : inf;
        double next_y =
            std::abs(uy) > 1e-15
                ? start + ((static_cast<double>(iy) + (uy > 0.0 ? 1.0 : 0.0)) - fy) * g.cell / uy
                : inf;
        float current = g.roof_height[static_cast<std::size_t>(iy * nx + ix)];
        for (;;) {
            const bool vertical = next_x < next_y;
            const double r = vertical ? next_x : next_y;
            std::uint32_t line = 0;
            if (vertical) {
                ix += step_x;
                next_x += delta_x;
                line = static_cast<std::uint32_t>(step_x > 0 ? ix : ix + 1);
            } else {
                iy += step_y;
                next_y += delta_y;
                line = static_cast<std::uint32_t>(step_y > 0 ? iy : iy + 1);
            }
            if (ix < 0 || iy < 0 || ix >= nx || iy >= ny) {
                return;
            }
            const float roof = g.roof_height[static_cast<std::size_t>(iy * nx + ix)];
            if (roof != current) {
                out.push_back({static_cast<float>(r),
                               static_cast<float>(ground_z_ + std::max(roof, current)), line,
                               vertical});
                current = roof;
            }
        }
    }

    const ServiceGrid* grid_ = nullptr;
    double ground_z_ = 0.0;
    double tx_x_ = 0.0;
    double tx_y_ = 0.0;
    std::size_t radials_ = 0;
    std::vector<std::vector<Step>> per_radial_;
    std::vector<std::uint32_t> start_;
    std::vector<Step> steps_;
};

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_DIFFRACTION_HPP
