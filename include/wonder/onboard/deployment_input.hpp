//! @file deployment_input.hpp
//! @brief The deployment-visible input x of one (UAV, candidate, committed context): what the
//! JEPA deployment encoder E_theta(I_i, tau, committed) reads (`subsec:radio_aware_world_model`).
//! Everything comes from the UAV's UavView, its static map and the commits it knows.
//!
//! x = [ o_i | trajectory | context | visibility | links ], deployment_input_size = 225 floats:
//! - o_i (160): observation.hpp, 5 groups x 32.
//! - trajectory (27): one-hot of the action at each of the first 5 steps (5 x 5), then the net
//!   displacement dx, dy in metres / range_scale.
//! - context (18): log(1 + number of commits); the share of commits by UAVs that are not
//!   neighbours (their positions are unknown to this UAV) / 8; then for the 4 committed
//!   neighbours whose planned endpoints are nearest this candidate's endpoint, that endpoint
//!   minus this one (dx, dy, distance) / range_scale and a presence flag.
//! - visibility (17): from the static map's visibility layer (visibility.hpp) at the
//!   candidate's endpoint e. Let V_r(e) be the ground samples visible from e in ring r, n_r(e)
//!   the samples in ring r, and U the samples visible from the UAVs this one knows of (its
//!   neighbours, at their planned endpoints when they committed, else where they are). Per ring
//!   r = 0..4: |V_r(e)| / n_r(e), |V_r(e) \ U| / n_r(e), |V_r(e) ∩ U| / n_r(e); then
//!   |V(e) \ (U ∪ V(p))| / S and |V(p) \ (U ∪ V(e))| / S with p the UAV's current point and S
//!   the number of samples: what the move alone newly sees and what it alone stops seeing.
//! - links (3): the share of current neighbours still linked at e (each at its planned endpoint
//!   or where it is), whether the parent is linked at e (1 without a parent), whether e is within
//!   the backhaul radius.
//! Nothing here is a radio quantity: line of sight is geometry, links are the A2A model the
//! paper gives every UAV. The metric changes themselves are what the model learns.
#ifndef WONDER_ONBOARD_DEPLOYMENT_INPUT_HPP
#define WONDER_ONBOARD_DEPLOYMENT_INPUT_HPP

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <wonder/core/ids.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/error.hpp>
#include <wonder/onboard/observation.hpp>
#include <wonder/onboard/uav_view.hpp>
#include <wonder/onboard/visibility.hpp>
#include <wonder/swarm/mobility.hpp>

namespace wonder::onboard {

inline constexpr std::size_t trajectory_input_size = 5 * swarm::action_count + 2;
inline constexpr std::size_t context_input_size = 2 + 4 * 4;
inline constexpr std::size_t visibility_input_size = 3 * visibility_rings + 2;
inline constexpr std::size_t link_input_size = 3;
inline constexpr std::size_t candidate_input_size =
    trajectory_input_size + context_input_size + visibility_input_size + link_input_size;
inline constexpr std::size_t deployment_input_size = observation_size + candidate_input_size;

//! The input of every candidate of one UAV under one context: built once per (UAV, context),
//! it holds what is shared by the candidates (the observation, the known UAVs' positions and
//! visibility union), then writes each candidate's x.
class DeploymentInput {
public:
    DeploymentInput(const UavView& view,
                    std::span<const Commit<swarm::Trajectory>> context,
                    const ObservationParams& params = {})
        : DeploymentInput(view, context, params, local_observation(view, params)) {}

