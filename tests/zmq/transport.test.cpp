// ZmqTransport in one process: one transport per agent, each agent on its own thread, over
// inproc:// (a shared context) or ipc:// sockets. Slots close on what the neighbours sent, the
// packets arrive bit-exact, and every failure is a bounded wait or a named protocol error.
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/negotiation/agent_driver.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/reference/synthetic_environment.hpp>
#include <wonder/zmq/transport.hpp>

#include "support/temp_dir.hpp"

using namespace wonder;
using wonder::zmq::ZmqTransport;
using wonder::zmq::ZmqTransportOptions;

namespace {

//! Short timeouts; a test that expects a failure lingers 0 ms on what it could not send.
ZmqTransportOptions quick(long ms, long linger_ms = -1) {
    ZmqTransportOptions options;
    options.slot_timeout = std::chrono::milliseconds(ms);
    options.linger = std::chrono::milliseconds(linger_ms < 0 ? ms : linger_ms);
    return options;
}

//! Runs body(i) on one thread per agent and rethrows the first exception.
template <class Body>
void on_threads(std::size_t n, const Body& body) {
    std::vector<std::exception_ptr> errors(n);
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < n; ++i) {
        threads.emplace_back([&, i] {
            try {
                body(i);
            } catch (...) {
                errors[i] = std::current_exception();
            }
        });
    }
    for (auto& thread : threads) {
        thread.join();
    }
    for (const auto& error : errors) {
        if (error) {
            std::rethrow_exception(error);
        }
    }
}

}  // namespace

TEST_CASE("endpoints: a tcp port per agent, or the id appended to an ipc path") {
    CHECK(wonder::zmq::endpoint_of("tcp://127.0.0.1:5600", AgentId{7}) == "tcp://127.0.0.1:5607");
    CHECK(wonder::zmq::endpoint_of("ipc:///tmp/x/agent-", AgentId{3}) == "ipc:///tmp/x/agent-3");
    CHECK_THROWS_WITH_AS((void)wonder::zmq::endpoint_of("tcp://127.0.0.1", AgentId{0}),
                         doctest::Contains("is not tcp://host:port"), Error);
    CHECK_THROWS_WITH_AS((void)wonder::zmq::endpoint_of("tcp://127.0.0.1:65535", AgentId{1}),
                         doctest::Contains("port 65536, outside 1..65535"), Error);
    CHECK_THROWS_WITH_AS((void)wonder::zmq::endpoint_of("udp://x", AgentId{0}),
                         doctest::Contains("neither tcp://host:port, ipc://path nor inproc://"),
                         Error);
}

TEST_CASE("three agents exchange bit-exact packets slot by slot, silent slots included") {
    // A triangle; in slot s agent i sends (i, s) in 9 + s bits to both others, except that
    // agent 2 keeps quiet in odd slots and agent 0 sends only to agent 1 in slot 2.
    ::zmq::context_t context(1);
    const std::vector<std::vector<AgentId>> links{
        {AgentId{1}, AgentId{2}}, {AgentId{0}, AgentId{2}}, {AgentId{0}, AgentId{1}}};
    auto packet = [](std::size_t i, std::size_t s) {
        return std::array<std::byte, 2>{static_cast<std::byte>(i * 16 + s),
                                        static_cast<std::byte>(s % 2)};
    };
    constexpr std::size_t slots = 6;
    std::vector<std::vector<std::string>> heard(3);
    on_threads(3, [&](std::size_t i) {
        ZmqTransport transport(
            agent_at(i), links[i],
            [](AgentId a) { return wonder::zmq::endpoint_of("inproc://triangle-", a); },
            quick(5000), &context);
        for (std::size_t s = 0; s < slots; ++s) {
            const auto bytes = packet(i, s);
            if (!(i == 2 && s % 2 == 1)) {
                const std::array<AgentId, 1> only_one{AgentId{1}};
                const std::span<const AgentId> to =
                    i == 0 && s == 2 ? std::span<const AgentId>(only_one) : links[i];
                transport.send(agent_at(i), to, bytes, 9 + s);
            }
            transport.deliver();
            std::string line;
            for (const ReceivedMessage& m : transport.inbox(agent_at(i))) {
                line += std::to_string(m.from.value()) + ":" + std::to_string(m.bits) + ":" +
                        std::to_string(static_cast<int>(m.bytes[0])) + ":" +
                        std::to_string(static_cast<int>(m.bytes[1])) + " ";
            }
            heard[i].push_back(line);
        }
        CHECK(transport.stats().slots == slots);
        CHECK(transport.stats().messages_sent == 2 * slots);
    });
    CHECK(heard[0][0] == "1:9:16:0 2:9:32:0 ");
    CHECK(heard[0][1] == "1:10:17:1 ");  // agent 2 silent: its empty message still closed the slot
    CHECK(heard[1][2] == "0:11:2:0 2:11:34:0 ");
    CHECK(heard[2][2] == "1:11:18:0 ");  // agent 0 sent only to agent 1 in slot 2
    CHECK(heard[2][5] == "0:14:5:1 1:14:21:1 ");
}

