// The clipped Huber value loss against values computed by hand on both sides of delta and of
// the clip, with and without value normalisation, and its gradient against central finite
// differences.
#include <cmath>
#include <cstdint>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/value_loss.hpp>
#include <wonder/nn/value_norm.hpp>

#include "nn/fixtures.hpp"

using namespace wonder;
using namespace wonder::nn;
using wonder::nn::testing::numeric_gradient;
using wonder::nn::testing::random_matrix;

TEST_CASE("clipped value loss: hand values on both sides of delta 10 and of the clip 0.2") {
    // Columns: v, v_old, target; v_c = v_old + clamp(v - v_old, -0.2, 0.2); l = max(H(t - v),
    // H(t - v_c)); dl/dv the chosen branch's -slope, 0 through a clamp that is active.
    Eigen::MatrixXd v(1, 6);
    Eigen::MatrixXd old(1, 6);
    Eigen::MatrixXd t(1, 6);
    v << 1.1, 1.5, 1.5, 0.1, 1.0, -1.0;
    old << 1.0, 1.0, 1.0, 0.0, 0.0, 0.0;
    t << 2.0, 2.0, 0.0, 25.0, 30.0, 30.0;
    // 0: inside the clip, quadratic: e = 0.9, l = 0.405, dl/dv = -0.9.
    // 1: clipped (v_c = 1.2), quadratic: H(0.5) = 0.125 < H(0.8) = 0.32, the clipped branch: 0.
    // 2: clipped (v_c = 1.2), quadratic: H(-1.5) = 1.125 > H(-1.2) = 0.72: dl/dv = 1.5.
    // 3: inside the clip, linear: e = 24.9, l = 10 (24.9 - 5) = 199, dl/dv = -10.
    // 4: clipped (v_c = 0.2), linear: H(29) = 240 < H(29.8) = 248, the clipped branch: 0.
    // 5: clipped (v_c = -0.2), linear: H(31) = 260 > H(30.2) = 252: dl/dv = -10.
    const double want[6] = {0.405, 0.32, 1.125, 199.0, 248.0, 260.0};
    const double want_grad[6] = {-0.9, 0.0, 1.5, -10.0, 0.0, -10.0};
    for (Eigen::Index i = 0; i < 6; ++i) {
        CAPTURE(i);
        Eigen::MatrixXd g;
        const double l =
            clipped_value_loss(v.col(i), old.col(i), t.col(i), nullptr, ValueLossParams{}, &g);
        CHECK(l == doctest::Approx(want[i]).epsilon(1e-12));
        CHECK(g(0, 0) == doctest::Approx(want_grad[i]).epsilon(1e-12));
    }
    // The batch is the mean of the six, its gradient a sixth of theirs.
    Eigen::MatrixXd g;
    const double l = clipped_value_loss(v, old, t, nullptr, ValueLossParams{}, &g);
    CHECK(l == doctest::Approx((0.405 + 0.32 + 1.125 + 199.0 + 248.0 + 260.0) / 6.0));
    for (Eigen::Index i = 0; i < 6; ++i) {
        CHECK(g(0, i) == doctest::Approx(want_grad[i] / 6.0));
    }
}

TEST_CASE("clipped value loss normalises the returns with the value norm it is given") {
    ValueNorm norm(ValueNormParams{.beta = 0.5});
    Eigen::MatrixXd first(1, 2);
    first << 10.0, 30.0;
    norm.update(first);  // d = 0.5, m = 10, q = 250: mu = 20, var = 500 - 400 = 100
    REQUIRE(norm.mean() == doctest::Approx(20.0));
    REQUIRE(norm.variance() == doctest::Approx(100.0));
    Eigen::MatrixXd returns(1, 2);
    returns << 45.0, 0.0;  // targets (45 - 20) / 10 = 2.5 and -2
    Eigen::MatrixXd v(1, 2);
    Eigen::MatrixXd old(1, 2);
    v << 2.0, 0.0;
    old << 2.1, 0.0;
    // 0: inside the clip: H(0.5) = 0.125. 1: inside: H(-2) = 2. Mean 1.0625.
    CHECK(clipped_value_loss(v, old, returns, &norm) == doctest::Approx(1.0625));
    Eigen::MatrixXd targets(1, 2);
    targets << 2.5, -2.0;
    CHECK(clipped_value_loss(v, old, returns, &norm) ==
          doctest::Approx(clipped_value_loss(v, old, targets, nullptr)));
}

TEST_CASE("clipped value loss gradient matches central finite differences") {
    for (const double delta : {10.0, 0.5}) {
        const std::uint64_t seed = derive_seed(71, 1, static_cast<std::uint64_t>(delta * 10.0));
        CAPTURE(seed);
        CAPTURE(delta);
        Rng rng(seed);
        // Steps v - v_old up to 0.6 (the clip is 0.2), errors up to 3 (both sides of delta 0.5).
        const Eigen::MatrixXd old = random_matrix(rng, 1, 40, 2.0);
        const Eigen::MatrixXd v = old + random_matrix(rng, 1, 40, 0.6);
        const Eigen::MatrixXd returns = random_matrix(rng, 1, 40, 3.0);
        const ValueLossParams params{.clip = 0.2, .huber_delta = delta};
        Eigen::MatrixXd grad;
        (void)clipped_value_loss(v, old, returns, nullptr, params, &grad);
        const Eigen::MatrixXd numeric = numeric_gradient(
            [&](const Eigen::MatrixXd& x) {
                return clipped_value_loss(x, old, returns, nullptr, params);
            },
            v);
        CHECK((grad - numeric).cwiseAbs().maxCoeff() <= 1e-8);
        CHECK((grad.array() == 0.0).count() > 0);  // some samples are on the clamped branch
        CHECK((grad.array() != 0.0).count() > 0);
    }
}

TEST_CASE("clipped value loss refuses mismatched shapes, bad constants and non-finite input") {
    const Eigen::MatrixXd a = Eigen::MatrixXd::Zero(1, 3);
    CHECK_THROWS_WITH_AS((void)clipped_value_loss(a, Eigen::MatrixXd::Zero(1, 2), a, nullptr),
                         doctest::Contains("old values"), Error);
    CHECK_THROWS_WITH_AS((void)clipped_value_loss(a, a, Eigen::MatrixXd::Zero(2, 3), nullptr),
                         doctest::Contains("returns"), Error);
    CHECK_THROWS_WITH_AS((void)clipped_value_loss(a, a, a, nullptr, ValueLossParams{.clip = 0.0}),
                         doctest::Contains("clip 0"), Error);
    CHECK_THROWS_WITH_AS(
        (void)clipped_value_loss(a, a, a, nullptr, ValueLossParams{.huber_delta = -1.0}),
        doctest::Contains("Huber delta -1"), Error);
    Eigen::MatrixXd nan = a;
    nan(0, 1) = std::nan("");
    CHECK_THROWS_WITH_AS((void)clipped_value_loss(a, a, nan, nullptr),
                         doctest::Contains("non-finite"), Error);
}
