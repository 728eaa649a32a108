// The vectorised metric combination (compute_metrics) against the scalar reference
// (compute_metrics_reference) on random fields and on fields of a real scene, plus its parts:
// the vector logarithm, the histogram selection, and the agreement of the per-CPU clones.
//
// Tolerance: the fractions (mu1, mu3, mu6) are counts and must match exactly; every other value
// within 1e-12 relative. The two differ only by the logarithm (detail::lanes_log, within 2 ulp
// of std::log) and by summing in 8 lanes instead of one, each a few ulp per cell; over 10^5
// cells that stays below 1e-13 relative.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/physics/a2g_field.hpp>
#include <wonder/physics/metrics.hpp>

#include "physics/fixtures.hpp"

using namespace wonder;
using namespace wonder::physics;

namespace {

constexpr double tolerance = 1e-12;

bool close(double a, double b) {
    return std::abs(a - b) <= tolerance * std::max({std::abs(a), std::abs(b), 1e-300});
}

void check_same(const Metrics& fast, const Metrics& ref) {
    CHECK(fast.cells == ref.cells);
    CHECK(fast.raw[0] == ref.raw[0]);
    CHECK(fast.raw[2] == ref.raw[2]);
    CHECK(fast.raw[5] == ref.raw[5]);
    for (const std::size_t k : {1, 3, 4, 6}) {
        CAPTURE(k);
        CAPTURE(fast.raw[k]);
        CAPTURE(ref.raw[k]);
        CHECK(close(fast.raw[k], ref.raw[k]));
    }
    CHECK(close(fast.mean_sinr_db, ref.mean_sinr_db));
    CHECK(close(fast.rate_p5, ref.rate_p5));
    CHECK(close(fast.score, ref.score));
}

// A random field: serving powers log-uniform over [10^lo, 10^hi] mW, a fraction `dark` of cells
// unreached (0 mW), interference up to 100 times the serving power.
void random_field(Rng& rng,
                  std::size_t n,
                  double dark,
                  double lo,
                  double hi,
                  std::vector<double>& serving,
                  std::vector<double>& total) {
    serving.assign(n, 0.0);
    total.assign(n, 0.0);
    for (std::size_t c = 0; c < n; ++c) {
        if (rng.uniform() < dark) {
            continue;
        }
        serving[c] = std::pow(10.0, lo + (hi - lo) * rng.uniform());
        total[c] = serving[c] * (1.0 + 100.0 * rng.uniform() * rng.uniform());
    }
}

}  // namespace

TEST_CASE("the logarithm's tables are ln(1 + j/16) and ln 2, split exactly as documented") {
    // Independent reference: long double (64-bit mantissa) logarithms.
    for (std::size_t j = 0; j < 16; ++j) {
        CAPTURE(j);
        const double hi = physics::detail::ln_table_hi[j];
        const double lo = physics::detail::ln_table_lo[j];
        CHECK(std::ldexp(hi, 32) == std::round(std::ldexp(hi, 32)));  // 32 fractional bits
        const long double want = std::log(1.0L + static_cast<long double>(j) / 16.0L);
        CHECK(std::abs(static_cast<long double>(hi) + static_cast<long double>(lo) - want) <=
              1e-19L);
    }
    const double hi = physics::detail::ln2_hi;
    CHECK(std::ldexp(hi, 21) == std::round(std::ldexp(hi, 21)));  // so e * hi is exact, |e| < 2^11
    const long double ln2 = std::log(2.0L);
    CHECK(std::abs(static_cast<long double>(hi) + physics::detail::ln2_lo - ln2) <= 1e-19L);
}

