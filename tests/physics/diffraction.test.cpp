// Knife-edge diffraction against published and independent numbers: J(nu) at the values of
// ITU-R P.526 eq. 31 (propagation-facts.md) and near the exact Fresnel-Kirchhoff integral
// computed here, nu from the path geometry, a two-edge and a three-edge Deygout profile worked
// out here, and the radial roof-edge profile against a walk along each receiver's own line.
//
// Tolerances: the published J values have three decimals, so J is checked to 1e-3 dB; the
// Deygout profiles are the library against the same P.526 formulas evaluated independently
// here, to 1e-9 dB (the acceptance is 0.1 dB); eq. 31 approximates the exact integral, within
// 0.5 dB for nu >= 0 (checked), which is P.526's own claim of "approximately".
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/physics/diffraction.hpp>

#include "physics/fixtures.hpp"

using namespace wonder;
using namespace wonder::physics;

namespace {

constexpr double lambda = 299792458.0 / 3.5e9;

double j_formula(double nu) {
    if (nu <= -0.78) {
        return 0.0;
    }
    return 6.9 + 20.0 * std::log10(std::sqrt((nu - 0.1) * (nu - 0.1) + 1.0) + nu - 0.1);
}

// The exact knife-edge loss: |E/E0|^2 = ((1/2 - C(nu))^2 + (1/2 - S(nu))^2) / 2 with the
// Fresnel integrals C, S by Simpson's rule.
double j_exact(double nu) {
    const int n = 20000;
    const double h = nu / n;
    double c = 0.0;
    double s = 0.0;
    for (int i = 0; i <= n; ++i) {
        const double t = i * h;
        const double w = (i == 0 || i == n) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
        c += w * std::cos(std::numbers::pi * t * t / 2.0);
        s += w * std::sin(std::numbers::pi * t * t / 2.0);
    }
    c *= h / 3.0;
    s *= h / 3.0;
    const double power = 0.5 * ((0.5 - c) * (0.5 - c) + (0.5 - s) * (0.5 - s));
    return -10.0 * std::log10(power);
}

// nu of an edge for a level path: P.526 eq. 26 with vertical h, horizontal d1, d2.
double nu_level(double h, double d1, double d2) {
    return h * std::sqrt(2.0 / lambda * (1.0 / d1 + 1.0 / d2));
}

}  // namespace

TEST_CASE("knife-edge loss J(nu) matches the published values") {
    const struct {
        double nu;
        double j;
    } table[] = {{-0.5, 1.959}, {0.0, 6.033},  {0.5, 10.288},
                 {1.0, 13.926}, {2.0, 19.043}, {5.0, 26.814}};
    for (const auto& row : table) {
        CAPTURE(row.nu);
        CHECK(std::abs(knife_edge_loss_db(row.nu) - row.j) < 1e-3);
    }
    CHECK(knife_edge_loss_db(-0.78) == 0.0);
    CHECK(knife_edge_loss_db(-3.0) == 0.0);
    // Where P.526 cuts the formula off it is within 0.004 dB of 0: continuous to the eye.
    CHECK(knife_edge_loss_db(-0.7799) < 0.005);
    for (const double nu : {0.0, 0.3, 1.0, 2.5, 5.0}) {
        CAPTURE(nu);
        CHECK(std::abs(knife_edge_loss_db(nu) - j_exact(nu)) < 0.5);
    }
}

