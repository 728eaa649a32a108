//! @file materials.hpp
//! @brief How a building face or the ground answers a wave: ITU-R P.2040-3 permittivity and
//! conductivity, the Fresnel coefficients of a half-space, the single-layer slab of P.2040
//! (equations 43-44), the paper's constant coefficients, and SurfaceResponse, the table of
//! power coefficients against the angle of incidence that the gain maps read
//! (`eq:ground_service_metrics`, G^{A2G}; `tab:params` for the constant coefficients).
//!
//! Three material models (MaterialModel), each available for every scene format:
//! - paper: every building takes the paper's height rule (concrete up to 15 m, glass to 40 m,
//!   metal above, `tab:params`) whatever the file says, with its constant reflection
//!   coefficients 0.6 / 0.4 / 0.85 at every angle;
//! - scene: the file's materials (Sionna's itu_* names, OBJ `usemtl`, GeoJSON
//!   `building:material`; the height rule where the file names none, as for generated cities),
//!   with the constant coefficients of reflection_coefficient();
//! - itu: the file's materials with their P.2040 electromagnetic parameters at the carrier:
//!   reflection and transmission of a slab of the material's thickness (eq. 43, what Sionna RT
//!   v1 evaluates at every surface), and Fresnel reflection of a half-space for the ground.
//!
//! The paper gives no transmission figure, so the two constant models transmit through a wall
//! what the P.2040 slab of the same material and thickness transmits: the constant coefficients
//! change reflections only. Powers are the mean of the TE and TM powers: the antennas are
//! isotropic and no polarisation is tracked (docs/radio-physics.md).
#ifndef WONDER_PHYSICS_MATERIALS_HPP
#define WONDER_PHYSICS_MATERIALS_HPP

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <string_view>
#include <vector>

#include <wonder/error.hpp>
#include <wonder/physics/scene.hpp>

namespace wonder::physics {

//! Which coefficients building faces and the ground get (file comment).
enum class MaterialModel : std::uint8_t {
    paper,  ///< the height rule for every building, constant |Gamma| (`tab:params`)
    scene,  ///< the file's materials, constant |Gamma|
    itu,    ///< the file's materials, ITU-R P.2040 slab and Fresnel coefficients
};

//! Name of a MaterialModel ("paper", "scene", "itu").
[[nodiscard]] constexpr const char* to_string(MaterialModel model) noexcept {
    switch (model) {
        case MaterialModel::paper:
            return "paper";
        case MaterialModel::scene:
            return "scene";
        case MaterialModel::itu:
            return "itu";
    }
    return "scene";
}

//! Parses "paper", "scene" or "itu"; throws wonder::Error naming the value otherwise.
[[nodiscard]] inline MaterialModel material_model_from_name(std::string_view name) {
    for (const MaterialModel m : {MaterialModel::paper, MaterialModel::scene, MaterialModel::itu}) {
        if (name == to_string(m)) {
            return m;
        }
    }
    wonder::detail::fail(ErrorCode::invalid_argument, "unknown material model '", name,
                         "' (expected paper, scene or itu)");
}

//! Vacuum permittivity epsilon_0, F/m.
inline constexpr double vacuum_permittivity = 8.8541878128e-12;

//! ITU-R P.2040-3 Table 3: real relative permittivity a * f^b and conductivity c * f^d S/m
//! (f in GHz), and the band where the fit holds.
struct ItuParameters {
    double a = 1.0;
    double b = 0.0;
    double c = 0.0;
    double d = 0.0;
    double min_ghz = 0.0;  //!< lower end of the validity band
    double max_ghz = 0.0;  //!< upper end of the validity band
};

//! The P.2040 parameters of a material. `ground` is P.2040's medium dry ground; unknown (a face
//! whose material nobody named; the loaders give such faces the height rule and warn) is
//! evaluated as concrete.
[[nodiscard]] constexpr ItuParameters itu_parameters(Material material) noexcept {
    switch (material) {
        case Material::concrete:
        case Material::unknown:
            return {5.24, 0.0, 0.0462, 0.7822, 1.0, 100.0};
        case Material::brick:
            return {3.91, 0.0, 0.0238, 0.16, 1.0, 40.0};
        case Material::plasterboard:
            return {2.73, 0.0, 0.0085, 0.9395, 1.0, 100.0};
        case Material::wood:
            return {1.99, 0.0, 0.0047, 1.0718, 0.001, 100.0};
        case Material::glass:
            return {6.31, 0.0, 0.0036, 1.3394, 0.1, 100.0};
        case Material::ceiling_board:
            return {1.48, 0.0, 0.0011, 1.0750, 1.0, 100.0};
        case Material::chipboard:
            return {2.58, 0.0, 0.0217, 0.7800, 1.0, 100.0};
        case Material::plywood:
            return {2.71, 0.0, 0.33, 0.0, 1.0, 40.0};
        case Material::marble:
            return {7.074, 0.0, 0.0055, 0.9262, 1.0, 60.0};
        case Material::floorboard:
            return {3.66, 0.0, 0.0044, 1.3515, 50.0, 100.0};
        case Material::metal:
            return {1.0, 0.0, 1.0e7, 0.0, 1.0, 100.0};
        case Material::very_dry_ground:
            return {3.0, 0.0, 0.00015, 2.52, 1.0, 10.0};
        case Material::ground:
            return {15.0, -0.1, 0.035, 1.63, 1.0, 10.0};
        case Material::wet_ground:
            return {30.0, -0.4, 0.15, 1.30, 1.0, 10.0};
    }
    return {5.24, 0.0, 0.0462, 0.7822, 1.0, 100.0};
}

//! Complex relative permittivity eta' - j sigma / (omega epsilon_0) of a material at
//! frequency_hz (P.2040 eqs. 8-9 with Table 3).
[[nodiscard]] inline std::complex<double> relative_permittivity(Material material,
                                                                double frequency_hz) noexcept {
    const ItuParameters p = itu_parameters(material);
    const double f_ghz = frequency_hz / 1e9;
    const double real = p.a * std::pow(f_ghz, p.b);
    const double sigma = p.c * std::pow(f_ghz, p.d);
    const double omega = 2.0 * std::numbers::pi * frequency_hz;
    return {real, -sigma / (omega * vacuum_permittivity)};
}

//! A pair of complex coefficients for the two polarisations.
struct Polarised {
    std::complex<double> te;  //!< transverse electric (E normal to the plane of incidence)
    std::complex<double> tm;  //!< transverse magnetic (E in the plane of incidence)

