//! @file partition.hpp
//! @brief Subgraphs of the A2A graph: the deterministic clique partition and user partitions.
//!
//! The paper's payload accounting (`app:comm`) treats a subgraph as a group whose members all
//! hear each other, so one multicast reaches the whole subgraph. Every subgraph here is
//! therefore a clique of the A2A graph; a user partition that is not is rejected. Subgraphs are
//! adjacent when some A2A link joins their members: that is the graph relay hops travel on.
#ifndef WONDER_NEGOTIATION_PARTITION_HPP
#define WONDER_NEGOTIATION_PARTITION_HPP

#include <algorithm>
#include <cstddef>
#include <span>
#include <vector>

#include <wonder/concepts/environment.hpp>
#include <wonder/core/graph.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/error.hpp>

namespace wonder {

//! The A2A graph an Environment describes. Throws wonder::Error if the neighbour relation names
//! an unknown agent, lists an agent as its own neighbour, or is not symmetric (links are two-way
//! by the −90 dBm rule, so an asymmetric list is a bug in the caller).
template <Environment E>
void a2a_graph_into(const E& env, Graph& graph) {
    const std::size_t n = env.agent_count();
    graph.reset(n);
    for (std::size_t i = 0; i < n; ++i) {
        for (const AgentId j : env.neighbours(agent_at(i))) {
            if (j.index() >= n) {
                detail::fail(ErrorCode::invalid_input, "agent ", i, " lists neighbour ", j,
                             " but there are only ", n, " agents");
            }
            if (j.index() == i) {
                detail::fail(ErrorCode::invalid_input, "agent ", i, " lists itself as a neighbour");
            }
            graph.add_edge(i, j.index());
        }
    }
    graph.finalise();
    for (std::size_t i = 0; i < n; ++i) {
        for (const std::uint32_t j : graph.neighbours(i)) {
            const auto& listed = env.neighbours(agent_at(j));
            if (std::find(std::ranges::begin(listed), std::ranges::end(listed), agent_at(i)) ==
                std::ranges::end(listed)) {
                const auto& mine = env.neighbours(agent_at(i));
                const bool i_lists_j = std::find(std::ranges::begin(mine), std::ranges::end(mine),
                                                 agent_at(j)) != std::ranges::end(mine);
                detail::fail(ErrorCode::invalid_input,
                             "neighbour relation is not symmetric: agent ", i_lists_j ? i : j,
                             " lists ", i_lists_j ? j : i, " but not the other way round");
            }
        }
    }
}

//! The A2A graph of `env`, freshly allocated (see a2a_graph_into).
template <Environment E>
[[nodiscard]] Graph a2a_graph(const E& env) {
    Graph graph;
    a2a_graph_into(env, graph);
    return graph;
}

//! A partition of the agents into cliques, with the subgraph adjacency relay uses.
class Partition {
public:
    Partition() = default;

    //! Deterministic greedy clique partition: agents in increasing id; an unassigned agent opens
    //! a subgraph and takes, in increasing id, every unassigned neighbour adjacent to all members
    //! so far. Depends only on the graph, so every agent computes the same partition.
    [[nodiscard]] static Partition cliques(const Graph& a2a) {
        Partition partition;
        partition.rebuild_cliques(a2a);
        return partition;
    }

    //! The clique partition of `a2a`, computed into this object's storage.
    void rebuild_cliques(const Graph& a2a) {
        const std::size_t n = a2a.vertex_count();
        subgraph_of_.resize(n);
        assigned_.assign(n, false);
        std::uint32_t next = 0;
        for (std::size_t i = 0; i < n; ++i) {
            if (assigned_[i]) {
                continue;
            }
            scratch_.assign(1, i);
            assigned_[i] = true;
            subgraph_of_[i] = SubgraphId{next};
            for (const std::uint32_t j : a2a.neighbours(i)) {
                if (assigned_[j]) {
                    continue;
                }
                const bool joins_all = std::all_of(scratch_.begin(), scratch_.end(),
                                                   [&](auto m) { return a2a.adjacent(m, j); });
                if (joins_all) {
                    scratch_.push_back(j);
                    assigned_[j] = true;
                    subgraph_of_[j] = SubgraphId{next};
                }
            }
            ++next;
        }
        index(a2a);
    }

