// MAPPO's actor and critic against independent references: the actor's PPO loss and the
// critic's clipped value loss through the networks against central finite differences of every
// parameter, the policy against the softmax and entropy in closed form, the greedy and sampled
// choices, the centralised state's layout, and the model-file round trip.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/mappo_actor.hpp>
#include <wonder/nn/model_io.hpp>
#include <wonder/nn/value_norm.hpp>

#include "nn/fixtures.hpp"

using namespace wonder;
using namespace wonder::nn;
using wonder::nn::testing::random_matrix;

namespace {

// Every parameter moved off its initial value (layer norms off the identity, biases and the
// actor's 0.01-gain output layer of order one), so no gradient is checked at a special point.
void perturb(MappoMlp& net, std::uint64_t seed) {
    Rng rng(derive_seed(seed, 99));
    const Eigen::VectorXd theta = net.parameters();
    net.set_parameters(theta + random_matrix(rng, theta.size(), 1, 0.3));
}

struct GradientCheck {
    double worst = 0.0;
    std::size_t checked = 0;
    std::size_t total = 0;
};

// Central differences of f over the parameters of `net`, against `analytic`. ReLU kinks: skip
// the (rare) coordinates where the two one-sided differences disagree.
GradientCheck compare_with_finite_differences(MappoMlp& net,
                                              const std::function<double()>& f,
                                              const Eigen::VectorXd& analytic) {
    const double h = 1e-6;
    const Eigen::VectorXd theta = net.parameters();
    const double f0 = f();
    GradientCheck out;
    out.total = static_cast<std::size_t>(theta.size());
    for (Eigen::Index i = 0; i < theta.size(); ++i) {
        Eigen::VectorXd t = theta;
        t(i) += h;
        net.set_parameters(t);
        const double fp = f();
        t(i) = theta(i) - h;
        net.set_parameters(t);
        const double fm = f();
        if (std::abs((fp - f0) - (f0 - fm)) > 1e-3 * h) {
            continue;
        }
        out.worst = std::max(out.worst, std::abs(analytic(i) - (fp - fm) / (2.0 * h)));
        ++out.checked;
    }
    net.set_parameters(theta);
    return out;
}

}  // namespace

TEST_CASE("MAPPO actor loss gradient matches central finite differences of every parameter") {
    const std::uint64_t seed = derive_seed(67, 1);
    CAPTURE(seed);
    Rng rng(seed);
    MappoActor actor(/*input=*/6, seed);
    perturb(actor.network(), seed);
    // Ratios exp(offset): inside the clip, beyond it on the advantage's side (clipped) and on
    // the other side; feasible sets of 1 to 5 candidates.
    const std::vector<std::array<double, 2>> cases{{0.05, 1.2},  {-0.1, -0.6}, {0.6, 0.9},
                                                   {-0.7, -1.1}, {0.6, -0.8},  {0.0, 0.4}};
    std::vector<MappoDecision> decisions;
    for (std::size_t i = 0; i < cases.size(); ++i) {
        MappoDecision d;
        const Eigen::Index k = 1 + static_cast<Eigen::Index>(i % 5);
        d.features = random_matrix(rng, 6, k, 1.5);
        d.action = static_cast<Eigen::Index>(rng.below(static_cast<std::uint64_t>(k)));
        d.old_log_prob = actor.policy(d.features).log_probabilities(d.action) - cases[i][0];
        d.advantage = cases[i][1];
        decisions.push_back(std::move(d));
    }
    const double clip = 0.2;
    const double c_ent = 0.05;
    MappoMlpGradients grads = actor.zero_gradients();
    const MappoActorLoss l = actor.loss(decisions, clip, c_ent, &grads);
    CHECK(l.clipped_fraction == doctest::Approx(2.0 / 6.0));
    const Eigen::VectorXd analytic = MappoMlp::gradients_to_vector(grads);
    REQUIRE(analytic.norm() > 0.0);
    const GradientCheck g = compare_with_finite_differences(
        actor.network(), [&] { return actor.loss(decisions, clip, c_ent).total(); }, analytic);
    CHECK(g.worst <= 1e-6 * (1.0 + analytic.cwiseAbs().maxCoeff()));
    CHECK(g.checked >= g.total * 9 / 10);
}