TEST_CASE("a neighbour that never starts fails the slot by name within the timeout") {
    const wonder::test::TempDir dir("wzmq");
    const std::array<AgentId, 3> neighbours{AgentId{1}, AgentId{2}, AgentId{5}};
    const std::string base = "ipc://" + dir.path() + "/agent-";
    ZmqTransport transport(
        AgentId{0}, neighbours, [&](AgentId a) { return wonder::zmq::endpoint_of(base, a); },
        quick(300, 0));
    const auto start = std::chrono::steady_clock::now();
    CHECK_THROWS_WITH_AS(transport.deliver(),
                         "agent 0, slot 0: no message from neighbour agent(s) 1, 2, 5 within 300 "
                         "ms (stopped, crashed or never started?)",
                         Error);
    const auto took = std::chrono::steady_clock::now() - start;
    CHECK(took >= std::chrono::milliseconds(300));
    CHECK(took < std::chrono::milliseconds(5000));
}

TEST_CASE("sends the protocol forbids are refused by name") {
    const wonder::test::TempDir dir("wzmq");
    const std::string base = "ipc://" + dir.path() + "/agent-";
    const std::array<AgentId, 1> neighbours{AgentId{1}};
    ZmqTransport transport(
        AgentId{0}, neighbours, [&](AgentId a) { return wonder::zmq::endpoint_of(base, a); },
        quick(300, 0));
    const std::array<std::byte, 1> byte{};
    const std::array<AgentId, 1> far{AgentId{2}};
    CHECK_THROWS_WITH_AS(transport.send(AgentId{0}, far, byte, 8),
                         doctest::Contains("cannot reach agent 2: not a one-hop A2A neighbour"),
                         Error);
    CHECK_THROWS_WITH_AS(transport.send(AgentId{1}, neighbours, byte, 8),
                         doctest::Contains("the ZmqTransport of agent 0 cannot send for agent 1"),
                         Error);
    CHECK_THROWS_WITH_AS(transport.send(AgentId{0}, neighbours, byte, 9),
                         doctest::Contains("sends 9 bits in 1 bytes"), Error);
    CHECK_THROWS_WITH_AS((void)transport.inbox(AgentId{1}),
                         doctest::Contains("holds no inbox of agent 1"), Error);
    const std::array<AgentId, 2> itself{AgentId{0}, AgentId{1}};
    CHECK_THROWS_WITH_AS(ZmqTransport(AgentId{0}, itself,
                                      [&](AgentId a) { return wonder::zmq::endpoint_of(base, a); }),
                         doctest::Contains("repeats an agent or names itself"), Error);
    CHECK_THROWS_WITH_AS(
        ZmqTransport(AgentId{3}, neighbours, [](AgentId) { return std::string("ipc://"); }),
        doctest::Contains("agent 3 cannot bind ipc://"), Error);
}

