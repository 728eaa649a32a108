//! @file link_guard.hpp
//! @brief The on-board connectivity guard: which of a UAV's candidate trajectories keep the
//! swarm connected to the gateway at every step (`eq:constrained_deployment_problem`'s hard
//! constraint C = 1), decided from the UavView, the committed context and the A2A link model of
//! the static map, with no oracle.
//!
//! The rule keeps every UAV anchored: linked, at every step s = 1..H, to a UAV of a lower hop
//! count (the routing state of uav_view.hpp at the start of the period), so that by induction
//! on the hop count every UAV reaches a root at every step. A UAV has decided once its plan is
//! known (a commit, or an announced fallback; the context carries both); a decided UAV's
//! positions are final. A candidate of UAV i is admissible when at every step s of it:
//! - (roots) i, a root (hop 0), stays within the backhaul radius, or is linked to a decided
//!   root neighbour that is within it at step s;
//! - (upward) i, not a root, is linked to its parent (at its planned position when it has
//!   decided, else where it is), or to a decided neighbour of a lower hop count than i's;
//! - (children) each child c of i (a neighbour that routes through i; at its planned position
//!   when it has decided, else where it is) is linked to i, or to a decided neighbour of i of a
//!   lower hop count than c's.
//! A candidate that hovers is always admissible. A UAV with no path to a root is not
//! constrained.
//!
//! Why it holds for the whole swarm: take a UAV u and its parent p. If p decides after u, p's
//! children rule anchors u's final plan, by p itself or by a decided UAV (final positions). If p
//! decides first, p's children rule anchors u hovering, and when u decides its upward rule
//! anchors its final plan by p's final plan or by a decided UAV; hovering stays anchored as p
//! left it, which is why it is always admissible even when u cannot see the anchor p relied on.
//! An undecided UAV other than the parent is never relied on (it may still move), and a decided
//! one never moves again. So at every step every non-root UAV is linked to a lower-hop UAV and
//! every root is within the radius or linked to a root that is: every UAV reaches a root.
//! Decisions of two neighbours are never simultaneous: commits of one round are more than
//! K_dep >= 1 subgraph hops apart (the commit rule), and the planner (planner.hpp) lets
//! uncommitted UAVs choose their fallbacks one after the other, root-first (by hop count, then
//! id), each knowing the choices of its neighbours. Links are the simulator's A2A model exactly
//! (same map, same code), so the guarantee is the simulator's C = 1, tested in tests/onboard and
//! in episodes.
//!
//! The rule before 2026-12-25 kept the routing tree itself (the parent link and every child link
//! at every step), a special case of this one: it refused a move that left a child to another
//! decided neighbour, and a child that moved to a decided neighbour away from its parent.
//! harness/onboard_oracle.hpp measured what that cost with exact scores (docs/learning.md).
#ifndef WONDER_ONBOARD_LINK_GUARD_HPP
#define WONDER_ONBOARD_LINK_GUARD_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <wonder/concepts/world_model.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/error.hpp>
#include <wonder/onboard/onboard_environment.hpp>
#include <wonder/onboard/uav_view.hpp>
#include <wonder/swarm/mobility.hpp>

