// Legitimate edge cases work; bad input is refused with a message naming the problem.
#include <string>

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