TEST_CASE("MAPPO actor policy is the softmax of per-candidate logits, entropy -sum p log p") {
    const std::uint64_t seed = derive_seed(67, 2);
    CAPTURE(seed);
    Rng rng(seed);
    MappoActor actor(5, seed);
    perturb(actor.network(), seed);
    const Eigen::MatrixXd x = random_matrix(rng, 5, 4, 1.0);
    // Each logit is the network's output on its column alone: candidates do not interact.
    const Categorical pi = actor.policy(x);
    double z = 0.0;
    std::array<double, 4> phi{};
    for (Eigen::Index k = 0; k < 4; ++k) {
        phi[static_cast<std::size_t>(k)] = actor.network().forward(x.col(k))(0, 0);
        z += std::exp(phi[static_cast<std::size_t>(k)]);
    }
    double h = 0.0;
    for (Eigen::Index k = 0; k < 4; ++k) {
        const double p = std::exp(phi[static_cast<std::size_t>(k)]) / z;
        CHECK(pi.probabilities(k) == doctest::Approx(p).epsilon(1e-12));
        h -= p * std::log(p);
    }
    CHECK(pi.entropy == doctest::Approx(h).epsilon(1e-12));
    Eigen::Index best = 0;
    pi.probabilities.maxCoeff(&best);
    CHECK(actor.greedy(x) == best);

    // Output weights zero: every logit is the output bias, the policy uniform over K, the
    // entropy term -c log K and the surrogate at ratio 1 is -A.
    MappoMlpParameters p = actor.network().params();
    p.output.weight.setZero();
    const MappoActor flat(MappoMlp(actor.network().shape(), p));
    const Categorical u = flat.policy(x);
    CHECK(u.entropy == doctest::Approx(std::log(4.0)));
    CHECK(flat.greedy(x) == 0);  // the first of equals
    const std::vector<MappoDecision> one{{x, 2, std::log(0.25), 0.7}};
    const MappoActorLoss l = flat.loss(one, 0.2, 0.01);
    CHECK(l.entropy == doctest::Approx(-0.01 * std::log(4.0)));
    CHECK(l.policy == doctest::Approx(-0.7));
    // Inverse-CDF draws.
    Eigen::VectorXd q(3);
    q << 0.2, 0.5, 0.3;
    CHECK(MappoActor::draw(q, 0.0) == 0);
    CHECK(MappoActor::draw(q, 0.19) == 0);
    CHECK(MappoActor::draw(q, 0.21) == 1);
    CHECK(MappoActor::draw(q, 0.71) == 2);
    CHECK(MappoActor::draw(q, 1.0) == 2);
}

TEST_CASE(
    "MAPPO critic value loss gradient matches central finite differences of every parameter") {
    const std::uint64_t seed = derive_seed(67, 3);
    CAPTURE(seed);
    Rng rng(seed);
    MappoCritic critic(/*agents=*/3, /*observation=*/4, seed);
    perturb(critic.network(), seed);
    const Eigen::Index batch = 6;
    const Eigen::MatrixXd states = random_matrix(rng, 12, batch, 1.0);
    const Eigen::MatrixXd v = critic.values(states);
    // Old values 0.05 from the prediction (inside the 0.2 clip) or 0.5 away (clipped), on
    // either side; returns spread so both the clipped and the plain branch win somewhere.
    Eigen::MatrixXd old(1, batch);
    old << 0.05, -0.05, 0.5, -0.5, 0.5, -0.5;
    old += v;
    const Eigen::MatrixXd returns = random_matrix(rng, 1, batch, 3.0);
    ValueNorm norm;
    norm.update(returns);
    const ValueLossParams params;
    const double weight = 1.0;
    MappoMlpGradients grads = critic.zero_gradients();
    const double l = critic.loss(states, old, returns, norm, params, weight, &grads);
    CHECK(l == doctest::Approx(clipped_value_loss(v, old, returns, &norm, params)));
    const Eigen::VectorXd analytic = MappoMlp::gradients_to_vector(grads);
    REQUIRE(analytic.norm() > 0.0);
    const GradientCheck g = compare_with_finite_differences(
        critic.network(), [&] { return critic.loss(states, old, returns, norm, params, weight); },
        analytic);
    CHECK(g.worst <= 1e-6 * (1.0 + analytic.cwiseAbs().maxCoeff()));
    CHECK(g.checked >= g.total * 9 / 10);
    // The weight scales loss and gradient.
    MappoMlpGradients half = critic.zero_gradients();
    CHECK(critic.loss(states, old, returns, norm, params, 0.5, &half) == doctest::Approx(0.5 * l));
    CHECK((MappoMlp::gradients_to_vector(half) - 0.5 * analytic).norm() <= 1e-12 * analytic.norm());
}

