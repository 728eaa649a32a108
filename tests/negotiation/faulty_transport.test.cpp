// Faulty links: the decorator is exact when it has no faults; under loss, delay, duplication and
// reordering the protocol terminates within its slot bound, and with CommitRule::every_ballot it
// never commits an agent twice, never names a commit its owner did not make, and never commits two
// proposals of one round within K_dep subgraph hops. Drop-out and join have defined outcomes.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/negotiation/commit_safety.hpp>
#include <wonder/negotiation/faulty_transport.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/reference/centralised.hpp>
#include <wonder/reference/synthetic_environment.hpp>

#include "support/instances.hpp"

using namespace wonder;
using reference::GreedyPolicy;
using reference::OracleModel;
using reference::ToyCell;
using reference::ToyEnvironment;
using reference::ToyTopology;
using ToyModel = OracleModel<const ToyEnvironment>;

namespace {

//! One negotiation over FaultyTransport(InMemoryTransport) on the environment's A2A graph.
template <class E, class Model, class Pol>
struct FaultyRun {
    Graph graph;
    Partition partition;
    InMemoryTransport memory;
    SyncDriver<E, Model, Pol> driver;
    NegotiationResult<trajectory_t<E>> result;
    RecordingObserver<trajectory_t<E>> observer;
    LinkFaultStats stats;
    std::uint64_t slots = 0;

    void run(const E& env,
             const Model& model,
             const Pol& policy,
             const NegotiationParams& params,
             std::uint64_t seed,
             const LinkFaults& faults,
             bool reorder,
             std::optional<std::pair<AgentId, std::uint64_t>> silent = std::nullopt) {
        graph = a2a_graph(env);
        partition = Partition::cliques(graph);
        memory.reset(graph);
        FaultyTransport<InMemoryTransport> links(memory, seed, faults);
        links.reorder_arrivals(reorder);
        if (silent) {
            links.silence(silent->first, silent->second);
        }
        observer.rounds.clear();
        driver.run(links, env, model, policy, partition, params, observer, result);
        stats = links.stats();
        slots = links.slot();
    }

    [[nodiscard]] CommitSafety safety(const NegotiationParams& params) const {
        return check_commit_safety<typename SyncDriver<E, Model, Pol>::Agent, trajectory_t<E>>(
            driver.agents(), partition, params.k_dep, result.commits);
    }
};

//! Link faults number `index` of a family: loss 0..30 %, late deliveries up to 4 slots,
//! duplicates, reordering on every other run.
LinkFaults varied_faults(std::uint64_t index) {
    Rng rng(derive_seed(0xFA17ULL, index));
    LinkFaults faults;
    faults.loss = 0.3 * rng.uniform();
    faults.delay = 0.3 * rng.uniform();
    faults.max_delay_slots = static_cast<std::uint32_t>(rng.below(5));
    faults.duplicate = 0.2 * rng.uniform();
    return faults;
}

template <class T>
void check_same_outcome(const NegotiationResult<T>& a, const NegotiationResult<T>& b) {
    CHECK(a.plan == b.plan);
    CHECK(a.source == b.source);
    CHECK(a.commits == b.commits);
    CHECK(a.rounds_run == b.rounds_run);
    CHECK(a.status == b.status);
}

}  // namespace

TEST_CASE("without faults the decorator gives exactly the in-memory result") {
    for (std::uint64_t index = 0; index < 120; ++index) {
        auto spec = test::varied_spec(index);
        spec.params.commit_rule =
            index % 3 == 0 ? CommitRule::every_ballot : CommitRule::silent_consent;
        CAPTURE(index);
        CAPTURE(spec.seed);
        const ToyEnvironment env = test::make_environment(spec);
        const OracleModel model(env);
        const GreedyPolicy policy;
        RecordingObserver<ToyCell> direct_rounds;
        const auto direct = negotiate(env, model, policy, spec.params, direct_rounds);
        FaultyRun<ToyEnvironment, ToyModel, GreedyPolicy> faulty;
        faulty.run(env, model, policy, spec.params, index, LinkFaults{}, false);
        check_same_outcome(faulty.result, direct);
        CHECK(faulty.result.traffic == direct.traffic);
        CHECK(faulty.result.incomplete_rounds == direct.incomplete_rounds);
        CHECK(faulty.result.stale_messages == 0);
        CHECK(faulty.stats.lost + faulty.stats.delayed + faulty.stats.duplicated == 0);
        REQUIRE(faulty.observer.rounds.size() == direct_rounds.rounds.size());
        for (std::size_t r = 0; r < direct_rounds.rounds.size(); ++r) {
            CHECK(faulty.observer.rounds[r].views == direct_rounds.rounds[r].views);
            CHECK(faulty.observer.rounds[r].gaps == direct_rounds.rounds[r].gaps);
        }
        // Reordering alone changes nothing either (arrival-order independence).
        FaultyRun<ToyEnvironment, ToyModel, GreedyPolicy> shuffled;
        shuffled.run(env, model, policy, spec.params, index, LinkFaults{}, true);
        check_same_outcome(shuffled.result, direct);
        CHECK(shuffled.result.traffic == direct.traffic);
    }
}

