//! @file world_model_training.hpp
//! @brief Stage 1 of `alg:wonder_training`: the world model's training samples built from
//! labelled situations (sample_file.hpp), the pretraining loop, and the measures it is selected
//! and reported by on scenes it never trained on.
//!
//! A sample is one (UAV i, candidate k) of one situation: x = the deployment input
//! (onboard/deployment_input.hpp) computed from the scene's static map, the situation's
//! positions and context; Delta mu = the oracle's exact change of the seven normalised metrics
//! divided by delta_unit; the candidate's endpoint / range_scale (for the coherence loss); and a
//! group id per situation, the candidates ranked against each other.
//!
//! Measures (on a held-out set, e.g. the validation scenes):
//! - per-UAV recall@k: the share of situations whose best candidate (by w^T Delta mu) is among
//!   the k best predicted ones (not the paper's recall, which is over the union of all UAVs'
//!   Top-K_c along the sequential rule: training/recall.hpp);
//! - calibration, because the reductions compare scores across UAVs: the mean absolute error of
//!   the predicted change of J, and Spearman's rank correlation of the predicted with the true
//!   change of J over all samples pooled (across UAVs and states) and within a situation.
#ifndef WONDER_TRAINING_WORLD_MODEL_TRAINING_HPP
#define WONDER_TRAINING_WORLD_MODEL_TRAINING_HPP

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <numeric>
#include <span>
#include <vector>

#include <Eigen/Core>

#include <wonder/core/proposal.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/adam.hpp>
#include <wonder/nn/jepa.hpp>
#include <wonder/onboard/deployment_input.hpp>
#include <wonder/onboard/onboard_environment.hpp>
#include <wonder/onboard/static_map.hpp>
#include <wonder/onboard/world_model.hpp>
#include <wonder/physics/metrics.hpp>
#include <wonder/training/sample_file.hpp>

namespace wonder::training {

// Training stands on the on-board models it trains and names them unqualified.
using namespace wonder::onboard;

//! Samples for the world model, one column each.
struct WorldModelSamples {
    std::vector<float> features;   //!< deployment_input_size per sample
    std::vector<float> delta_mu;   //!< metric_count per sample, in units of delta_unit
    std::vector<float> endpoints;  //!< 2 per sample, / range_scale
    std::vector<std::uint32_t> group;
    std::uint32_t groups = 0;  //!< number of group ids used

    [[nodiscard]] std::size_t size() const noexcept { return group.size(); }

    //! The sample indices of every group id (one pass; the training loop builds it once).
    [[nodiscard]] std::vector<std::vector<std::size_t>> members() const {
        std::vector<std::vector<std::size_t>> out(groups);
        for (std::size_t s = 0; s < size(); ++s) {
            out.at(group[s]).push_back(s);
        }
        return out;
    }

    //! The samples of the given groups (ascending ids) as a JEPA batch.
    [[nodiscard]] nn::JepaBatch batch(std::span<const std::uint32_t> groups_wanted) const {
        return batch(groups_wanted, members());
    }