TEST_CASE("nu follows P.526 eq. 26 on a level path and does not change when the path tilts") {
    const PlanePoint a{0.0, 10.0};
    const PlanePoint b{400.0, 10.0};
    for (const double h : {-3.0, -0.5, 0.0, 2.0, 17.0}) {
        for (const double s : {20.0, 150.0, 380.0}) {
            CAPTURE(h);
            CAPTURE(s);
            const double nu = fresnel_nu(a, b, {s, 10.0 + h}, lambda);
            CHECK(nu == doctest::Approx(nu_level(h, s, 400.0 - s)).epsilon(1e-12));
            // The same triangle rotated by 0.3 rad about a.
            const double c = std::cos(0.3);
            const double sn = std::sin(0.3);
            const auto rot = [&](PlanePoint p) {
                return PlanePoint{c * p.s - sn * (p.z - 10.0), 10.0 + sn * p.s + c * (p.z - 10.0)};
            };
            CHECK(fresnel_nu(rot(a), rot(b), rot({s, 10.0 + h}), lambda) ==
                  doctest::Approx(nu).epsilon(1e-9));
        }
    }
    // Beyond the ends an edge cannot obstruct.
    CHECK(fresnel_nu(a, b, {-5.0, 30.0}, lambda) == -std::numeric_limits<double>::infinity());
}

TEST_CASE("a single edge gives J(nu), plus P.526's correction when it is on") {
    const PlanePoint a{0.0, 1.5};
    const PlanePoint b{300.0, 70.0};
    const PlanePoint edge{40.0, 25.0};
    const std::vector<PlanePoint> edges{edge};
    const double nu = fresnel_nu(a, b, edge, lambda);
    const double lp = j_formula(nu);
    DeygoutParams plain;
    plain.correction = false;
    CHECK(deygout_loss(edges, a, b, lambda, plain).loss_db == doctest::Approx(lp));
    const double d_km = std::hypot(300.0, 68.5) / 1000.0;
    const double corrected = lp + (1.0 - std::exp(-lp / 6.0)) * (10.0 + 0.04 * d_km);
    const DiffractionLoss with = deygout_loss(edges, a, b, lambda);
    CHECK(with.loss_db == doctest::Approx(corrected).epsilon(1e-12));
    CHECK(with.edges == 1);
    // A clear path loses nothing, unless it is known to be blocked (then the shadow boundary).
    const std::vector<PlanePoint> low{{40.0, 2.0}};
    CHECK(deygout_loss(low, a, b, lambda).loss_db == 0.0);
    DeygoutParams blocked;
    blocked.min_principal_nu = 0.0;
    blocked.correction = false;
    CHECK(deygout_loss(low, a, b, lambda, blocked).loss_db == doctest::Approx(j_formula(0.0)));
}

TEST_CASE("a two-edge Deygout profile equals the construction worked out here") {
    // A level 1 km path 10 m above the reference, edges 25 m high at 300 m and 20 m at 700 m.
    const PlanePoint a{0.0, 10.0};
    const PlanePoint b{1000.0, 10.0};
    const PlanePoint e1{300.0, 25.0};
    const PlanePoint e2{700.0, 20.0};
    const std::vector<PlanePoint> edges{e2, e1};  // any order
    const double nu1 = nu_level(15.0, 300.0, 700.0);
    const double nu2 = nu_level(10.0, 700.0, 300.0);
    REQUIRE(nu1 > nu2);  // e1 is the principal edge
    const double lp = j_formula(nu1);
    // The secondary edge e2 on the sub-path e1 -> b: its height above the line from e1 (25 m)
    // to b (10 m) at 700 m is 20 - (25 - 15 * 400 / 700).
    const double h2 = 20.0 - (25.0 - 15.0 * 400.0 / 700.0);
    // That sub-path descends at alpha; nu is measured perpendicular to it (the library's
    // geometry): h cos(alpha), with d1, d2 from the ends to the foot of the perpendicular,
    // which lies h sin(alpha) back towards e1 from the point below the edge.
    const double alpha = std::atan2(15.0, 700.0);
    const double d1 = 400.0 / std::cos(alpha) - h2 * std::sin(alpha);
    const double d2 = 300.0 / std::cos(alpha) + h2 * std::sin(alpha);
    const double nu_s = h2 * std::cos(alpha) * std::sqrt(2.0 / lambda * (1.0 / d1 + 1.0 / d2));
    const double ls = j_formula(nu_s);
    REQUIRE(ls > 0.0);
    DeygoutParams plain;
    plain.correction = false;
    const DiffractionLoss sum = deygout_loss(edges, a, b, lambda, plain);
    CHECK(sum.loss_db == doctest::Approx(lp + ls).epsilon(1e-12));
    CHECK(sum.edges == 2);
    const double t = 1.0 - std::exp(-lp / 6.0);
    CHECK(deygout_loss(edges, a, b, lambda).loss_db ==
          doctest::Approx(lp + t * (ls + 10.0 + 0.04 * 1.0)).epsilon(1e-12));
    // One edge allowed: the principal edge alone.
    DeygoutParams one = plain;
    one.max_edges = 1;
    CHECK(deygout_loss(edges, a, b, lambda, one).loss_db == doctest::Approx(lp));
}

