// Legitimate edge cases work; bad input is refused with a message naming the problem.
#include <string>
#include <utility>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/negotiation/negotiate.hpp>
#include <wonder/reference/centralised.hpp>

#include "support/instances.hpp"

using namespace wonder;
using reference::GreedyPolicy;
using reference::OracleModel;
using reference::ToyEnvironment;
using reference::ToyInstance;
using reference::ToyTopology;

namespace {

std::string error_of(auto&& action) {
    try {
        action();
    } catch (const Error& error) {
        return error.what();
    }
    return "";
}

struct NanModel {
    std::size_t latent_dim() const { return 0; }
    template <class E>
    void score(const AgentView<E>& view,
               std::span<const Commit<trajectory_t<E>>>,
               CandidateScores& out) const {
        out.reset(view.candidates.size(), 0, 0);
        out.score(0) = std::nanf("");
    }
};

struct Wild {
    template <class T>
    Election elect(std::span<const Proposal<T>> pool,
                   std::span<const Commit<T>>,
                   const ElectionInfo&) const {
        return Election::pick(pool.size());
    }
};

//! The in-memory transport with the first proposal of every local Top-K packet rewritten to
//! name agent `stranger`: a well-formed packet about an agent the swarm does not have.
class StrangerTransport {
public:
    StrangerTransport(Graph graph, std::size_t latent_dim, std::uint32_t stranger)
        : graph_(std::move(graph)), codec_(latent_dim), stranger_(stranger) {
        inner_.reset(graph_);  // the transport keeps a reference: graph_ outlives it
    }

    void send(AgentId from,
              std::span<const AgentId> to,
              std::span<const std::byte> bytes,
              std::size_t bits) {
        BitReader reader(bytes, bits);
        const MessageHeader header = codec_.read_header(reader);
        if (header.kind != MessageKind::local || header.count == 0) {
            inner_.send(from, to, bytes, bits);
            return;
        }
        std::vector<Proposal<reference::ToyCell>> proposals(header.count);
        for (auto& proposal : proposals) {
            codec_.read_proposal(reader, proposal);
        }
        proposals.front().agent = AgentId{stranger_};
        ++rewritten_;
        BitWriter writer;
        codec_.write_header(writer, header.kind, header.round, header.count);
        for (const auto& proposal : proposals) {
            (void)codec_.write_proposal(writer, proposal);
        }
        inner_.send(from, to, writer.bytes(), writer.bit_count());
    }
    void deliver() { inner_.deliver(); }
    [[nodiscard]] std::size_t rewritten() const noexcept { return rewritten_; }
    [[nodiscard]] auto inbox(AgentId agent) const { return inner_.inbox(agent); }

private:
    Graph graph_;
    InMemoryTransport inner_;
    PacketCodec<reference::ToyCell> codec_;
    std::uint32_t stranger_;
    std::size_t rewritten_ = 0;
};

}  // namespace

TEST_CASE("an empty swarm negotiates to an empty plan") {
    const ToyEnvironment env(ToyInstance{});
    const OracleModel model(env);
    const auto result = negotiate(env, model, GreedyPolicy{}, NegotiationParams{});
    CHECK(result.plan.agent_count() == 0);
    CHECK(result.commits.empty());
    CHECK(result.rounds_run == 0);
    CHECK(result.traffic.total_bits() == 0);
}

TEST_CASE("agents without feasible candidates follow the base plan") {
    ToyInstance instance = ToyInstance::random(3, 6, ToyTopology::chain, 4);
    instance.candidates[2].clear();
    instance.candidates[4].clear();
    const ToyEnvironment env(instance);
    const OracleModel model(env);
    for (const Fallback fallback : {Fallback::best_local, Fallback::keep_base}) {
        NegotiationParams params;
        params.fallback = fallback;
        const auto result = negotiate(env, model, GreedyPolicy{}, params);
        CHECK_FALSE(result.plan.has_choice(agent_at(2)));
        CHECK_FALSE(result.plan.has_choice(agent_at(4)));
        CHECK(result.source[2] == PlanSource::base);
        const auto oracle = reference::negotiate_centralised(
            env, model, GreedyPolicy{}, Partition::cliques(a2a_graph(env)), params);
        CHECK(result.plan == oracle.plan);
    }
}

TEST_CASE("K_c larger than any pool keeps everything") {
    const ToyEnvironment env(ToyInstance::random(4, 5, ToyTopology::complete, 3));
    const OracleModel model(env);
    NegotiationParams params;
    params.k_c = 1000;
    params.rounds = 1;
    RecordingObserver<reference::ToyCell> seen;
    (void)negotiate(env, model, GreedyPolicy{}, params, seen);
    REQUIRE(seen.rounds.size() == 1);
    CHECK(seen.rounds[0].views[0].size() == 15);
}

TEST_CASE("disconnected swarms negotiate per component") {
    ToyInstance instance = ToyInstance::random(9, 8, ToyTopology::chain, 5);
    instance.links = {{0, 1}, {1, 2}, {4, 5}, {6, 7}};  // agent 3 alone
    const ToyEnvironment env(instance);
    const OracleModel model(env);
    NegotiationParams params;
    params.rounds = 2;
    const auto result = negotiate(env, model, GreedyPolicy{}, params);
    const auto oracle = reference::negotiate_centralised(
        env, model, GreedyPolicy{}, Partition::cliques(a2a_graph(env)), params);
    CHECK(result.commits == oracle.commits);
    CHECK(result.commits.size() >= 2);  // components commit in parallel
}