    //! Mean of the two powers |te|^2 and |tm|^2 (an unpolarised wave).
    [[nodiscard]] double mean_power() const noexcept {
        return 0.5 * (std::norm(te) + std::norm(tm));
    }
};

//! Fresnel reflection coefficients of a half-space of relative permittivity eta for a wave from
//! vacuum at incidence angle theta (cos_theta = cos theta): with a = sqrt(eta - sin^2 theta),
//! r_TE = (cos - a) / (cos + a), r_TM = (eta cos - a) / (eta cos + a) (P.2040 eq. 37, the
//! form Sionna RT uses).
[[nodiscard]] inline Polarised fresnel_reflection(double cos_theta,
                                                  std::complex<double> eta) noexcept {
    const double c = std::clamp(cos_theta, 0.0, 1.0);
    const std::complex<double> a = std::sqrt(eta - (1.0 - c * c));
    return {(c - a) / (c + a), (eta * c - a) / (eta * c + a)};
}

//! Reflection and transmission of a single-layer slab of thickness d (P.2040 eqs. 43-44).
struct SlabCoefficients {
    Polarised reflection;
    Polarised transmission;
};

//! The slab of thickness_m and relative permittivity eta in vacuum, wavelength_m, incidence
//! cos_theta: q = (2 pi d / lambda) sqrt(eta - sin^2 theta), R = r (1 - e^{-j2q}) / (1 - r^2
//! e^{-j2q}), T = (1 - r^2) e^{-jq} / (1 - r^2 e^{-j2q}) for each polarisation's Fresnel r. The
//! transmitted wave leaves parallel to the incident one (no lateral shift is modelled).
[[nodiscard]] inline SlabCoefficients slab_coefficients(double cos_theta,
                                                        std::complex<double> eta,
                                                        double thickness_m,
                                                        double wavelength_m) noexcept {
    const double c = std::clamp(cos_theta, 0.0, 1.0);
    const std::complex<double> root = std::sqrt(eta - (1.0 - c * c));
    const std::complex<double> q = (2.0 * std::numbers::pi * thickness_m / wavelength_m) * root;
    const std::complex<double> j{0.0, 1.0};
    const std::complex<double> e1 = std::exp(-j * q);
    const std::complex<double> e2 = std::exp(-2.0 * j * q);
    const Polarised r = fresnel_reflection(c, eta);
    const auto one = [&](std::complex<double> rp) {
        const std::complex<double> denominator = 1.0 - rp * rp * e2;
        return std::array<std::complex<double>, 2>{rp * (1.0 - e2) / denominator,
                                                   (1.0 - rp * rp) * e1 / denominator};
    };
    const auto te = one(r.te);
    const auto tm = one(r.tm);
    return {{te[0], tm[0]}, {te[1], tm[1]}};
}

//! Power coefficients of every material against the angle of incidence, for one material model
//! and carrier: what a bounce keeps (reflectance) and what a crossing lets through
//! (transmittance). The complex TE and TM coefficients are tabulated at `samples` + 1 points
//! evenly spaced in sqrt(cos theta), which crowds them towards grazing incidence where the
//! coefficients turn fastest (a conductor's pseudo-Brewster dip sits at cos theta ~ 2e-4), and
//! interpolated linearly before their powers are taken, so a coefficient passing through zero
//! (a slab's interference minimum) is followed too. Wherever a power is above 1e-8 it is
//! within 1e-3 dB of the closed form up to 89.4 degrees (cos theta >= 0.01) and within 0.1 dB
//! closer to grazing (tested), far below anything the field resolves. A constant coefficient
//! is returned exactly (c * c).
class SurfaceResponse {
public:
    static constexpr std::size_t samples = 2048;  //!< intervals of the table

