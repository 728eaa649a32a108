//! @file metrics.hpp
//! @brief The seven deployment metrics mu_1..mu_7 of `eq:constrained_deployment_problem`, their
//! normalisation to [0, 1] and the balanced score J = w^T norm(mu).
//!
//! Inputs are per-service-cell powers in mW: the serving power P_{i*}(x) and the total power of
//! all UAVs; interference I(x) = total - serving (`eq:ground_service_metrics`). Everything here
//! is plain arithmetic on those arrays, so the tests check it on hand-made fields.
//!
//! Definitions (<.> is the mean over service cells):
//! - mu1 = <1[RSRP >= -90 dBm]>, RSRP = 10 log10(P_{i*} / 1 mW).
//! - mu2, selectable (the paper's text and table disagree):
//!   mean_sinr_db: <10 log10 SINR>, each cell's SINR floored at sinr_floor_db first (a cell no
//!   UAV reaches has SINR 0, i.e. -inf dB);
//!   rate_p5: 5th-percentile rate, nearest-rank (the ceil(0.05 n)-th smallest).
//!   Both are always computed and reported.
//! - mu3 = <1[10 log10 SINR >= 0 dB]>.
//! - mu4 = <R>, R = B log2(1 + SINR), bit/s.
//! - mu5 = mu4^2 / <R^2> (Jain's index; 0 when every rate is 0).
//! - mu6 = C, the gateway connectivity (`eq:connectivity_metric`).
//! - mu7 = <I>, mW.
//!
//! Normalisation (ours; the paper does not publish one):
//! - mu1, mu3, mu5, mu6 are fractions already: identity.
//! - mean SINR: (mu2 - (-10 dB)) / 40 dB, clamped: -10 dB -> 0, 30 dB -> 1.
//! - rates (mu4, and mu2 as rate_p5): mu / R_ref, clamped, R_ref = B log2(1 + 10^3), the rate
//!   at 30 dB SINR (996.6 Mbit/s at 100 MHz).
//! - mu7: (10 log10(mu7 / 1 mW) - (-100)) / 60, clamped: -100 dBm -> 0, -40 dBm -> 1; 0 mW -> 0.
//! J = sum_k w_k norm(mu)_k with w = (0.25, 0.10, 0.20, 0.20, 0.10, 0.10, -0.05) (`tab:params`).
#ifndef WONDER_RADIO_METRICS_HPP
#define WONDER_RADIO_METRICS_HPP

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <wonder/config.hpp>
#include <wonder/error.hpp>

namespace wonder::radio {

//! Which quantity mu_2 is.
enum class SinrMetric : std::uint8_t {
    mean_sinr_db,  ///< the paper's equation: mean SINR in dB
    rate_p5,       ///< the paper's table: 5th-percentile rate
};

//! Number of metrics.
inline constexpr std::size_t metric_count = 7;

//! Thresholds, constants and weights of the metrics (`tab:params`).
struct MetricParams {
    double coverage_threshold_dbm = -90.0;  //!< RSRP coverage threshold
    double sinr_threshold_db = 0.0;         //!< SINR coverage threshold
    double bandwidth_hz = 100e6;            //!< B^{A2G}
    double noise_mw = 0.0;                  //!< sigma^2; set from A2gParams::noise_mw()
    SinrMetric mu2 = SinrMetric::mean_sinr_db;
    double sinr_floor_db = -30.0;  //!< per-cell floor before averaging SINR in dB
    double sinr_norm_lo_db = -10.0;
    double sinr_norm_hi_db = 30.0;
    double rate_ref_sinr_db = 30.0;  //!< R_ref = B log2(1 + SINR_ref)
    double interference_norm_lo_dbm = -100.0;
    double interference_norm_hi_dbm = -40.0;
    std::array<double, metric_count> weights{0.25, 0.10, 0.20, 0.20, 0.10, 0.10, -0.05};

    //! The reference rate of the normalisation, bit/s.
    [[nodiscard]] double rate_ref() const noexcept {
        return bandwidth_hz * std::log2(1.0 + std::pow(10.0, rate_ref_sinr_db / 10.0));
    }

    //! Throws wonder::Error on a non-physical value.
    void validate() const {
        if (!(bandwidth_hz > 0.0) || !(noise_mw > 0.0) || !std::isfinite(noise_mw) ||
            !(sinr_norm_hi_db > sinr_norm_lo_db) ||
            !(interference_norm_hi_dbm > interference_norm_lo_dbm)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "metric parameters: bandwidth ",
                                 bandwidth_hz, " Hz, noise ", noise_mw,
                                 " mW (need positive values and increasing normalisation ranges)");
        }
        for (const double w : weights) {
            if (!std::isfinite(w)) {
                wonder::detail::fail(ErrorCode::invalid_argument, "metric weight ", w,
                                     " is not finite");
            }
        }
    }
};

//! mu_1..mu_7 raw and normalised, both mu_2 variants, and the balanced score.
struct Metrics {
    std::array<double, metric_count> raw{};         //!< mu_1..mu_7 in their units
    std::array<double, metric_count> normalised{};  //!< each in [0, 1]
    double score = 0.0;                             //!< J = w^T normalised
    double mean_sinr_db = 0.0;                      //!< mu_2, equation variant
    double rate_p5 = 0.0;                           //!< mu_2, table variant, bit/s
    std::size_t cells = 0;                          //!< service cells averaged over
};

//! Names of the metrics, for reports ("coverage", ...).
inline constexpr std::array<const char*, metric_count> metric_names{
    "rsrp_coverage", "sinr_or_rate_p5", "sinr_coverage",    "mean_rate",
    "jain_fairness", "connectivity",    "mean_interference"};

