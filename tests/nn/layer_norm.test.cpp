// LayerNorm against independent references: a column normalised by hand (mean, biased variance,
// PyTorch's eps), and its gradients of gain, bias and input against central finite differences
// of its own forward pass (1, 4 and 7 features; batches of 1 and 5).
#include <cmath>
#include <cstdint>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/layer_norm.hpp>

#include "nn/fixtures.hpp"

using namespace wonder;
using namespace wonder::nn;
using wonder::nn::testing::numeric_gradient;
using wonder::nn::testing::random_matrix;

namespace {

// L = sum(c .* y), so dL/dy = c.
double linear_loss(const LayerNorm& norm, const Eigen::MatrixXd& x, const Eigen::MatrixXd& c) {
    return (norm.forward(x).array() * c.array()).sum();
}

}  // namespace

TEST_CASE("layer norm of a known column: mean 2, biased variance 2/3, eps 1e-5") {
    LayerNorm norm = LayerNorm::identity(3);
    norm.gain << 2.0, 1.0, 0.5;
    norm.bias << 0.0, 1.0, -1.0;
    Eigen::MatrixXd x(3, 2);
    x << 1.0, 10.0, 2.0, 10.0, 3.0, 10.0;  // the second column is constant: xhat = 0
    const double s = 1.0 / std::sqrt(2.0 / 3.0 + 1e-5);
    const Eigen::MatrixXd y = norm.forward(x);
    CHECK(y(0, 0) == doctest::Approx(2.0 * -s));
    CHECK(y(1, 0) == doctest::Approx(1.0));
    CHECK(y(2, 0) == doctest::Approx(0.5 * s - 1.0));
    CHECK(y.col(1) == norm.bias);

    // With gain 1 and bias 0 every column has mean 0 and variance var / (var + eps).
    const std::uint64_t seed = derive_seed(53, 1);
    CAPTURE(seed);
    Rng rng(seed);
    const Eigen::MatrixXd z = random_matrix(rng, 6, 4, 3.0);
    const Eigen::MatrixXd u = LayerNorm::identity(6).forward(z);
    for (Eigen::Index c = 0; c < z.cols(); ++c) {
        const double mean = z.col(c).mean();
        const double var = (z.col(c).array() - mean).square().mean();
        CHECK(std::abs(u.col(c).mean()) <= 1e-12);
        CHECK(u.col(c).array().square().mean() == doctest::Approx(var / (var + 1e-5)));
    }
}

TEST_CASE("layer norm gradients of gain, bias and input match central finite differences") {
    for (const Eigen::Index features : {1, 4, 7}) {
        for (const Eigen::Index batch : {1, 5}) {
            const std::uint64_t seed =
                derive_seed(53, 2, static_cast<std::uint64_t>(features * 10 + batch));
            CAPTURE(seed);
            CAPTURE(features);
            CAPTURE(batch);
            Rng rng(seed);
            LayerNorm norm{random_matrix(rng, features, 1, 2.0),
                           random_matrix(rng, features, 1, 1.0)};
            const Eigen::MatrixXd x = random_matrix(rng, features, batch, 3.0);
            const Eigen::MatrixXd c = random_matrix(rng, features, batch);

            LayerNormCache cache;
            (void)norm.forward(x, cache);
            LayerNorm grads = norm.zero_gradients();
            const Eigen::MatrixXd dx = norm.backward(cache, c, grads);

            const Eigen::MatrixXd num_x = numeric_gradient(
                [&](const Eigen::MatrixXd& v) { return linear_loss(norm, v, c); }, x);
            const Eigen::MatrixXd num_gain = numeric_gradient(
                [&](const Eigen::MatrixXd& g) {
                    LayerNorm n = norm;
                    n.gain = g;
                    return linear_loss(n, x, c);
                },
                norm.gain);
            const Eigen::MatrixXd num_bias = numeric_gradient(
                [&](const Eigen::MatrixXd& b) {
                    LayerNorm n = norm;
                    n.bias = b;
                    return linear_loss(n, x, c);
                },
                norm.bias);
            CHECK((dx - num_x).cwiseAbs().maxCoeff() <= 1e-7);
            CHECK((grads.gain - num_gain).cwiseAbs().maxCoeff() <= 1e-7);
            CHECK((grads.bias - num_bias).cwiseAbs().maxCoeff() <= 1e-7);

            // backward accumulates: a second call doubles the parameter gradients.
            (void)norm.backward(cache, c, grads);
            CHECK((grads.gain - 2.0 * num_gain).cwiseAbs().maxCoeff() <= 2e-7);
        }
    }
}

TEST_CASE("layer norm refuses bad shapes and inputs, naming them") {
    CHECK_THROWS_WITH_AS((void)LayerNorm::identity(0), doctest::Contains("at least one feature"),
                         Error);
    const LayerNorm norm = LayerNorm::identity(3);
    CHECK_THROWS_WITH_AS((void)norm.forward(Eigen::MatrixXd::Zero(2, 1)),
                         doctest::Contains("layer norm input is 2x1, expected 3 rows"), Error);
    Eigen::MatrixXd nan = Eigen::MatrixXd::Zero(3, 1);
    nan(2, 0) = std::nan("");
    CHECK_THROWS_WITH_AS((void)norm.forward(nan), doctest::Contains("non-finite"), Error);
    CHECK_THROWS_WITH_AS((void)LayerNorm{}.forward(Eigen::MatrixXd::Zero(3, 1)),
                         doctest::Contains("0 gains"), Error);
    LayerNormCache cache;
    (void)norm.forward(Eigen::MatrixXd::Ones(3, 2), cache);
    LayerNorm grads = norm.zero_gradients();
    CHECK_THROWS_WITH_AS((void)norm.backward(cache, Eigen::MatrixXd::Zero(3, 1), grads),
                         doctest::Contains("gradient 3x1 for a forward pass of 3x2"), Error);
}
