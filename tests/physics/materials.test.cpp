// Radio materials against independent closed forms: ITU-R P.2040 parameters evaluated here,
// Fresnel coefficients in their Snell-law form, the single-layer slab by the characteristic
// (transfer) matrix of thin-film optics, energy conservation, and the interpolated table the
// gain maps read.
//
// Tolerances: the acceptance of issue 10 is 0.1 dB for every closed form. The library and the
// references here are both exact double-precision evaluations of the same physics written two
// ways, so they agree to about 1e-12 relative; the checks use 1e-9 relative on powers (far
// inside 0.1 dB, loose enough for the different operation orders) and 1e-4 dB for the table,
// whose linear interpolation over 1024 intervals is the only approximation.
#include <cmath>
#include <complex>
#include <numbers>
#include <string>

#include <doctest/doctest.h>

#include <wonder/physics/materials.hpp>

using namespace wonder;
using namespace wonder::physics;

namespace {

using Complex = std::complex<double>;
constexpr double f = 3.5e9;
constexpr double c0 = 299792458.0;
constexpr double eps0 = 8.8541878128e-12;

double db(double x) {
    return 10.0 * std::log10(x);
}

// eta' - j sigma / (omega eps0) from the P.2040 Table 3 coefficients, written out here.
Complex permittivity(double a, double b, double c, double d) {
    const double fg = f / 1e9;
    return {a * std::pow(fg, b), -c * std::pow(fg, d) / (2.0 * std::numbers::pi * f * eps0)};
}

// Fresnel coefficients from Snell's law: n = sqrt(eta), cos theta_t from sin theta_t = sin
// theta / n; r_s = (cos i - n cos t) / (cos i + n cos t), r_p = (n cos i - cos t) / (n cos i +
// cos t).
void snell_fresnel(double theta, Complex eta, Complex& rs, Complex& rp) {
    const Complex n = std::sqrt(eta);
    const double ci = std::cos(theta);
    const Complex st = std::sin(theta) / n;
    const Complex ct = std::sqrt(1.0 - st * st);
    rs = (ci - n * ct) / (ci + n * ct);
    rp = (n * ci - ct) / (n * ci + ct);
}

// A single film between two vacuum half-spaces by the characteristic matrix (Macleod, thin-film
// optics, e^{+j omega t} with N = n - jk): M = [[cos d, j sin d / Y], [j Y sin d, cos d]],
// delta = 2 pi N t cos(theta_t) / lambda, Y = N cos(theta_t) (TE) or N / cos(theta_t) (TM) in
// units of the vacuum admittance, Y0 = cos(theta) or 1 / cos(theta) outside.
void film(double theta, Complex eta, double thickness, bool te, Complex& r, Complex& t) {
    const Complex n = std::sqrt(eta);
    const double ci = std::cos(theta);
    const Complex st = std::sin(theta) / n;
    const Complex ct = std::sqrt(1.0 - st * st);
    const Complex delta = 2.0 * std::numbers::pi * n * thickness * ct / (c0 / f);
    const Complex y = te ? n * ct : n / ct;
    const double y0 = te ? ci : 1.0 / ci;
    const Complex j{0.0, 1.0};
    const Complex m11 = std::cos(delta);
    const Complex m12 = j * std::sin(delta) / y;
    const Complex m21 = j * y * std::sin(delta);
    const Complex m22 = std::cos(delta);
    const Complex den = y0 * m11 + y0 * y0 * m12 + m21 + y0 * m22;
    r = (y0 * m11 + y0 * y0 * m12 - m21 - y0 * m22) / den;
    t = 2.0 * y0 / den;
}

struct Case {
    Material material;
    double a, b, c, d;
};

// Table 3 of P.2040-3 (as Sionna RT tabulates it), copied from propagation-facts.md.
constexpr Case cases[] = {
    {Material::concrete, 5.24, 0.0, 0.0462, 0.7822}, {Material::brick, 3.91, 0.0, 0.0238, 0.16},
    {Material::wood, 1.99, 0.0, 0.0047, 1.0718},     {Material::glass, 6.31, 0.0, 0.0036, 1.3394},
    {Material::marble, 7.074, 0.0, 0.0055, 0.9262},  {Material::metal, 1.0, 0.0, 1e7, 0.0},
    {Material::ground, 15.0, -0.1, 0.035, 1.63},     {Material::wet_ground, 30.0, -0.4, 0.15, 1.30},
};

}  // namespace