TEST_CASE("zero rounds runs only the fallback") {
    const ToyEnvironment env(ToyInstance::random(2, 4, ToyTopology::chain, 3));
    const OracleModel model(env);
    NegotiationParams params;
    params.rounds = 0;
    params.fallback = Fallback::hover;
    const auto result = negotiate(env, model, GreedyPolicy{}, params);
    CHECK(result.rounds_run == 0);
    for (std::size_t i = 0; i < env.agent_count(); ++i) {
        CHECK(result.plan.choice(agent_at(i)) == env.hover_candidate(agent_at(i)));
        CHECK(result.source[i] == PlanSource::hover);
    }
}

TEST_CASE("bad parameters are refused by name") {
    const ToyEnvironment env(ToyInstance::random(2, 4, ToyTopology::chain, 3));
    const OracleModel model(env);
    NegotiationParams params;
    params.k_c = 0;
    CHECK(error_of([&] {
              (void)negotiate(env, model, GreedyPolicy{}, params);
          }).find("k_c must be at least 1") != std::string::npos);
}

TEST_CASE("a user partition that is not a clique is refused") {
    const ToyEnvironment env(ToyInstance::random(2, 4, ToyTopology::chain, 3));
    const OracleModel model(env);
    NegotiationOptions options;
    const std::string message = error_of([&] {
        options.partition = Partition::from_assignment(
            a2a_graph(env), {SubgraphId{0}, SubgraphId{0}, SubgraphId{0}, SubgraphId{1}});
    });
    CHECK(message.find("not a clique") != std::string::npos);
}

TEST_CASE("a user partition replaces the clique partition") {
    const ToyEnvironment env(ToyInstance::random(6, 6, ToyTopology::complete, 4));
    const OracleModel model(env);
    const Graph graph = a2a_graph(env);
    NegotiationOptions options;
    options.partition = Partition::from_assignment(
        graph,
        {SubgraphId{0}, SubgraphId{0}, SubgraphId{1}, SubgraphId{1}, SubgraphId{2}, SubgraphId{2}});
    NegotiationParams params;
    params.k_dep = 0;  // three subgraphs, each elects alone
    RecordingObserver<reference::ToyCell> seen;
    const auto result = negotiate(env, model, GreedyPolicy{}, params, seen, options);
    const auto oracle =
        reference::negotiate_centralised(env, model, GreedyPolicy{}, *options.partition, params);
    CHECK(result.commits == oracle.commits);
    REQUIRE_FALSE(seen.rounds.empty());
    CHECK(seen.rounds[0].views.size() == 3);
}

TEST_CASE("an asymmetric neighbour relation is refused") {
    struct OneWay {
        using Trajectory = int;
        std::vector<int> options{0, 1};
        std::vector<AgentId> none;
        std::vector<AgentId> to_one{AgentId{1}};
        std::size_t agent_count() const { return 2; }
        const std::vector<int>& candidates(AgentId) const { return options; }
        const std::vector<AgentId>& neighbours(AgentId agent) const {
            return agent.value() == 0 ? to_one : none;
        }
    };
    const std::string message = error_of([] { (void)a2a_graph(OneWay{}); });
    CHECK(message.find("not symmetric") != std::string::npos);
}

TEST_CASE("a world model returning NaN is refused") {
    const ToyEnvironment env(ToyInstance::random(2, 3, ToyTopology::chain, 2));
    const std::string message =
        error_of([&] { (void)negotiate(env, NanModel{}, GreedyPolicy{}, NegotiationParams{}); });
    CHECK(message.find("NaN score for agent 0") != std::string::npos);
}

TEST_CASE("a policy electing outside its pool is refused") {
    const ToyEnvironment env(ToyInstance::random(2, 3, ToyTopology::chain, 2));
    const OracleModel model(env);
    const std::string message =
        error_of([&] { (void)negotiate(env, model, Wild{}, NegotiationParams{}); });
    CHECK(message.find("policy elected position") != std::string::npos);
}

TEST_CASE("a packet naming an agent outside the swarm is refused by name") {
    // Found by reading the decoders while fuzzing the codec (docs/robustness.md): the id of a
    // decoded proposal, vote, ballot or commit indexes per-agent tables further on.
    const ToyEnvironment env(ToyInstance::random(3, 3, ToyTopology::complete, 5));
    const OracleModel model(env);
    StrangerTransport transport(a2a_graph(env), model.latent_dim(), 99);
    const Partition partition = Partition::cliques(a2a_graph(env));
    const std::string message = error_of([&] {
        (void)negotiate_over(transport, env, model, GreedyPolicy{}, partition, NegotiationParams{});
    });
    INFO(message);
    CHECK(transport.rewritten() > 0);
    CHECK(message.find("naming agent 99") != std::string::npos);
    CHECK(message.find("the swarm has 3 agents") != std::string::npos);
}
