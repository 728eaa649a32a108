// Adam against its closed-form first step and on a quadratic it must minimise; gradient-norm
// clipping against its closed form; a small MLP trained with Adam on a smooth regression
// (tiny, < 1 s).
#include <cmath>
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/adam.hpp>
#include <wonder/nn/losses.hpp>
#include <wonder/nn/mlp.hpp>

using namespace wonder;
using namespace wonder::nn;

TEST_CASE("Adam's first step is -lr * sign(g) (bias correction), up to epsilon") {
    Adam adam(3, AdamParams{.learning_rate = 0.01});
    Eigen::VectorXd theta = Eigen::VectorXd::Zero(3);
    Eigen::VectorXd g(3);
    g << 2.0, -0.5, 1e-3;
    adam.step(theta, g);
    CHECK(theta(0) == doctest::Approx(-0.01));
    CHECK(theta(1) == doctest::Approx(0.01));
    CHECK(theta(2) == doctest::Approx(-0.01 * 1e-3 / (1e-3 + 1e-8)));
    CHECK(adam.steps() == 1);
}

TEST_CASE("Adam minimises an ill-conditioned quadratic") {
    // f = 0.5 sum a_i (x_i - c_i)^2 with a from 1e-2 to 1e2.
    const Eigen::Vector3d a(1e-2, 1.0, 1e2);
    const Eigen::Vector3d c(1.0, -2.0, 0.5);
    Adam adam(3, AdamParams{.learning_rate = 0.05});
    Eigen::VectorXd x = Eigen::VectorXd::Zero(3);
    for (int i = 0; i < 3000; ++i) {
        adam.step(x, a.cwiseProduct(x - c));
    }
    CHECK((x - c).cwiseAbs().maxCoeff() <= 1e-2);
}

TEST_CASE("Adam refuses non-finite gradients and mismatched sizes, leaving the state alone") {
    Adam adam(2, AdamParams{});
    Eigen::VectorXd theta = Eigen::VectorXd::Ones(2);
    Eigen::VectorXd g(2);
    g << 1.0, std::nan("");
    CHECK_THROWS_WITH_AS(adam.step(theta, g), doctest::Contains("non-finite gradient"), Error);
    CHECK(theta == Eigen::VectorXd::Ones(2));
    CHECK(adam.steps() == 0);
    CHECK_THROWS_WITH_AS(adam.step(theta, Eigen::VectorXd::Ones(3)),
                         doctest::Contains("Adam over 2 parameters"), Error);
    CHECK_THROWS_WITH_AS(Adam(2, AdamParams{.learning_rate = -1.0}),
                         doctest::Contains("learning rate"), Error);
    CHECK_THROWS_AS(Adam(2, AdamParams{.beta1 = 1.0}), Error);
}

TEST_CASE("gradient-norm clipping: scaled by max / (norm + 1e-6) above the bound, else untouched") {
    Eigen::VectorXd g(2);
    g << 3.0, 4.0;
    CHECK(clip_gradient_norm(g, 10.0) == 5.0);
    CHECK(g == Eigen::Vector2d(3.0, 4.0));
    g << 30.0, -40.0;
    CHECK(clip_gradient_norm(g, 10.0) == doctest::Approx(50.0));
    const double factor = 10.0 / (50.0 + 1e-6);
    CHECK(g(0) == doctest::Approx(30.0 * factor).epsilon(1e-14));
    CHECK(g(1) == doctest::Approx(-40.0 * factor).epsilon(1e-14));
    CHECK(g.norm() == doctest::Approx(50.0 * factor).epsilon(1e-14));
    CHECK(g.norm() < 10.0);
    // At the bound the factor max / (norm + 1e-6) is below 1: PyTorch scales it too.
    g << 6.0, 8.0;
    (void)clip_gradient_norm(g, 10.0);
    CHECK(g(0) == doctest::Approx(6.0 * 10.0 / (10.0 + 1e-6)).epsilon(1e-14));
    CHECK(g(0) < 6.0);
    CHECK_THROWS_WITH_AS((void)clip_gradient_norm(g, 0.0), doctest::Contains("clip norm 0"), Error);
    g(1) = std::nan("");
    CHECK_THROWS_WITH_AS((void)clip_gradient_norm(g, 10.0), doctest::Contains("non-finite"), Error);
    CHECK(g(0) == doctest::Approx(6.0 * 10.0 / (10.0 + 1e-6)).epsilon(1e-14));
}

TEST_CASE("an MLP trained with Adam and the Huber loss fits sin on [-pi, pi]") {
    const std::uint64_t seed = derive_seed(47, 1);
    CAPTURE(seed);
    Mlp net(MlpShape{{1, 16, 16, 1}, Activation::tanh, Activation::identity}, seed);
    Adam adam(net.parameter_count(), AdamParams{.learning_rate = 0.01});
    Eigen::MatrixXd x(1, 64);
    for (Eigen::Index i = 0; i < x.cols(); ++i) {
        x(0, i) = -M_PI + 2.0 * M_PI * static_cast<double>(i) / 63.0;
    }
    const Eigen::MatrixXd y = x.array().sin().matrix();
    const double initial = huber(net.forward(x), y, 1.0);
    MlpCache cache;
    MlpGradients grads = net.zero_gradients();
    Eigen::MatrixXd dy;
    Eigen::VectorXd theta = net.parameters();
    for (int epoch = 0; epoch < 1500; ++epoch) {
        (void)huber(net.forward(x, cache), y, 1.0, &dy);
        grads.zero();
        (void)net.backward(cache, dy, grads);
        adam.step(theta, Mlp::gradients_to_vector(grads));
        net.set_parameters(theta);
    }
    const double final_loss = huber(net.forward(x), y, 1.0);
    CAPTURE(initial);
    CAPTURE(final_loss);
    CHECK(final_loss < 1e-3);
    CHECK(final_loss < initial / 50.0);
}

TEST_CASE("Adam resumed from its saved moments and step count continues bit for bit") {
    const std::uint64_t seed = derive_seed(71, 1);
    CAPTURE(seed);
    Rng rng(seed);
    const AdamParams params{.learning_rate = 1e-2, .epsilon = 1e-5};
    Adam whole(4, params);
    Eigen::VectorXd a = Eigen::VectorXd::Zero(4);
    std::vector<Eigen::VectorXd> grads;
    for (int i = 0; i < 6; ++i) {
        Eigen::VectorXd g(4);
        for (Eigen::Index j = 0; j < 4; ++j) {
            g(j) = 2.0 * rng.uniform() - 1.0;
        }
        grads.push_back(g);
    }
    for (int i = 0; i < 3; ++i) {
        whole.step(a, grads[static_cast<std::size_t>(i)]);
    }
    Adam resumed(params, whole.first_moment(), whole.second_moment(), whole.steps());
    Eigen::VectorXd b = a;
    for (int i = 3; i < 6; ++i) {
        whole.step(a, grads[static_cast<std::size_t>(i)]);
        resumed.step(b, grads[static_cast<std::size_t>(i)]);
    }
    CHECK(a == b);
    CHECK(resumed.steps() == 6);
    CHECK_THROWS_WITH_AS(Adam(params, Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(4), 1),
                         doctest::Contains("Adam state of 3 and 4 moments"), Error);
    CHECK_THROWS_WITH_AS(
        Adam(params, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, -1.0), 1),
        doctest::Contains("second moment >= 0"), Error);
}
