// The protocol against its oracle (the centralised reference of Algorithm 1), and the protocol's
// own guarantees: arrival-order independence, one global commit per round when K_dep covers the
// subgraph graph, separation of simultaneous commits otherwise, exact payload accounting.
#include <algorithm>
#include <limits>
#include <set>

#include <doctest/doctest.h>

#include <wonder/negotiation/negotiate.hpp>
#include <wonder/reference/centralised.hpp>

#include "support/instances.hpp"

using namespace wonder;
using reference::GreedyPolicy;
using reference::OracleModel;
using reference::ToyEnvironment;
using reference::ToyTopology;

namespace {

template <class T>
void check_same_result(const NegotiationResult<T>& protocol, const NegotiationResult<T>& oracle) {
    CHECK(protocol.plan == oracle.plan);
    CHECK(protocol.source == oracle.source);
    CHECK(protocol.commits == oracle.commits);
    CHECK(protocol.rounds_run == oracle.rounds_run);
    CHECK(protocol.status == oracle.status);
}

template <class T>
void check_same_rounds(const std::vector<RoundRecord<T>>& protocol,
                       const std::vector<RoundRecord<T>>& oracle) {
    REQUIRE(protocol.size() == oracle.size());
    for (std::size_t r = 0; r < protocol.size(); ++r) {
        CAPTURE(r);
        CHECK(protocol[r].local == oracle[r].local);
        CHECK(protocol[r].pools == oracle[r].pools);
        CHECK(protocol[r].views == oracle[r].views);
        CHECK(protocol[r].votes == oracle[r].votes);
        CHECK(protocol[r].commits == oracle[r].commits);
    }
}

}  // namespace

TEST_CASE("protocol equals the centralised reference on 240 varied instances") {
    std::size_t commits = 0;
    std::size_t multi_commit_rounds = 0;
    for (std::uint64_t index = 0; index < 240; ++index) {
        const auto spec = test::varied_spec(index);
        CAPTURE(index);
        CAPTURE(spec.seed);
        CAPTURE(spec.agents);
        CAPTURE(test::topology_name(spec.topology));
        CAPTURE(spec.params.k_c);
        CAPTURE(spec.params.k_dep);
        CAPTURE(spec.params.rounds);
        const ToyEnvironment env = test::make_environment(spec);
        const OracleModel model(env);
        const Partition partition = Partition::cliques(a2a_graph(env));
        RecordingObserver<reference::ToyCell> seen_protocol;
        RecordingObserver<reference::ToyCell> seen_oracle;
        if (index % 2 == 0) {
            const GreedyPolicy policy;
            const auto protocol = negotiate(env, model, policy, spec.params, seen_protocol);
            const auto oracle = reference::negotiate_centralised(env, model, policy, partition,
                                                                 spec.params, seen_oracle);
            check_same_result(protocol, oracle);
        } else {
            const test::SoftmaxPolicy policy;
            const auto protocol = negotiate(env, model, policy, spec.params, seen_protocol);
            const auto oracle = reference::negotiate_centralised(env, model, policy, partition,
                                                                 spec.params, seen_oracle);
            check_same_result(protocol, oracle);
        }
        check_same_rounds(seen_protocol.rounds, seen_oracle.rounds);
        for (const auto& round : seen_protocol.rounds) {
            commits += round.commits.size();
            multi_commit_rounds += round.commits.size() > 1 ? 1 : 0;
        }
    }
    // The family must exercise the interesting cases, or the comparison proves little.
    CHECK(commits > 300);
    CHECK(multi_commit_rounds > 10);
}

TEST_CASE("protocol equals the reference when scores tie everywhere") {
    for (std::uint64_t index = 0; index < 60; ++index) {
        auto spec = test::varied_spec(1000 + index);
        spec.candidates = 6;
        CAPTURE(index);
        CAPTURE(spec.seed);
        const ToyEnvironment env = test::make_environment(spec);
        const OracleModel oracle_model(env);
        const test::QuantisedModel<OracleModel<const ToyEnvironment>> model{&oracle_model, 0.1F};
        const GreedyPolicy policy;
        const Partition partition = Partition::cliques(a2a_graph(env));
        RecordingObserver<reference::ToyCell> seen_protocol;
        RecordingObserver<reference::ToyCell> seen_oracle;
        const auto protocol = negotiate(env, model, policy, spec.params, seen_protocol);
        const auto oracle = reference::negotiate_centralised(env, model, policy, partition,
                                                             spec.params, seen_oracle);
        check_same_result(protocol, oracle);
        check_same_rounds(seen_protocol.rounds, seen_oracle.rounds);
    }
}

