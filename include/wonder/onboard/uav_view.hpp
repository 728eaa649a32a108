//! @file uav_view.hpp
//! @brief UavView: what one UAV knows of the swarm at a synchronisation state, besides the
//! static map: its own state, its one-hop neighbours' states and what its mesh routing tells it.
//! The deployment-available information I_i of `eq:decentralized_deployment_information`, minus
//! the proposal messages, which the negotiation delivers.
//!
//! - Own state: id, lattice point.
//! - One-hop neighbours (`UAVNeighbor_i`, the A2A graph's links, which the UAV's radio hears):
//!   id, lattice point, degree (how many neighbours it has), and what its routing advertises.
//! - Routing: hop count to the backhaul root set (0 for a root; `unreachable` without a path)
//!   and the parent, the neighbour one hop nearer the roots that this UAV routes through
//!   (the lowest id among equals). A mesh radio's routing protocol (distance-vector, as in
//!   B.A.T.M.A.N. or OLSR) provides exactly this on board: hop counts and next hops, not the
//!   positions of the UAVs behind them. The connectivity guard (link_guard.hpp) rests on it.
//!
//! Non-neighbours appear nowhere: tests/onboard check that moving a UAV outside the one-hop
//! neighbourhood leaves the view unchanged.
#ifndef WONDER_ONBOARD_UAV_VIEW_HPP
#define WONDER_ONBOARD_UAV_VIEW_HPP

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <wonder/core/ids.hpp>
#include <wonder/onboard/static_map.hpp>
#include <wonder/swarm/mobility.hpp>

namespace wonder::onboard {

//! Hop count of a UAV with no path to a root.
inline constexpr std::uint32_t unreachable = std::numeric_limits<std::uint32_t>::max();

//! A one-hop neighbour as heard over its link.
struct NeighbourState {
    AgentId id;
    swarm::LatticePoint point;
    std::uint32_t degree = 0;          //!< its own neighbour count
    std::uint32_t hops = unreachable;  //!< its hop count to the roots
    std::optional<AgentId> parent;     //!< its next hop towards the roots
    friend bool operator==(const NeighbourState&, const NeighbourState&) = default;
};

//! One UAV's view (file comment). Neighbours are sorted by id.
struct UavView {
    const StaticMap* map = nullptr;
    AgentId id;
    swarm::LatticePoint point;
    std::uint32_t hops = unreachable;
    std::optional<AgentId> parent;
    std::vector<NeighbourState> neighbours;

    //! Whether the UAV has direct backhaul access.
    [[nodiscard]] bool root() const noexcept { return hops == 0; }
    //! The neighbour with this id, if it is one.
    [[nodiscard]] const NeighbourState* neighbour(AgentId j) const noexcept {
        for (const NeighbourState& n : neighbours) {
            if (n.id == j) {
                return &n;
            }
        }
        return nullptr;
    }
    //! Neighbours that route through this UAV.
    [[nodiscard]] std::vector<AgentId> children() const {
        std::vector<AgentId> out;
        for (const NeighbourState& n : neighbours) {
            if (n.parent == id) {
                out.push_back(n.id);
            }
        }
        return out;
    }
    //! Everything but the map pointer compares (two views of the same state are equal).
    friend bool operator==(const UavView& a, const UavView& b) {
        return a.id == b.id && a.point == b.point && a.hops == b.hops && a.parent == b.parent &&
               a.neighbours == b.neighbours;
    }
};

}  // namespace wonder::onboard

#endif  // WONDER_ONBOARD_UAV_VIEW_HPP
