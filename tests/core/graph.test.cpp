// Graph searches against hand-worked small graphs and a brute-force Floyd–Warshall.
#include <algorithm>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/graph.hpp>
#include <wonder/core/rng.hpp>

using namespace wonder;

TEST_CASE("a path and an isolated vertex") {
    const std::vector<std::pair<std::size_t, std::size_t>> edges{{0, 1}, {1, 2}, {2, 3}, {1, 2}};
    const Graph graph = Graph::from_edges(5, edges);
    CHECK(graph.edge_count() == 3);  // the duplicate edge is dropped
    CHECK(graph.distances_from(0) == std::vector<std::size_t>{0, 1, 2, 3, Graph::unreachable});
    CHECK(graph.components() == std::vector<std::size_t>{0, 0, 0, 0, 1});
    CHECK(graph.diameter() == 3);
    CHECK_THROWS_WITH_AS(
        Graph::from_edges(2, std::vector<std::pair<std::size_t, std::size_t>>{{0, 2}}),
        doctest::Contains("outside 0..1"), Error);
}

TEST_CASE("BFS distances equal Floyd–Warshall on random graphs") {
    for (std::uint64_t seed = 0; seed < 40; ++seed) {
        CAPTURE(seed);
        Rng rng(seed);
        const std::size_t n = 1 + rng.below(25);
        std::vector<std::pair<std::size_t, std::size_t>> edges;
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t j = i + 1; j < n; ++j) {
                if (rng.uniform() < 0.12) {
                    edges.emplace_back(i, j);
                }
            }
        }
        const Graph graph = Graph::from_edges(n, edges);
        const std::size_t inf = Graph::unreachable;
        std::vector<std::vector<std::size_t>> d(n, std::vector<std::size_t>(n, inf));
        for (std::size_t i = 0; i < n; ++i) {
            d[i][i] = 0;
        }
        for (const auto& [a, b] : edges) {
            d[a][b] = d[b][a] = 1;
        }
        for (std::size_t k = 0; k < n; ++k) {
            for (std::size_t i = 0; i < n; ++i) {
                for (std::size_t j = 0; j < n; ++j) {
                    if (d[i][k] != inf && d[k][j] != inf) {
                        d[i][j] = std::min(d[i][j], d[i][k] + d[k][j]);
                    }
                }
            }
        }
        CHECK(graph.all_distances() == d);
    }
}
