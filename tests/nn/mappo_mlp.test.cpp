// MappoMlp against independent references: its gradients against central finite differences of
// its own forward pass (every parameter and the input), its forward pass against the layers
// written out by hand, orthogonal initialisation against W W^T = gain^2 I and the sign rule of
// the QR, determinism from the seed, and the flat view Adam steps on.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/adam.hpp>
#include <wonder/nn/losses.hpp>
#include <wonder/nn/mappo_mlp.hpp>

#include "nn/fixtures.hpp"

using namespace wonder;
using namespace wonder::nn;
using wonder::nn::testing::random_matrix;

namespace {

// L = sum(c .* y), so dL/dy = c.
double linear_loss(const MappoMlp& net, const Eigen::MatrixXd& x, const Eigen::MatrixXd& c) {
    return (net.forward(x).array() * c.array()).sum();
}

// Layer normalisation written out per column, independent of layer_norm.hpp.
Eigen::MatrixXd normalise_by_hand(const LayerNorm& p, const Eigen::MatrixXd& x) {
    Eigen::MatrixXd y(x.rows(), x.cols());
    for (Eigen::Index c = 0; c < x.cols(); ++c) {
        double mean = 0.0;
        for (Eigen::Index r = 0; r < x.rows(); ++r) {
            mean += x(r, c);
        }
        mean /= static_cast<double>(x.rows());
        double var = 0.0;
        for (Eigen::Index r = 0; r < x.rows(); ++r) {
            var += (x(r, c) - mean) * (x(r, c) - mean);
        }
        var /= static_cast<double>(x.rows());
        for (Eigen::Index r = 0; r < x.rows(); ++r) {
            y(r, c) = p.gain(r) * (x(r, c) - mean) / std::sqrt(var + 1e-5) + p.bias(r);
        }
    }
    return y;
}

// The network with every parameter moved off its initial value (layer norms away from the
// identity, biases non-zero), so no gradient is checked only at a special point.
MappoMlp perturbed(MappoMlpShape shape, std::uint64_t seed) {
    MappoMlp net(shape, seed);
    Rng rng(derive_seed(seed, 99));
    const Eigen::VectorXd theta = net.parameters();
    net.set_parameters(theta + random_matrix(rng, theta.size(), 1, 0.3));
    return net;
}

}  // namespace

TEST_CASE("MAPPO MLP gradients of every parameter and the input match central finite differences") {
    struct Case {
        MappoMlpShape shape;
        Eigen::Index batch;
    };
    for (const Case& k :
         {Case{{5, 6, 2, 3, 1.0}, 1}, Case{{5, 6, 2, 3, 1.0}, 4}, Case{{4, 7, 3, 1, 0.5}, 3},
          Case{MappoMlpShape::actor(9), 5}, Case{MappoMlpShape::critic(12), 2}}) {
        const std::uint64_t seed =
            derive_seed(61, 1, k.shape.input, k.shape.hidden, k.shape.hidden_layers,
                        static_cast<std::uint64_t>(k.batch));
        CAPTURE(seed);
        CAPTURE(k.shape.input);
        CAPTURE(k.shape.hidden);
        CAPTURE(k.batch);
        Rng rng(seed);
        const MappoMlp net = perturbed(k.shape, seed);
        const Eigen::MatrixXd x =
            random_matrix(rng, static_cast<Eigen::Index>(k.shape.input), k.batch, 2.0);
        const Eigen::MatrixXd c =
            random_matrix(rng, static_cast<Eigen::Index>(k.shape.output), k.batch);

        MappoMlpCache cache;
        (void)net.forward(x, cache);
        MappoMlpGradients grads = net.zero_gradients();
        const Eigen::MatrixXd dx = net.backward(cache, c, grads);
        const Eigen::VectorXd analytic = MappoMlp::gradients_to_vector(grads);
        REQUIRE(analytic.size() == static_cast<Eigen::Index>(net.parameter_count()));

        // ReLU kinks: skip the (rare) coordinates where the one-sided differences disagree.
        const double h = 1e-6;
        const double f0 = linear_loss(net, x, c);
        const Eigen::VectorXd theta = net.parameters();
        const double tolerance = 1e-6 * (1.0 + analytic.cwiseAbs().maxCoeff());
        std::size_t checked = 0;
        double worst = 0.0;
        MappoMlp moved = net;
        for (Eigen::Index i = 0; i < theta.size(); ++i) {
            Eigen::VectorXd t = theta;
            t(i) += h;
            moved.set_parameters(t);
            const double fp = linear_loss(moved, x, c);
            t(i) = theta(i) - h;
            moved.set_parameters(t);
            const double fm = linear_loss(moved, x, c);
            if (std::abs((fp - f0) - (f0 - fm)) > 1e-3 * h) {
                continue;
            }
            worst = std::max(worst, std::abs(analytic(i) - (fp - fm) / (2.0 * h)));
            ++checked;
        }
        CHECK(worst <= tolerance);
        CHECK(checked >= static_cast<std::size_t>(theta.size()) * 9 / 10);
        double worst_x = 0.0;
        for (Eigen::Index i = 0; i < x.size(); ++i) {
            Eigen::MatrixXd xp = x;
            Eigen::MatrixXd xm = x;
            xp(i) += h;
            xm(i) -= h;
            const double numeric = (linear_loss(net, xp, c) - linear_loss(net, xm, c)) / (2.0 * h);
            worst_x = std::max(worst_x, std::abs(dx(i) - numeric));
        }
        CHECK(worst_x <= 1e-6 * (1.0 + dx.cwiseAbs().maxCoeff()));
        CHECK(analytic.norm() > 0.0);
    }
}

