// ValueNorm against a closed form: after a known sequence of batches its mean and variance are
// the debiased exponential averages computed here by hand (weights (1 - beta) beta^(T-1-k)
// over their sum 1 - beta^T), with the floors of the debiasing term and the variance; normalize
// and denormalize are inverse.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/value_norm.hpp>

#include "nn/fixtures.hpp"

using namespace wonder;
using namespace wonder::nn;
using wonder::nn::testing::random_matrix;

namespace {

Eigen::MatrixXd row(std::vector<double> v) {
    return Eigen::Map<const Eigen::MatrixXd>(v.data(), 1, static_cast<Eigen::Index>(v.size()));
}

}  // namespace

TEST_CASE("value norm: a fresh normaliser has mean 0 and the variance floor 1e-2") {
    const ValueNorm norm;
    CHECK(norm.params().beta == 0.99999);
    CHECK(norm.mean() == 0.0);
    CHECK(norm.variance() == doctest::Approx(1e-2));
    CHECK(norm.normalize(row({1.0, -2.0}))(0, 1) == doctest::Approx(-20.0));
}

TEST_CASE("value norm matches the debiased EMA of a known sequence computed by hand") {
    const std::vector<std::vector<double>> batches{{1.0, 3.0}, {2.0}, {-4.0, 0.0, 5.0}, {7.5, 8.5}};
    for (const double beta : {0.99999, 0.9, 0.5}) {
        CAPTURE(beta);
        ValueNorm norm(ValueNormParams{.beta = beta});
        const auto t_total = static_cast<double>(batches.size());
        double weighted_mean = 0.0;
        double weighted_square = 0.0;
        for (std::size_t k = 0; k < batches.size(); ++k) {
            norm.update(row(batches[k]));
            double mean = 0.0;
            double square = 0.0;
            for (const double x : batches[k]) {
                mean += x;
                square += x * x;
            }
            mean /= static_cast<double>(batches[k].size());
            square /= static_cast<double>(batches[k].size());
            const double w = (1.0 - beta) * std::pow(beta, t_total - 1.0 - static_cast<double>(k));
            weighted_mean += w * mean;
            weighted_square += w * square;
        }
        const double total_weight = 1.0 - std::pow(beta, t_total);  // > 1e-5: not clamped
        const double mu = weighted_mean / total_weight;
        const double var = weighted_square / total_weight - mu * mu;
        CHECK(norm.debiasing_term() == doctest::Approx(total_weight).epsilon(1e-9));
        CHECK(norm.running_mean() == doctest::Approx(weighted_mean).epsilon(1e-9));
        CHECK(norm.mean() == doctest::Approx(mu).epsilon(1e-8));
        CHECK(var > 1e-2);
        CHECK(norm.variance() == doctest::Approx(var).epsilon(1e-7));
        const Eigen::MatrixXd y = norm.normalize(row({10.0}));
        CHECK(y(0, 0) == doctest::Approx((10.0 - mu) / std::sqrt(var)).epsilon(1e-7));
    }
}

TEST_CASE("value norm floors: the debiasing term at epsilon, the variance at 1e-2") {
    // beta = 1 - 1e-6: one update gives d = 1e-6 < epsilon = 1e-5, so mu = m / 1e-5.
    ValueNorm norm(ValueNormParams{.beta = 1.0 - 1e-6});
    norm.update(row({4.0, 6.0}));
    CHECK(norm.debiasing_term() == doctest::Approx(1e-6));
    CHECK(norm.mean() == doctest::Approx(norm.running_mean() / 1e-5));
    CHECK(norm.mean() == doctest::Approx(0.5));
    // A constant sequence has variance 0: the floor holds it at 1e-2.
    ValueNorm constant;
    for (int i = 0; i < 5; ++i) {
        constant.update(row({3.0, 3.0, 3.0}));
    }
    CHECK(constant.mean() == doctest::Approx(3.0));
    CHECK(constant.variance() == 1e-2);
    CHECK(constant.normalize(row({3.5}))(0, 0) == doctest::Approx(5.0));
}

TEST_CASE("value norm: normalize and denormalize are inverse, and saved state resumes") {
    const std::uint64_t seed = derive_seed(67, 1);
    CAPTURE(seed);
    Rng rng(seed);
    ValueNorm norm(ValueNormParams{.beta = 0.9});
    for (int i = 0; i < 6; ++i) {
        norm.update((random_matrix(rng, 1, 8, 20.0).array() + 5.0).matrix());
    }
    const Eigen::MatrixXd x = random_matrix(rng, 2, 5, 30.0);
    CHECK((norm.denormalize(norm.normalize(x)) - x).cwiseAbs().maxCoeff() <= 1e-12);
    CHECK((norm.normalize(norm.denormalize(x)) - x).cwiseAbs().maxCoeff() <= 1e-12);

    ValueNorm resumed(norm.params(), norm.running_mean(), norm.running_mean_square(),
                      norm.debiasing_term());
    const Eigen::MatrixXd next = random_matrix(rng, 1, 4, 10.0);
    norm.update(next);
    resumed.update(next);
    CHECK(resumed.mean() == norm.mean());
    CHECK(resumed.variance() == norm.variance());
}

TEST_CASE("value norm refuses bad parameters, state and batches, naming them") {
    CHECK_THROWS_WITH_AS(ValueNorm(ValueNormParams{.beta = 1.0}), doctest::Contains("beta 1"),
                         Error);
    CHECK_THROWS_WITH_AS(ValueNorm(ValueNormParams{.epsilon = 0.0}), doctest::Contains("epsilon 0"),
                         Error);
    CHECK_THROWS_WITH_AS(ValueNorm(ValueNormParams{}, 0.0, 0.0, 1.5),
                         doctest::Contains("debiasing term 1.5"), Error);
    ValueNorm norm;
    CHECK_THROWS_WITH_AS(norm.update(Eigen::MatrixXd(1, 0)), doctest::Contains("no returns"),
                         Error);
    CHECK_THROWS_WITH_AS(norm.update(row({1.0, std::nan("")})), doctest::Contains("non-finite"),
                         Error);
    CHECK(norm.debiasing_term() == 0.0);
}