namespace wonder::onboard {

//! Positions at steps 1..H of a UAV at `start` that follows `plan`, or hovers without one.
[[nodiscard]] inline std::vector<swarm::LatticePoint> planned_positions(
    const StaticMap& map, swarm::LatticePoint start, const swarm::Trajectory* plan) {
    const std::size_t h = map.params().mobility.horizon;
    if (plan == nullptr) {
        return std::vector<swarm::LatticePoint>(h, start);
    }
    auto path = map.lattice().follow(start, *plan);
    if (!path || path->size() != h) {
        wonder::detail::fail(ErrorCode::invalid_input, "a planned trajectory of ",
                             static_cast<unsigned>(plan->length), " steps from (", start.ix, ", ",
                             start.iy, ") is not a feasible ", h, "-step path");
    }
    return std::move(*path);
}

//! Which candidates of the UAV of `view` are admissible (file comment): out[k] = 1 or 0.
inline void admissible_candidates(const UavView& view,
                                  std::span<const swarm::Trajectory> candidates,
                                  std::span<const Commit<swarm::Trajectory>> context,
                                  std::vector<std::uint8_t>& out) {
    if (view.map == nullptr) {
        wonder::detail::fail(ErrorCode::invalid_argument, "link guard of a view without a map");
    }
    const StaticMap& map = *view.map;
    out.assign(candidates.size(), 1);
    if (view.hops == unreachable) {
        return;
    }
    const std::size_t h = map.params().mobility.horizon;
    const auto plan_of = [&](AgentId j) -> const swarm::Trajectory* {
        const swarm::Trajectory* found = nullptr;
        for (const auto& c : context) {
            if (c.agent == j) {
                found = &c.trajectory;  // the last entry wins (a fallback after a commit)
            }
        }
        return found;
    };
    // Each neighbour's positions over the period (on its plan when it has decided, else where
    // it is), parallel to view.neighbours.
    std::vector<std::vector<swarm::LatticePoint>> at;
    std::vector<std::uint8_t> decided;
    at.reserve(view.neighbours.size());
    for (const NeighbourState& n : view.neighbours) {
        const swarm::Trajectory* plan = plan_of(n.id);
        at.push_back(planned_positions(map, n.point, plan));
        decided.push_back(plan != nullptr && n.hops != unreachable ? 1 : 0);
    }
    // Per step, the positions this UAV may be anchored to.
    std::vector<std::vector<swarm::LatticePoint>> anchors(h);
    for (std::size_t j = 0; j < view.neighbours.size(); ++j) {
        const NeighbourState& n = view.neighbours[j];
        const bool eligible =
            view.root() ? (decided[j] == 1 && n.hops == 0)
                        : (n.id == view.parent || (decided[j] == 1 && n.hops < view.hops));
        if (!eligible) {
            continue;
        }
        for (std::size_t s = 0; s < h; ++s) {
            // A root anchors another root only while it is within the backhaul radius itself.
            if (!view.root() || map.is_root(at[j][s])) {
                anchors[s].push_back(at[j][s]);
            }
        }
    }
    // Each child, and per step whether a decided neighbour of a lower hop count than the
    // child's already anchors it (then this UAV need not).
    struct Child {
        const std::vector<swarm::LatticePoint>* at;
        std::vector<std::uint8_t> covered;
    };
    std::vector<Child> children;
    for (std::size_t j = 0; j < view.neighbours.size(); ++j) {
        const NeighbourState& n = view.neighbours[j];
        if (n.parent != view.id) {
            continue;
        }
        Child c{&at[j], std::vector<std::uint8_t>(h, 0)};
        for (std::size_t s = 0; s < h; ++s) {
            for (std::size_t d = 0; d < view.neighbours.size() && c.covered[s] == 0; ++d) {
                if (decided[d] == 1 && view.neighbours[d].hops < n.hops &&
                    map.link_up(at[d][s], at[j][s])) {
                    c.covered[s] = 1;
                }
            }
        }
        children.push_back(std::move(c));
    }
    for (std::size_t k = 0; k < candidates.size(); ++k) {
        const auto path = map.lattice().follow(view.point, candidates[k]);
        if (!path) {
            out[k] = 0;
            continue;
        }
        if (std::all_of(path->begin(), path->end(),
                        [&](const swarm::LatticePoint& p) { return p == view.point; })) {
            continue;  // hovering keeps every link as it is (file comment)
        }
        bool ok = true;
        for (std::size_t s = 0; s < path->size() && ok; ++s) {
            const swarm::LatticePoint p = (*path)[s];
            const auto& here = anchors[std::min(s, h - 1)];
            const bool linked_up = std::any_of(here.begin(), here.end(),
                                               [&](const auto& a) { return map.link_up(p, a); });
            ok = view.root() ? (map.is_root(p) || linked_up) : linked_up;
            for (const Child& c : children) {
                const std::size_t cs = std::min(s, h - 1);
                ok = ok && (c.covered[cs] == 1 || map.link_up(p, (*c.at)[cs]));
            }
        }
        out[k] = ok ? 1 : 0;
    }
}

//! A WorldModel wrapper that excludes (concepts/world_model.hpp) every candidate the link guard
//! refuses; the inner model's scores of the others are untouched. The recall diagnostic and
//! training use the inner model: the guard is a constraint, not part of the prediction.
template <class Inner>
class LinkSafeModel {
public:
    explicit LinkSafeModel(const Inner& inner) : inner_(&inner) {}

    [[nodiscard]] std::size_t latent_dim() const { return inner_->latent_dim(); }

    void score(const AgentView<OnboardEnvironment>& view,
               std::span<const Commit<swarm::Trajectory>> context,
               CandidateScores& out) const {
        if (view.observation == nullptr) {
            wonder::detail::fail(ErrorCode::invalid_argument, "link guard without a UAV view");
        }
        admissible_candidates(*view.observation, view.candidates, context, mask_);
        const std::span<const std::uint8_t> mask(mask_);
        if constexpr (requires { inner_->score_admitted(view, context, mask, out); }) {
            // A model that can skip the refused candidates does not score them at all.
            inner_->score_admitted(view, context, mask, out);
        } else {
            inner_->score(view, context, out);
            for (std::size_t k = 0; k < out.size(); ++k) {
                if (mask_[k] == 0) {
                    out.exclude(k);
                }
            }
        }
    }

private:
    const Inner* inner_;
    mutable std::vector<std::uint8_t> mask_;
};

}  // namespace wonder::onboard

#endif  // WONDER_ONBOARD_LINK_GUARD_HPP