TEST_CASE("MAPPO MLP forward is input norm, Linear-ReLU-LayerNorm layers and a Linear") {
    const std::uint64_t seed = derive_seed(61, 2);
    CAPTURE(seed);
    Rng rng(seed);
    const MappoMlp net = perturbed(MappoMlpShape{6, 5, 2, 3, 1.0}, seed);
    const Eigen::MatrixXd x = random_matrix(rng, 6, 4, 2.0);
    const MappoMlpParameters& p = net.params();
    Eigen::MatrixXd a = normalise_by_hand(p.input_norm, x);
    for (std::size_t l = 0; l < 2; ++l) {
        Eigen::MatrixXd z = p.hidden[l].weight * a;
        z.colwise() += p.hidden[l].bias;
        a = normalise_by_hand(p.hidden_norm[l], z.cwiseMax(0.0));
    }
    Eigen::MatrixXd want = p.output.weight * a;
    want.colwise() += p.output.bias;
    CHECK((net.forward(x) - want).cwiseAbs().maxCoeff() <= 1e-12);
    CHECK(net.parameter_count() ==
          (6 + 6) + (5 * 6 + 5 + 5 + 5) + (5 * 5 + 5 + 5 + 5) + (3 * 5 + 3));
}

TEST_CASE("orthogonal initialisation: W W^T = gain^2 I on the short side, R's diagonal positive") {
    struct Case {
        Eigen::Index rows;
        Eigen::Index cols;
        double gain;
    };
    for (const Case& k : {Case{4, 4, 1.0}, Case{7, 3, 1.5}, Case{3, 7, 0.01}, Case{1, 64, 1.0}}) {
        const std::uint64_t seed = derive_seed(61, 3, static_cast<std::uint64_t>(k.rows),
                                               static_cast<std::uint64_t>(k.cols));
        CAPTURE(seed);
        CAPTURE(k.rows);
        CAPTURE(k.cols);
        Rng rng(seed);
        const Eigen::MatrixXd w = orthogonal_matrix(k.rows, k.cols, k.gain, rng);
        REQUIRE(w.rows() == k.rows);
        REQUIRE(w.cols() == k.cols);
        const Eigen::MatrixXd gram = k.rows >= k.cols ? Eigen::MatrixXd(w.transpose() * w)
                                                      : Eigen::MatrixXd(w * w.transpose());
        const Eigen::Index side = std::min(k.rows, k.cols);
        CHECK((gram - k.gain * k.gain * Eigen::MatrixXd::Identity(side, side))
                  .cwiseAbs()
                  .maxCoeff() <= 1e-12);
        // The sign rule: with G the Gaussian draw (tall orientation) and Q = W / gain (tall), Q^T G
        // is R, upper triangular with a positive diagonal.
        Rng again(seed);
        const Eigen::Index tall = std::max(k.rows, k.cols);
        Eigen::MatrixXd g(tall, side);
        for (Eigen::Index c = 0; c < side; ++c) {
            for (Eigen::Index r = 0; r < tall; ++r) {
                g(r, c) = nn::detail::standard_normal(again);
            }
        }
        const Eigen::MatrixXd q = (k.rows >= k.cols ? Eigen::MatrixXd(w) : w.transpose()) / k.gain;
        const Eigen::MatrixXd r = q.transpose() * g;
        for (Eigen::Index i = 0; i < side; ++i) {
            CHECK(r(i, i) > 0.0);
            for (Eigen::Index j = 0; j < i; ++j) {
                CHECK(std::abs(r(i, j)) <= 1e-10);
            }
        }
    }
    Rng rng(1);
    CHECK_THROWS_WITH_AS((void)orthogonal_matrix(0, 3, 1.0, rng), doctest::Contains("0x3"), Error);
}