    //! batch() with the group index of members() built beforehand.
    [[nodiscard]] nn::JepaBatch batch(std::span<const std::uint32_t> groups_wanted,
                                      const std::vector<std::vector<std::size_t>>& index) const {
        std::vector<std::size_t> cols;
        for (const std::uint32_t g : groups_wanted) {
            const auto& m = index.at(g);
            cols.insert(cols.end(), m.begin(), m.end());
        }
        std::sort(cols.begin(), cols.end());  // sample order, as a scan would give
        nn::JepaBatch b;
        const auto n = static_cast<Eigen::Index>(cols.size());
        b.features.resize(static_cast<Eigen::Index>(deployment_input_size), n);
        b.delta_mu.resize(static_cast<Eigen::Index>(physics::metric_count), n);
        b.endpoints.resize(2, n);
        b.group.resize(cols.size());
        for (Eigen::Index c = 0; c < n; ++c) {
            const std::size_t s = cols[static_cast<std::size_t>(c)];
            for (std::size_t f = 0; f < deployment_input_size; ++f) {
                b.features(static_cast<Eigen::Index>(f), c) =
                    features[s * deployment_input_size + f];
            }
            for (std::size_t m = 0; m < physics::metric_count; ++m) {
                b.delta_mu(static_cast<Eigen::Index>(m), c) =
                    delta_mu[s * physics::metric_count + m];
            }
            b.endpoints(0, c) = endpoints[2 * s];
            b.endpoints(1, c) = endpoints[2 * s + 1];
            b.group[static_cast<std::size_t>(c)] = group[s];
        }
        return b;
    }
};

//! Appends the samples of every situation of `set` (a scene whose static map is `map`).
inline void append_situations(const onboard::StaticMap& map,
                              const SampleSet& set,
                              WorldModelSamples& out,
                              const onboard::ObservationParams& params = {}) {
    std::vector<float> column(deployment_input_size);
    std::vector<Commit<swarm::Trajectory>> context;
    const swarm::Lattice& lattice = map.lattice();
    for (const Situation& s : set.situations) {
        const onboard::OnboardEnvironment env(map, s.positions);
        const AgentId agent = s.agent;
        const auto& candidates = env.candidates(agent);
        if (candidates.size() != s.delta_mu.size()) {
            wonder::detail::fail(ErrorCode::invalid_input, "a situation of UAV ", agent, " has ",
                                 s.delta_mu.size(), " labels for ", candidates.size(),
                                 " candidates on this map (another scene or configuration?)");
        }
        context.clear();
        for (const ContextEntry& c : s.context) {
            context.push_back({c.agent, c.candidate, c.trajectory, 1, 0.0F});
        }
        const onboard::DeploymentInput input(env.view(agent), context, params);
        const auto& endpoints = env.endpoints(agent);
        const std::uint32_t g = out.groups++;
        for (std::size_t k = 0; k < candidates.size(); ++k) {
            input.write(candidates[k], endpoints[k], column);
            out.features.insert(out.features.end(), column.begin(), column.end());
            for (const float v : s.delta_mu[k]) {
                out.delta_mu.push_back(static_cast<float>(v / onboard::delta_unit));
            }
            const physics::Vec3 e = lattice.position(endpoints[k]);
            out.endpoints.push_back(static_cast<float>(e.x / params.range_scale));
            out.endpoints.push_back(static_cast<float>(e.y / params.range_scale));
            out.group.push_back(g);
        }
    }
}

//! Spearman's rank correlation of a and b (average ranks for ties); 0 for fewer than 2 values
//! or a constant side.
[[nodiscard]] inline double spearman(std::span<const double> a, std::span<const double> b) {
    if (a.size() != b.size()) {
        wonder::detail::fail(ErrorCode::invalid_argument, "spearman of ", a.size(), " and ",
                             b.size(), " values");
    }
    const std::size_t n = a.size();
    if (n < 2) {
        return 0.0;
    }
    const auto ranks = [n](std::span<const double> v) {
        std::vector<std::size_t> order(n);
        std::iota(order.begin(), order.end(), std::size_t{0});
        std::sort(order.begin(), order.end(),
                  [&](std::size_t x, std::size_t y) { return v[x] < v[y]; });
        std::vector<double> r(n);
        for (std::size_t i = 0; i < n;) {
            std::size_t j = i;
            while (j + 1 < n && v[order[j + 1]] == v[order[i]]) {
                ++j;
            }
            const double mean = 0.5 * static_cast<double>(i + j);
            for (std::size_t k = i; k <= j; ++k) {
                r[order[k]] = mean;
            }
            i = j + 1;
        }
        return r;
    };
    const std::vector<double> ra = ranks(a);
    const std::vector<double> rb = ranks(b);
    const double mean = 0.5 * static_cast<double>(n - 1);
    double sab = 0.0;
    double saa = 0.0;
    double sbb = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        sab += (ra[i] - mean) * (rb[i] - mean);
        saa += (ra[i] - mean) * (ra[i] - mean);
        sbb += (rb[i] - mean) * (rb[i] - mean);
    }
    return saa > 0.0 && sbb > 0.0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

//! How well a world model predicts on a set of situations (file comment).
struct WorldModelQuality {
    std::size_t situations = 0;
    std::size_t samples = 0;
    std::array<double, 5> recall{};    //!< per-UAV recall@k, k = 1..5
    double score_mae = 0.0;            //!< mean |predicted - true| change of J
    double true_score_mean_abs = 0.0;  //!< mean |true change of J|, the scale of the error
    double spearman_pooled = 0.0;      //!< over all samples of all situations
    double spearman_within = 0.0;      //!< mean over situations
};

//! The measures of `model` on the given groups of `samples`.
[[nodiscard]] inline WorldModelQuality world_model_quality(const nn::JepaWorldModel& model,
                                                           const WorldModelSamples& samples,
                                                           std::span<const std::uint32_t> groups,
                                                           std::span<const double> metric_weights) {
    if (groups.empty() || metric_weights.size() != physics::metric_count) {
        wonder::detail::fail(ErrorCode::invalid_argument, "world-model quality over ",
                             groups.size(), " groups with ", metric_weights.size(),
                             " metric weights");
    }
    std::vector<std::uint32_t> sorted(groups.begin(), groups.end());
    std::sort(sorted.begin(), sorted.end());
    const nn::JepaBatch b = samples.batch(sorted);
    const Eigen::MatrixXd predicted = model.predict(b.features);
    const Eigen::Map<const Eigen::VectorXd> w(metric_weights.data(),
                                              static_cast<Eigen::Index>(metric_weights.size()));
    std::map<std::uint32_t, std::vector<Eigen::Index>> members;
    for (std::size_t c = 0; c < b.group.size(); ++c) {
        members[b.group[c]].push_back(static_cast<Eigen::Index>(c));
    }
    WorldModelQuality q;
    q.situations = members.size();
    q.samples = b.group.size();
    std::vector<double> all_pred;
    std::vector<double> all_true;
    double within = 0.0;
    for (const auto& [g, cols] : members) {
        std::vector<double> pred;
        std::vector<double> truth;
        for (const Eigen::Index c : cols) {
            pred.push_back(w.dot(predicted.col(c)));
            truth.push_back(w.dot(b.delta_mu.col(c)));
        }
        std::size_t best = 0;
        for (std::size_t j = 1; j < truth.size(); ++j) {
            best = truth[j] > truth[best] ? j : best;
        }
        std::size_t above = 0;
        for (std::size_t j = 0; j < pred.size(); ++j) {
            above += (pred[j] > pred[best] || (pred[j] == pred[best] && j < best)) ? 1U : 0U;
        }
        for (std::size_t k = 0; k < q.recall.size(); ++k) {
            q.recall[k] += above <= k ? 1.0 : 0.0;
        }
        for (std::size_t j = 0; j < pred.size(); ++j) {
            q.score_mae += std::abs(pred[j] - truth[j]);
            q.true_score_mean_abs += std::abs(truth[j]);
        }
        within += spearman(pred, truth);
        all_pred.insert(all_pred.end(), pred.begin(), pred.end());
        all_true.insert(all_true.end(), truth.begin(), truth.end());
    }
    const double n = static_cast<double>(q.situations);
    for (double& r : q.recall) {
        r /= n;
    }
    // Scores are in units of delta_unit here; report the change of J itself.
    q.score_mae *= delta_unit / static_cast<double>(q.samples);
    q.true_score_mean_abs *= delta_unit / static_cast<double>(q.samples);
    q.spearman_pooled = spearman(all_pred, all_true);
    q.spearman_within = within / n;
    return q;
}

//! Knobs of the pretraining loop.
struct WorldModelTrainParams {
    std::size_t epochs = 20;
    std::size_t groups_per_batch = 8;
    nn::AdamParams adam{.learning_rate = 1e-3};
    //! The objective; sigma_score in the units of the scores here (delta_unit: J moves by 0.1
    //! to 1 of them per move).
    nn::JepaLossParams loss = [] {
        nn::JepaLossParams p;
        p.score_sigma = 0.3;
        return p;
    }();
    std::uint64_t seed = 0;  //!< shuffles the groups each epoch
};

//! Trains the four networks of `model` on `samples` (stage 1); calls `progress(epoch, mean
//! loss terms)` after every epoch and returns the per-epoch mean objective.
inline std::vector<double> train_world_model(
    nn::JepaWorldModel& model,
    const WorldModelSamples& samples,
    const WorldModelTrainParams& params,
    const std::function<void(std::size_t, const nn::JepaLoss&)>& progress = {}) {
    if (samples.size() == 0 || params.groups_per_batch == 0) {
        wonder::detail::fail(ErrorCode::invalid_argument, "world-model training needs samples (",
                             samples.size(), ") and groups per batch (", params.groups_per_batch,
                             ")");
    }
    std::vector<nn::Mlp*> nets{&model.encoder(), &model.predictor(), &model.target_encoder(),
                               &model.target_predictor()};
    std::vector<nn::Adam> optimisers;
    for (nn::Mlp* net : nets) {
        optimisers.emplace_back(net->parameter_count(), params.adam);
    }
    std::vector<std::uint32_t> order(samples.groups);
    std::iota(order.begin(), order.end(), 0U);
    Rng rng(params.seed);
    std::vector<double> curve;
    const std::vector<std::vector<std::size_t>> index = samples.members();
    for (std::size_t epoch = 0; epoch < params.epochs; ++epoch) {
        for (std::size_t i = order.size(); i > 1; --i) {  // Fisher-Yates with our generator
            std::swap(order[i - 1], order[rng.below(i)]);
        }
        nn::JepaLoss mean;
        std::size_t batches = 0;
        for (std::size_t at = 0; at < order.size(); at += params.groups_per_batch) {
            std::vector<std::uint32_t> wanted(
                order.begin() + static_cast<std::ptrdiff_t>(at),
                order.begin() + static_cast<std::ptrdiff_t>(
                                    std::min(order.size(), at + params.groups_per_batch)));
            std::sort(wanted.begin(), wanted.end());
            const nn::JepaBatch batch = samples.batch(wanted, index);
            nn::JepaGradients g = model.zero_gradients();
            const nn::JepaLoss l = model.loss(batch, params.loss, &g);
            const std::vector<const nn::MlpGradients*> gs{&g.encoder, &g.predictor,
                                                          &g.target_encoder, &g.target_predictor};
            for (std::size_t k = 0; k < nets.size(); ++k) {
                Eigen::VectorXd theta = nets[k]->parameters();
                optimisers[k].step(theta, nn::Mlp::gradients_to_vector(*gs[k]));
                nets[k]->set_parameters(theta);
            }
            mean.reconstruction += l.reconstruction;
            mean.target_reconstruction += l.target_reconstruction;
            mean.alignment += l.alignment;
            mean.coherence += l.coherence;
            mean.ranking += l.ranking;
            ++batches;
        }
        const double b = static_cast<double>(batches);
        mean.reconstruction /= b;
        mean.target_reconstruction /= b;
        mean.alignment /= b;
        mean.coherence /= b;
        mean.ranking /= b;
        curve.push_back(mean.total());
        if (progress) {
            progress(epoch, mean);
        }
    }
    return curve;
}

}  // namespace wonder::training

#endif  // WONDER_TRAINING_WORLD_MODEL_TRAINING_HPP