TEST_CASE("excluded candidates are never proposed, committed or fallen back on") {
    std::size_t emptied = 0;
    std::size_t fallbacks = 0;
    std::size_t bases = 0;
    for (std::uint64_t index = 0; index < 80; ++index) {
        const auto spec = test::varied_spec(3000 + index);
        CAPTURE(index);
        CAPTURE(spec.seed);
        const ToyEnvironment env = test::make_environment(spec);
        const OracleModel inner(env);
        // Odd instances exclude what depends on the round's context; even ones a fixed set, so
        // the fallback can be checked against it. Every fourth excludes almost everything.
        const test::ExcludingModel<OracleModel<const ToyEnvironment>> model{
            &inner, spec.seed, index % 4 == 0 ? 0.95 : 0.4, index % 2 == 1};
        const Partition partition = Partition::cliques(a2a_graph(env));
        RecordingObserver<reference::ToyCell> seen_protocol;
        RecordingObserver<reference::ToyCell> seen_oracle;
        const GreedyPolicy policy;
        const auto protocol = negotiate(env, model, policy, spec.params, seen_protocol);
        const auto oracle = reference::negotiate_centralised(env, model, policy, partition,
                                                             spec.params, seen_oracle);
        check_same_result(protocol, oracle);
        check_same_rounds(seen_protocol.rounds, seen_oracle.rounds);
        for (const auto& round : seen_protocol.rounds) {
            for (const auto& local : round.local) {
                emptied += local.empty() ? 1 : 0;
                for (const auto& p : local) {
                    CHECK(p.score != -std::numeric_limits<float>::infinity());
                }
            }
        }
        if (model.by_context || spec.params.fallback != Fallback::best_local) {
            continue;
        }
        for (std::size_t i = 0; i < env.agent_count(); ++i) {
            const AgentId agent = agent_at(i);
            const auto choice = protocol.plan.choice(agent);
            bool any_allowed = false;
            for (std::size_t k = 0; k < env.candidates(agent).size(); ++k) {
                any_allowed = any_allowed || !model.excludes(agent, k, 0);
            }
            if (protocol.source[i] == PlanSource::best_local) {
                REQUIRE(choice.has_value());
                CHECK_FALSE(model.excludes(agent, choice->index(), 0));
                ++fallbacks;
            } else if (protocol.source[i] == PlanSource::base) {
                // Only an agent left with nothing allowed keeps its base plan.
                CHECK_FALSE(any_allowed);
                ++bases;
            }
        }
    }
    // The family must empty some local pools and exercise both fallback outcomes.
    CHECK(emptied > 10);
    CHECK(fallbacks > 50);
    CHECK(bases > 5);
}

TEST_CASE("shuffling every inbox changes nothing (100 permutations per instance)") {
    for (std::uint64_t index = 0; index < 12; ++index) {
        auto spec = test::varied_spec(2000 + index);
        spec.agents = 8 + index;
        spec.params.k_dep = 1 + index % 3;
        CAPTURE(spec.seed);
        const ToyEnvironment env = test::make_environment(spec);
        const OracleModel model(env);
        const test::SoftmaxPolicy policy;
        RecordingObserver<reference::ToyCell> baseline_rounds;
        const auto baseline = negotiate(env, model, policy, spec.params, baseline_rounds);
        for (std::uint64_t permutation = 0; permutation < 100; ++permutation) {
            CAPTURE(permutation);
            NegotiationOptions options;
            options.shuffle_arrivals = true;
            options.shuffle_seed = derive_seed(spec.seed, permutation);
            RecordingObserver<reference::ToyCell> rounds;
            const auto shuffled = negotiate(env, model, policy, spec.params, rounds, options);
            REQUIRE(shuffled.plan == baseline.plan);
            REQUIRE(shuffled.commits == baseline.commits);
            REQUIRE(shuffled.traffic == baseline.traffic);
            REQUIRE(rounds.rounds.size() == baseline_rounds.rounds.size());
            for (std::size_t r = 0; r < rounds.rounds.size(); ++r) {
                REQUIRE(rounds.rounds[r].views == baseline_rounds.rounds[r].views);
            }
        }
    }
}