TEST_CASE("lanes_log is within 2 ulp of std::log over the whole normal range") {
    Rng rng(derive_seed(7, 1));
    double worst = 0.0;
    for (int i = 0; i < 60000; ++i) {
        physics::detail::Lanes x;
        for (std::size_t j = 0; j < physics::detail::lane_count; ++j) {
            // A third over the whole range, a third over [0.4, 2.4) (where e ln 2 and the table
            // value can cancel), a third within 1e-3 of 1 (where the result is small).
            if (i % 3 == 0) {
                x[j] = std::ldexp(1.0 + rng.uniform(), static_cast<int>(rng.below(2040)) - 1020);
            } else if (i % 3 == 1) {
                x[j] = 0.4 + 2.0 * rng.uniform();
            } else {
                x[j] = 1.0 + (rng.uniform() - 0.5) * 1e-3;
            }
        }
        if (i == 0) {
            x[0] = 1.0;
            x[1] = std::numeric_limits<double>::min();
            x[2] = std::numeric_limits<double>::max();
            x[3] = std::nextafter(1.0, 2.0);
            x[4] = std::nextafter(1.0, 0.0);
            x[5] = std::numbers::sqrt2;
            x[6] = 1.0 - 1.0 / 64.0;  // where rounding to the nearest table point changes e
            x[7] = std::nextafter(1.0 - 1.0 / 64.0, 0.0);
        }
        physics::detail::Lanes y = x;
        physics::detail::lanes_log<8>(y);
        // The narrower widths of the AVX2 and SSE2 clones give the same bits.
        for (std::size_t h = 0; h < 2; ++h) {
            physics::detail::Simd<4>::D x4;
            for (std::size_t j = 0; j < 4; ++j) {
                x4[j] = x[4 * h + j];
            }
            physics::detail::lanes_log<4>(x4);
            for (std::size_t j = 0; j < 4; ++j) {
                const double got = x4[j];  // (a vector element cannot bind to doctest's reference)
                REQUIRE(got == double{y[4 * h + j]});
            }
        }
        for (std::size_t h = 0; h < 4; ++h) {
            physics::detail::Simd<2>::D x2{x[2 * h], x[2 * h + 1]};
            physics::detail::lanes_log<2>(x2);
            const double got0 = x2[0];
            const double got1 = x2[1];
            REQUIRE(got0 == double{y[2 * h]});
            REQUIRE(got1 == double{y[2 * h + 1]});
        }
        for (std::size_t j = 0; j < physics::detail::lane_count; ++j) {
            const double want = std::log(x[j]);
            const double ulp = std::abs(std::nextafter(want, 0.0) - want);
            const double err = want == 0.0 ? std::abs(y[j]) : std::abs(y[j] - want) / ulp;
            worst = std::max(worst, err);
        }
    }
    CAPTURE(worst);
    CHECK(worst <= 2.0);
}

TEST_CASE("select_positive equals nth_element over the positive values") {
    Rng rng(derive_seed(7, 2));
    for (const std::size_t n : {1, 2, 7, 100, 5000}) {
        std::vector<double> v(n);
        for (auto& x : v) {
            const double r = rng.uniform();
            x = r < 0.2 ? 0.0 : (r < 0.3 ? 42.0 : std::pow(10.0, 12.0 * rng.uniform()));
        }
        std::vector<double> pos;
        for (const double x : v) {
            if (x > 0.0) {
                pos.push_back(x);
            }
        }
        if (pos.empty()) {
            continue;
        }
        const double lo = *std::min_element(pos.begin(), pos.end());
        const double hi = *std::max_element(pos.begin(), pos.end());
        std::sort(pos.begin(), pos.end());
        for (std::size_t k = 0; k < pos.size(); k += std::max<std::size_t>(1, pos.size() / 17)) {
            auto copy = v;
            CHECK(physics::detail::select_positive(copy, k, lo, hi) == pos[k]);
        }
    }
}

TEST_CASE("fast metrics match the reference on random fields") {
    Rng rng(derive_seed(7, 3));
    MetricParams p;
    p.noise_mw = 1.995e-9;
    std::vector<double> serving;
    std::vector<double> total;
    std::vector<double> scratch;
    for (const std::size_t n : {1, 3, 8, 9, 15, 16, 17, 1000, 68001}) {
        for (const double dark : {0.0, 0.02, 0.5, 1.0}) {
            for (const SinrMetric mu2 : {SinrMetric::mean_sinr_db, SinrMetric::rate_p5}) {
                CAPTURE(n);
                CAPTURE(dark);
                p.mu2 = mu2;
                random_field(rng, n, dark, -14.0, -4.0, serving, total);
                check_same(compute_metrics(serving, total, 0.7, p, scratch),
                           compute_metrics_reference(serving, total, 0.7, p));
            }
        }
    }
    // Every SINR at or below the floor, and far above the 30 dB reference.
    random_field(rng, 999, 0.0, -20.0, -15.0, serving, total);
    check_same(compute_metrics(serving, total, 1.0, p),
               compute_metrics_reference(serving, total, 1.0, p));
    random_field(rng, 999, 0.0, 0.0, 3.0, serving, total);
    check_same(compute_metrics(serving, total, 1.0, p),
               compute_metrics_reference(serving, total, 1.0, p));
}

