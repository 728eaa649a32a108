// Issue 14 (1): agents as separate processes. Ten examples/zmq_agent processes, one per agent,
// each building the swarm from the seed and talking to its neighbours over ipc:// sockets in a
// fresh directory (and once over loopback tcp), must produce the in-memory negotiation: the same
// plan, commits, rounds and bit counts, and the same packets bit for bit (a digest of what every
// agent heard). Every launch is bounded in time: processes still running at the deadline are killed
// and the test fails naming them, and a process that fails makes the test fail with its error
// message.
#ifdef WONDER_ZMQ_AGENT

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <doctest/doctest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <wonder/core/rng.hpp>
#include <wonder/negotiation/agent_driver.hpp>
#include <wonder/negotiation/memory_transport.hpp>
#include <wonder/negotiation/negotiate.hpp>

#include "../../examples/zmq_agent/swarm.hpp"
#include "support/temp_dir.hpp"

extern char** environ;

using namespace wonder;

namespace {

//! One finished (or killed) agent process.
struct Finished {
    int status = -1;  ///< exit code, or -1 when killed at the deadline or not started
    std::string out;
    std::string err;
};

std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

//! Starts `zmq_agent` once per argument list and waits for all of them until `deadline`; what
//! still runs then is killed. Every process writes to its own files in `dir`.
std::vector<Finished> run_agents(const std::string& dir,
                                 const std::vector<std::vector<std::string>>& argument_lists,
                                 std::chrono::seconds deadline) {
    const std::size_t n = argument_lists.size();
    std::vector<pid_t> pids(n, -1);
    std::vector<Finished> finished(n);
    for (std::size_t p = 0; p < n; ++p) {
        std::vector<std::string> words{WONDER_ZMQ_AGENT};
        words.insert(words.end(), argument_lists[p].begin(), argument_lists[p].end());
        std::vector<char*> argv;
        for (auto& word : words) {
            argv.push_back(word.data());
        }
        argv.push_back(nullptr);
        const std::string out = dir + "/process-" + std::to_string(p) + ".out";
        const std::string err = dir + "/process-" + std::to_string(p) + ".err";
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                         0644);
        posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                         0644);
        const int rc = posix_spawn(&pids[p], argv[0], &actions, nullptr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&actions);
        if (rc != 0) {
            pids[p] = -1;
            finished[p].err = "could not start " + words[0] + ": error " + std::to_string(rc);
        }
    }
    const auto end = std::chrono::steady_clock::now() + deadline;
    std::size_t running = 0;
    for (const pid_t pid : pids) {
        running += pid > 0 ? 1 : 0;
    }
    // Polls every 5 ms: bounded by the deadline, then by one kill and wait per process.
    while (running > 0 && std::chrono::steady_clock::now() < end) {
        for (std::size_t p = 0; p < n; ++p) {
            int status = 0;
            if (pids[p] > 0 && waitpid(pids[p], &status, WNOHANG) == pids[p]) {
                finished[p].status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
                pids[p] = -1;
                --running;
            }
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    for (std::size_t p = 0; p < n; ++p) {
        if (pids[p] > 0) {  // only processes this function started
            kill(pids[p], SIGKILL);
            int status = 0;
            waitpid(pids[p], &status, 0);
            finished[p].err +=
                "killed: still running after " + std::to_string(deadline.count()) + " s\n";
        }
        finished[p].out = slurp(dir + "/process-" + std::to_string(p) + ".out");
        finished[p].err = slurp(dir + "/process-" + std::to_string(p) + ".err") + finished[p].err;
    }
    return finished;
}

std::vector<std::string> agent_arguments(const zmq_agent::SwarmSpec& spec,
                                         std::size_t agent,
                                         const std::string& endpoint,
                                         long timeout_ms) {
    return {
        "--agent",      std::to_string(agent),           "--agents",   std::to_string(spec.agents),
        "--candidates", std::to_string(spec.candidates), "--latent",   std::to_string(spec.latent),
        "--seed",       std::to_string(spec.seed),       "--endpoint", endpoint,
        "--timeout-ms", std::to_string(timeout_ms)};
}

//! The in-memory run: one AgentDriver per agent in lockstep, digesting every inbox.
struct InMemory {
    std::vector<zmq_agent::Outcome> outcomes;
    std::vector<std::uint64_t> digests;
    std::vector<std::size_t> heard_bits;
};

InMemory run_in_memory(const zmq_agent::SwarmSpec& spec, const zmq_agent::Swarm& swarm) {
    const Graph graph = a2a_graph(swarm.environment);
    InMemoryTransport memory(graph);
    std::vector<AgentId> everyone;
    for (std::size_t i = 0; i < spec.agents; ++i) {
        everyone.push_back(agent_at(i));
    }
    zmq_agent::DigestingTransport<InMemoryTransport> transport(memory, everyone);
    std::vector<std::unique_ptr<zmq_agent::Driver>> drivers;
    for (const AgentId agent : everyone) {
        drivers.push_back(std::make_unique<zmq_agent::Driver>());
        drivers.back()->start(swarm.environment, agent, swarm.model, swarm.policy, swarm.partition,
                              spec.params);
    }
    InMemory result;
    result.heard_bits.assign(spec.agents, 0);
    const std::size_t slots = drivers.empty() ? 0 : drivers.front()->total_slots();
    for (std::size_t slot = 0; slot < slots; ++slot) {
        for (auto& driver : drivers) {
            driver->send_slot(transport);
        }
        transport.deliver();
        for (auto& driver : drivers) {
            for (const ReceivedMessage& message : memory.inbox(driver->outcome().agent)) {
                result.heard_bits[driver->outcome().agent.index()] += message.bits;
            }
            driver->receive_slot(transport);
        }
    }
    for (const auto& driver : drivers) {
        result.outcomes.push_back(driver->outcome());
        result.digests.push_back(transport.digest(driver->outcome().agent));
    }
    return result;
}

//! The first line of `out` that is a report, or a failure naming the process.
zmq_agent::Report report_of(const Finished& process, std::size_t p) {
    std::istringstream lines(process.out);
    std::string line;
    while (std::getline(lines, line)) {
        if (line.rfind("report ", 0) == 0) {
            return zmq_agent::parse_report(line);
        }
    }
    detail::fail(ErrorCode::parse_error, "process ", p,
                 " printed no report; stderr: ", process.err);
}

//! Every process succeeded and reported what the in-memory run gives its agent, and together
//! they give SyncDriver's result.
void check_matches_memory(const zmq_agent::SwarmSpec& spec,
                          const zmq_agent::Swarm& swarm,
                          const std::vector<Finished>& processes) {
    bool all_ok = true;
    for (std::size_t p = 0; p < processes.size(); ++p) {
        CAPTURE(p);
        CAPTURE(processes[p].err);
        CHECK(processes[p].status == 0);
        all_ok = all_ok && processes[p].status == 0;
    }
    REQUIRE(all_ok);

    const InMemory memory = run_in_memory(spec, swarm);
    std::vector<zmq_agent::Outcome> outcomes;
    std::size_t delivered = 0;
    std::size_t received = 0;
    for (std::size_t p = 0; p < processes.size(); ++p) {
        CAPTURE(p);
        const zmq_agent::Report report = report_of(processes[p], p);
        const zmq_agent::Outcome& expected = memory.outcomes[p];
        const zmq_agent::Outcome& got = report.outcome;
        REQUIRE(got.agent == agent_at(p));
        CHECK(got.choice == expected.choice);
        CHECK(got.source == expected.source);
        CHECK(got.commit == expected.commit);
        CHECK(got.active == expected.active);
        CHECK(got.ended == expected.ended);
        CHECK(got.proposing_rounds == expected.proposing_rounds);
        CHECK(got.slots == expected.slots);
        CHECK(got.traffic == expected.traffic);
        CHECK(got.delivered_bits == expected.delivered_bits);
        CHECK(report.received_bits == memory.heard_bits[p]);
        CHECK(report.digest == memory.digests[p]);
        delivered += got.delivered_bits;
        received += report.received_bits;
        outcomes.push_back(got);
    }
    CHECK(received == delivered);
    // And the swarm's result is SyncDriver's, which skips the idle rounds the agents ran.
    const auto sockets = swarm_outcome<std::uint32_t>(outcomes);
    const auto sync = negotiate(swarm.environment, swarm.model, swarm.policy, spec.params);
    CHECK(sockets.plan == sync.plan);
    CHECK(sockets.source == sync.source);
    CHECK(sockets.commits == sync.commits);
    CHECK(sockets.rounds_run == sync.rounds_run);
    CHECK(sockets.status == sync.status);
    CHECK(sockets.traffic == sync.traffic);
    CHECK(sync.traffic.total_bits() > 0);
    CHECK_FALSE(sync.commits.empty());
}

}  // namespace

