// Closed forms the radio tests check the library against, written independently of it: Friis,
// Fresnel coefficients in their Snell-law form, a single film by the characteristic matrix of
// thin-film optics, and P.526's knife-edge formula with its Deygout correction.
#ifndef WONDER_TESTS_PHYSICS_CLOSED_FORMS_HPP
#define WONDER_TESTS_PHYSICS_CLOSED_FORMS_HPP

#include <cmath>
#include <complex>
#include <numbers>

namespace wonder::physics::testing {

inline constexpr double test_frequency = 3.5e9;
inline constexpr double test_lambda = 299792458.0 / test_frequency;

//! (lambda / (4 pi d))^2.
inline double friis(double d) {
    const double a = test_lambda / (4.0 * 3.14159265358979323846 * d);
    return a * a;
}

//! 10 log10.
inline double to_db(double x) {
    return 10.0 * std::log10(x);
}

//! P.2040 Table 3 evaluated at 3.5 GHz: eta' - j sigma / (omega eps0).
inline std::complex<double> p2040_permittivity(double a, double b, double c, double d) {
    const double fg = test_frequency / 1e9;
    return {a * std::pow(fg, b),
            -c * std::pow(fg, d) / (2.0 * std::numbers::pi * test_frequency * 8.8541878128e-12)};
}

//! Mean of the TE and TM power reflection of a half-space, Snell-law form of Fresnel.
inline double snell_reflectance(double cos_theta, std::complex<double> eta) {
    const std::complex<double> n = std::sqrt(eta);
    const double si = std::sqrt(1.0 - cos_theta * cos_theta);
    const std::complex<double> st = si / n;
    const std::complex<double> ct = std::sqrt(1.0 - st * st);
    const std::complex<double> rs = (cos_theta - n * ct) / (cos_theta + n * ct);
    const std::complex<double> rp = (n * cos_theta - ct) / (n * cos_theta + ct);
    return 0.5 * (std::norm(rs) + std::norm(rp));
}

//! Mean TE/TM power transmission of a film of `thickness` in vacuum by the characteristic
//! matrix (Macleod): M = [[cos d, j sin d / Y], [j Y sin d, cos d]], t = 2 Y0 / (Y0 M11 + Y0^2
//! M12 + M21 + Y0 M22).
inline double film_transmittance(double cos_theta, std::complex<double> eta, double thickness) {
    const std::complex<double> n = std::sqrt(eta);
    const double si = std::sqrt(1.0 - cos_theta * cos_theta);
    const std::complex<double> st = si / n;
    const std::complex<double> ct = std::sqrt(1.0 - st * st);
    const std::complex<double> delta = 2.0 * std::numbers::pi * n * thickness * ct / test_lambda;
    const std::complex<double> j{0.0, 1.0};
    double sum = 0.0;
    for (const bool te : {true, false}) {
        const std::complex<double> y = te ? n * ct : n / ct;
        const double y0 = te ? cos_theta : 1.0 / cos_theta;
        const std::complex<double> den = y0 * std::cos(delta) + y0 * y0 * j * std::sin(delta) / y +
                                         j * y * std::sin(delta) + y0 * std::cos(delta);
        sum += std::norm(2.0 * y0 / den);
    }
    return 0.5 * sum;
}

//! P.526 eq. 31.
inline double knife_edge(double nu) {
    if (nu <= -0.78) {
        return 0.0;
    }
    return 6.9 + 20.0 * std::log10(std::sqrt((nu - 0.1) * (nu - 0.1) + 1.0) + nu - 0.1);
}

//! nu of edge (es, ez) for the path (ps, pz) -> (qs, qz) in a vertical plane, measured
//! perpendicular to the path (the steep-path form of P.526 eq. 26).
inline double edge_nu(double ps, double pz, double qs, double qz, double es, double ez) {
    const double ds = qs - ps;
    const double dz = qz - pz;
    const double len = std::sqrt(ds * ds + dz * dz);
    const double along = ((es - ps) * ds + (ez - pz) * dz) / len;
    const double h = (ds * (ez - pz) - dz * (es - ps)) / len;
    return h * std::sqrt(2.0 / test_lambda * (1.0 / along + 1.0 / (len - along)));
}

}  // namespace wonder::physics::testing

#endif  // WONDER_TESTS_PHYSICS_CLOSED_FORMS_HPP