TEST_CASE("three edges: the principal edge and the strongest edge of each sub-path") {
    const PlanePoint a{0.0, 5.0};
    const PlanePoint b{900.0, 5.0};
    // Principal at 450 m; on its left, 150 m (secondary) beats 250 m; on its right, 700 m.
    const std::vector<PlanePoint> edges{{150.0, 12.0}, {250.0, 9.0}, {450.0, 30.0}, {700.0, 22.0}};
    DeygoutParams plain;
    plain.correction = false;
    double want = j_formula(nu_level(25.0, 450.0, 450.0));
    // Sub-paths a -> (450, 30) and (450, 30) -> b, worked out with the perpendicular geometry.
    const auto sub = [](PlanePoint p, PlanePoint q, PlanePoint e) {
        const double ds = q.s - p.s;
        const double dz = q.z - p.z;
        const double len = std::sqrt(ds * ds + dz * dz);
        const double along = ((e.s - p.s) * ds + (e.z - p.z) * dz) / len;
        const double h = (ds * (e.z - p.z) - dz * (e.s - p.s)) / len;
        return h * std::sqrt(2.0 / lambda * (1.0 / along + 1.0 / (len - along)));
    };
    const PlanePoint p{450.0, 30.0};
    const double left = std::max(sub(a, p, edges[0]), sub(a, p, edges[1]));
    const double right = sub(p, b, edges[3]);
    want += j_formula(left) + j_formula(right);
    const DiffractionLoss got = deygout_loss(edges, a, b, lambda, plain);
    CHECK(got.loss_db == doctest::Approx(want).epsilon(1e-12));
    CHECK(got.edges == 3);
    DeygoutParams two = plain;
    two.max_edges = 2;
    CHECK(deygout_loss(edges, a, b, lambda, two).loss_db ==
          doctest::Approx(j_formula(nu_level(25.0, 450.0, 450.0)) +
                          std::max(j_formula(left), j_formula(right)))
              .epsilon(1e-12));
}