TEST_CASE("ten agent processes over ZeroMQ negotiate exactly as the in-memory swarm") {
    for (const std::uint64_t seed : {1ULL, 2ULL, 3ULL, 7ULL}) {
        CAPTURE(seed);
        zmq_agent::SwarmSpec spec;
        spec.seed = seed;
        const zmq_agent::Swarm swarm(spec);
        const wonder::test::TempDir dir("wzmq");
        const std::string endpoint = "ipc://" + dir.path() + "/agent-";
        std::vector<std::vector<std::string>> arguments;
        for (std::size_t i = 0; i < spec.agents; ++i) {
            arguments.push_back(agent_arguments(spec, i, endpoint, 30000));
        }
        const auto start = std::chrono::steady_clock::now();
        const auto processes = run_agents(dir.path(), arguments, std::chrono::seconds(120));
        const auto wall = std::chrono::duration_cast<std::chrono::milliseconds>(
            std::chrono::steady_clock::now() - start);
        MESSAGE("seed ", seed, ": ", spec.agents, " processes finished in ", wall.count(), " ms");
        check_matches_memory(spec, swarm, processes);
    }
}

TEST_CASE("ten agent processes agree over tcp on the loopback interface too") {
    // Ten consecutive ports from a base that depends on this process's id, so concurrent runs
    // rarely meet; a port that is taken all the same shows as "cannot bind", and the launch is
    // retried on another base (three attempts at most).
    zmq_agent::SwarmSpec spec;
    spec.seed = 11;
    const zmq_agent::Swarm swarm(spec);
    for (std::uint64_t attempt = 0; attempt < 3; ++attempt) {
        CAPTURE(attempt);
        const wonder::test::TempDir dir("wzmq");
        Rng rng(derive_seed(static_cast<std::uint64_t>(getpid()), attempt));
        const std::uint64_t base = 20000 + rng.below(30000);
        const std::string endpoint = "tcp://127.0.0.1:" + std::to_string(base);
        std::vector<std::vector<std::string>> arguments;
        for (std::size_t i = 0; i < spec.agents; ++i) {
            arguments.push_back(agent_arguments(spec, i, endpoint, 30000));
        }
        const auto processes = run_agents(dir.path(), arguments, std::chrono::seconds(120));
        const bool port_taken = std::any_of(processes.begin(), processes.end(), [](const auto& p) {
            return p.err.find("cannot bind") != std::string::npos;
        });
        if (port_taken && attempt + 1 < 3) {
            MESSAGE("a port from ", base, " was taken; trying another base");
            continue;
        }
        check_matches_memory(spec, swarm, processes);
        return;
    }
}

