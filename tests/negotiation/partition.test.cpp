// The clique partition against brute force: every subgraph a clique, every agent in exactly one,
// maximal in the greedy sense, and deterministic.
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/negotiation/partition.hpp>

using namespace wonder;

TEST_CASE("clique partition of random graphs is a valid, greedy-maximal partition") {
    for (std::uint64_t seed = 0; seed < 100; ++seed) {
        CAPTURE(seed);
        Rng rng(seed);
        const std::size_t n = rng.below(30);
        std::vector<std::pair<std::size_t, std::size_t>> edges;
        const double p = rng.uniform();
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t j = i + 1; j < n; ++j) {
                if (rng.uniform() < p) {
                    edges.emplace_back(i, j);
                }
            }
        }
        const Graph graph = Graph::from_edges(n, edges);
        const Partition partition = Partition::cliques(graph);
        CHECK(partition.agent_count() == n);
        std::vector<int> seen(n, 0);
        for (std::size_t s = 0; s < partition.subgraph_count(); ++s) {
            const auto members = partition.members(SubgraphId{static_cast<std::uint32_t>(s)});
            REQUIRE_FALSE(members.empty());
            for (std::size_t a = 0; a < members.size(); ++a) {
                ++seen[members[a].index()];
                CHECK(partition.subgraph_of(members[a]).index() == s);
                for (std::size_t b = a + 1; b < members.size(); ++b) {
                    CHECK(graph.adjacent(members[a].index(), members[b].index()));
                }
            }
            // Greedy maximality: no agent of a later subgraph with a larger id than the
            // founder is adjacent to every member (it would have been taken).
            for (std::size_t v = members.front().index() + 1; v < n; ++v) {
                if (partition.subgraph_of(agent_at(v)).index() <= s) {
                    continue;
                }
                bool joins_all = true;
                for (const AgentId m : members) {
                    joins_all = joins_all && graph.adjacent(m.index(), v);
                }
                CHECK_FALSE(joins_all);
            }
        }
        for (const int count : seen) {
            CHECK(count == 1);
        }
        // Subgraph adjacency: an A2A edge between members, and nothing else.
        for (std::size_t a = 0; a < partition.subgraph_count(); ++a) {
            for (std::size_t b = 0; b < partition.subgraph_count(); ++b) {
                bool linked = false;
                for (const auto& [i, j] : edges) {
                    const auto si = partition.subgraph_of(agent_at(i)).index();
                    const auto sj = partition.subgraph_of(agent_at(j)).index();
                    linked = linked || (si == a && sj == b) || (si == b && sj == a);
                }
                CHECK(partition.subgraph_graph().adjacent(a, b) == (linked && a != b));
            }
        }
    }
}

TEST_CASE("user partitions are validated") {
    const std::vector<std::pair<std::size_t, std::size_t>> edges{{0, 1}, {1, 2}};
    const Graph graph = Graph::from_edges(3, edges);
    CHECK_NOTHROW(Partition::from_assignment(graph, {SubgraphId{0}, SubgraphId{0}, SubgraphId{1}}));
    CHECK_THROWS_WITH_AS(
        Partition::from_assignment(graph, {SubgraphId{0}, SubgraphId{1}, SubgraphId{0}}),
        doctest::Contains("not a clique: agents 0 and 2"), Error);
    CHECK_THROWS_WITH_AS(
        Partition::from_assignment(graph, {SubgraphId{0}, SubgraphId{0}, SubgraphId{2}}),
        doctest::Contains("dense"), Error);
    CHECK_THROWS_WITH_AS(Partition::from_assignment(graph, {SubgraphId{0}}),
                         doctest::Contains("assigns 1 agents"), Error);
}