TEST_CASE("the per-CPU clones of the metric pass give bit-identical sums") {
    Rng rng(derive_seed(7, 4));
    std::vector<double> serving;
    std::vector<double> total;
    random_field(rng, 10007, 0.01, -14.0, -4.0, serving, total);
    const physics::detail::MetricConstants k{.coverage_mw = 1e-9,
                                             .sinr_min = 1.0,
                                             .floor_db = -30.0,
                                             .floor_sinr = 1e-3,
                                             .noise = 2e-9,
                                             .db_per_ln = 10.0 / std::numbers::ln10,
                                             .rate_per_ln = 1e8 / std::numbers::ln2};
    std::vector<double> r0(serving.size());
    std::vector<double> r1(serving.size());
    const auto base = physics::detail::metric_pass_baseline(serving.data(), total.data(),
                                                            serving.size(), k, r0.data());
    const auto same = [&](const physics::detail::MetricSums& s) {
        CHECK(s.db == base.db);
        CHECK(s.rate == base.rate);
        CHECK(s.rate2 == base.rate2);
        CHECK(s.interference == base.interference);
        CHECK(s.covered == base.covered);
        CHECK(s.sinr_ok == base.sinr_ok);
        CHECK(s.zero_rates == base.zero_rates);
        CHECK(r1 == r0);
    };
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2")) {
        same(physics::detail::metric_pass_avx2(serving.data(), total.data(), serving.size(), k,
                                               r1.data()));
    }
    if (__builtin_cpu_supports("avx512f")) {
        same(physics::detail::metric_pass_avx512(serving.data(), total.data(), serving.size(), k,
                                                 r1.data()));
    }

    // The incremental path: block sums of a base, then the delta pass over some blocks of a
    // changed field (including the last, partial block).
    const std::size_t block_count = (serving.size() + 7) / 8;
    std::vector<physics::detail::BlockSums> sums0(block_count);
    std::vector<physics::detail::BlockSums> sums1(block_count);
    (void)physics::detail::metric_pass_baseline(serving.data(), total.data(), serving.size(), k,
                                                r0.data(), sums0.data());
    std::vector<double> serving2 = serving;
    std::vector<double> total2 = total;
    std::vector<std::uint32_t> blocks;
    for (std::uint32_t b = 0; b < block_count; b += 1 + static_cast<std::uint32_t>(rng.below(5))) {
        blocks.push_back(b);
        for (std::size_t c = b * 8U; c < std::min<std::size_t>(serving.size(), b * 8U + 8U); ++c) {
            serving2[c] *= 1.5;
            total2[c] *= 1.25;
        }
    }
    if (blocks.back() != block_count - 1) {
        blocks.push_back(static_cast<std::uint32_t>(block_count - 1));
    }
    std::vector<double> d0(serving.size());
    std::vector<double> d1(serving.size());
    const auto delta = physics::detail::metric_delta_pass_baseline(
        serving2.data(), total2.data(), serving.size(), blocks.data(), blocks.size(), k,
        sums0.data(), d0.data());
    const auto same_incremental = [&](const physics::detail::MetricSums& s) {
        for (std::size_t b = 0; b < block_count; ++b) {
            CAPTURE(b);
            REQUIRE(sums1[b].db == sums0[b].db);
            REQUIRE(sums1[b].rate2 == sums0[b].rate2);
            REQUIRE(sums1[b].counts == sums0[b].counts);
        }
        CHECK(s.db == delta.db);
        CHECK(s.rate == delta.rate);
        CHECK(s.rate2 == delta.rate2);
        CHECK(s.interference == delta.interference);
        CHECK(s.covered == delta.covered);
        CHECK(s.sinr_ok == delta.sinr_ok);
        CHECK(s.zero_rates == delta.zero_rates);
        CHECK(d1 == d0);
    };
    if (__builtin_cpu_supports("avx2")) {
        (void)physics::detail::metric_pass_avx2(serving.data(), total.data(), serving.size(), k,
                                                r1.data(), sums1.data());
        same_incremental(physics::detail::metric_delta_pass_avx2(
            serving2.data(), total2.data(), serving.size(), blocks.data(), blocks.size(), k,
            sums1.data(), d1.data()));
    }
    if (__builtin_cpu_supports("avx512f")) {
        (void)physics::detail::metric_pass_avx512(serving.data(), total.data(), serving.size(), k,
                                                  r1.data(), sums1.data());
        same_incremental(physics::detail::metric_delta_pass_avx512(
            serving2.data(), total2.data(), serving.size(), blocks.data(), blocks.size(), k,
            sums1.data(), d1.data()));
    }
}

