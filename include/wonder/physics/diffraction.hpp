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

//! The rooftop edges of paths over a grid's roof raster (ServiceGrid::roof_height), with a
//! pyramid of block maxima that lets a walk skip the stretches where a path runs clear above
//! every roof.
//!
//! The candidate edges of a path are every step of the roof height along its horizontal line,
//! at the cell boundary where it happens, with the height of the higher side (ground_z + roof).
//! A flat roof thus gives its two edges and no points in between, so one building is at most
//! two knife edges. Cells are visited in order from the path's first end (Amanatides-Woo
//! traversal), crossing runs of one roof height in jumps as long as the distance to the
//! nearest cell of another height allows. An edge more than `clearance` below the path cannot reach
//! nu > -0.78 on the path or on any sub-path towards an edge above it (which runs higher still), so
//! it is not listed; and a block of 4, 16 or 64 cells a side whose tallest roof lies that far below
//! the path from where the path is to where it leaves the block is crossed in one step. The walk
//! resumes beyond it with the roof of the block's last cell on the line, so the list is exactly
//! the one a walk through every cell gives.
class RoofProfile {
public:
    RoofProfile() = default;
    //! Indexes `grid`'s roof raster (which must outlive this) over a ground at ground_z.
    RoofProfile(const ServiceGrid& grid, double ground_z) : grid_(&grid), ground_z_(ground_z) {
        if (grid.roof_height.size() != grid.cell_count() || grid.cell_count() == 0) {
            grid_ = nullptr;
            return;
        }
        // Chessboard distance (in cells, capped) from every cell to the nearest cell of another
        // roof height or off the grid: two chamfer passes from the cells that border one.
        const std::size_t nx = grid.nx;
        const std::size_t ny = grid.ny;
        constexpr std::uint8_t far = 255;
        same_.assign(nx * ny, far);
        const auto roof = [&](std::size_t ix, std::size_t iy) {
            return grid.roof_height[iy * nx + ix];
        };
        for (std::size_t iy = 0; iy < ny; ++iy) {
            for (std::size_t ix = 0; ix < nx; ++ix) {
                bool border = ix == 0 || iy == 0 || ix + 1 == nx || iy + 1 == ny;
                for (std::size_t jy = iy == 0 ? 0 : iy - 1; !border && jy <= iy + 1 && jy < ny;
                     ++jy) {
                    for (std::size_t jx = ix == 0 ? 0 : ix - 1; jx <= ix + 1 && jx < nx; ++jx) {
                        border = border || roof(jx, jy) != roof(ix, iy);
                    }
                }
                if (border) {
                    same_[iy * nx + ix] = 1;
                }
            }
        }
        const auto relax = [&](std::size_t i, std::size_t j) {
            same_[i] = std::min<std::uint8_t>(
                same_[i], static_cast<std::uint8_t>(std::min<int>(same_[j] + 1, far)));
        };
        for (std::size_t iy = 0; iy < ny; ++iy) {
            for (std::size_t ix = 0; ix < nx; ++ix) {
                const std::size_t i = iy * nx + ix;
                if (ix > 0) {
                    relax(i, i - 1);
                }
                if (iy > 0) {
                    relax(i, i - nx);
                    if (ix > 0) {
                        relax(i, i - nx - 1);
                    }
                    if (ix + 1 < nx) {
                        relax(i, i - nx + 1);
                    }
                }
            }
        }
        for (std::size_t iy = ny; iy-- > 0;) {
            for (std::size_t ix = nx; ix-- > 0;) {
                const std::size_t i = iy * nx + ix;
                if (ix + 1 < nx) {
                    relax(i, i + 1);
                }
                if (iy + 1 < ny) {
                    relax(i, i + nx);
                    if (ix + 1 < nx) {
                        relax(i, i + nx + 1);
                    }
                    if (ix > 0) {
                        relax(i, i + nx - 1);
                    }
                }
            }
        }
        for (std::size_t level = 0; level < levels; ++level) {
            const std::size_t size = std::size_t{4} << (2 * level);  // 4, 16, 64 cells
            Level& l = level_[level];
            l.size = size;
            l.nx = (grid.nx + size - 1) / size;
            l.ny = (grid.ny + size - 1) / size;
            l.top.assign(l.nx * l.ny, 0.0F);
            for (std::size_t iy = 0; iy < grid.ny; ++iy) {
                for (std::size_t ix = 0; ix < grid.nx; ++ix) {
                    float& t = l.top[(iy / size) * l.nx + ix / size];
                    t = std::max(t, grid.roof_height[iy * grid.nx + ix]);
                }
            }
        }
    }