TEST_CASE("radial roof edges equal a walk along each receiver's own line but at corners") {
    // Reference: Amanatides-Woo from the receiver through every cell of its own line, a step
    // at every roof change, filtered by the same clearance rule.
    const auto reference = [](const ServiceGrid& g, double x0, double y0, double z0, double x1,
                              double y1, double z1, double clearance) {
        std::vector<PlanePoint> out;
        const double len = std::hypot(x1 - x0, y1 - y0);
        const double ux = (x1 - x0) / len;
        const double uy = (y1 - y0) / len;
        double fx = (x0 - g.origin_x) / g.cell;
        double fy = (y0 - g.origin_y) / g.cell;
        auto ix = static_cast<long>(fx);
        auto iy = static_cast<long>(fy);
        const double inf = std::numeric_limits<double>::infinity();
        const auto cx = static_cast<double>(ix);
        const auto cy = static_cast<double>(iy);
        double nx = ux > 0 ? (cx + 1 - fx) * g.cell / ux : ux < 0 ? (cx - fx) * g.cell / ux : inf;
        double ny = uy > 0 ? (cy + 1 - fy) * g.cell / uy : uy < 0 ? (cy - fy) * g.cell / uy : inf;
        const double dx = ux != 0 ? g.cell / std::abs(ux) : inf;
        const double dy = uy != 0 ? g.cell / std::abs(uy) : inf;
        double cur = g.roof_height[iy * g.nx + ix];
        for (;;) {
            const double s = std::min(nx, ny);
            if (!(s < len)) {
                break;
            }
            if (nx < ny) {
                ix += ux > 0 ? 1 : -1;
                nx += dx;
            } else {
                iy += uy > 0 ? 1 : -1;
                ny += dy;
            }
            if (ix < 0 || iy < 0 || ix >= static_cast<long>(g.nx) ||
                iy >= static_cast<long>(g.ny)) {
                break;
            }
            const double r = g.roof_height[iy * g.nx + ix];
            if (r != cur) {
                const double z = std::max(r, cur);
                if (z > z0 + (z1 - z0) * s / len - clearance) {
                    out.push_back({s, z});
                }
                cur = r;
            }
        }
        return out;
    };
    const std::uint64_t seed = 21;
    CAPTURE(seed);
    const Scene scene = testing::small_city(seed, 240.0, 2.0);
    Rng rng(derive_seed(seed, 4));
    std::vector<PlanePoint> got;
    std::size_t cells = 0;
    std::size_t same = 0;
    std::size_t edges = 0;
    for (int trial = 0; trial < 3; ++trial) {
        const double tx = 5.0 + 230.0 * rng.uniform();
        const double ty = 5.0 + 230.0 * rng.uniform();
        const double tz = 40.0 + 60.0 * rng.uniform();
        RadialProfile radial;
        radial.build(scene.grid, 0.0, tx, ty, [](std::size_t n, auto&& body) {
            for (std::size_t i = 0; i < n; ++i) {
                body(i);
            }
        });
        REQUIRE(radial.radials() > 64);
        for (std::size_t iy = 0; iy < scene.grid.ny; ++iy) {
            for (std::size_t ix = 0; ix < scene.grid.nx; ++ix) {
                if (!scene.grid.is_service(ix, iy)) {
                    continue;
                }
                const auto c = scene.grid.cell_centre(ix, iy);
                const double clearance = (ix + iy) % 2 == 0 ? 1.5 : 1e9;
                radial.edges(c[0], c[1], 1.5, tz, clearance, got);
                const auto want = reference(scene.grid, c[0], c[1], 1.5, tx, ty, tz, clearance);
                std::sort(got.begin(), got.end(),
                          [](const PlanePoint& a, const PlanePoint& b) { return a.s < b.s; });
                bool match = got.size() == want.size();
                for (std::size_t k = 0; match && k < got.size(); ++k) {
                    match = std::abs(got[k].s - want[k].s) < 1e-3 && got[k].z == want[k].z;
                }
                ++cells;
                same += match ? 1U : 0U;
                edges += want.size();
            }
        }
    }
    CAPTURE(cells);
    CAPTURE(same);
    CHECK(edges > cells);  // the paths cross buildings
    // The radial and the receiver's line pass different sides of a building corner only for
    // receivers whose line runs within a quarter cell of one.
    CHECK(static_cast<double>(same) >= 0.97 * static_cast<double>(cells));
    // A box building 10 m tall from x = 40 to 60: its two walls, exactly, seen from the west.
    const Scene box = testing::square_scene({testing::box(40, 0, 60, 100, 10, Material::concrete)});
    RadialProfile one;
    one.build(box.grid, 0.0, 91.0, 51.0, [](std::size_t n, auto&& body) {
        for (std::size_t i = 0; i < n; ++i) {
            body(i);
        }
    });
    one.edges(11.0, 51.0, 1.5, 70.0, 1e9, got);
    REQUIRE(got.size() == 2);
    std::sort(got.begin(), got.end(),
              [](const PlanePoint& a, const PlanePoint& b) { return a.s < b.s; });
    CHECK(got[0].s == doctest::Approx(29.0));
    CHECK(got[1].s == doctest::Approx(49.0));
    CHECK(got[0].z == 10.0);
    CHECK(got[1].z == 10.0);
}