TEST_CASE("every_ballot commits what silent_consent commits over a reliable channel") {
    std::size_t commits = 0;
    for (std::uint64_t index = 0; index < 240; ++index) {
        auto spec = test::varied_spec(index);
        CAPTURE(index);
        CAPTURE(spec.seed);
        const ToyEnvironment env = test::make_environment(spec);
        const OracleModel model(env);
        const Partition partition = Partition::cliques(a2a_graph(env));
        auto ballots = spec.params;
        ballots.commit_rule = CommitRule::every_ballot;
        RecordingObserver<ToyCell> seen;
        NegotiationResult<ToyCell> silent;
        NegotiationResult<ToyCell> counted;
        if (index % 2 == 0) {
            const GreedyPolicy policy;
            silent = negotiate(env, model, policy, spec.params);
            counted = negotiate(env, model, policy, ballots, seen);
            check_same_outcome(
                counted, reference::negotiate_centralised(env, model, policy, partition, ballots));
        } else {
            const test::SoftmaxPolicy policy;
            silent = negotiate(env, model, policy, spec.params);
            counted = negotiate(env, model, policy, ballots, seen);
        }
        check_same_outcome(counted, silent);
        commits += counted.commits.size();
        for (const auto& round : seen.rounds) {
            for (const ViewGaps& gaps : round.gaps) {
                CHECK(gaps.missing_ballots.empty());
                CHECK(gaps.stale_messages == 0);
            }
        }
        // Ballots cost vote and announcement bits only, never proposal payload.
        CHECK(counted.traffic.proposals_sent == silent.traffic.proposals_sent);
        CHECK(counted.traffic.proposal_bits_sent == silent.traffic.proposal_bits_sent);
    }
    CHECK(commits > 200);
}

TEST_CASE("members of a subgraph agree over a reliable channel and their views are complete") {
    for (std::uint64_t index = 0; index < 60; ++index) {
        auto spec = test::varied_spec(index);
        spec.params.commit_rule =
            index % 2 == 0 ? CommitRule::every_ballot : CommitRule::silent_consent;
        CAPTURE(index);
        const ToyEnvironment env = test::make_environment(spec);
        const OracleModel model(env);
        FaultyRun<ToyEnvironment, ToyModel, GreedyPolicy> run;
        run.run(env, model, GreedyPolicy{}, spec.params, index, LinkFaults{}, false);
        for (const auto& agent : run.driver.agents()) {
            const auto members = run.partition.members(agent.subgraph());
            const auto& first = run.driver.agents()[members.front().index()];
            CHECK(std::ranges::equal(agent.pool(), first.pool()));
            CHECK(agent.vote() == first.vote());
            CHECK(agent.gaps().missing_ballots.empty());
        }
        CHECK(run.result.stale_messages == 0);
        CHECK(run.safety(spec.params).ok());
    }
}

TEST_CASE("over faulty links every_ballot keeps its promises on toy swarms") {
    std::size_t lost = 0;
    std::size_t late = 0;
    std::size_t stale = 0;
    std::size_t commits = 0;
    std::size_t incomplete = 0;
    for (std::uint64_t index = 0; index < 400; ++index) {
        auto spec = test::varied_spec(index);
        spec.params.commit_rule = CommitRule::every_ballot;
        const LinkFaults faults = varied_faults(index);
        const std::uint64_t seed = derive_seed(0x10557ULL, index);
        CAPTURE(index);
        CAPTURE(spec.seed);
        CAPTURE(seed);
        CAPTURE(faults.loss);
        CAPTURE(faults.delay);
        CAPTURE(faults.max_delay_slots);
        CAPTURE(faults.duplicate);
        const ToyEnvironment env = test::make_environment(spec);
        const OracleModel model(env);
        FaultyRun<ToyEnvironment, ToyModel, GreedyPolicy> run;
        run.run(env, model, GreedyPolicy{}, spec.params, seed, faults, index % 2 == 1);
        CHECK(run.slots <= spec.params.rounds * slots_per_round(spec.params));
        const CommitSafety safety = run.safety(spec.params);
        CHECK(safety.double_commits == 0);
        CHECK(safety.phantom_commits == 0);
        CHECK(safety.close_pairs == 0);
        CHECK(run.result.plan.agent_count() == env.agent_count());
        lost += run.stats.lost;
        late += run.stats.delayed;
        stale += run.result.stale_messages;
        commits += run.result.commits.size();
        for (const std::uint32_t rounds : run.result.incomplete_rounds) {
            incomplete += rounds > 0 ? 1 : 0;
        }
    }
    // The family really is faulty, and the agents noticed.
    CHECK(lost > 1000);
    CHECK(late > 100);
    CHECK(stale > 0);
    CHECK(incomplete > 100);
    CHECK(commits > 50);
}