    //! A user's partition: `subgraph_of[i]` for every agent, ids dense from 0. Throws
    //! wonder::Error if ids are not dense or a subgraph is not a clique of `a2a`.
    [[nodiscard]] static Partition from_assignment(const Graph& a2a,
                                                   std::vector<SubgraphId> subgraph_of) {
        if (subgraph_of.size() != a2a.vertex_count()) {
            detail::fail(ErrorCode::invalid_input, "partition assigns ", subgraph_of.size(),
                         " agents but the A2A graph has ", a2a.vertex_count());
        }
        Partition partition;
        partition.subgraph_of_ = std::move(subgraph_of);
        partition.index(a2a);
        return partition;
    }

    [[nodiscard]] std::size_t agent_count() const noexcept { return subgraph_of_.size(); }
    [[nodiscard]] std::size_t subgraph_count() const noexcept { return members_.size(); }
    [[nodiscard]] SubgraphId subgraph_of(AgentId agent) const noexcept {
        return subgraph_of_[agent.index()];
    }
    //! Members of a subgraph in increasing id.
    [[nodiscard]] std::span<const AgentId> members(SubgraphId subgraph) const noexcept {
        return members_[subgraph.index()];
    }
    //! Subgraphs joined by at least one A2A link.
    [[nodiscard]] const Graph& subgraph_graph() const noexcept { return subgraph_graph_; }

    //! Throws wonder::Error unless this partition fits `a2a` (same agents, clique subgraphs).
    void validate_against(const Graph& a2a) const {
        if (a2a.vertex_count() != agent_count()) {
            detail::fail(ErrorCode::invalid_input, "partition covers ", agent_count(),
                         " agents but the environment has ", a2a.vertex_count());
        }
        for (std::size_t s = 0; s < members_.size(); ++s) {
            const auto& group = members_[s];
            for (std::size_t a = 0; a < group.size(); ++a) {
                for (std::size_t b = a + 1; b < group.size(); ++b) {
                    if (!a2a.adjacent(group[a].index(), group[b].index())) {
                        detail::fail(ErrorCode::invalid_input, "subgraph ", s,
                                     " is not a clique: agents ", group[a], " and ", group[b],
                                     " are not A2A neighbours");
                    }
                }
            }
        }
    }

private:
    //! Builds members and the subgraph graph from subgraph_of_, and validates.
    void index(const Graph& a2a) {
        std::size_t count = 0;
        for (const SubgraphId s : subgraph_of_) {
            count = std::max<std::size_t>(count, s.index() + 1);
        }
        members_.resize(count);
        for (auto& group : members_) {
            group.clear();
        }
        for (std::size_t i = 0; i < subgraph_of_.size(); ++i) {
            members_[subgraph_of_[i].index()].push_back(agent_at(i));
        }
        for (std::size_t s = 0; s < count; ++s) {
            if (members_[s].empty()) {
                detail::fail(ErrorCode::invalid_input,
                             "partition subgraph ids must be dense: ", "subgraph ", s,
                             " has no member");
            }
        }
        validate_against(a2a);
        subgraph_graph_.reset(count);
        for (std::size_t i = 0; i < a2a.vertex_count(); ++i) {
            for (const std::uint32_t j : a2a.neighbours(i)) {
                subgraph_graph_.add_edge(subgraph_of_[i].index(), subgraph_of_[j].index());
            }
        }
        subgraph_graph_.finalise();
    }

    std::vector<SubgraphId> subgraph_of_;
    std::vector<std::vector<AgentId>> members_;
    Graph subgraph_graph_;
    std::vector<bool> assigned_;        // scratch of rebuild_cliques
    std::vector<std::size_t> scratch_;  // scratch of rebuild_cliques
};

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_PARTITION_HPP