TEST_CASE("a message that is not a slot message, or from a stranger, is a protocol error") {
    const wonder::test::TempDir dir("wzmq");
    const std::string base = "ipc://" + dir.path() + "/agent-";
    const std::array<AgentId, 1> neighbours{AgentId{1}};
    auto endpoint = [&](AgentId a) {
        return wonder::zmq::endpoint_of(base, a);
    };
    ::zmq::context_t context(1);
    ::zmq::socket_t intruder(context, ::zmq::socket_type::push);
    intruder.set(::zmq::sockopt::linger, 0);
    intruder.connect(endpoint(AgentId{0}));
    SUBCASE("garbage") {
        ZmqTransport transport(AgentId{0}, neighbours, endpoint, quick(2000, 0));
        intruder.send(::zmq::buffer(std::string("hello")), ::zmq::send_flags::none);
        CHECK_THROWS_WITH_AS(transport.deliver(),
                             doctest::Contains("not a wonder slot message (5-byte first frame)"),
                             Error);
    }
    SUBCASE("a well-formed message from agent 7, who is no neighbour") {
        ZmqTransport transport(AgentId{0}, neighbours, endpoint, quick(2000, 0));
        std::array<std::uint8_t, 24> header{'W', 'Z', 'M', 'Q', 1, 0, 0, 0, 7};
        intruder.send(::zmq::buffer(header), ::zmq::send_flags::none);
        CHECK_THROWS_WITH_AS(transport.deliver(),
                             doctest::Contains("message from agent 7, which is not a one-hop"),
                             Error);
    }
    SUBCASE("a message of a slot far ahead") {
        ZmqTransport transport(AgentId{0}, neighbours, endpoint, quick(2000, 0));
        std::array<std::uint8_t, 24> header{'W', 'Z', 'M', 'Q', 1, 0, 0, 0, 1};
        header[16] = 5;
        intruder.send(::zmq::buffer(header), ::zmq::send_flags::none);
        CHECK_THROWS_WITH_AS(transport.deliver(),
                             doctest::Contains("unexpected message of slot 5 from agent 1"), Error);
    }
}

TEST_CASE("ten agents on ten threads negotiate over sockets as SyncDriver does in memory") {
    using Env = reference::SyntheticEnvironment;
    using Driver = AgentDriver<Env, reference::SyntheticModel, reference::GreedyPolicy>;
    for (const std::uint64_t seed : {3ULL, 4ULL}) {
        CAPTURE(seed);
        const Env env(10, 8, seed);
        const reference::SyntheticModel model(28, seed + 1);
        const reference::GreedyPolicy policy;
        const NegotiationParams params;
        const Partition partition = Partition::cliques(a2a_graph(env));
        ::zmq::context_t context(1);
        const std::string base = "inproc://swarm-" + std::to_string(seed) + "-";
        std::vector<AgentOutcome<std::uint32_t>> outcomes(env.agent_count());
        std::vector<std::size_t> received(env.agent_count());
        on_threads(env.agent_count(), [&](std::size_t i) {
            ZmqTransport transport(
                agent_at(i), env.neighbours(agent_at(i)),
                [&](AgentId a) { return wonder::zmq::endpoint_of(base, a); }, quick(20000),
                &context);
            Driver driver;
            driver.start(env, agent_at(i), model, policy, partition, params);
            outcomes[i] = driver.run(transport);
            received[i] = transport.stats().bits_received;
        });
        const auto sockets = swarm_outcome<std::uint32_t>(outcomes);
        const auto memory = negotiate(env, model, policy, params);
        CHECK(sockets.plan == memory.plan);
        CHECK(sockets.commits == memory.commits);
        CHECK(sockets.rounds_run == memory.rounds_run);
        CHECK(sockets.status == memory.status);
        CHECK(sockets.traffic == memory.traffic);
        std::size_t delivered = 0;
        std::size_t heard = 0;
        for (std::size_t i = 0; i < outcomes.size(); ++i) {
            delivered += outcomes[i].delivered_bits;
            heard += received[i];
        }
        CHECK(heard == delivered);
        CHECK(heard > 0);
    }
}
