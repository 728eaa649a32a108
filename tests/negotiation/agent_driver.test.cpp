// One AgentDriver per agent, each knowing only its own agent, stepped slot by slot over the
// in-memory transport, must give exactly SyncDriver's negotiation: plan, sources, commits,
// rounds, status and every traffic counter, although AgentDriver runs all R rounds (it cannot
// know that nobody will propose again) where SyncDriver skips the idle ones.
#include <memory>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/negotiation/agent_driver.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/reference/oracle_model.hpp>
#include <wonder/reference/synthetic_environment.hpp>

#include "support/instances.hpp"

using namespace wonder;
using reference::GreedyPolicy;
using reference::OracleModel;
using reference::ToyEnvironment;

namespace {

//! Every agent's outcome from lockstep AgentDrivers over one InMemoryTransport.
template <class E, class Model, class Pol>
std::vector<AgentOutcome<trajectory_t<E>>> run_per_agent(const E& env,
                                                         const Model& model,
                                                         const Pol& policy,
                                                         const NegotiationParams& params) {
    const Graph graph = a2a_graph(env);
    const Partition partition = Partition::cliques(graph);
    InMemoryTransport transport(graph);
    std::vector<std::unique_ptr<AgentDriver<E, Model, Pol>>> drivers;
    for (std::size_t i = 0; i < env.agent_count(); ++i) {
        drivers.push_back(std::make_unique<AgentDriver<E, Model, Pol>>());
        drivers.back()->start(env, agent_at(i), model, policy, partition, params);
    }
    const std::size_t slots = drivers.empty() ? 0 : drivers.front()->total_slots();
    for (std::size_t slot = 0; slot < slots; ++slot) {
        for (auto& driver : drivers) {
            REQUIRE_FALSE(driver->finished());
            driver->send_slot(transport);
        }
        transport.deliver();
        for (auto& driver : drivers) {
            driver->receive_slot(transport);
        }
    }
    std::vector<AgentOutcome<trajectory_t<E>>> outcomes;
    for (const auto& driver : drivers) {
        CHECK(driver->finished());
        CHECK(driver->outcome().slots == slots);
        outcomes.push_back(driver->outcome());
    }
    return outcomes;
}

template <class T>
void check_same(const NegotiationResult<T>& per_agent,
                const NegotiationResult<T>& sync,
                const NegotiationParams& params = {}) {
    CHECK(per_agent.plan == sync.plan);
    CHECK(per_agent.source == sync.source);
    CHECK(per_agent.commits == sync.commits);
    CHECK(per_agent.rounds_run == sync.rounds_run);
    CHECK(per_agent.status == sync.status);
    if (params.commit_rule == CommitRule::every_ballot && sync.rounds_run < params.rounds) {
        // Under the ballot rule every agent sends a ballot (abstain, if nothing else) each
        // round. SyncDriver skips the idle rounds at the end, whose ballots change nothing; a
        // per-agent driver cannot know a round is idle and sends them: the same traffic plus
        // those abstentions (none from an agent without neighbours).
        CHECK(per_agent.traffic.total_bits() >= sync.traffic.total_bits());  // = alone
        for (std::size_t k = 0; k < message_kind_count; ++k) {
            CAPTURE(k);
            if (k == static_cast<std::size_t>(MessageKind::vote)) {
                CHECK(per_agent.traffic.bits_sent[k] >= sync.traffic.bits_sent[k]);
            } else {
                CHECK(per_agent.traffic.bits_sent[k] == sync.traffic.bits_sent[k]);
                CHECK(per_agent.traffic.transmissions[k] == sync.traffic.transmissions[k]);
            }
        }
    } else {
        CHECK(per_agent.traffic == sync.traffic);
    }
}

}  // namespace

TEST_CASE("the phase schedule is SyncDriver's: local, relay, votes, announcements") {
    const reference::SyntheticEnvironment env(4, 3, 1);
    const reference::SyntheticModel model(2, 1);
    const GreedyPolicy policy;
    const Partition partition = Partition::cliques(a2a_graph(env));
    AgentDriver<reference::SyntheticEnvironment, reference::SyntheticModel, GreedyPolicy> driver;
    driver.start(env, AgentId{0}, model, policy, partition, NegotiationParams{});
    const std::vector<Phase> expected{
        Phase::local,         Phase::relay_cross,    Phase::relay_intra,    Phase::relay_cross,
        Phase::relay_intra,   Phase::vote_cross,     Phase::vote_intra,     Phase::vote_cross,
        Phase::vote_intra,    Phase::announce_cross, Phase::announce_intra, Phase::announce_cross,
        Phase::announce_intra};
    CHECK(std::vector<Phase>(driver.schedule().begin(), driver.schedule().end()) == expected);
    CHECK(driver.elect_after() == 5);
    CHECK(driver.decide_after() == 9);
    CHECK(driver.total_slots() == 39);
    CHECK(driver.schedule().size() == slots_per_round(NegotiationParams{}));
    // The ballot rule's own slots sit where SyncDriver runs them: after the election and after
    // the decision.
    NegotiationParams ballots;
    ballots.commit_rule = CommitRule::every_ballot;
    driver.start(env, AgentId{0}, model, policy, partition, ballots);
    CHECK(driver.schedule().size() == slots_per_round(ballots));
    CHECK(driver.schedule()[driver.elect_after()] == Phase::vote_own);
    CHECK(driver.schedule()[driver.decide_after()] == Phase::announce_own);
    NegotiationParams flat;
    flat.k_dep = 0;
    driver.start(env, AgentId{0}, model, policy, partition, flat);
    CHECK(driver.schedule().size() == 1);
    CHECK(driver.elect_after() == 1);
    CHECK(driver.decide_after() == 1);
}