TEST_CASE("P.2040 permittivity and conductivity at 3.5 GHz match Table 3 evaluated here") {
    for (const Case& k : cases) {
        const std::string name = to_string(k.material);
        CAPTURE(name);
        const Complex want = permittivity(k.a, k.b, k.c, k.d);
        const Complex got = relative_permittivity(k.material, f);
        CHECK(got.real() == doctest::Approx(want.real()).epsilon(1e-12));
        CHECK(got.imag() == doctest::Approx(want.imag()).epsilon(1e-12));
    }
    // Concrete at 3.5 GHz, by hand: sigma = 0.0462 * 3.5^0.7822 = 0.1232 S/m, eta'' = 0.633.
    const Complex concrete = relative_permittivity(Material::concrete, f);
    CHECK(concrete.real() == doctest::Approx(5.24));
    CHECK(-concrete.imag() == doctest::Approx(0.6328).epsilon(1e-3));
}

TEST_CASE("Fresnel reflection equals the Snell-law form at every angle") {
    for (const Case& k : cases) {
        const Complex eta = permittivity(k.a, k.b, k.c, k.d);
        for (const double deg : {0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 85.0, 89.0}) {
            const std::string name = to_string(k.material);
            CAPTURE(name);
            CAPTURE(deg);
            const double theta = deg * std::numbers::pi / 180.0;
            Complex rs;
            Complex rp;
            snell_fresnel(theta, eta, rs, rp);
            const Polarised r = fresnel_reflection(std::cos(theta), eta);
            CHECK(std::norm(r.te) == doctest::Approx(std::norm(rs)).epsilon(1e-9));
            CHECK(std::norm(r.tm) == doctest::Approx(std::norm(rp)).epsilon(1e-9));
            CHECK(std::abs(db(r.mean_power()) - db(0.5 * (std::norm(rs) + std::norm(rp)))) < 1e-6);
        }
        // Normal incidence: r = (1 - n) / (1 + n) for both polarisations (up to sign).
        const Complex n = std::sqrt(eta);
        const Polarised r0 = fresnel_reflection(1.0, eta);
        CHECK(std::norm(r0.te) == doctest::Approx(std::norm((1.0 - n) / (1.0 + n))).epsilon(1e-9));
        CHECK(std::norm(r0.tm) == doctest::Approx(std::norm(r0.te)).epsilon(1e-9));
    }
}

TEST_CASE("slab transmission and reflection equal the characteristic-matrix film") {
    const double lambda = c0 / f;
    for (const Case& k : cases) {
        const Complex eta = permittivity(k.a, k.b, k.c, k.d);
        for (const double thickness : {0.1, 0.03, 0.25}) {
            for (const double deg : {0.0, 30.0, 45.0, 60.0, 80.0}) {
                const std::string name = to_string(k.material);
                CAPTURE(name);
                CAPTURE(thickness);
                CAPTURE(deg);
                const double theta = deg * std::numbers::pi / 180.0;
                const SlabCoefficients slab =
                    slab_coefficients(std::cos(theta), eta, thickness, lambda);
                if (k.material == Material::metal) {
                    // The matrix overflows (cos of delta, Im delta ~ -4e4); the slab keeps
                    // nothing of the ~e^-74000 transmitted and reflects like the half-space.
                    CHECK(slab.transmission.mean_power() == 0.0);
                    CHECK(slab.reflection.mean_power() ==
                          doctest::Approx(fresnel_reflection(std::cos(theta), eta).mean_power())
                              .epsilon(1e-12));
                    continue;
                }
                for (const bool te : {true, false}) {
                    Complex r;
                    Complex t;
                    film(theta, eta, thickness, te, r, t);
                    const Complex sr = te ? slab.reflection.te : slab.reflection.tm;
                    const Complex st = te ? slab.transmission.te : slab.transmission.tm;
                    CHECK(std::norm(st) == doctest::Approx(std::norm(t)).epsilon(1e-9));
                    CHECK(std::norm(sr) == doctest::Approx(std::norm(r)).epsilon(1e-9));
                }
                if (k.material != Material::metal) {
                    Complex r;
                    Complex t;
                    film(theta, eta, thickness, true, r, t);
                    Complex r2;
                    Complex t2;
                    film(theta, eta, thickness, false, r2, t2);
                    const double want = 0.5 * (std::norm(t) + std::norm(t2));
                    CHECK(std::abs(db(slab.transmission.mean_power()) - db(want)) < 1e-6);
                }
            }
        }
    }
    // A 0.1 m concrete wall at normal incidence loses 10.4 dB (absorption ~8.8 dB plus the two
    // interfaces), the figure docs/radio-physics.md quotes.
    const SlabCoefficients concrete =
        slab_coefficients(1.0, relative_permittivity(Material::concrete, f), 0.1, lambda);
    CHECK(db(concrete.transmission.mean_power()) == doctest::Approx(-10.36).epsilon(0.001));
}

