// One agent of a WONDER negotiation in its own process, talking to its one-hop neighbours over
// ZeroMQ (wonder::zmq::ZmqTransport). Start one process per agent, each with its id; every
// process builds the same swarm from --seed (as every UAV would load the same mission) and
// knows only the endpoints of its neighbours. At the end it prints one report line: its plan
// entry, its commit, what it sent and a digest of what it heard (docs/transports.md).
//
//   dir=$(mktemp -d)
//   for i in $(seq 0 9); do zmq_agent --agent $i --endpoint ipc://$dir/agent- & done; wait
#include <chrono>
#include <cstdint>
#include <exception>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include <wonder/error.hpp>
#include <wonder/negotiation/agent_driver.hpp>
#include <wonder/zmq/transport.hpp>

#include "swarm.hpp"

namespace {

// This example runs every agent on one machine: tcp only on the loopback interface.
void require_loopback(const std::string& base) {
    if (base.rfind("tcp://", 0) == 0 && base.rfind("tcp://127.0.0.1:", 0) != 0 &&
        base.rfind("tcp://localhost:", 0) != 0) {
        wonder::detail::fail(wonder::ErrorCode::invalid_argument, "--endpoint '", base,
                             "': this example binds only tcp://127.0.0.1:PORT or ipc://");
    }
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"zmq_agent: one WONDER agent in its own process, over ZeroMQ"};
    zmq_agent::SwarmSpec spec;
    std::uint32_t agent = 0;
    std::string endpoint;
    long timeout_ms = 10000;
    app.add_option("--agent", agent, "this process's agent id, 0..agents-1")->required();
    app.add_option("--endpoint", endpoint,
                   "endpoint base: ipc:///dir/agent- (id appended) or tcp://127.0.0.1:PORT "
                   "(PORT + id)")
        ->required();
    app.add_option("--agents", spec.agents, "swarm size N")->capture_default_str();
    app.add_option("--candidates", spec.candidates, "candidates per agent")->capture_default_str();
    app.add_option("--latent", spec.latent, "latent floats per proposal")->capture_default_str();
    app.add_option("--seed", spec.seed, "the swarm's seed, the same in every process")
        ->capture_default_str();
    app.add_option("--rounds", spec.params.rounds, "round limit R")->capture_default_str();
    app.add_option("--k-c", spec.params.k_c, "Top-K_c")->capture_default_str();
    app.add_option("--k-dep", spec.params.k_dep, "relay depth K_dep")->capture_default_str();
    app.add_option("--timeout-ms", timeout_ms,
                   "longest wait for the neighbours in one slot (the first includes their start)")
        ->capture_default_str();
    CLI11_PARSE(app, argc, argv);
    try {
        if (spec.agents == 0 || spec.agents > 100000) {
            wonder::detail::fail(wonder::ErrorCode::invalid_argument,
                                 "--agents must be between 1 and 100000 (got ", spec.agents, ")");
        }
        if (agent >= spec.agents) {
            wonder::detail::fail(wonder::ErrorCode::invalid_argument, "--agent ", agent,
                                 " is not in a swarm of ", spec.agents, " agents (0..",
                                 spec.agents - 1, ")");
        }
        if (timeout_ms <= 0 || timeout_ms > 3600000) {
            wonder::detail::fail(wonder::ErrorCode::invalid_argument,
                                 "--timeout-ms must be between 1 and 3600000 (got ", timeout_ms,
                                 ")");
        }
        require_loopback(endpoint);
        const wonder::AgentId self{agent};
        const zmq_agent::Swarm swarm(spec);

        // The agent's side of the air: a socket per neighbour, nothing shared with the others.
        wonder::zmq::ZmqTransportOptions options;
        options.slot_timeout = std::chrono::milliseconds(timeout_ms);
        options.linger = options.slot_timeout;
        wonder::zmq::ZmqTransport socket(
            self, swarm.environment.neighbours(self),
            [&endpoint](wonder::AgentId a) { return wonder::zmq::endpoint_of(endpoint, a); },
            options);
        zmq_agent::DigestingTransport<wonder::zmq::ZmqTransport> transport(socket, {self});

        // The negotiation, slot by slot: the same phases SyncDriver runs for a whole swarm.
        zmq_agent::Driver driver;
        driver.start(swarm.environment, self, swarm.model, swarm.policy, swarm.partition,
                     spec.params);
        const auto& outcome = driver.run(transport);

        std::cout
            << zmq_agent::format_report(
                   {outcome, transport.digest(self), socket.stats().bits_received})
            << " waited_ms="
            << std::chrono::duration_cast<std::chrono::milliseconds>(socket.stats().waited).count()
            << " messages=" << socket.stats().messages_sent
            << " wire_bytes=" << socket.stats().wire_bytes_sent << '\n'
            << std::flush;
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "zmq_agent: agent " << agent << ": error: " << e.what() << '\n';
        return 1;
    }
}