TEST_CASE("over faulty links every_ballot keeps its promises on synthetic lattices") {
    const reference::SyntheticModel model(4);
    for (std::uint64_t index = 0; index < 60; ++index) {
        Rng rng(derive_seed(0x5717ULL, index));
        const std::size_t agents = 4 + rng.below(60);
        const reference::SyntheticEnvironment env(agents, 1 + rng.below(8), index);
        NegotiationParams params;
        params.commit_rule = CommitRule::every_ballot;
        params.k_dep = rng.below(4);
        params.rounds = 1 + rng.below(5);
        const LinkFaults faults = varied_faults(1000 + index);
        const std::uint64_t seed = derive_seed(0x5EEDULL, index);
        CAPTURE(index);
        CAPTURE(agents);
        CAPTURE(seed);
        CAPTURE(faults.loss);
        FaultyRun<reference::SyntheticEnvironment, reference::SyntheticModel, GreedyPolicy> run;
        run.run(env, model, GreedyPolicy{}, params, seed, faults, true);
        CHECK(run.slots <= params.rounds * slots_per_round(params));
        CHECK(run.safety(params).ok());
    }
}

TEST_CASE("silent_consent survives faulty links but its promises need a reliable channel") {
    // It must terminate and never throw on late or duplicated packets; its separation and
    // announcement promises hold only over reliable links (docs/robustness.md measures how
    // often they break). No agent commits twice under either rule.
    std::size_t unsafe = 0;
    for (std::uint64_t index = 0; index < 200; ++index) {
        auto spec = test::varied_spec(index);
        const LinkFaults faults = varied_faults(index);
        const std::uint64_t seed = derive_seed(0x51147ULL, index);
        CAPTURE(index);
        CAPTURE(seed);
        const ToyEnvironment env = test::make_environment(spec);
        const OracleModel model(env);
        FaultyRun<ToyEnvironment, ToyModel, GreedyPolicy> run;
        run.run(env, model, GreedyPolicy{}, spec.params, seed, faults, true);
        CHECK(run.slots <= spec.params.rounds * slots_per_round(spec.params));
        const CommitSafety safety = run.safety(spec.params);
        CHECK(safety.double_commits == 0);
        unsafe += safety.ok() ? 0 : 1;
    }
    MESSAGE("silent_consent runs with a violated promise: ", unsafe, " of 200");
}

TEST_CASE("the same seed gives the same faulty run, another seed another") {
    auto spec = test::varied_spec(7);
    spec.agents = 30;
    spec.params.commit_rule = CommitRule::every_ballot;
    const ToyEnvironment env = test::make_environment(spec);
    const OracleModel model(env);
    const LinkFaults faults{0.2, 0.2, 3, 0.1};
    FaultyRun<ToyEnvironment, ToyModel, GreedyPolicy> a;
    FaultyRun<ToyEnvironment, ToyModel, GreedyPolicy> b;
    FaultyRun<ToyEnvironment, ToyModel, GreedyPolicy> c;
    a.run(env, model, GreedyPolicy{}, spec.params, 5, faults, true);
    b.run(env, model, GreedyPolicy{}, spec.params, 5, faults, true);
    c.run(env, model, GreedyPolicy{}, spec.params, 6, faults, true);
    check_same_outcome(a.result, b.result);
    CHECK(a.stats == b.stats);
    CHECK_FALSE(a.stats == c.stats);
}

TEST_CASE("a late packet of an earlier round is dropped, never taken as current") {
    // Every delivery late by 1..20 slots: most arrive in a later slot kind or round.
    auto spec = test::varied_spec(3);
    spec.agents = 20;
    spec.params.rounds = 4;
    spec.params.commit_rule = CommitRule::every_ballot;
    const ToyEnvironment env = test::make_environment(spec);
    const OracleModel model(env);
    FaultyRun<ToyEnvironment, ToyModel, GreedyPolicy> run;
    run.run(env, model, GreedyPolicy{}, spec.params, 11, LinkFaults{0.0, 1.0, 20, 0.0}, false);
    CHECK(run.result.stale_messages > 0);
    CHECK(run.safety(spec.params).ok());
    std::size_t stale_in_records = 0;
    for (const auto& round : run.observer.rounds) {
        for (const ViewGaps& gaps : round.gaps) {
            stale_in_records += gaps.stale_messages;
        }
    }
    CHECK(stale_in_records == run.result.stale_messages);
}