TEST_CASE("K_dep at least the subgraph diameter: one commit per round, the global election") {
    for (std::uint64_t index = 0; index < 60; ++index) {
        auto spec = test::varied_spec(3000 + index);
        spec.topology = index % 2 == 0 ? ToyTopology::chain : ToyTopology::random;
        spec.agents = 2 + index % 30;
        spec.candidates = 2 + index % 5;
        CAPTURE(spec.seed);
        const ToyEnvironment env = test::make_environment(spec);
        const Partition partition = Partition::cliques(a2a_graph(env));
        spec.params.k_dep = partition.subgraph_graph().diameter();
        CAPTURE(spec.params.k_dep);
        const OracleModel model(env);
        const GreedyPolicy policy;
        RecordingObserver<reference::ToyCell> seen;
        const auto result = negotiate(env, model, policy, spec.params, seen);

        // Independent global election: every proposing agent's Top-K_c under the full context,
        // merged into one Top-K_c, elected by the same policy.
        std::vector<Commit<reference::ToyCell>> context;
        std::set<std::size_t> committed;
        for (const auto& round : seen.rounds) {
            CAPTURE(round.round);
            std::vector<Proposal<reference::ToyCell>> global;
            CandidateScores scores;
            for (std::size_t i = 0; i < env.agent_count(); ++i) {
                if (committed.count(i) != 0) {
                    continue;
                }
                const auto& options = env.candidates(agent_at(i));
                const AgentView<ToyEnvironment> view{agent_at(i),
                                                     partition.subgraph_of(agent_at(i)),
                                                     options,
                                                     env.neighbours(agent_at(i)),
                                                     {}};
                scores.reset(options.size(), model.latent_dim(), 0);
                model.score(view, std::span<const Commit<reference::ToyCell>>(context), scores);
                for (std::size_t k = 0; k < options.size(); ++k) {
                    const auto latent = scores.latent(k);
                    global.push_back({agent_at(i), CandidateIndex{static_cast<std::uint32_t>(k)},
                                      scores.score(k), options[k],
                                      std::vector<float>(latent.begin(), latent.end())});
                }
            }
            keep_top_k(global, spec.params.k_c);
            for (const auto& view : round.views) {
                CHECK(view == global);
            }
            const Election election =
                policy.elect(std::span<const Proposal<reference::ToyCell>>(global),
                             std::span<const Commit<reference::ToyCell>>(context), {});
            if (election.is_end()) {
                CHECK(round.commits.empty());
                continue;
            }
            REQUIRE(round.commits.size() == 1);
            CHECK(round.commits.front().key() == global[election.index()].key());
            context.push_back(round.commits.front());
            committed.insert(round.commits.front().agent.index());
        }
        CHECK(result.commits.size() == committed.size());
    }
}

TEST_CASE("with a smaller K_dep, commits of one round are more than K_dep subgraph hops apart") {
    std::size_t checked_pairs = 0;
    for (std::uint64_t index = 0; index < 80; ++index) {
        auto spec = test::varied_spec(4000 + index);
        spec.topology = index % 2 == 0 ? ToyTopology::chain : ToyTopology::grid;
        spec.agents = 20 + index % 30;
        spec.candidates = 4;
        spec.params.k_dep = index % 3;
        spec.params.rounds = 4;
        CAPTURE(spec.seed);
        CAPTURE(spec.params.k_dep);
        const ToyEnvironment env = test::make_environment(spec);
        const Partition partition = Partition::cliques(a2a_graph(env));
        const auto distance = partition.subgraph_graph().all_distances();
        const OracleModel model(env);
        const test::SoftmaxPolicy policy{0.2};
        RecordingObserver<reference::ToyCell> seen;
        (void)negotiate(env, model, policy, spec.params, seen);
        for (const auto& round : seen.rounds) {
            for (std::size_t a = 0; a < round.commits.size(); ++a) {
                for (std::size_t b = a + 1; b < round.commits.size(); ++b) {
                    const auto sa = partition.subgraph_of(round.commits[a].agent).index();
                    const auto sb = partition.subgraph_of(round.commits[b].agent).index();
                    CHECK(distance[sa][sb] > spec.params.k_dep);
                    ++checked_pairs;
                }
            }
        }
    }
    CHECK(checked_pairs > 20);
}