TEST_CASE("MAPPO critic state is the agents' observations one after the other") {
    const MappoCritic critic(3, 2, 5);
    CHECK(critic.input_size() == 6);
    const std::vector<std::array<float, 2>> obs{{1.0F, 2.0F}, {3.0F, 4.0F}, {5.0F, 6.0F}};
    const Eigen::VectorXd s = critic.state(std::span<const std::array<float, 2>>(obs));
    for (Eigen::Index i = 0; i < 6; ++i) {
        CHECK(s(i) == static_cast<double>(i + 1));
    }
    const std::vector<std::array<float, 2>> two(obs.begin(), obs.begin() + 2);
    CHECK_THROWS_WITH_AS((void)critic.state(std::span<const std::array<float, 2>>(two)),
                         doctest::Contains("state of 2 observations (the critic takes 3)"), Error);
    const std::vector<std::array<float, 3>> wide(3);
    CHECK_THROWS_WITH_AS((void)critic.state(std::span<const std::array<float, 3>>(wide)),
                         doctest::Contains("observation 0 has 3 floats (need 2)"), Error);
    CHECK_THROWS_WITH_AS((void)MappoCritic(0, 4, 1), doctest::Contains("for 0 agents"), Error);
}

TEST_CASE("MAPPO actor and critic round-trip through a model file bit for bit") {
    const std::uint64_t seed = derive_seed(67, 4);
    CAPTURE(seed);
    Rng rng(seed);
    MappoActor actor(7, seed);
    MappoCritic critic(2, 5, seed);
    perturb(actor.network(), seed);
    perturb(critic.network(), derive_seed(seed, 1));
    std::vector<NamedMlp> nets = actor.named_networks();
    for (auto& n : critic.named_networks()) {
        nets.push_back(std::move(n));
    }
    const std::vector<NamedMlp> back = decode_models(encode_models(nets), "memory");
    const MappoActor a = MappoActor::from_networks(back);
    const MappoCritic c = MappoCritic::from_networks(back, 2);
    CHECK(a.network().parameters() == actor.network().parameters());
    CHECK(c.network().parameters() == critic.network().parameters());
    CHECK(a.network().shape().output_gain == MappoMlpShape::actor_output_gain);
    CHECK(c.network().shape().output_gain == MappoMlpShape::critic_output_gain);
    const Eigen::MatrixXd x = random_matrix(rng, 7, 3, 1.0);
    CHECK(a.logits(x) == actor.logits(x));
    // A file without the norms, or a critic for another swarm size, is refused by name.
    const std::vector<NamedMlp> no_norm(back.begin(), back.begin() + 1);
    CHECK_THROWS_WITH_AS((void)MappoActor::from_networks(no_norm),
                         doctest::Contains("no network \"mappo.actor.norm.0\""), Error);
    CHECK_THROWS_WITH_AS((void)MappoCritic::from_networks(back, 3),
                         doctest::Contains("for 3 agents"), Error);
}

TEST_CASE("MAPPO defaults are on-policy's and bad settings are refused by name") {
    const MappoParams p;
    CHECK(p.clip == 0.2);
    CHECK(p.entropy_coefficient == 0.01);
    CHECK(p.epochs == 15);
    CHECK(p.mini_batches == 1);
    CHECK(p.adam().learning_rate == 5e-4);
    CHECK(p.adam().epsilon == 1e-5);
    CHECK(p.max_grad_norm == 10.0);
    CHECK(p.value_loss().huber_delta == 10.0);
    CHECK(p.value_loss_coefficient == 1.0);
    p.validate();
    MappoParams bad;
    bad.epochs = 0;
    CHECK_THROWS_WITH_AS(bad.validate(), doctest::Contains("0 epochs"), Error);
    bad = {};
    bad.gamma = 1.5;
    CHECK_THROWS_WITH_AS(bad.validate(), doctest::Contains("gamma 1.5"), Error);
    const MappoActor actor(4, 1);
    CHECK_THROWS_WITH_AS((void)actor.logits(Eigen::MatrixXd::Zero(3, 2)),
                         doctest::Contains("features are 3x2; the actor takes 4 rows"), Error);
    const std::vector<MappoDecision> d{{Eigen::MatrixXd::Zero(4, 2), 2, 0.0, 1.0}};
    CHECK_THROWS_WITH_AS((void)actor.loss(d, 0.2, 0.01),
                         doctest::Contains("action 2 among 2 candidates"), Error);
}
