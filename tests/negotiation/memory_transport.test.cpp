// The in-memory transport delivers one slot at a time, only over one-hop links.
#include <algorithm>
#include <array>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/negotiation/memory_transport.hpp>

using namespace wonder;

TEST_CASE("multicast reaches exactly its recipients in the next slot") {
    const std::vector<std::pair<std::size_t, std::size_t>> edges{{0, 1}, {0, 2}, {1, 2}, {2, 3}};
    const Graph graph = Graph::from_edges(4, edges);
    InMemoryTransport transport(graph);
    const std::array<std::byte, 2> payload{std::byte{0xAB}, std::byte{0x01}};
    const std::array<AgentId, 2> to{AgentId{1}, AgentId{2}};
    transport.send(AgentId{0}, to, payload, 9);
    CHECK(transport.inbox(AgentId{1}).empty());  // nothing until the slot closes
    transport.deliver();
    REQUIRE(transport.inbox(AgentId{1}).size() == 1);
    CHECK(transport.inbox(AgentId{1})[0].from == AgentId{0});
    CHECK(transport.inbox(AgentId{1})[0].bits == 9);
    CHECK(std::ranges::equal(transport.inbox(AgentId{2})[0].bytes, payload));
    CHECK(transport.inbox(AgentId{0}).empty());
    CHECK(transport.inbox(AgentId{3}).empty());
    transport.deliver();  // a silent slot empties every inbox
    CHECK(transport.inbox(AgentId{1}).empty());
}

TEST_CASE("a transmission to a non-neighbour is refused") {
    const std::vector<std::pair<std::size_t, std::size_t>> edges{{0, 1}, {1, 2}};
    const Graph graph = Graph::from_edges(3, edges);
    InMemoryTransport transport(graph);
    const std::array<AgentId, 1> far{AgentId{2}};
    CHECK_THROWS_WITH_AS(transport.send(AgentId{0}, far, {}, 0),
                         doctest::Contains("not a one-hop A2A neighbour"), Error);
}

TEST_CASE("shuffled arrivals permute inboxes, reproducibly") {
    const std::vector<std::pair<std::size_t, std::size_t>> edges{{0, 1}, {0, 2}, {0, 3}, {0, 4}};
    const Graph graph = Graph::from_edges(5, edges);
    auto senders_heard = [&](std::uint64_t seed) {
        InMemoryTransport transport(graph);
        transport.shuffle_arrivals(seed);
        const std::array<AgentId, 1> hub{AgentId{0}};
        for (std::uint32_t i = 1; i < 5; ++i) {
            transport.send(AgentId{i}, hub, {}, 0);
        }
        transport.deliver();
        std::vector<std::uint32_t> order;
        for (const auto& message : transport.inbox(AgentId{0})) {
            order.push_back(message.from.value());
        }
        return order;
    };
    CHECK(senders_heard(1) == senders_heard(1));
    bool differs = false;
    for (std::uint64_t seed = 2; seed < 12; ++seed) {
        auto order = senders_heard(seed);
        differs = differs || order != senders_heard(1);
        std::sort(order.begin(), order.end());
        CHECK(order == std::vector<std::uint32_t>{1, 2, 3, 4});
    }
    CHECK(differs);
}