namespace {

// The paper's audited topology: subgraphs of 3, 4 and 3 UAVs in a chain, joined through one
// border agent of the middle subgraph (b0 hears a2 and c0).
ToyEnvironment paper_topology(std::size_t candidates) {
    reference::ToyInstance instance =
        reference::ToyInstance::random(5, 10, ToyTopology::complete, candidates);
    instance.links.clear();
    auto clique = [&](std::size_t first, std::size_t size) {
        for (std::size_t i = first; i < first + size; ++i) {
            for (std::size_t j = i + 1; j < first + size; ++j) {
                instance.links.emplace_back(i, j);
            }
        }
    };
    clique(0, 3);
    clique(3, 4);
    clique(7, 3);
    instance.links.emplace_back(2, 3);
    instance.links.emplace_back(3, 7);
    return ToyEnvironment(std::move(instance));
}

}  // namespace

TEST_CASE("measured proposal bits equal the closed form of app:comm on the paper's topology") {
    const ToyEnvironment env = paper_topology(6);
    const Partition partition = Partition::cliques(a2a_graph(env));
    REQUIRE(partition.subgraph_count() == 3);
    CHECK(partition.members(SubgraphId{0}).size() == 3);
    CHECK(partition.members(SubgraphId{1}).size() == 4);
    CHECK(partition.members(SubgraphId{2}).size() == 3);

    const OracleModel model(env);
    NegotiationParams params;  // K_c = 3, K_dep = 2
    params.rounds = 1;         // the closed form assumes all N agents propose in every round
    const auto result = negotiate(env, model, GreedyPolicy{}, params);

    const PacketCodec<reference::ToyCell> codec(model.latent_dim());
    Proposal<reference::ToyCell> probe;
    probe.latent.assign(model.latent_dim(), 0.0F);
    const std::size_t packet_bits = codec.proposal_bits(probe);
    // 96 bits of ids and score, a binary32 per latent entry, 2 × 32 bits of trajectory.
    CHECK(packet_bits == 96 + 32 * model.latent_dim() + 64);

    // app:comm per round: (N·K_c + L·K_c·K_dep) proposals = 10·3 + 3·3·2 = 48.
    const auto local = static_cast<std::size_t>(MessageKind::local);
    const auto relay = static_cast<std::size_t>(MessageKind::relay);
    CHECK(result.traffic.proposals_sent[local] == 30);
    CHECK(result.traffic.proposals_sent[relay] == 18);
    CHECK(result.traffic.proposal_bits_sent[local] + result.traffic.proposal_bits_sent[relay] ==
          48 * packet_bits);
    // One multicast per agent and per border agent per hop.
    CHECK(result.traffic.transmissions[local] == 10);
    CHECK(result.traffic.transmissions[relay] == 6);
    // Headers come on top: a proposal message is exactly its packets plus a 40-bit header.
    for (const MessageKind kind : {MessageKind::local, MessageKind::relay, MessageKind::forward}) {
        const auto k = static_cast<std::size_t>(kind);
        CHECK(result.traffic.bits_sent[k] ==
              result.traffic.proposal_bits_sent[k] +
                  result.traffic.transmissions[k] * PacketCodec<reference::ToyCell>::header_bits);
    }
}

namespace {
// A policy that always ends leaves every agent active for exactly one round.
struct AlwaysEnd {
    template <class T>
    Election elect(std::span<const Proposal<T>>,
                   std::span<const Commit<T>>,
                   const ElectionInfo&) const {
        return Election::end();
    }
};
}  // namespace

TEST_CASE("local proposal traffic matches N·K_c per round for agents that stay active") {
    for (std::uint64_t index = 0; index < 20; ++index) {
        auto spec = test::varied_spec(5000 + index);
        CAPTURE(spec.seed);
        const ToyEnvironment env = test::make_environment(spec);
        const OracleModel model(env);
        const auto result = negotiate(env, model, AlwaysEnd{}, spec.params);
        const Partition partition = Partition::cliques(a2a_graph(env));
        std::size_t expected = 0;
        for (std::size_t i = 0; i < env.agent_count(); ++i) {
            if (partition.members(partition.subgraph_of(agent_at(i))).size() > 1) {
                expected += std::min(spec.params.k_c, env.candidates(agent_at(i)).size());
            }
        }
        CHECK(result.traffic.proposals_sent[static_cast<std::size_t>(MessageKind::local)] ==
              expected);
        CHECK(result.commits.empty());
        CHECK(result.rounds_run == 1);
        CHECK(result.status == NegotiationStatus::ended);
    }
}