TEST_CASE("per-agent drivers equal SyncDriver on 200 varied instances, under both commit rules") {
    std::size_t idle_rounds = 0;
    for (std::uint64_t index = 0; index < 400; ++index) {
        // Every instance under each rule; greedy and softmax elections alternate.
        auto spec = test::varied_spec(index % 200);
        spec.params.commit_rule =
            index < 200 ? CommitRule::silent_consent : CommitRule::every_ballot;
        CAPTURE(index);
        CAPTURE(to_string(spec.params.commit_rule));
        CAPTURE(spec.agents);
        CAPTURE(test::topology_name(spec.topology));
        CAPTURE(spec.params.k_dep);
        CAPTURE(spec.params.rounds);
        const ToyEnvironment env = test::make_environment(spec);
        const OracleModel model(env);
        if (index % 2 == 0) {
            const GreedyPolicy policy;
            const auto sync = negotiate(env, model, policy, spec.params);
            const auto outcomes = run_per_agent(env, model, policy, spec.params);
            check_same(swarm_outcome<reference::ToyCell>(outcomes), sync, spec.params);
            idle_rounds += spec.params.rounds - sync.rounds_run;
        } else {
            const test::SoftmaxPolicy policy;
            const auto sync = negotiate(env, model, policy, spec.params);
            const auto outcomes = run_per_agent(env, model, policy, spec.params);
            check_same(swarm_outcome<reference::ToyCell>(outcomes), sync, spec.params);
            idle_rounds += spec.params.rounds - sync.rounds_run;
        }
    }
    // The family must contain negotiations SyncDriver cut short, or the idle rounds are untested.
    CHECK(idle_rounds > 100);
}

TEST_CASE("per-agent drivers equal SyncDriver on the synthetic swarm of the socket tests") {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        CAPTURE(seed);
        const reference::SyntheticEnvironment env(10, 8, seed);
        const reference::SyntheticModel model(28, seed + 100);
        const GreedyPolicy policy;
        const NegotiationParams params;
        const auto sync = negotiate(env, model, policy, params);
        const auto outcomes = run_per_agent(env, model, policy, params);
        check_same(swarm_outcome<std::uint32_t>(outcomes), sync);
        CHECK(sync.traffic.total_bits() > 0);
    }
}

TEST_CASE("an AgentDriver refuses bad use by name") {
    const reference::SyntheticEnvironment env(4, 3, 1);
    const reference::SyntheticModel model(2, 1);
    const GreedyPolicy policy;
    const Partition partition = Partition::cliques(a2a_graph(env));
    AgentDriver<reference::SyntheticEnvironment, reference::SyntheticModel, GreedyPolicy> driver;
    const Graph graph = a2a_graph(env);
    InMemoryTransport transport(graph);  // the transport keeps a pointer to the graph
    CHECK_THROWS_WITH_AS((void)driver.run(transport), doctest::Contains("run before start()"),
                         Error);
    CHECK_THROWS_WITH_AS(driver.start(env, AgentId{4}, model, policy, partition, {}),
                         doctest::Contains("agent 4 is not in the partition of 4 agents"), Error);
    NegotiationParams zero;
    zero.rounds = 0;
    driver.start(env, AgentId{1}, model, policy, partition, zero);
    CHECK(driver.finished());
    CHECK_THROWS_WITH_AS(driver.send_slot(transport), doctest::Contains("after its last slot"),
                         Error);
    AgentOutcome<std::uint32_t> twice;
    twice.agent = AgentId{0};
    const std::vector<AgentOutcome<std::uint32_t>> outcomes{twice, twice};
    CHECK_THROWS_WITH_AS((void)swarm_outcome<std::uint32_t>(outcomes),
                         doctest::Contains("outcome of agent 0 appears twice among 2 agents"),
                         Error);
}