    //! The same with o_i given: local_observation(view, params), computed once by a caller
    //! that scores the same view under several contexts (the observation does not depend on
    //! the context).
    DeploymentInput(const UavView& view,
                    std::span<const Commit<swarm::Trajectory>> context,
                    const ObservationParams& params,
                    const LocalObservation& observation)
        : view_(&view), params_(params), observation_(observation) {
        if (view.map == nullptr) {
            wonder::detail::fail(ErrorCode::invalid_argument, "deployment input without a map");
        }
        const StaticMap& map = *view.map;
        const swarm::Lattice& lattice = map.lattice();
        step_ = map.params().mobility.step;
        me_ = lattice.position(view.point);
        const VisibilityLayer& vis = map.visibility();
        known_.assign(vis.words(), 0);
        // Each neighbour at its planned endpoint (a commit it announced) or where it is.
        for (const NeighbourState& n : view.neighbours) {
            const Commit<swarm::Trajectory>* plan = nullptr;
            for (const auto& c : context) {
                if (c.agent == n.id) {
                    plan = &c;
                }
            }
            swarm::LatticePoint at = n.point;
            if (plan != nullptr) {
                const auto d = plan->trajectory.displacement();
                at = {n.point.ix + d[0], n.point.iy + d[1]};
                const physics::Vec3 q = lattice.position(at);
                committed_.push_back({q.x, q.y});
            }
            neighbours_.push_back(at);
            const auto& bits = vis.at(at).all;
            for (std::size_t w = 0; w < known_.size(); ++w) {
                known_[w] |= bits[w];
            }
        }
        commits_ = context.size();
        for (const auto& c : context) {
            if (c.agent != view.id && view.neighbour(c.agent) == nullptr) {
                ++strangers_;
            }
        }
        own_ = &vis.at(view.point).all;
        own_words_ = vis.at(view.point).all_words;
        samples_ = std::max<std::size_t>(1, vis.samples().size());
    }

    //! Writes x of the candidate `trajectory` (ending at lattice point `endpoint`) into `out`
    //! (deployment_input_size floats).
    void write(const swarm::Trajectory& trajectory,
               swarm::LatticePoint endpoint,
               std::span<float> out) const {
        if (out.size() != deployment_input_size) {
            wonder::detail::fail(ErrorCode::invalid_argument, "deployment input of ", out.size(),
                                 " floats (need ", deployment_input_size, ")");
        }
        std::copy(observation_.begin(), observation_.end(), out.begin());
        write_candidate(trajectory, endpoint, out.subspan(observation_size));
    }

    //! Writes the part of x after o_i (candidate_input_size floats): what differs between
    //! one UAV's candidates. The observation is observation().
    void write_candidate(const swarm::Trajectory& trajectory,
                         swarm::LatticePoint endpoint,
                         std::span<float> out) const {
        if (out.size() != candidate_input_size) {
            wonder::detail::fail(ErrorCode::invalid_argument, "candidate input of ", out.size(),
                                 " floats (need ", candidate_input_size, ")");
        }
        const StaticMap& map = *view_->map;
        const swarm::Lattice& lattice = map.lattice();
        std::fill(out.begin(), out.end(), 0.0F);
        const auto range = [&](double d) {
            return static_cast<float>(d / params_.range_scale);
        };
        std::size_t at = 0;

        // Trajectory.
        for (std::size_t t = 0; t < std::min<std::size_t>(5, trajectory.length); ++t) {
            out[at + t * swarm::action_count + static_cast<std::size_t>(trajectory.actions[t])] =
                1.0F;
        }
        const auto d = trajectory.displacement();
        out[at + 25] = range(step_ * d[0]);
        out[at + 26] = range(step_ * d[1]);
        at += trajectory_input_size;

        // Context: committed neighbours by distance of their endpoints to this one.
        const physics::Vec3 e = lattice.position(endpoint);
        std::vector<std::pair<double, std::array<double, 2>>> near;
        near.reserve(committed_.size());
        for (const auto& c : committed_) {
            const double dx = c[0] - e.x;
            const double dy = c[1] - e.y;
            near.emplace_back(std::hypot(dx, dy), std::array<double, 2>{dx, dy});
        }
        std::sort(near.begin(), near.end());  // by distance, then offset: a fixed order
        out[at] = static_cast<float>(std::log1p(static_cast<double>(commits_)));
        out[at + 1] = static_cast<float>(static_cast<double>(strangers_) / 8.0);
        for (std::size_t n = 0; n < std::min<std::size_t>(4, near.size()); ++n) {
            out[at + 2 + 4 * n] = range(near[n].second[0]);
            out[at + 3 + 4 * n] = range(near[n].second[1]);
            out[at + 4 + 4 * n] = range(near[n].first);
            out[at + 5 + 4 * n] = 1.0F;
        }
        at += context_input_size;

        // Visibility.
        const VisibilityLayer& vis = map.visibility();
        const VisibilityLayer::Entry& v = vis.at(endpoint);
        for (std::size_t r = 0; r < visibility_rings; ++r) {
            const std::size_t seen = v.visible_count[r];
            const std::size_t fresh = count_and_not(v.visible[r], known_, v.ring_words[r]);
            const double n = std::max<double>(1.0, v.in_ring[r]);
            out[at + r] = static_cast<float>(static_cast<double>(seen) / n);
            out[at + visibility_rings + r] = static_cast<float>(static_cast<double>(fresh) / n);
            out[at + 2 * visibility_rings + r] =
                static_cast<float>(static_cast<double>(seen - fresh) / n);
        }
        const std::size_t gained = count_and_not_either(v.all, known_, *own_, v.all_words);
        const std::size_t lost = count_and_not_either(*own_, known_, v.all, own_words_);
        out[at + 3 * visibility_rings] =
            static_cast<float>(static_cast<double>(gained) / static_cast<double>(samples_));
        out[at + 3 * visibility_rings + 1] =
            static_cast<float>(static_cast<double>(lost) / static_cast<double>(samples_));
        at += visibility_input_size;

        // Links at the endpoint.
        std::size_t linked = 0;
        float parent_ok = 1.0F;
        for (std::size_t n = 0; n < neighbours_.size(); ++n) {
            const bool up = map.link_up(endpoint, neighbours_[n]);
            linked += up ? 1 : 0;
            if (view_->neighbours[n].id == view_->parent && !up) {
                parent_ok = 0.0F;
            }
        }
        out[at] = neighbours_.empty() ? 1.0F
                                      : static_cast<float>(static_cast<double>(linked) /
                                                           static_cast<double>(neighbours_.size()));
        out[at + 1] = parent_ok;
        out[at + 2] = map.is_root(endpoint) ? 1.0F : 0.0F;
    }