TEST_CASE("fast metrics match the reference on fields of a procedural city") {
    const Scene scene = testing::small_city(3);
    const EmbreeScene tracer(scene.mesh);
    ThreadPool pool(2);
    const ServiceCells cells(scene.grid, scene.ground_z);
    const GainMapBuilder builder(scene, tracer, cells, pool);
    Rng rng(derive_seed(7, 5));
    std::vector<std::shared_ptr<const GainMap>> maps;
    for (const Vec3& position : testing::uav_positions(scene, rng, 10)) {
        maps.push_back(std::make_shared<const GainMap>(builder.build(position)));
    }
    MetricParams p;
    p.noise_mw = builder.params().noise_mw();
    for (const std::size_t uavs : {1, 3, 10}) {
        RadioField field(cells.size(), builder.params().eirp_mw());
        field.assign({maps.begin(), maps.begin() + static_cast<std::ptrdiff_t>(uavs)});
        for (const SinrMetric mu2 : {SinrMetric::mean_sinr_db, SinrMetric::rate_p5}) {
            CAPTURE(uavs);
            p.mu2 = mu2;
            check_same(compute_metrics(field.serving(), field.total(), 0.9, p),
                       compute_metrics_reference(field.serving(), field.total(), 0.9, p));
        }
    }
}

TEST_CASE("incremental metrics of one UAV moved match full recomputation") {
    const Scene scene = testing::small_city(4);
    const EmbreeScene tracer(scene.mesh);
    ThreadPool pool(2);
    const ServiceCells cells(scene.grid, scene.ground_z);
    const GainMapBuilder builder(scene, tracer, cells, pool);
    Rng rng(derive_seed(7, 6));
    std::vector<std::shared_ptr<const GainMap>> maps;
    for (const Vec3& position : testing::uav_positions(scene, rng, 16)) {
        maps.push_back(std::make_shared<const GainMap>(builder.build(position)));
    }
    MetricParams p;
    p.noise_mw = builder.params().noise_mw();
    for (const SinrMetric mu2 : {SinrMetric::mean_sinr_db, SinrMetric::rate_p5}) {
        p.mu2 = mu2;
        RadioField field(cells.size(), builder.params().eirp_mw());
        field.assign({maps.begin(), maps.begin() + 10});
        IncrementalMetrics incremental;
        const Metrics base = incremental.assign(field.serving(), field.total(), 1.0, p);
        const Metrics full_base = compute_metrics(field.serving(), field.total(), 1.0, p);
        CHECK(base.raw == full_base.raw);  // assign is compute_metrics exactly
        CHECK(base.score == full_base.score);
        std::vector<double> serving;
        std::vector<double> total;
        std::vector<std::uint32_t> blocks;
        std::vector<double> full_serving;
        std::vector<double> full_total;
        for (std::size_t uav = 0; uav < 10; ++uav) {
            for (std::size_t spare = 10; spare < maps.size(); ++spare) {
                CAPTURE(uav);
                CAPTURE(spare);
                field.preview_replace_blocks(uav, *maps[spare], serving, total, blocks);
                field.preview_replace(uav, *maps[spare], full_serving, full_total);
                for (const std::uint32_t b : blocks) {
                    for (std::size_t c = std::size_t{b} * 8;
                         c < std::min(cells.size(), std::size_t{b} * 8 + 8); ++c) {
                        REQUIRE(serving[c] == full_serving[c]);
                        REQUIRE(total[c] == full_total[c]);
                    }
                }
                const Metrics inc = incremental.update(serving, total, blocks, 0.5);
                check_same(inc, compute_metrics(full_serving, full_total, 0.5, p));
                check_same(inc, compute_metrics_reference(full_serving, full_total, 0.5, p));
            }
        }
    }
}