TEST_CASE("a missing agent process makes its neighbours fail by name, and every process stops") {
    zmq_agent::SwarmSpec spec;
    spec.seed = 5;
    const zmq_agent::Swarm swarm(spec);
    const AgentId missing{4};
    const wonder::test::TempDir dir("wzmq");
    const std::string endpoint = "ipc://" + dir.path() + "/agent-";
    std::vector<std::vector<std::string>> arguments;
    std::vector<AgentId> started;
    for (std::size_t i = 0; i < spec.agents; ++i) {
        if (agent_at(i) != missing) {
            arguments.push_back(agent_arguments(spec, i, endpoint, 1500));
            started.push_back(agent_at(i));
        }
    }
    const auto processes = run_agents(dir.path(), arguments, std::chrono::seconds(90));
    const auto& neighbours = swarm.environment.neighbours(missing);
    REQUIRE_FALSE(neighbours.empty());
    for (std::size_t p = 0; p < processes.size(); ++p) {
        CAPTURE(started[p]);
        CAPTURE(processes[p].err);
        CHECK(processes[p].status == 1);  // failed on its own, not killed at the deadline
        CHECK(processes[p].err.find("no message from neighbour agent(s) ") != std::string::npos);
        if (std::find(neighbours.begin(), neighbours.end(), started[p]) != neighbours.end()) {
            // A neighbour of the missing agent names it (perhaps beside others that gave up).
            const std::string& err = processes[p].err;
            const auto list = err.find("agent(s) ");
            REQUIRE(list != std::string::npos);
            const std::string names = err.substr(list + 9, err.find(" within", list) - list - 9);
            CHECK((", " + names + ",").find(" 4,") != std::string::npos);
        }
    }
}

#endif  // WONDER_ZMQ_AGENT