    SurfaceResponse() : SurfaceResponse(MaterialModel::scene, 3.5e9) {}

    //! The table for `model` at frequency_hz; `thickness` gives each material's slab thickness
    //! (metres, indexed by Material), default 0.1 m everywhere. Throws wonder::Error on a
    //! non-positive or non-finite frequency or thickness.
    SurfaceResponse(MaterialModel model,
                    double frequency_hz,
                    const MaterialThickness& thickness = default_thicknesses())
        : model_(model), table_(kinds * material_count * (samples + 1)) {
        if (!(frequency_hz > 0.0) || !std::isfinite(frequency_hz)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "surface response: frequency ",
                                 frequency_hz, " Hz must be positive and finite");
        }
        const double lambda = 299'792'458.0 / frequency_hz;
        for (std::size_t m = 0; m < material_count; ++m) {
            const auto material = static_cast<Material>(m);
            const double d = thickness[m];
            if (!(d > 0.0) || !std::isfinite(d)) {
                wonder::detail::fail(ErrorCode::invalid_argument, "thickness of ",
                                     to_string(material), " is ", d,
                                     " m (must be positive and finite)");
            }
            const std::complex<double> eta = relative_permittivity(material, frequency_hz);
            const Polarised constant{reflection_coefficient(material),
                                     reflection_coefficient(material)};
            for (std::size_t i = 0; i <= samples; ++i) {
                const double u = static_cast<double>(i) / static_cast<double>(samples);
                const double c = u * u;
                const SlabCoefficients slab = slab_coefficients(c, eta, d, lambda);
                at(slab_reflection, m, i) =
                    model == MaterialModel::itu ? slab.reflection : constant;
                at(slab_transmission, m, i) = slab.transmission;
                at(half_space, m, i) =
                    model == MaterialModel::itu ? fresnel_reflection(c, eta) : constant;
            }
        }
    }

    //! The model in use.
    [[nodiscard]] MaterialModel model() const noexcept { return model_; }

    //! Power reflection coefficient |Gamma|^2 of a face of `material` at incidence cos_theta.
    [[nodiscard]] double reflectance(Material material, double cos_theta) const noexcept {
        return lookup(slab_reflection, material, cos_theta);
    }
    //! Power transmission coefficient |T|^2 of a face of `material` at incidence cos_theta.
    [[nodiscard]] double transmittance(Material material, double cos_theta) const noexcept {
        return lookup(slab_transmission, material, cos_theta);
    }
    //! Power reflection coefficient of a half-space (the ground plane) of `material`: Fresnel in
    //! the itu model, the constant coefficient otherwise.
    [[nodiscard]] double half_space_reflectance(Material material,
                                                double cos_theta) const noexcept {
        return lookup(half_space, material, cos_theta);
    }

private:
    static constexpr std::size_t kinds = 3;
    static constexpr std::size_t slab_reflection = 0;
    static constexpr std::size_t slab_transmission = 1;
    static constexpr std::size_t half_space = 2;

    [[nodiscard]] Polarised& at(std::size_t kind, std::size_t m, std::size_t i) noexcept {
        return table_[(kind * material_count + m) * (samples + 1) + i];
    }
    [[nodiscard]] double lookup(std::size_t kind,
                                Material material,
                                double cos_theta) const noexcept {
        const std::size_t m = static_cast<std::size_t>(material) < material_count
                                  ? static_cast<std::size_t>(material)
                                  : static_cast<std::size_t>(Material::unknown);
        const Polarised* row = table_.data() + (kind * material_count + m) * (samples + 1);
        const double x =
            std::sqrt(std::clamp(std::abs(cos_theta), 0.0, 1.0)) * static_cast<double>(samples);
        const auto i = std::min(samples - 1, static_cast<std::size_t>(x));
        const double f = x - static_cast<double>(i);
        const Polarised& a = row[i];
        const Polarised& b = row[i + 1];
        if (a.te == b.te && a.tm == b.tm) {
            return a.mean_power();  // constant (or flat): exact
        }
        const Polarised v{a.te + f * (b.te - a.te), a.tm + f * (b.tm - a.tm)};
        return v.mean_power();
    }

    MaterialModel model_ = MaterialModel::scene;
    std::vector<Polarised> table_;
};

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_MATERIALS_HPP