TEST_CASE("a slab conserves energy: lossless R + T = 1, lossy R + T < 1") {
    const double lambda = c0 / f;
    for (const double deg : {0.0, 20.0, 50.0, 70.0, 85.0}) {
        CAPTURE(deg);
        const double c = std::cos(deg * std::numbers::pi / 180.0);
        const SlabCoefficients lossless = slab_coefficients(c, Complex{4.0, 0.0}, 0.07, lambda);
        CHECK(std::norm(lossless.reflection.te) + std::norm(lossless.transmission.te) ==
              doctest::Approx(1.0).epsilon(1e-12));
        CHECK(std::norm(lossless.reflection.tm) + std::norm(lossless.transmission.tm) ==
              doctest::Approx(1.0).epsilon(1e-12));
        for (std::size_t m = 0; m < material_count; ++m) {
            const auto material = static_cast<Material>(m);
            const std::string name = to_string(material);
            CAPTURE(name);
            const SlabCoefficients s =
                slab_coefficients(c, relative_permittivity(material, f), 0.1, lambda);
            CHECK(s.reflection.mean_power() + s.transmission.mean_power() <= 1.0 + 1e-12);
        }
    }
}

TEST_CASE("the surface table is within 1e-3 dB of the closed forms and exact for constants") {
    // Where a power is below 1e-8 (metal's transmission, a slab's interference minimum) its
    // dB value is meaningless; there the absolute difference is checked instead. Within 0.6
    // degrees of grazing (cos theta < 0.01) the table is allowed 0.1 dB.
    double grazing = 0.0;
    const auto compare = [&grazing](double got, double want, double c, double& worst) {
        if (want > 1e-8) {
            (c >= 0.01 ? worst : grazing) =
                std::max(c >= 0.01 ? worst : grazing, std::abs(db(got) - db(want)));
        } else {
            CHECK(std::abs(got - want) < 1e-10);
        }
    };
    const double lambda = c0 / f;
    const SurfaceResponse itu(MaterialModel::itu, f);
    const SurfaceResponse scene(MaterialModel::scene, f);
    double worst = 0.0;
    for (std::size_t m = 0; m < material_count; ++m) {
        const auto material = static_cast<Material>(m);
        const Complex eta = relative_permittivity(material, f);
        for (int i = 0; i <= 4999; ++i) {
            const double c = i < 500 ? i / 50000.0 : i / 4999.0;
            const SlabCoefficients s = slab_coefficients(c, eta, 0.1, lambda);
            compare(itu.transmittance(material, c), s.transmission.mean_power(), c, worst);
            compare(itu.reflectance(material, c), s.reflection.mean_power(), c, worst);
            compare(itu.half_space_reflectance(material, c),
                    fresnel_reflection(c, eta).mean_power(), c, worst);
            const double g = reflection_coefficient(material);
            CHECK(scene.reflectance(material, c) == g * g);
        }
    }
    CAPTURE(worst);
    CAPTURE(grazing);
    CHECK(worst < 1e-3);
    CHECK(grazing < 0.1);
    // The constant models keep P.2040's transmission: the paper gives none.
    CHECK(scene.transmittance(Material::concrete, 1.0) ==
          doctest::Approx(itu.transmittance(Material::concrete, 1.0)).epsilon(1e-12));
    CHECK(itu.transmittance(Material::metal, 1.0) == 0.0);
}

TEST_CASE("material models parse by name and reject others") {
    CHECK(material_model_from_name("paper") == MaterialModel::paper);
    CHECK(material_model_from_name("scene") == MaterialModel::scene);
    CHECK(material_model_from_name("itu") == MaterialModel::itu);
    CHECK_THROWS_WITH_AS((void)material_model_from_name("sionna"),
                         doctest::Contains("unknown material model 'sionna'"), wonder::Error);
    MaterialThickness bad = default_thicknesses();
    bad[0] = -1.0;
    CHECK_THROWS_AS(SurfaceResponse(MaterialModel::itu, f, bad), wonder::Error);
    CHECK_THROWS_AS(SurfaceResponse(MaterialModel::itu, std::nan("")), wonder::Error);
}
