//! @file local_view.hpp
//! @brief What the driver hands each agent: its own copy of its feasible set, its neighbours
//! and their subgraphs, its observation. Nothing else about the swarm.
#ifndef WONDER_NEGOTIATION_LOCAL_VIEW_HPP
#define WONDER_NEGOTIATION_LOCAL_VIEW_HPP

#include <algorithm>
#include <optional>
#include <ranges>
#include <vector>

#include <wonder/concepts/environment.hpp>
#include <wonder/negotiation/partition.hpp>

namespace wonder {

//! An agent's on-board knowledge, owning its storage so AgentView spans stay valid however the
//! Environment returns its ranges.
template <Environment E>
struct LocalKnowledge {
    AgentId agent;
    SubgraphId subgraph;
    std::vector<trajectory_t<E>> candidates;
    std::vector<AgentId> neighbours;
    std::vector<AgentId> subgraph_peers;  ///< neighbours in the same subgraph (= the rest of it)
    std::vector<AgentId> other_subgraph_neighbours;  ///< neighbours across a subgraph border
    observation_t<E> observation{};
    std::optional<CandidateIndex> hover;

    //! The view the world model sees.
    [[nodiscard]] AgentView<E> view() const {
        return AgentView<E>{agent, subgraph, candidates, neighbours, observation};
    }
};

//! Refreshes `local` with agent i's knowledge from the environment and the partition,
//! reusing its storage.
template <Environment E>
void refresh_local_knowledge(LocalKnowledge<E>& local,
                             const E& env,
                             AgentId agent,
                             const Partition& partition) {
    local.agent = agent;
    local.subgraph = partition.subgraph_of(agent);
    const auto& candidates = env.candidates(agent);
    local.candidates.assign(std::ranges::begin(candidates), std::ranges::end(candidates));
    const auto& neighbours = env.neighbours(agent);
    local.neighbours.assign(std::ranges::begin(neighbours), std::ranges::end(neighbours));
    std::ranges::sort(local.neighbours);
    local.subgraph_peers.clear();
    local.other_subgraph_neighbours.clear();
    for (const AgentId j : local.neighbours) {
        if (partition.subgraph_of(j) == local.subgraph) {
            local.subgraph_peers.push_back(j);
        } else {
            local.other_subgraph_neighbours.push_back(j);
        }
    }
    if constexpr (ObservingEnvironment<E>) {
        local.observation = env.observe(agent);
    }
    local.hover.reset();
    if constexpr (HoverEnvironment<E>) {
        local.hover = env.hover_candidate(agent);
        if (local.hover && local.hover->index() >= local.candidates.size()) {
            detail::fail(ErrorCode::invalid_input, "agent ", agent, " names hover candidate ",
                         *local.hover, " but has only ", local.candidates.size(), " candidates");
        }
    }
}

//! Agent i's local knowledge, freshly allocated.
template <Environment E>
[[nodiscard]] LocalKnowledge<E> local_knowledge(const E& env,
                                                AgentId agent,
                                                const Partition& partition) {
    LocalKnowledge<E> local;
    refresh_local_knowledge(local, env, agent, partition);
    return local;
}

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_LOCAL_VIEW_HPP