TEST_CASE("a lossy link shows in the gaps of the agent behind it") {
    // Two agents, one link, every delivery 1 -> 0 lost: agent 0 misses agent 1's Top-K and
    // ballot every round; agent 1 misses nothing. Neither commits under every_ballot.
    reference::ToyInstance instance = reference::ToyInstance::random(3, 2, ToyTopology::chain, 3);
    const ToyEnvironment env(instance);
    const OracleModel model(env);
    NegotiationParams params;
    params.commit_rule = CommitRule::every_ballot;
    Graph graph = a2a_graph(env);
    const Partition partition = Partition::cliques(graph);
    REQUIRE(partition.subgraph_count() == 1);
    InMemoryTransport memory(graph);
    FaultyTransport<InMemoryTransport> links(memory, 1);
    links.set_link(AgentId{1}, AgentId{0}, LinkFaults{1.0, 0.0, 0, 0.0});
    SyncDriver<ToyEnvironment, ToyModel, GreedyPolicy> driver;
    RecordingObserver<ToyCell> seen;
    NegotiationResult<ToyCell> result;
    driver.run(links, env, model, GreedyPolicy{}, partition, params, seen, result);
    REQUIRE_FALSE(seen.rounds.empty());
    for (const auto& round : seen.rounds) {
        CHECK(round.gaps[0].silent_peers == std::vector<AgentId>{AgentId{1}});
        CHECK(round.gaps[0].missing_ballots == std::vector<AgentId>{AgentId{1}});
        CHECK(round.gaps[1].complete());
    }
    CHECK(result.incomplete_rounds[0] == seen.rounds.size());
    CHECK(result.incomplete_rounds[1] == 0);
    // Agent 0 elects on its own proposals only; agent 1 holds 0's ballot, so it commits only what
    // 0 elected, which is never its own: every commit is agent 0's, made when 0 comes first in
    // the round's ballot order (it then needs no ballot from 1).
    for (const auto& commit : result.commits) {
        CHECK(commit.agent == AgentId{0});
        CHECK(ballot_priority(params.seed, commit.round, AgentId{0}) <
              ballot_priority(params.seed, commit.round, AgentId{1}));
    }
}

TEST_CASE("drop-out: a silent agent blocks the commits that need its ballot, not others") {
    // Chains are long in subgraph hops, so commits far from the silent agent can go on.
    std::size_t far_commits = 0;
    for (std::uint64_t index = 0; index < 60; ++index) {
        const std::size_t n = 12 + index % 20;
        const ToyEnvironment env(
            reference::ToyInstance::random(derive_seed(99, index), n, ToyTopology::chain, 4));
        const OracleModel model(env);
        NegotiationParams params;
        params.commit_rule = CommitRule::every_ballot;
        params.k_dep = 1 + index % 2;
        params.rounds = 4;
        const AgentId silent = agent_at(index % n);
        const std::uint64_t from_slot = index % (slots_per_round(params) * 2);
        CAPTURE(index);
        CAPTURE(silent);
        CAPTURE(from_slot);
        FaultyRun<ToyEnvironment, ToyModel, GreedyPolicy> run;
        run.run(env, model, GreedyPolicy{}, params, index, LinkFaults{}, false,
                std::pair{silent, from_slot});
        REQUIRE(run.safety(params).ok());
        std::vector<std::size_t> hops;
        subgraph_hops(run.partition, run.partition.subgraph_of(silent), hops);
        const std::size_t per_round = slots_per_round(params);
        for (const auto& commit : run.result.commits) {
            // Rounds whose every slot came after the silence began.
            if ((commit.round - 1) * per_round < from_slot || commit.agent == silent) {
                continue;
            }
            // Within range only an owner before the silent agent in the round's ballot order
            // (which needs no ballot from it) can commit.
            const std::size_t d = hops[run.partition.subgraph_of(commit.agent).index()];
            const bool before = ballot_priority(params.seed, commit.round, commit.agent) <
                                ballot_priority(params.seed, commit.round, silent);
            CHECK((d == no_path || d > params.k_dep || before));
            far_commits += d == no_path || d > params.k_dep ? 1 : 0;
        }
        // Everyone within range knows what it lacks: the silent agent's ballot.
        for (const auto& round : run.observer.rounds) {
            if ((round.round - 1) * per_round < from_slot) {
                continue;
            }
            for (std::size_t i = 0; i < n; ++i) {
                const std::size_t d = hops[run.partition.subgraph_of(agent_at(i)).index()];
                if (agent_at(i) != silent && d <= params.k_dep) {
                    CHECK(std::ranges::count(round.gaps[i].missing_ballots, silent) == 1);
                }
            }
        }
    }
    CHECK(far_commits > 0);
}

