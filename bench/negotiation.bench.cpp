// Microbenchmarks of negotiation rounds: cost against swarm size N, candidates |F|, K_c, K_dep
// and R, for the protocol (agents exchanging bit-exact packets through the in-memory
// transport) and, in the same binary, its baselines: the centralised reference of Algorithm 1
// (no messages) and the world-model scoring alone (the floor any implementation pays).
//
// Every run reports per-round counters: transmissions, bits on air, proposal packets.
#include <cstdint>

#include <benchmark/benchmark.h>

#include <wonder/negotiation/negotiate.hpp>
#include <wonder/reference/centralised.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/reference/synthetic_environment.hpp>

namespace {

using wonder::NegotiationParams;
using wonder::reference::GreedyPolicy;
using wonder::reference::SyntheticEnvironment;
using wonder::reference::SyntheticModel;

struct Setting {
    std::size_t agents, candidates, k_c, k_dep, rounds;
};

Setting setting_of(const benchmark::State& state) {
    return {static_cast<std::size_t>(state.range(0)), static_cast<std::size_t>(state.range(1)),
            static_cast<std::size_t>(state.range(2)), static_cast<std::size_t>(state.range(3)),
            static_cast<std::size_t>(state.range(4))};
}

NegotiationParams params_of(const Setting& s) {
    NegotiationParams params;
    params.k_c = s.k_c;
    params.k_dep = s.k_dep;
    params.rounds = s.rounds;
    return params;
}

void BM_Protocol(benchmark::State& state) {
    const Setting s = setting_of(state);
    const SyntheticEnvironment env(s.agents, s.candidates, 11);
    const SyntheticModel model;
    const GreedyPolicy policy;
    const NegotiationParams params = params_of(s);
    wonder::Negotiator<SyntheticEnvironment, SyntheticModel, GreedyPolicy> negotiator;
    wonder::NegotiationResult<std::uint32_t> result;
    for (auto _ : state) {
        negotiator.run(env, model, policy, params, result);
        benchmark::DoNotOptimize(result.commits.data());
    }
    const double rounds = static_cast<double>(std::max<std::size_t>(result.rounds_run, 1));
    state.counters["rounds"] = static_cast<double>(result.rounds_run);
    state.counters["commits"] = static_cast<double>(result.commits.size());
    state.counters["tx/round"] = static_cast<double>(result.traffic.total_transmissions()) / rounds;
    state.counters["kbit/round"] = static_cast<double>(result.traffic.total_bits()) / rounds / 1e3;
    state.counters["proposals/round"] =
        static_cast<double>(result.traffic.total_proposals()) / rounds;
    state.counters["subgraphs"] = static_cast<double>(negotiator.partition().subgraph_count());
    state.SetItemsProcessed(state.iterations() *
                            static_cast<std::int64_t>(s.agents * s.candidates) *
                            static_cast<std::int64_t>(result.rounds_run));
}

void BM_Centralised(benchmark::State& state) {
    const Setting s = setting_of(state);
    const SyntheticEnvironment env(s.agents, s.candidates, 11);
    const SyntheticModel model;
    const GreedyPolicy policy;
    const NegotiationParams params = params_of(s);
    const auto partition = wonder::Partition::cliques(wonder::a2a_graph(env));
    std::size_t rounds = 0;
    for (auto _ : state) {
        auto result =
            wonder::reference::negotiate_centralised(env, model, policy, partition, params);
        rounds = result.rounds_run;
        benchmark::DoNotOptimize(result.commits.data());
    }
    state.counters["rounds"] = static_cast<double>(rounds);
    state.SetItemsProcessed(state.iterations() *
                            static_cast<std::int64_t>(s.agents * s.candidates) *
                            static_cast<std::int64_t>(rounds));
}

// The floor: scoring every agent's feasible set once per round, nothing else.
void BM_ModelOnly(benchmark::State& state) {
    const Setting s = setting_of(state);
    const SyntheticEnvironment env(s.agents, s.candidates, 11);
    const SyntheticModel model;
    wonder::CandidateScores scores;
    const std::vector<wonder::AgentId> no_neighbours;
    for (auto _ : state) {
        for (std::size_t r = 0; r < s.rounds; ++r) {
            for (std::size_t i = 0; i < s.agents; ++i) {
                const auto agent = wonder::agent_at(i);
                const wonder::AgentView<SyntheticEnvironment> view{
                    agent, wonder::SubgraphId{0}, env.candidates(agent), no_neighbours, {}};
                model.score(view, {}, scores);
                benchmark::DoNotOptimize(scores.scores().data());
            }
        }
    }
    state.SetItemsProcessed(state.iterations() *
                            static_cast<std::int64_t>(s.agents * s.candidates) *
                            static_cast<std::int64_t>(s.rounds));
}

// Argument grids: {N, |F|, K_c, K_dep, R}. One round (R = 1) and a full negotiation (R = 3).
void swarm_sizes(benchmark::internal::Benchmark* b) {
    for (const std::int64_t rounds : {1, 3}) {
        for (const std::int64_t n : {10, 30, 100, 300, 1000}) {
            b->Args({n, 61, 3, 2, rounds});
        }
    }
}
void parameters(benchmark::internal::Benchmark* b) {
    for (const std::int64_t k_c : {1, 8, 16}) {
        b->Args({100, 61, k_c, 2, 3});
    }
    for (const std::int64_t k_dep : {0, 1, 4}) {
        b->Args({100, 61, 3, k_dep, 3});
    }
    for (const std::int64_t rounds : {5, 10}) {
        b->Args({100, 61, 3, 2, rounds});
    }
    for (const std::int64_t f : {5, 25, 121}) {
        b->Args({100, f, 3, 2, 3});
    }
}

BENCHMARK(BM_Protocol)->Apply(swarm_sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Centralised)->Apply(swarm_sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ModelOnly)->Apply(swarm_sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Protocol)->Apply(parameters)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Centralised)->Apply(parameters)->Unit(benchmark::kMicrosecond);

}  // namespace
