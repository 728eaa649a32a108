//! @file graph.hpp
//! @brief A small undirected graph (the A2A graph, the subgraph graph) with the searches the
//! protocol and the simulator need: BFS distances, connected components, diameter.
#ifndef WONDER_CORE_GRAPH_HPP
#define WONDER_CORE_GRAPH_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include <wonder/core/ids.hpp>
#include <wonder/error.hpp>

namespace wonder {

//! Undirected simple graph on vertices 0..n-1. Adjacency lists are sorted and free of
//! duplicates and self-loops, so iteration order is deterministic.
class Graph {
public:
    //! Distance reported for unreachable vertices.
    static constexpr std::size_t unreachable = std::numeric_limits<std::size_t>::max();

    Graph() = default;
    explicit Graph(std::size_t vertex_count) : adjacency_(vertex_count) {}

    //! Builds from an edge list; throws wonder::Error on an endpoint out of range.
    static Graph from_edges(std::size_t vertex_count,
                            std::span<const std::pair<std::size_t, std::size_t>> edges) {
        Graph graph(vertex_count);
        for (const auto& [a, b] : edges) {
            graph.add_edge(a, b);
        }
        graph.finalise();
        return graph;
    }

    //! Empties the graph to `vertex_count` isolated vertices, keeping storage for reuse.
    void reset(std::size_t vertex_count) {
        adjacency_.resize(vertex_count);
        for (auto& list : adjacency_) {
            list.clear();
        }
    }

    //! Adds an undirected edge (a self-loop is ignored). Call finalise() after the last one.
    void add_edge(std::size_t a, std::size_t b) {
        if (a >= adjacency_.size() || b >= adjacency_.size()) {
            detail::fail(ErrorCode::invalid_input, "graph edge (", a, ", ", b,
                         ") names a vertex outside 0..", adjacency_.size() - 1);
        }
        if (a == b) {
            return;
        }
        adjacency_[a].push_back(static_cast<std::uint32_t>(b));
        adjacency_[b].push_back(static_cast<std::uint32_t>(a));
    }

    //! Sorts adjacency lists and removes duplicate edges.
    void finalise() {
        for (auto& list : adjacency_) {
            std::sort(list.begin(), list.end());
            list.erase(std::unique(list.begin(), list.end()), list.end());
        }
    }

    [[nodiscard]] std::size_t vertex_count() const noexcept { return adjacency_.size(); }

    [[nodiscard]] std::size_t edge_count() const noexcept {
        std::size_t twice = 0;
        for (const auto& list : adjacency_) {
            twice += list.size();
        }
        return twice / 2;
    }

    //! Sorted neighbours of v.
    [[nodiscard]] std::span<const std::uint32_t> neighbours(std::size_t v) const noexcept {
        return adjacency_[v];
    }

    [[nodiscard]] bool adjacent(std::size_t a, std::size_t b) const noexcept {
        const auto& list = adjacency_[a];
        return std::binary_search(list.begin(), list.end(), static_cast<std::uint32_t>(b));
    }

    //! Hop distances from `source`; `unreachable` for other components.
    [[nodiscard]] std::vector<std::size_t> distances_from(std::size_t source) const {
        std::vector<std::size_t> distance(adjacency_.size(), unreachable);
        std::vector<std::uint32_t> frontier{static_cast<std::uint32_t>(source)};
        distance[source] = 0;
        for (std::size_t head = 0; head < frontier.size(); ++head) {
            const std::uint32_t v = frontier[head];
            for (const std::uint32_t w : adjacency_[v]) {
                if (distance[w] == unreachable) {
                    distance[w] = distance[v] + 1;
                    frontier.push_back(w);
                }
            }
        }
        return distance;
    }

    //! All-pairs hop distances (BFS from every vertex; the graphs here are small).
    [[nodiscard]] std::vector<std::vector<std::size_t>> all_distances() const {
        std::vector<std::vector<std::size_t>> table;
        table.reserve(adjacency_.size());
        for (std::size_t v = 0; v < adjacency_.size(); ++v) {
            table.push_back(distances_from(v));
        }
        return table;
    }

    //! Component label per vertex, labels 0.. in order of their smallest vertex.
    [[nodiscard]] std::vector<std::size_t> components() const {
        std::vector<std::size_t> label(adjacency_.size(), unreachable);
        std::size_t next = 0;
        for (std::size_t v = 0; v < adjacency_.size(); ++v) {
            if (label[v] != unreachable) {
                continue;
            }
            std::vector<std::uint32_t> stack{static_cast<std::uint32_t>(v)};
            label[v] = next;
            while (!stack.empty()) {
                const std::uint32_t u = stack.back();
                stack.pop_back();
                for (const std::uint32_t w : adjacency_[u]) {
                    if (label[w] == unreachable) {
                        label[w] = next;
                        stack.push_back(w);
                    }
                }
            }
            ++next;
        }
        return label;
    }

    //! Largest finite distance within any component (0 for an empty or edgeless graph).
    [[nodiscard]] std::size_t diameter() const {
        std::size_t best = 0;
        for (std::size_t v = 0; v < adjacency_.size(); ++v) {
            for (const std::size_t d : distances_from(v)) {
                if (d != unreachable) {
                    best = std::max(best, d);
                }
            }
        }
        return best;
    }

private:
    std::vector<std::vector<std::uint32_t>> adjacency_;
};

}  // namespace wonder

#endif  // WONDER_CORE_GRAPH_HPP