TEST_CASE("MAPPO MLP initialisation: gains sqrt 2 hidden, 0.01 actor and 1 critic output, zeros") {
    const MappoMlp actor(MappoMlpShape::actor(10), 5);
    const MappoMlp critic(MappoMlpShape::critic(100), 5);
    for (const MappoMlp* net : {&actor, &critic}) {
        const MappoMlpParameters& p = net->params();
        REQUIRE(p.hidden.size() == 2);
        CHECK(p.input_norm.gain == Eigen::VectorXd::Ones(p.input_norm.gain.size()));
        CHECK(p.input_norm.bias.norm() == 0.0);
        for (std::size_t l = 0; l < 2; ++l) {
            CAPTURE(l);
            const Eigen::MatrixXd& w = p.hidden[l].weight;
            CHECK(w.rows() == 64);
            const Eigen::MatrixXd gram = w.rows() >= w.cols() ? Eigen::MatrixXd(w.transpose() * w)
                                                              : Eigen::MatrixXd(w * w.transpose());
            CHECK((gram - 2.0 * Eigen::MatrixXd::Identity(gram.rows(), gram.cols()))
                      .cwiseAbs()
                      .maxCoeff() <= 1e-12);
            CHECK(p.hidden[l].bias.norm() == 0.0);
            CHECK(p.hidden_norm[l].gain == Eigen::VectorXd::Ones(64));
            CHECK(p.hidden_norm[l].bias.norm() == 0.0);
        }
        CHECK(p.output.bias.norm() == 0.0);
    }
    // A 1 x 64 output layer: W W^T = |w|^2 = gain^2.
    CHECK(actor.params().output.weight.squaredNorm() == doctest::Approx(1e-4));
    CHECK(critic.params().output.weight.squaredNorm() == doctest::Approx(1.0));
    // 100 inputs into 64 units: the wide side, W W^T = 2 I.
    CHECK(critic.params().hidden[0].weight.cols() == 100);
}

TEST_CASE("MAPPO MLP initialisation is deterministic from its seed") {
    const MappoMlpShape shape = MappoMlpShape::actor(8);
    const MappoMlp a(shape, 17);
    const MappoMlp b(shape, 17);
    const MappoMlp c(shape, 18);
    CHECK(a.parameters() == b.parameters());
    CHECK(a.parameters() != c.parameters());
    // The two 64 x 64 layers of a deeper network come from different streams.
    const MappoMlp deep(MappoMlpShape{8, 64, 3, 1, 0.01}, 17);
    CHECK(deep.params().hidden[1].weight != deep.params().hidden[2].weight);
}

TEST_CASE("MAPPO MLP's flat view round-trips, and Adam with clipping fits a small regression") {
    const std::uint64_t seed = derive_seed(61, 4);
    CAPTURE(seed);
    Rng rng(seed);
    MappoMlp net(MappoMlpShape{3, 16, 2, 1, 1.0}, seed);
    const Eigen::VectorXd theta = net.parameters();
    MappoMlp copy = net;
    copy.set_parameters(theta);
    CHECK(copy.parameters() == theta);
    const Eigen::MatrixXd x = random_matrix(rng, 3, 32, 1.0);
    const Eigen::MatrixXd y = (x.row(0).array() * x.row(1).array() + x.row(2).array()).matrix();
    const auto loss_of = [&](const MappoMlp& n) {
        return huber(n.forward(x), y, 10.0);
    };
    const double before = loss_of(net);
    Adam adam(net.parameter_count(), AdamParams{.learning_rate = 5e-3, .epsilon = 1e-5});
    for (int step = 0; step < 300; ++step) {
        MappoMlpCache cache;
        Eigen::MatrixXd d_y;
        (void)huber(net.forward(x, cache), y, 10.0, &d_y);
        MappoMlpGradients g = net.zero_gradients();
        (void)net.backward(cache, d_y, g);
        Eigen::VectorXd flat = MappoMlp::gradients_to_vector(g);
        (void)clip_gradient_norm(flat, 10.0);
        Eigen::VectorXd t = net.parameters();
        adam.step(t, flat);
        net.set_parameters(t);
    }
    CHECK(loss_of(net) < 0.2 * before);
}

TEST_CASE("MAPPO MLP refuses bad shapes, parameters and inputs, naming them") {
    CHECK_THROWS_WITH_AS(MappoMlp(MappoMlpShape{0, 64, 2, 1, 0.01}, 1),
                         doctest::Contains("input width is 0"), Error);
    CHECK_THROWS_WITH_AS(MappoMlp(MappoMlpShape{4, 64, 0, 1, 0.01}, 1),
                         doctest::Contains("0 hidden layers"), Error);
    CHECK_THROWS_WITH_AS(MappoMlp(MappoMlpShape{4, 64, 2, 1, 0.0}, 1),
                         doctest::Contains("output gain 0"), Error);
    const MappoMlp net(MappoMlpShape{4, 5, 2, 2, 1.0}, 1);
    MappoMlpParameters p = net.params();
    p.hidden[1].weight.resize(5, 4);
    CHECK_THROWS_WITH_AS(MappoMlp(net.shape(), p), doctest::Contains("do not match the shape"),
                         Error);
    CHECK_NOTHROW(MappoMlp(net.shape(), net.params()));
    CHECK_THROWS_WITH_AS((void)net.forward(Eigen::MatrixXd::Zero(3, 1)),
                         doctest::Contains("MAPPO MLP input is 3x1, expected 4 rows"), Error);
    CHECK_THROWS_WITH_AS((void)MappoMlp{}.forward(Eigen::MatrixXd::Zero(4, 1)),
                         doctest::Contains("no layers"), Error);
    MappoMlp copy = net;
    CHECK_THROWS_WITH_AS(copy.set_parameters(Eigen::VectorXd::Zero(3)),
                         doctest::Contains("parameters, got 3"), Error);
}