    [[nodiscard]] const LocalObservation& observation() const noexcept { return observation_; }

private:
    const UavView* view_;
    ObservationParams params_;
    LocalObservation observation_{};
    double step_ = 0.0;
    physics::Vec3 me_{};
    SampleBits known_;
    const SampleBits* own_ = nullptr;
    WordRange own_words_;
    std::size_t samples_ = 1;
    std::vector<swarm::LatticePoint> neighbours_;  // parallel to view.neighbours
    std::vector<std::array<double, 2>> committed_;
    std::size_t commits_ = 0;
    std::size_t strangers_ = 0;
};

//! The deployment inputs of every candidate of one UAV under one context, one column each
//! (deployment_input_size x candidates.size(), in double precision): what the double-precision
//! networks read (LearnedWorldModel::inputs, MAPPO's actor). Each candidate's endpoint is the
//! UAV's point plus the trajectory's displacement. `observation` is local_observation(uav,
//! params), passed by a caller that needs it too.
[[nodiscard]] inline Eigen::MatrixXd deployment_inputs(
    const UavView& uav,
    std::span<const swarm::Trajectory> candidates,
    std::span<const Commit<swarm::Trajectory>> context,
    const ObservationParams& params,
    const LocalObservation& observation) {
    Eigen::MatrixXd x(static_cast<Eigen::Index>(deployment_input_size),
                      static_cast<Eigen::Index>(candidates.size()));
    if (candidates.empty()) {
        return x;
    }
    const DeploymentInput input(uav, context, params, observation);
    std::vector<float> column(deployment_input_size);
    for (std::size_t c = 0; c < candidates.size(); ++c) {
        const auto d = candidates[c].displacement();
        input.write(candidates[c], {uav.point.ix + d[0], uav.point.iy + d[1]}, column);
        for (std::size_t f = 0; f < deployment_input_size; ++f) {
            x(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(c)) = column[f];
        }
    }
    return x;
}

//! The same, computing o_i.
[[nodiscard]] inline Eigen::MatrixXd deployment_inputs(
    const UavView& uav,
    std::span<const swarm::Trajectory> candidates,
    std::span<const Commit<swarm::Trajectory>> context,
    const ObservationParams& params = {}) {
    return deployment_inputs(uav, candidates, context, params, local_observation(uav, params));
}

}  // namespace wonder::onboard

#endif  // WONDER_ONBOARD_DEPLOYMENT_INPUT_HPP