TEST_CASE("join: an agent added between negotiations takes part from round 1") {
    // The next negotiation's environment lists one more agent; a warm Negotiator prepares it and
    // carries nothing over, so its result is that of a fresh negotiation on the larger swarm.
    for (std::uint64_t index = 0; index < 30; ++index) {
        const std::size_t n = 3 + index % 15;
        auto before =
            reference::ToyInstance::random(derive_seed(5, index), n, ToyTopology::grid, 4);
        auto after =
            reference::ToyInstance::random(derive_seed(5, index), n + 1, ToyTopology::grid, 4);
        CAPTURE(index);
        const ToyEnvironment small(before);
        const ToyEnvironment large(after);
        const OracleModel small_model(small);
        const OracleModel large_model(large);
        NegotiationParams params;
        params.commit_rule = index % 2 == 0 ? CommitRule::every_ballot : CommitRule::silent_consent;
        Negotiator<ToyEnvironment, ToyModel, GreedyPolicy> negotiator;
        NegotiationResult<ToyCell> first;
        NegotiationResult<ToyCell> second;
        negotiator.run(small, small_model, GreedyPolicy{}, params, first);
        negotiator.run(large, large_model, GreedyPolicy{}, params, second);
        const auto fresh = negotiate(large, large_model, GreedyPolicy{}, params);
        check_same_outcome(second, fresh);
        CHECK(second.plan.agent_count() == n + 1);
        CHECK(second.source.size() == n + 1);
        // And back: the agent leaves between negotiations just as cleanly.
        NegotiationResult<ToyCell> third;
        negotiator.run(small, small_model, GreedyPolicy{}, params, third);
        check_same_outcome(third, first);
    }
}

TEST_CASE("link faults out of range are refused with the value named") {
    auto message = [](const LinkFaults& faults) {
        try {
            faults.validate();
        } catch (const Error& error) {
            return std::string(error.what());
        }
        return std::string();
    };
    CHECK(message(LinkFaults{1.5, 0, 0, 0}).find("loss") != std::string::npos);
    CHECK(message(LinkFaults{0, std::nan(""), 1, 0}).find("delay") != std::string::npos);
    CHECK(message(LinkFaults{0, 0, 0, -0.1}).find("duplicate") != std::string::npos);
    CHECK(message(LinkFaults{0, 0, 5000, 0}).find("max_delay_slots") != std::string::npos);
    InMemoryTransport memory;
    CHECK_THROWS_AS(FaultyTransport<InMemoryTransport>(memory, 0, LinkFaults{-1, 0, 0, 0}), Error);
    static_assert(Transport<FaultyTransport<InMemoryTransport>>);
}

TEST_CASE("a Negotiator runs over faulty links when its options ask for them") {
    auto spec = test::varied_spec(21);
    spec.agents = 25;
    spec.params.commit_rule = CommitRule::every_ballot;
    const ToyEnvironment env = test::make_environment(spec);
    const ToyModel model(env);
    Negotiator<ToyEnvironment, ToyModel, GreedyPolicy> negotiator;
    NegotiationResult<ToyCell> reliable;
    NegotiationResult<ToyCell> faultless;
    NegotiationResult<ToyCell> lossy;
    NegotiationResult<ToyCell> again;
    negotiator.run(env, model, GreedyPolicy{}, spec.params, reliable);
    NegotiationOptions options;
    options.link_faults = LinkFaults{};
    negotiator.run(env, model, GreedyPolicy{}, spec.params, faultless, NullObserver{}, options);
    check_same_outcome(faultless, reliable);
    CHECK(faultless.traffic == reliable.traffic);
    options.link_faults = LinkFaults{0.3, 0.0, 0, 0.0};
    options.link_seed = 4;
    negotiator.run(env, model, GreedyPolicy{}, spec.params, lossy, NullObserver{}, options);
    negotiator.run(env, model, GreedyPolicy{}, spec.params, again, NullObserver{}, options);
    check_same_outcome(lossy, again);
    CHECK(std::ranges::any_of(lossy.incomplete_rounds, [](std::uint32_t r) { return r > 0; }));
}
