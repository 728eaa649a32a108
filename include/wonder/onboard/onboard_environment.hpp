//! @file onboard_environment.hpp
//! @brief OnboardEnvironment: a swarm of UAVs that each know only their StaticMap and UavView,
//! as a wonder::Environment the negotiation runs on (Environment, ObservingEnvironment,
//! HoverEnvironment; not a PlanEvaluator).
//!
//! It is what the protocol needs to simulate N UAVs in one process: each UAV's feasible set
//! (computed from the flight lattice of the static map and its own position, as on board), the
//! one-hop A2A graph (the link model over the map at the current positions: what the radios
//! hear), and each UAV's observation, a pointer to its UavView. The world model and the
//! election see a UAV only through AgentView, which carries the candidates, the neighbour ids
//! and that pointer, never the environment; nothing here evaluates a plan or knows a radio
//! field. Routing (hop counts, parents) is a breadth-first search from the root set over the
//! A2A graph, which is what a distance-vector mesh protocol converges to.
#ifndef WONDER_ONBOARD_ONBOARD_ENVIRONMENT_HPP
#define WONDER_ONBOARD_ONBOARD_ENVIRONMENT_HPP

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <vector>

#include <wonder/concepts/environment.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/error.hpp>
#include <wonder/onboard/static_map.hpp>
#include <wonder/onboard/uav_view.hpp>
#include <wonder/swarm/mobility.hpp>

namespace wonder::onboard {

//! The swarm as the negotiation sees it on board (file comment).
class OnboardEnvironment {
public:
    using Trajectory = swarm::Trajectory;
    using Observation = const UavView*;

    //! The swarm at `positions` over `map`. Throws wonder::Error for a position off the lattice
    //! or inside a building.
    OnboardEnvironment(const StaticMap& map, std::vector<swarm::LatticePoint> positions)
        : map_(&map), positions_(std::move(positions)) {
        const std::size_t n = positions_.size();
        const swarm::Lattice& lattice = map.lattice();
        sets_.reserve(n);
        for (std::size_t i = 0; i < n; ++i) {
            if (!lattice.feasible(positions_[i])) {
                wonder::detail::fail(ErrorCode::invalid_input, "UAV ", i, " at lattice point (",
                                     positions_[i].ix, ", ", positions_[i].iy,
                                     ") is off the lattice or inside a building");
            }
            sets_.push_back(
                swarm::feasible_set(lattice, positions_[i], map.params().mobility.horizon));
        }
        neighbours_.assign(n, {});
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t j = i + 1; j < n; ++j) {
                if (map.link_up(positions_[i], positions_[j])) {
                    neighbours_[i].push_back(agent_at(j));
                    neighbours_[j].push_back(agent_at(i));
                }
            }
        }
        route();
        views_.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            UavView& v = views_[i];
            v.map = &map;
            v.id = agent_at(i);
            v.point = positions_[i];
            v.hops = hops_[i];
            v.parent = parent_[i];
            for (const AgentId j : neighbours_[i]) {
                v.neighbours.push_back({j, positions_[j.index()],
                                        static_cast<std::uint32_t>(neighbours_[j.index()].size()),
                                        hops_[j.index()], parent_[j.index()]});
            }
        }
    }

    // ---- Environment ----------------------------------------------------------------------
    [[nodiscard]] std::size_t agent_count() const noexcept { return positions_.size(); }
    [[nodiscard]] const std::vector<Trajectory>& candidates(AgentId i) const {
        return set(i).trajectories;
    }
    [[nodiscard]] const std::vector<AgentId>& neighbours(AgentId i) const {
        check(i);
        return neighbours_[i.index()];
    }
    [[nodiscard]] Observation observe(AgentId i) const {
        check(i);
        return &views_[i.index()];
    }
    [[nodiscard]] std::optional<CandidateIndex> hover_candidate(AgentId i) const {
        const auto& h = set(i).hover;
        if (!h) {
            return std::nullopt;
        }
        return CandidateIndex{static_cast<CandidateIndex::rep_type>(*h)};
    }

    // ---- What the UAVs know ---------------------------------------------------------------
    [[nodiscard]] const StaticMap& map() const noexcept { return *map_; }
    //! UAV i's view (its own state, its neighbours, its routing).
    [[nodiscard]] const UavView& view(AgentId i) const {
        check(i);
        return views_[i.index()];
    }
    //! UAV i's candidate endpoints (parallel to candidates(i)).
    [[nodiscard]] const std::vector<swarm::LatticePoint>& endpoints(AgentId i) const {
        return set(i).endpoints;
    }

private:
    void check(AgentId i) const {
        if (i.index() >= positions_.size()) {
            wonder::detail::fail(ErrorCode::invalid_argument, "agent ", i, " of ",
                                 positions_.size());
        }
    }
    [[nodiscard]] const swarm::CandidateSet& set(AgentId i) const {
        check(i);
        return sets_[i.index()];
    }

    // Breadth-first search from the roots; a parent is the lowest-id neighbour one hop nearer.
    void route() {
        const std::size_t n = positions_.size();
        hops_.assign(n, unreachable);
        parent_.assign(n, std::nullopt);
        std::deque<std::size_t> queue;
        for (std::size_t i = 0; i < n; ++i) {
            if (map_->is_root(positions_[i])) {
                hops_[i] = 0;
                queue.push_back(i);
            }
        }
        while (!queue.empty()) {
            const std::size_t i = queue.front();
            queue.pop_front();
            for (const AgentId j : neighbours_[i]) {
                if (hops_[j.index()] == unreachable) {
                    hops_[j.index()] = hops_[i] + 1;
                    queue.push_back(j.index());
                }
            }
        }
        for (std::size_t i = 0; i < n; ++i) {
            if (hops_[i] == 0 || hops_[i] == unreachable) {
                continue;
            }
            for (const AgentId j : neighbours_[i]) {  // ascending ids
                if (hops_[j.index()] + 1 == hops_[i]) {
                    parent_[i] = j;
                    break;
                }
            }
        }
    }

    const StaticMap* map_;
    std::vector<swarm::LatticePoint> positions_;
    std::vector<swarm::CandidateSet> sets_;
    std::vector<std::vector<AgentId>> neighbours_;
    std::vector<std::uint32_t> hops_;
    std::vector<std::optional<AgentId>> parent_;
    std::vector<UavView> views_;
};

static_assert(Environment<OnboardEnvironment>);
static_assert(ObservingEnvironment<OnboardEnvironment>);
static_assert(HoverEnvironment<OnboardEnvironment>);

//! UAV i's AgentView in subgraph s: its candidates, its neighbours and its UavView, as the
//! planners hand them to a world model. The spans point into `env`.
[[nodiscard]] inline AgentView<OnboardEnvironment> agent_view(const OnboardEnvironment& env,
                                                              AgentId i,
                                                              SubgraphId s = SubgraphId{0}) {
    const auto& candidates = env.candidates(i);
    const auto& neighbours = env.neighbours(i);
    return {i, s, std::span<const swarm::Trajectory>(candidates.data(), candidates.size()),
            std::span<const AgentId>(neighbours.data(), neighbours.size()), env.observe(i)};
}

}  // namespace wonder::onboard

#endif  // WONDER_ONBOARD_ONBOARD_ENVIRONMENT_HPP