    //! The candidate edges (s from (x0, y0), height) of the path from (x0, y0, z0) to (x1, y1,
    //! z1) that lie less than `clearance` metres below it; `out` is cleared first. Nothing when
    //! the first end is outside the grid.
    void edges(double x0,
               double y0,
               double z0,
               double x1,
               double y1,
               double z1,
               double clearance,
               std::vector<PlanePoint>& out) const {
        out.clear();
        if (grid_ == nullptr) {
            return;
        }
        const ServiceGrid& g = *grid_;
        const double dx = x1 - x0;
        const double dy = y1 - y0;
        const double length = std::hypot(dx, dy);
        const double fx = (x0 - g.origin_x) / g.cell;
        const double fy = (y0 - g.origin_y) / g.cell;
        const double nxd = static_cast<double>(g.nx);
        const double nyd = static_cast<double>(g.ny);
        if (!(length > 0.0) || !(fx >= 0.0 && fy >= 0.0 && fx < nxd && fy < nyd)) {
            return;
        }
        // Everything below in cell units: position fx + vx * s, fy + vy * s for s in metres.
        const double vx = dx / length / g.cell;
        const double vy = dy / length / g.cell;
        const double rise = (z1 - z0) / length;
        constexpr double inf = std::numeric_limits<double>::infinity();
        const double inv_x = vx != 0.0 ? 1.0 / vx : inf;
        const double inv_y = vy != 0.0 ? 1.0 / vy : inf;
        const auto line = [&](double s) {
            return z0 + rise * s;
        };
        // Distance along the line from s to where it leaves the square of 2^shift cells holding
        // cell (ix, iy).
        const auto exit = [&](double s, std::ptrdiff_t ix, std::ptrdiff_t iy, std::size_t shift) {
            const auto bx = static_cast<double>(((ix >> shift) + (vx > 0.0 ? 1 : 0)) << shift);
            const auto by = static_cast<double>(((iy >> shift) + (vy > 0.0 ? 1 : 0)) << shift);
            const double px = fx + vx * s;
            const double py = fy + vy * s;
            const double tx = vx != 0.0 ? (bx - px) * inv_x : inf;
            const double ty = vy != 0.0 ? (by - py) * inv_y : inf;
            return s + std::max(0.0, std::min(tx, ty));
        };
        const auto cell_at = [&](double s, std::ptrdiff_t& ix, std::ptrdiff_t& iy) {
            const double px = fx + vx * s;
            const double py = fy + vy * s;
            if (!(px >= 0.0 && py >= 0.0 && px < nxd && py < nyd)) {
                return false;
            }
            ix = static_cast<std::ptrdiff_t>(px);
            iy = static_cast<std::ptrdiff_t>(py);
            return true;
        };
        const auto roof_at = [&](std::ptrdiff_t ix, std::ptrdiff_t iy) {
            return static_cast<double>(
                g.roof_height[static_cast<std::size_t>(iy) * g.nx + static_cast<std::size_t>(ix)]);
        };
        std::ptrdiff_t ix = 0;
        std::ptrdiff_t iy = 0;
        (void)cell_at(0.0, ix, iy);
        double current = roof_at(ix, iy);
        double s = 0.0;
        // Each pass moves at least this far, so rounding at a boundary cannot stall the walk.
        const double min_step = 1e-7 * (1.0 + length);
        // Per level, the distance up to which the block last found not clear lasts: it is not
        // tested again before the walk leaves it (a later test could pass as the path rises;
        // skipping it costs time, never an edge).
        std::array<double, levels> busy{};
        busy.fill(-1.0);
        while (s < length) {
            // Cross the largest clear block holding the current cell, if there is one.
            double next = -1.0;
            for (std::size_t level = levels; level-- > 0;) {
                if (s < busy[level]) {
                    continue;
                }
                const Level& l = level_[level];
                const std::size_t shift = 2 * (level + 1);
                const double top =
                    ground_z_ + l.top[(static_cast<std::size_t>(iy) >> shift) * l.nx +
                                      (static_cast<std::size_t>(ix) >> shift)];
                const double leave = std::min(exit(s, ix, iy, shift), length);
                if (std::min(line(s), line(leave)) - top > clearance) {
                    next = leave;
                    break;
                }
                busy[level] = leave;
            }
            if (next < 0.0) {
                const std::uint8_t same =
                    same_[static_cast<std::size_t>(iy) * g.nx + static_cast<std::size_t>(ix)];
                if (same >= 2) {
                    // Every cell within same - 1 of this one has its roof: jump that far (a
                    // move shorter than that changes neither cell index by more).
                    next =
                        std::min(s + (static_cast<double>(same) - 1.0) * g.cell * 0.999999, length);
                } else {
                    next = std::min(exit(s, ix, iy, 0), length);  // to the next cell
                }
            } else {
                // The last cell of the block on the line: where the walk stands when it leaves.
                std::ptrdiff_t lx = ix;
                std::ptrdiff_t ly = iy;
                if (cell_at(std::max(s, next - min_step), lx, ly)) {
                    current = roof_at(lx, ly);
                }
            }
            s = std::max(next, s + min_step);
            if (!(s < length) || !cell_at(s + min_step, ix, iy)) {
                break;
            }
            const double roof = roof_at(ix, iy);
            if (roof != current) {
                const double z = ground_z_ + std::max(roof, current);
                if (z > line(s) - clearance) {
                    out.push_back({s, z});
                }
                current = roof;
            }
        }
    }

private:
    static constexpr std::size_t levels = 3;
    struct Level {
        std::size_t size = 0;
        std::size_t nx = 0;
        std::size_t ny = 0;
        std::vector<float> top;
    };

    const ServiceGrid* grid_ = nullptr;
    double ground_z_ = 0.0;
    std::vector<std::uint8_t> same_;  // chessboard distance to another roof height, cells
    std::array<Level, levels> level_{};
};

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_DIFFRACTION_HPP