namespace detail {
[[nodiscard]] inline double clamp01(double v) noexcept {
    return std::isnan(v) ? 0.0 : std::clamp(v, 0.0, 1.0);
}
}  // namespace detail

//! Normalises raw metrics (see the file comment) and fills `normalised` and `score`.
inline void normalise(Metrics& m, const MetricParams& p) {
    const double r_ref = p.rate_ref();
    m.normalised[0] = detail::clamp01(m.raw[0]);
    m.normalised[1] = p.mu2 == SinrMetric::mean_sinr_db
                          ? detail::clamp01((m.raw[1] - p.sinr_norm_lo_db) /
                                            (p.sinr_norm_hi_db - p.sinr_norm_lo_db))
                          : detail::clamp01(m.raw[1] / r_ref);
    m.normalised[2] = detail::clamp01(m.raw[2]);
    m.normalised[3] = detail::clamp01(m.raw[3] / r_ref);
    m.normalised[4] = detail::clamp01(m.raw[4]);
    m.normalised[5] = detail::clamp01(m.raw[5]);
    m.normalised[6] =
        m.raw[6] > 0.0
            ? detail::clamp01((10.0 * std::log10(m.raw[6]) - p.interference_norm_lo_dbm) /
                              (p.interference_norm_hi_dbm - p.interference_norm_lo_dbm))
            : 0.0;
    m.score = 0.0;
    for (std::size_t k = 0; k < metric_count; ++k) {
        m.score += p.weights[k] * m.normalised[k];
    }
}

//! Computes mu_1..mu_7 over the cells from serving and total power (mW) and connectivity C.
//! `scratch` holds the per-cell rates for the percentile (reused to avoid allocation).
//! Throws wonder::Error when the arrays differ in length; an empty cell set gives zeros.
[[nodiscard]] inline Metrics compute_metrics(std::span<const double> serving_mw,
                                             std::span<const double> total_mw,
                                             double connectivity,
                                             const MetricParams& params,
                                             std::vector<double>& scratch) {
    if (serving_mw.size() != total_mw.size()) {
        wonder::detail::fail(ErrorCode::invalid_input, "metrics: ", serving_mw.size(),
                             " serving powers but ", total_mw.size(), " total powers");
    }
    Metrics m;
    const std::size_t n = serving_mw.size();
    m.cells = n;
    m.raw[5] = connectivity;
    if (n == 0) {
        // No cells: nothing is covered and the SINR average is the floor, not 0 dB.
        m.mean_sinr_db = params.sinr_floor_db;
        m.raw[1] = params.mu2 == SinrMetric::mean_sinr_db ? m.mean_sinr_db : 0.0;
        normalise(m, params);
        return m;
    }
    const double coverage_mw = std::pow(10.0, params.coverage_threshold_dbm / 10.0);
    const double sinr_min = std::pow(10.0, params.sinr_threshold_db / 10.0);
    const double floor_db = params.sinr_floor_db;
    const double noise = params.noise_mw;
    const double b = params.bandwidth_hz;
    scratch.resize(n);
    std::size_t covered = 0;
    std::size_t sinr_ok = 0;
    double sum_db = 0.0;
    double sum_rate = 0.0;
    double sum_rate2 = 0.0;
    double sum_interference = 0.0;
    std::size_t zero_rates = 0;
    for (std::size_t c = 0; c < n; ++c) {
        const double s = serving_mw[c];
        const double interference = std::max(0.0, total_mw[c] - s);
        const double sinr = s / (noise + interference);
        covered += s >= coverage_mw ? 1U : 0U;
        sinr_ok += sinr >= sinr_min ? 1U : 0U;
        sum_db += sinr > 0.0 ? std::max(floor_db, 10.0 * std::log10(sinr)) : floor_db;
        // Cells no UAV reaches (common behind buildings) skip both logarithms.
        const double rate = sinr > 0.0 ? b * std::log2(1.0 + sinr) : 0.0;
        zero_rates += rate == 0.0 ? 1U : 0U;
        scratch[c] = rate;
        sum_rate += rate;
        sum_rate2 += rate * rate;
        sum_interference += interference;
    }
    const double inv = 1.0 / static_cast<double>(n);
    m.mean_sinr_db = sum_db * inv;
    const std::size_t rank = static_cast<std::size_t>(std::ceil(0.05 * static_cast<double>(n)));
    const std::size_t at = std::min(n - 1, rank == 0 ? 0 : rank - 1);
    if (zero_rates > at) {
        m.rate_p5 = 0.0;  // the at-th smallest is one of the zeros; no selection needed
    } else {
        std::nth_element(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(at),
                         scratch.end());
        m.rate_p5 = scratch[at];
    }
    m.raw[0] = static_cast<double>(covered) * inv;
    m.raw[1] = params.mu2 == SinrMetric::mean_sinr_db ? m.mean_sinr_db : m.rate_p5;
    m.raw[2] = static_cast<double>(sinr_ok) * inv;
    m.raw[3] = sum_rate * inv;
    m.raw[4] = sum_rate2 > 0.0 ? (m.raw[3] * m.raw[3]) / (sum_rate2 * inv) : 0.0;
    m.raw[6] = sum_interference * inv;
    normalise(m, params);
    return m;
}

//! Convenience overload with its own scratch buffer.
[[nodiscard]] inline Metrics compute_metrics(std::span<const double> serving_mw,
                                             std::span<const double> total_mw,
                                             double connectivity,
                                             const MetricParams& params) {
    std::vector<double> scratch;
    return compute_metrics(serving_mw, total_mw, connectivity, params, scratch);
}

}  // namespace wonder::radio

#endif  // WONDER_RADIO_METRICS_HPP
