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
#ifndef WONDER_PHYSICS_METRICS_HPP
#define WONDER_PHYSICS_METRICS_HPP

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <span>
#include <vector>

#include <wonder/config.hpp>
#include <wonder/error.hpp>

WONDER_EXACT_FP_BEGIN

namespace wonder::physics {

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

namespace detail {
inline void check_metric_inputs(std::span<const double> serving_mw,
                                std::span<const double> total_mw) {
    if (serving_mw.size() != total_mw.size()) {
        wonder::detail::fail(ErrorCode::invalid_input, "metrics: ", serving_mw.size(),
                             " serving powers but ", total_mw.size(), " total powers");
    }
}

//! Metrics of an empty cell set: nothing is covered and the SINR average is the floor, not 0 dB.
[[nodiscard]] inline Metrics empty_metrics(double connectivity, const MetricParams& params) {
    Metrics m;
    m.raw[5] = connectivity;
    m.mean_sinr_db = params.sinr_floor_db;
    m.raw[1] = params.mu2 == SinrMetric::mean_sinr_db ? m.mean_sinr_db : 0.0;
    normalise(m, params);
    return m;
}

//! Index of the nearest-rank 5th percentile (the ceil(0.05 n)-th smallest) among n > 0 values.
[[nodiscard]] inline std::size_t p5_rank(std::size_t n) noexcept {
    const std::size_t rank = static_cast<std::size_t>(std::ceil(0.05 * static_cast<double>(n)));
    return std::min(n - 1, rank == 0 ? 0 : rank - 1);
}
}  // namespace detail

//! The straightforward scalar implementation of compute_metrics (std::log10 and std::log2 per
//! cell, sequential sums, std::nth_element for the percentile). compute_metrics gives the same
//! metrics to within 1e-12 relative (docs/performance.md); tests compare the two.
[[nodiscard]] inline Metrics compute_metrics_reference(std::span<const double> serving_mw,
                                                       std::span<const double> total_mw,
                                                       double connectivity,
                                                       const MetricParams& params,
                                                       std::vector<double>& scratch) {
    detail::check_metric_inputs(serving_mw, total_mw);
    const std::size_t n = serving_mw.size();
    if (n == 0) {
        return detail::empty_metrics(connectivity, params);
    }
    Metrics m;
    m.cells = n;
    m.raw[5] = connectivity;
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
    const std::size_t at = detail::p5_rank(n);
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

//! compute_metrics_reference with its own scratch buffer.
[[nodiscard]] inline Metrics compute_metrics_reference(std::span<const double> serving_mw,
                                                       std::span<const double> total_mw,
                                                       double connectivity,
                                                       const MetricParams& params) {
    std::vector<double> scratch;
    return compute_metrics_reference(serving_mw, total_mw, connectivity, params, scratch);
}

namespace detail {

// ---- Vectorised metric combination ----------------------------------------------------------
//
// The combination is compute-bound on two logarithms per cell, and the standard ones do not
// vectorise without -ffast-math, which must not reach users through the exported target. So the
// kernel below uses its own natural logarithm, written with GCC vector extensions, and is
// compiled three times with function-level target attributes behind a run-time CPU check:
// AVX-512F on vectors of 8 doubles, AVX2 on 4, baseline SSE2 on 2. (Each clone uses its native
// width: GCC 12 turns comparisons and selects on vectors wider than the hardware into scalar
// code, which made an 8-wide AVX2 clone slower than the scalar reference.) Cells are taken in
// blocks of 8 whatever the width, and the sums are kept in 8 lanes (lane j of the accumulator
// holds cells j, j + 8, ...), so every clone does the same IEEE operations in the same order,
// with floating-point contraction switched off: results do not depend on the CPU.

//! A native vector of W doubles (D), 64-bit integers (I, also the mask type of comparisons of D)
//! and unsigned integers (U).
template <std::size_t W>
struct Simd;
template <>
struct Simd<8> {
    using D = double __attribute__((vector_size(64)));
    using I = std::int64_t __attribute__((vector_size(64)));
    using U = std::uint64_t __attribute__((vector_size(64)));
};
template <>
struct Simd<4> {
    using D = double __attribute__((vector_size(32)));
    using I = std::int64_t __attribute__((vector_size(32)));
    using U = std::uint64_t __attribute__((vector_size(32)));
};
template <>
struct Simd<2> {
    using D = double __attribute__((vector_size(16)));
    using I = std::int64_t __attribute__((vector_size(16)));
    using U = std::uint64_t __attribute__((vector_size(16)));
};

//! Cells per block (and lanes of the accumulators), whatever the vector width.
inline constexpr std::size_t lane_count = 8;
//! 8 doubles and their mask type, the widest vectors (AVX-512).
using Lanes = Simd<8>::D;
using LaneMask = Simd<8>::I;

// The logarithm is table-driven (Tang's method): x = 2^e m with m within 1/32 of a table point
// c = 1 + j/16, so ln x = e ln 2 + ln c + ln(m / c), and ln(m / c) = 2 atanh(s) with
// s = (m - c) / (m + c), |s| <= 1/62, takes four series terms. The table holds ln c split in a
// high part with 32 fractional bits, so that e ln2_hi + ln_table_hi[j] is exact, and the rest;
// then the result is accurate to about 2 ulp even where e ln 2 and ln c nearly cancel (x just
// below 1). The points are rounded to, not floored to: m in [1 - 1/32, 2 - 1/32), so 1 itself
// is a table point with ln c = 0 and results near x = 1 keep their relative precision.

//! ln(1 + j/16) rounded to a multiple of 2^-32, j = 0..15 (decimal arithmetic at 60 digits).
// clang-format off
alignas(64) inline constexpr std::array<double, 16> ln_table_hi{
    0x0.0p+0, 0x1.f0a30c0000000p-5, 0x1.e27076e000000p-4, 0x1.5ff3070800000p-3,
    0x1.c8ff7c7800000p-3, 0x1.1675cabc00000p-2, 0x1.4618bc2000000p-2, 0x1.739d7f6c00000p-2,
    0x1.9f323ecc00000p-2, 0x1.c8ff7c7800000p-2, 0x1.f128f5fc00000p-2, 0x1.0be72e4200000p-1,
    0x1.1e85f5e800000p-1, 0x1.307d733400000p-1, 0x1.41d8fe8400000p-1, 0x1.52a2d26600000p-1,
};
// clang-format on
//! ln(1 + j/16) - ln_table_hi[j], rounded to double.
// clang-format off
alignas(64) inline constexpr std::array<double, 16> ln_table_lo{
    0x0.0p+0, 0x1.162a6617cc971p-37, 0x1.57972f4f54400p-35, 0x1.3c9e9e439f105p-34,
    0x1.a9a21ac25d81fp-35, -0x1.459f1fc63382bp-34, 0x1.c5ec27d0b7b38p-34, -0x1.0bfe58c76ceb0p-36,
    -0x1.9ed03525ca264p-40, 0x1.a9a21ac25d81fp-34, -0x1.0f9134ca37c4fp-34, 0x1.4aa0ada625eedp-35,
    -0x1.f7e5f84274cb4p-34, 0x1.e217c3f6b2144p-34, 0x1.9cab99192f30cp-35, -0x1.0e9544620dd44p-35,
};
// clang-format on
//! ln 2 with its low 32 mantissa bits cleared: e * ln2_hi is exact for every binary exponent.
inline constexpr double ln2_hi = 0x1.62e42p-1;
//! ln 2 - ln2_hi, rounded to double (so ln 2 is carried to about 75 bits).
inline constexpr double ln2_lo = 0x1.fdf473de6af28p-22;

//! Replaces W positive, finite, normal doubles by their natural logarithms, within 2 ulp. (In
//! place: vectors passed by value would change the calling convention between the clones.)
template <std::size_t W>
[[gnu::always_inline]] inline void lanes_log(typename Simd<W>::D& x) noexcept {
    using D = typename Simd<W>::D;
    using I = typename Simd<W>::I;
    using U = typename Simd<W>::U;
    const auto bits = __builtin_bit_cast(U, x);
    // Adding half a table step to the bits rounds m to the nearest point; a carry out of the
    // mantissa moves m from just below 2 to just below 1 and increments e, as it should.
    const U rounded = bits + (std::uint64_t{1} << 47U);
    const auto e = __builtin_bit_cast(I, rounded >> 52U) - 1023;
    const auto j = __builtin_bit_cast(I, (rounded >> 48U) & 15U);
    // m = x 2^-e by exponent arithmetic (exact); c = 1 + j/16 from its bits.
    const D m = __builtin_bit_cast(D, bits - __builtin_bit_cast(U, e << 52));
    const D c = __builtin_bit_cast(D, (j << 48) | 0x3FF0000000000000LL);
    D table_hi;
    D table_lo;
#if defined(__clang__)
    constexpr bool two_source_permute = false;  // clang has no __builtin_shuffle
#else
    constexpr bool two_source_permute = W == 8;
#endif
    if constexpr (two_source_permute) {
        D hi_lo;
        D hi_hi;
        D lo_lo;
        D lo_hi;
        std::memcpy(&hi_lo, ln_table_hi.data(), sizeof(hi_lo));
        std::memcpy(&hi_hi, ln_table_hi.data() + W, sizeof(hi_hi));
        std::memcpy(&lo_lo, ln_table_lo.data(), sizeof(lo_lo));
        std::memcpy(&lo_hi, ln_table_lo.data() + W, sizeof(lo_hi));
        table_hi = __builtin_shuffle(hi_lo, hi_hi, j);  // one vpermt2pd
        table_lo = __builtin_shuffle(lo_lo, lo_hi, j);
    } else {
        // Narrower vectors: one load per lane (measured faster on AVX2 than two permutes and a
        // select); also clang's AVX-512 path, the same values.
        for (std::size_t q = 0; q < W; ++q) {
            table_hi[q] = ln_table_hi[static_cast<std::size_t>(j[q])];
            table_lo[q] = ln_table_lo[static_cast<std::size_t>(j[q])];
        }
    }
    const D s = (m - c) / (m + c);  // m - c is exact (Sterbenz)
    const D z = s * s;
    // 2 atanh(s) = 2s (1 + z/3 + z^2/5 + z^3/7 + z^4/9 + ...); the first term left out is
    // below 2^-60 relative.
    const D p = ((z * (1.0 / 9.0) + 1.0 / 7.0) * z + 1.0 / 5.0) * z + 1.0 / 3.0;
    const D s2 = s + s;
    const D ln_m = s2 + s2 * (z * p);
    // e as a double without an int64 -> double conversion (AVX-512F and AVX2 have none): add it
    // to the bits of 1.5 * 2^52, whose unit in the last place is 1, and subtract 1.5 * 2^52.
    constexpr double magic = 0x1.8p52;
    const D ed = __builtin_bit_cast(D, e + __builtin_bit_cast(std::int64_t, magic)) - magic;
    x = (ed * ln2_hi + table_hi) + ((ln_m + table_lo) + ed * ln2_lo);
}

//! Per-lane sums of one pass over the cells (see compute_metrics).
struct MetricSums {
    double db = 0.0;
    double rate = 0.0;
    double rate2 = 0.0;
    double interference = 0.0;
    std::size_t covered = 0;
    std::size_t sinr_ok = 0;
    std::size_t zero_rates = 0;
};

//! Constants of the pass, derived once from MetricParams.
struct MetricConstants {
    double coverage_mw;
    double sinr_min;
    double floor_db;
    double floor_sinr;  //!< below this SINR the cell's dB value is the floor
    double noise;
    double db_per_ln;    //!< 10 / ln 10
    double rate_per_ln;  //!< B / ln 2
};

//! Per-cell values of W cells that enter the sums (zero in lanes that are not valid).
template <std::size_t W>
struct CellValues {
    typename Simd<W>::D db;
    typename Simd<W>::D rate;
    typename Simd<W>::D interference;
    typename Simd<W>::I covered;
    typename Simd<W>::I sinr_ok;
    typename Simd<W>::I zero;
};

//! The values of W cells of serving power s and total power t (mW); lanes where `valid` is 0
//! give zeros.
template <std::size_t W>
[[gnu::always_inline]] inline void cell_values(const typename Simd<W>::D& s,
                                               const typename Simd<W>::D& t,
                                               const typename Simd<W>::I& valid,
                                               const MetricConstants& k,
                                               CellValues<W>& v) noexcept {
    using D = typename Simd<W>::D;
    const D diff = t - s;
    const D interference = diff > 0.0 ? diff : D{};
    const D sinr = s / (interference + k.noise);
    v.covered = valid & (s >= k.coverage_mw);
    v.sinr_ok = valid & (sinr >= k.sinr_min);
    // Below floor_sinr the floor wins; clamping there keeps the logarithm's argument normal.
    D cell_db = sinr > k.floor_sinr ? sinr : D{} + k.floor_sinr;
    lanes_log<W>(cell_db);
    cell_db *= k.db_per_ln;
    const D clamped_db = cell_db > k.floor_db ? cell_db : D{} + k.floor_db;
    v.db = valid ? clamped_db : D{};
    D rate = sinr + 1.0;
    lanes_log<W>(rate);
    // Padded lanes (s = t = 0) already give rate 0 and interference 0; only the floor of the dB
    // value and the zero-rate flag need masking.
    v.rate = rate * k.rate_per_ln;
    v.zero = valid & (v.rate == 0.0);
    v.interference = interference;
}

//! A block of 8 cells as 8 / W vectors of W.
template <std::size_t W>
struct BlockValues {
    static constexpr std::size_t parts = lane_count / W;
    std::array<CellValues<W>, parts> part;

    //! Writes the block's rates to out[0..count).
    [[gnu::always_inline]] void store_rates(double* out, std::size_t count) const noexcept {
        if (count == lane_count) {
            for (std::size_t q = 0; q < parts; ++q) {
                std::memcpy(out + q * W, &part[q].rate, sizeof(part[q].rate));
            }
            return;
        }
        for (std::size_t j = 0; j < count; ++j) {
            out[j] = part[j / W].rate[j % W];
        }
    }
};

//! The values of the 8 cells sp[0..8), tp[0..8), all valid.
template <std::size_t W>
[[gnu::always_inline]] inline void block_values(const double* sp,
                                                const double* tp,
                                                const MetricConstants& k,
                                                BlockValues<W>& v) noexcept {
    using D = typename Simd<W>::D;
    using I = typename Simd<W>::I;
    for (std::size_t q = 0; q < BlockValues<W>::parts; ++q) {
        D s;
        D t;
        std::memcpy(&s, sp + q * W, sizeof(s));
        std::memcpy(&t, tp + q * W, sizeof(t));
        cell_values<W>(s, t, I{} - 1, k, v.part[q]);
    }
}

//! Cells [c, c + count < 8) padded to a full block.
template <std::size_t W>
[[gnu::always_inline]] inline void partial_values(const double* serving,
                                                  const double* total,
                                                  std::size_t c,
                                                  std::size_t count,
                                                  const MetricConstants& k,
                                                  BlockValues<W>& v) noexcept {
    using D = typename Simd<W>::D;
    using I = typename Simd<W>::I;
    for (std::size_t q = 0; q < BlockValues<W>::parts; ++q) {
        D s{};
        D t{};
        I valid{};
        for (std::size_t j = 0; j < W && q * W + j < count; ++j) {
            s[j] = serving[c + q * W + j];
            t[j] = total[c + q * W + j];
            valid[j] = -1;
        }
        cell_values<W>(s, t, valid, k, v.part[q]);
    }
}

//! Lane-wise accumulators of the pass over the cells: 8 lanes as 8 / W vectors.
template <std::size_t W>
struct MetricLanes {
    static constexpr std::size_t parts = lane_count / W;
    std::array<typename Simd<W>::D, parts> db{};
    std::array<typename Simd<W>::D, parts> rate_sum{};
    std::array<typename Simd<W>::D, parts> rate2_sum{};
    std::array<typename Simd<W>::D, parts> interference_sum{};
    std::array<typename Simd<W>::I, parts> covered{};
    std::array<typename Simd<W>::I, parts> sinr_ok{};
    std::array<typename Simd<W>::I, parts> zero{};

    [[gnu::always_inline]] void add(const BlockValues<W>& v) noexcept {
        for (std::size_t q = 0; q < parts; ++q) {
            const CellValues<W>& x = v.part[q];
            db[q] += x.db;
            rate_sum[q] += x.rate;
            rate2_sum[q] += x.rate * x.rate;
            interference_sum[q] += x.interference;
            covered[q] -= x.covered;  // masks are -1 where true
            sinr_ok[q] -= x.sinr_ok;
            zero[q] -= x.zero;
        }
    }

    [[gnu::always_inline]] MetricSums reduce() const noexcept {
        MetricSums out;
        for (std::size_t lane = 0; lane < lane_count; ++lane) {  // lane 0 first: a fixed order
            const std::size_t q = lane / W;
            const std::size_t j = lane % W;
            out.db += db[q][j];
            out.rate += rate_sum[q][j];
            out.rate2 += rate2_sum[q][j];
            out.interference += interference_sum[q][j];
            out.covered += static_cast<std::size_t>(covered[q][j]);
            out.sinr_ok += static_cast<std::size_t>(sinr_ok[q][j]);
            out.zero_rates += static_cast<std::size_t>(zero[q][j]);
        }
        return out;
    }
};

//! Sums over one block of 8 cells of a base field, kept by IncrementalMetrics so that taking
//! the block back out of the field's sums costs four additions, not a recomputation.
struct BlockSums {
    double db;
    double rate;
    double rate2;
    double interference;
    std::uint32_t counts;  //!< covered | sinr_ok << 8 | zero rates << 16

    template <std::size_t W>
    [[gnu::always_inline]] static BlockSums of(const BlockValues<W>& v) noexcept {
        BlockSums b{0.0, 0.0, 0.0, 0.0, 0};
        std::uint32_t covered = 0;
        std::uint32_t sinr_ok = 0;
        std::uint32_t zero = 0;
        for (std::size_t lane = 0; lane < lane_count; ++lane) {
            const CellValues<W>& x = v.part[lane / W];
            const std::size_t j = lane % W;
            b.db += x.db[j];
            b.rate += x.rate[j];
            b.rate2 += x.rate[j] * x.rate[j];
            b.interference += x.interference[j];
            covered += x.covered[j] != 0 ? 1U : 0U;
            sinr_ok += x.sinr_ok[j] != 0 ? 1U : 0U;
            zero += x.zero[j] != 0 ? 1U : 0U;
        }
        b.counts = covered | (sinr_ok << 8U) | (zero << 16U);
        return b;
    }
};

//! One pass: per-cell SINR, the dB value and the rate, summed lane-wise; rates go to `rates`,
//! each block's sums to `block_sums` when it is not null. Cells are processed 8 at a time; the
//! last partial block is padded and its lanes masked out.
template <std::size_t W>
[[gnu::always_inline]] inline MetricSums metric_pass(const double* serving,
                                                     const double* total,
                                                     std::size_t n,
                                                     const MetricConstants& k,
                                                     double* rates,
                                                     BlockSums* block_sums) noexcept {
    MetricLanes<W> acc;
    BlockValues<W> v;
    std::size_t c = 0;
    for (; c + lane_count <= n; c += lane_count) {
        block_values<W>(serving + c, total + c, k, v);
        acc.add(v);
        v.store_rates(rates + c, lane_count);
        if (block_sums != nullptr) {
            block_sums[c / lane_count] = BlockSums::of(v);
        }
    }
    if (c < n) {
        partial_values<W>(serving, total, c, n - c, k, v);
        acc.add(v);
        v.store_rates(rates + c, n - c);
        if (block_sums != nullptr) {
            block_sums[c / lane_count] = BlockSums::of(v);
        }
    }
    return acc.reduce();
}

//! The change of the sums when the blocks of 8 cells listed in `blocks` change from the base
//! (whose block sums are `base`) to the values of (serving, total); their new rates go to
//! `rates`.
template <std::size_t W>
[[gnu::always_inline]] inline MetricSums metric_delta_pass(const double* serving,
                                                           const double* total,
                                                           std::size_t n,
                                                           const std::uint32_t* blocks,
                                                           std::size_t block_count,
                                                           const MetricConstants& k,
                                                           const BlockSums* base,
                                                           double* rates) noexcept {
    MetricLanes<W> acc;
    BlockValues<W> fresh;
    BlockSums old{0.0, 0.0, 0.0, 0.0, 0};
    std::size_t old_covered = 0;
    std::size_t old_sinr_ok = 0;
    std::size_t old_zero = 0;
    for (std::size_t b = 0; b < block_count; ++b) {
        const std::size_t c = std::size_t{blocks[b]} * lane_count;
        const std::size_t count = std::min(lane_count, n - c);
        if (count == lane_count) {
            block_values<W>(serving + c, total + c, k, fresh);
        } else {
            partial_values<W>(serving, total, c, count, k, fresh);
        }
        fresh.store_rates(rates + c, count);
        acc.add(fresh);
        const BlockSums& o = base[blocks[b]];
        old.db += o.db;
        old.rate += o.rate;
        old.rate2 += o.rate2;
        old.interference += o.interference;
        old_covered += o.counts & 0xFFU;
        old_sinr_ok += (o.counts >> 8U) & 0xFFU;
        old_zero += o.counts >> 16U;
    }
    MetricSums out = acc.reduce();
    out.db -= old.db;
    out.rate -= old.rate;
    out.rate2 -= old.rate2;
    out.interference -= old.interference;
    // Unsigned wrap-around: the caller adds these differences to the base's counts.
    out.covered -= old_covered;
    out.sinr_ok -= old_sinr_ok;
    out.zero_rates -= old_zero;
    return out;
}

// The clones. Each is the same template at its CPU's native width.
[[gnu::target("avx512f")]] WONDER_NO_FP_CONTRACT inline MetricSums metric_pass_avx512(
    const double* serving,
    const double* total,
    std::size_t n,
    const MetricConstants& k,
    double* rates,
    BlockSums* block_sums = nullptr) noexcept {
    return metric_pass<8>(serving, total, n, k, rates, block_sums);
}
[[gnu::target("avx2")]] WONDER_NO_FP_CONTRACT inline MetricSums metric_pass_avx2(
    const double* serving,
    const double* total,
    std::size_t n,
    const MetricConstants& k,
    double* rates,
    BlockSums* block_sums = nullptr) noexcept {
    return metric_pass<4>(serving, total, n, k, rates, block_sums);
}
WONDER_NO_FP_CONTRACT inline MetricSums metric_pass_baseline(
    const double* serving,
    const double* total,
    std::size_t n,
    const MetricConstants& k,
    double* rates,
    BlockSums* block_sums = nullptr) noexcept {
    return metric_pass<2>(serving, total, n, k, rates, block_sums);
}

[[gnu::target("avx512f")]] WONDER_NO_FP_CONTRACT inline MetricSums metric_delta_pass_avx512(
    const double* serving,
    const double* total,
    std::size_t n,
    const std::uint32_t* blocks,
    std::size_t block_count,
    const MetricConstants& k,
    const BlockSums* base,
    double* rates) noexcept {
    return metric_delta_pass<8>(serving, total, n, blocks, block_count, k, base, rates);
}
[[gnu::target("avx2")]] WONDER_NO_FP_CONTRACT inline MetricSums metric_delta_pass_avx2(
    const double* serving,
    const double* total,
    std::size_t n,
    const std::uint32_t* blocks,
    std::size_t block_count,
    const MetricConstants& k,
    const BlockSums* base,
    double* rates) noexcept {
    return metric_delta_pass<4>(serving, total, n, blocks, block_count, k, base, rates);
}
WONDER_NO_FP_CONTRACT inline MetricSums metric_delta_pass_baseline(const double* serving,
                                                                   const double* total,
                                                                   std::size_t n,
                                                                   const std::uint32_t* blocks,
                                                                   std::size_t block_count,
                                                                   const MetricConstants& k,
                                                                   const BlockSums* base,
                                                                   double* rates) noexcept {
    return metric_delta_pass<2>(serving, total, n, blocks, block_count, k, base, rates);
}

//! 2 with AVX-512F, 1 with AVX2, else 0; asked once.
[[nodiscard]] inline int simd_level() noexcept {
    static const int level = [] {
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx512f") ? 2 : (__builtin_cpu_supports("avx2") ? 1 : 0);
    }();
    return level;
}

//! The pass for the CPU this runs on.
inline MetricSums metric_pass_dispatch(const double* serving,
                                       const double* total,
                                       std::size_t n,
                                       const MetricConstants& k,
                                       double* rates,
                                       BlockSums* block_sums = nullptr) noexcept {
    switch (simd_level()) {
        case 2:
            return metric_pass_avx512(serving, total, n, k, rates, block_sums);
        case 1:
            return metric_pass_avx2(serving, total, n, k, rates, block_sums);
        default:
            return metric_pass_baseline(serving, total, n, k, rates, block_sums);
    }
}

//! The delta pass for the CPU this runs on.
inline MetricSums metric_delta_dispatch(const double* serving,
                                        const double* total,
                                        std::size_t n,
                                        std::span<const std::uint32_t> blocks,
                                        const MetricConstants& k,
                                        const BlockSums* base,
                                        double* rates) noexcept {
    switch (simd_level()) {
        case 2:
            return metric_delta_pass_avx512(serving, total, n, blocks.data(), blocks.size(), k,
                                            base, rates);
        case 1:
            return metric_delta_pass_avx2(serving, total, n, blocks.data(), blocks.size(), k, base,
                                          rates);
        default:
            return metric_delta_pass_baseline(serving, total, n, blocks.data(), blocks.size(), k,
                                              base, rates);
    }
}

//! The k-th smallest (0-based) positive value of v, which holds non-negative doubles with
//! positive ones in [lo, hi]; v is reordered. Same value as std::nth_element over the positive
//! values: non-negative doubles order like their bit patterns, so one histogram pass over 4096
//! buckets of the bit range finds the bucket holding rank k, and only that bucket is selected.
[[nodiscard]] inline double select_positive(std::span<double> v,
                                            std::size_t k,
                                            double lo,
                                            double hi) {
    const std::uint64_t lo_bits = std::bit_cast<std::uint64_t>(lo);
    const std::uint64_t range = std::bit_cast<std::uint64_t>(hi) - lo_bits;
    constexpr std::size_t buckets = 4096;
    unsigned shift = 0;
    while ((range >> shift) >= buckets) {
        ++shift;
    }
    std::array<std::uint32_t, buckets> hist{};
    for (const double x : v) {
        if (x > 0.0) {
            ++hist[(std::bit_cast<std::uint64_t>(x) - lo_bits) >> shift];
        }
    }
    std::size_t below = 0;
    std::size_t b = 0;
    while (below + hist[b] <= k) {
        below += hist[b];
        ++b;
    }
    std::size_t kept = 0;
    for (const double x : v) {
        if (x > 0.0 && ((std::bit_cast<std::uint64_t>(x) - lo_bits) >> shift) == b) {
            v[kept++] = x;
        }
    }
    const auto first = v.begin();
    std::nth_element(first, first + static_cast<std::ptrdiff_t>(k - below),
                     first + static_cast<std::ptrdiff_t>(kept));
    return v[k - below];
}

}  // namespace detail

namespace detail {

[[nodiscard]] inline MetricConstants metric_constants(const MetricParams& params) {
    return {.coverage_mw = std::pow(10.0, params.coverage_threshold_dbm / 10.0),
            .sinr_min = std::pow(10.0, params.sinr_threshold_db / 10.0),
            .floor_db = params.sinr_floor_db,
            .floor_sinr = std::max(std::numeric_limits<double>::min(),
                                   std::pow(10.0, params.sinr_floor_db / 10.0)),
            .noise = params.noise_mw,
            .db_per_ln = 10.0 / std::numbers::ln10,
            .rate_per_ln = params.bandwidth_hz / std::numbers::ln2};
}

//! Metrics from the sums of a pass over n > 0 cells; `rates` holds every cell's rate (reordered
//! when the percentile needs a selection).
[[nodiscard]] inline Metrics finish_metrics(const MetricSums& sums,
                                            std::size_t n,
                                            double connectivity,
                                            const MetricParams& params,
                                            std::span<double> rates) {
    Metrics m;
    m.cells = n;
    m.raw[5] = connectivity;
    const double inv = 1.0 / static_cast<double>(n);
    m.mean_sinr_db = sums.db * inv;
    const std::size_t at = p5_rank(n);
    if (sums.zero_rates > at) {
        m.rate_p5 = 0.0;  // the at-th smallest is one of the zeros; no selection needed
    } else {
        // Rare on real scenes (unreached cells usually cover the 5th percentile), so the range
        // of the positive rates is found here rather than in the vector pass.
        double lo = std::numeric_limits<double>::infinity();
        double hi = 0.0;
        for (const double r : rates) {
            if (r > 0.0) {
                lo = std::min(lo, r);
                hi = std::max(hi, r);
            }
        }
        m.rate_p5 = select_positive(rates, at - sums.zero_rates, lo, hi);
    }
    m.raw[0] = static_cast<double>(sums.covered) * inv;
    m.raw[1] = params.mu2 == SinrMetric::mean_sinr_db ? m.mean_sinr_db : m.rate_p5;
    m.raw[2] = static_cast<double>(sums.sinr_ok) * inv;
    m.raw[3] = sums.rate * inv;
    m.raw[4] = sums.rate2 > 0.0 ? (m.raw[3] * m.raw[3]) / (sums.rate2 * inv) : 0.0;
    m.raw[6] = sums.interference * inv;
    normalise(m, params);
    return m;
}

}  // namespace detail

//! Computes mu_1..mu_7 over the cells from serving and total power (mW) and connectivity C.
//! `scratch` holds the per-cell rates for the percentile (reused to avoid allocation).
//! Throws wonder::Error when the arrays differ in length; an empty cell set gives zeros.
//!
//! The vectorised implementation (detail::metric_pass): coverage and the SINR threshold are
//! compared in the linear domain, the two logarithms per cell come from detail::lanes_log, sums
//! are kept in 8 lanes, and the percentile is a histogram selection. Matches
//! compute_metrics_reference to within 1e-12 relative on every metric (the fractions exactly);
//! the result is the same on every x86-64 CPU.
[[nodiscard]] inline Metrics compute_metrics(std::span<const double> serving_mw,
                                             std::span<const double> total_mw,
                                             double connectivity,
                                             const MetricParams& params,
                                             std::vector<double>& scratch) {
    detail::check_metric_inputs(serving_mw, total_mw);
    const std::size_t n = serving_mw.size();
    if (n == 0) {
        return detail::empty_metrics(connectivity, params);
    }
    scratch.resize(n);
    const detail::MetricConstants k = detail::metric_constants(params);
    const detail::MetricSums sums =
        detail::metric_pass_dispatch(serving_mw.data(), total_mw.data(), n, k, scratch.data());
    return detail::finish_metrics(sums, n, connectivity, params, scratch);
}
//! Convenience overload with its own scratch buffer.
[[nodiscard]] inline Metrics compute_metrics(std::span<const double> serving_mw,
                                             std::span<const double> total_mw,
                                             double connectivity,
                                             const MetricParams& params) {
    std::vector<double> scratch;
    return compute_metrics(serving_mw, total_mw, connectivity, params, scratch);
}

//! Metrics of a base field with its per-cell values kept, so that a field differing from it only
//! in some blocks of 8 cells (one UAV moved: RadioField::preview_replace_blocks lists them) gets
//! its metrics by recomputing those blocks alone: the base sums plus the blocks' differences.
//! assign() gives exactly compute_metrics; update() gives compute_metrics of the changed field to
//! within the rounding of those few additions (1e-12 relative, the fractions exactly; tested).
class IncrementalMetrics {
public:
    //! Block size, in cells, of the blocks update() takes.
    static constexpr std::size_t block = detail::lane_count;

    //! Metrics of the base field (serving, total), which is kept.
    Metrics assign(std::span<const double> serving_mw,
                   std::span<const double> total_mw,
                   double connectivity,
                   const MetricParams& params) {
        detail::check_metric_inputs(serving_mw, total_mw);
        params_ = params;
        k_ = detail::metric_constants(params);
        n_ = serving_mw.size();
        if (n_ == 0) {
            return detail::empty_metrics(connectivity, params);
        }
        rates_.resize(n_);
        block_sums_.resize((n_ + block - 1) / block);
        base_ = detail::metric_pass_dispatch(serving_mw.data(), total_mw.data(), n_, k_,
                                             rates_.data(), block_sums_.data());
        scratch_.assign(rates_.begin(), rates_.end());
        return detail::finish_metrics(base_, n_, connectivity, params_, scratch_);
    }

    //! Metrics of the field that equals the base outside the listed blocks (ascending block
    //! indices, cell c in block c / block) and (serving, total) inside them; entries of
    //! serving and total outside those blocks are not read.
    Metrics update(std::span<const double> serving_mw,
                   std::span<const double> total_mw,
                   std::span<const std::uint32_t> blocks,
                   double connectivity) {
        if (serving_mw.size() != n_ || total_mw.size() != n_) {
            wonder::detail::fail(ErrorCode::invalid_input,
                                 "incremental metrics: ", serving_mw.size(), " serving and ",
                                 total_mw.size(), " total powers for a base of ", n_, " cells");
        }
        if (n_ == 0) {
            return detail::empty_metrics(connectivity, params_);
        }
        fresh_rates_.resize(n_);
        const detail::MetricSums d =
            detail::metric_delta_dispatch(serving_mw.data(), total_mw.data(), n_, blocks, k_,
                                          block_sums_.data(), fresh_rates_.data());
        detail::MetricSums sums = base_;
        sums.db += d.db;
        sums.rate += d.rate;
        sums.rate2 += d.rate2;
        sums.interference += d.interference;
        // Unsigned wrap-around adds the (possibly negative) count differences exactly.
        sums.covered += d.covered;
        sums.sinr_ok += d.sinr_ok;
        sums.zero_rates += d.zero_rates;
        if (sums.zero_rates <= detail::p5_rank(n_)) {
            // The percentile needs every rate: the base's with the changed blocks replaced.
            scratch_.assign(rates_.begin(), rates_.end());
            for (const std::uint32_t b : blocks) {
                const std::size_t c = std::size_t{b} * block;
                const std::size_t end = std::min(n_, c + block);
                std::copy(fresh_rates_.begin() + static_cast<std::ptrdiff_t>(c),
                          fresh_rates_.begin() + static_cast<std::ptrdiff_t>(end),
                          scratch_.begin() + static_cast<std::ptrdiff_t>(c));
            }
        }
        return detail::finish_metrics(sums, n_, connectivity, params_, scratch_);
    }

    //! Number of cells of the base.
    [[nodiscard]] std::size_t size() const noexcept { return n_; }

private:
    MetricParams params_;
    detail::MetricConstants k_{};
    std::size_t n_ = 0;
    detail::MetricSums base_;
    std::vector<double> rates_;
    std::vector<detail::BlockSums> block_sums_;
    std::vector<double> fresh_rates_;
    std::vector<double> scratch_;
};

}  // namespace wonder::physics

WONDER_EXACT_FP_END

#endif  // WONDER_PHYSICS_METRICS_HPP
