// One negotiation round of the deployable WONDER with the learned models (N = 10 UAVs, 61
// candidates each, the warm-up state of the default city), on one core, beside the same round
// with the oracle world model (exact evaluations) in the same binary: the cost a UAV swarm pays
// per round on board, against what an oracle would pay. Rows:
// - LearnedRound: the full method's round (OnboardPlanner, R = 1, the learned election):
//   world-model inputs and forward pass for every UAV, the link guard, the protocol's messages,
//   the PPO actor's elections, the root-first fallbacks.
// - GreedyElectionRound: the same with the deterministic election (wonder-no-election).
// - LearnedRoundNoGuard: GreedyElectionRound without the link guard.
// - NegotiationRound: LearnedRound's negotiation alone (one protocol round, R = 1, with the
//   link guard and the learned election), without the fallback step that follows the last
//   round of a synchronisation (the uncommitted UAVs' choices under the commits they learnt of).
// - LearnedScoring: the world model's scores of every UAV's feasible set only (the floor).
// - OracleRound: WONDER (oracle)'s round, R = 1: the exact evaluator scores every candidate.
// Caches (visibility, links, gain maps) are warm: an untimed run fills them first. The weights of
// the first rows are seeded, not trained: the cost of one forward pass depends only on the shapes,
// which are the shipped ones. How many UAVs a round commits does depend on the weights, and every
// UAV left uncommitted is scored again in the fallback step; the rows named `...Shipped` run the
// same with the shipped models/wonder.wnn (trained world model and election), the cost a user of
// `wonder run` pays (they report an error if the file is missing).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include <benchmark/benchmark.h>

#include <wonder/harness/deployable_method.hpp>
#include <wonder/harness/learned_methods.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/nn/election_actor.hpp>
#include <wonder/nn/jepa.hpp>
#include <wonder/onboard/link_guard.hpp>
#include <wonder/onboard/planner.hpp>
#include <wonder/onboard/world_model.hpp>
#include <wonder/physics/city_generator.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/swarm/episode.hpp>
#include <wonder/swarm/methods.hpp>
#include <wonder/training/election_training.hpp>

namespace {

using namespace wonder;

//! The default city at the end of the flocking warm-up of episode seed 0, one ray thread.
struct Fixture {
    std::unique_ptr<swarm::RadioEnvironment> env;
    std::unique_ptr<onboard::StaticMap> map;
    nn::JepaWorldModel world;
    nn::ElectionActor actor;

    Fixture()
        : world(nn::JepaShape{.feature_dim = onboard::deployment_input_size}, 1),
          actor(world.shape().latent_dim, training::election_state_dim, 64, 2) {
        swarm::RadioEnvironmentParams p;
        p.threads = 1;
        env = std::make_unique<swarm::RadioEnvironment>(physics::generate_city(0), p);
        swarm::EpisodeConfig config;
        const auto warm = swarm::warmup_positions(*env, config);
        env->set_positions(warm.back());
        map = harness::static_map_of(*env);
    }
};

Fixture& fixture() {
    static Fixture f;
    return f;
}

//! The shipped WONDER models (models/wonder.wnn), read once; empty when the file is missing.
const std::optional<harness::LearnedBundle>& shipped() {
    static const std::optional<harness::LearnedBundle> bundle =
        []() -> std::optional<harness::LearnedBundle> {
        const std::filesystem::path path = std::filesystem::path(WONDER_MODELS_DIR) / "wonder.wnn";
        if (!std::filesystem::exists(path)) {
            return std::nullopt;
        }
        return harness::load_bundle(path);
    }();
    return bundle;
}

//! The world model of a row: seeded, or the shipped one.
template <bool Shipped>
const nn::JepaWorldModel& world_of(const Fixture& f) {
    if constexpr (Shipped) {
        return *shipped()->world;
    } else {
        return f.world;
    }
}

//! Whether a row can run; a row on the shipped models without the file reports why.
template <bool Shipped>
bool ready(benchmark::State& state) {
    if (Shipped && (!shipped() || !shipped()->election)) {
        state.SkipWithError("models/wonder.wnn (with its election) not found");
        return false;
    }
    return true;
}

nn::LearnedElection learned_election() {
    return {&fixture().actor, false};
}
nn::LearnedElection shipped_election() {
    return {shipped()->election.get(), false};
}
reference::GreedyPolicy greedy_election() {
    return {};
}

template <auto MakePolicy, bool Guard, bool Shipped = false>
void BM_LearnedRound(benchmark::State& state) {
    if (!ready<Shipped>(state)) {
        return;
    }
    Fixture& f = fixture();
    const onboard::OnboardEnvironment on = harness::onboard_view_of(*f.env, *f.map);
    const onboard::LearnedWorldModel model(world_of<Shipped>(f));
    onboard::PlannerOptions options;
    options.negotiation.rounds = 1;
    options.guard = Guard;
    onboard::OnboardPlanner<onboard::LearnedWorldModel, decltype(MakePolicy())> planner(
        model, MakePolicy(), options);
    (void)planner.plan(on, 1);  // warm the caches
    std::size_t bits = 0;
    std::size_t commits = 0;
    std::size_t refused = 0;
    for (auto _ : state) {
        const onboard::OnboardPlan plan = planner.plan(on, 1);
        bits = plan.total_bits();
        commits = plan.negotiation.commits.size();
        refused = plan.guarded;
        benchmark::DoNotOptimize(plan.plan);
    }
    state.counters["kbit"] = static_cast<double>(bits) / 1e3;
    // UAVs committed in the round; the others are scored again in the fallback step.
    state.counters["commits"] = static_cast<double>(commits);
    // Candidates the link guard refused in the fallback step (not scored: LinkSafeModel).
    state.counters["refused"] = static_cast<double>(refused);
    state.counters["uavs"] = static_cast<double>(on.agent_count());
    state.counters["candidates/uav"] = static_cast<double>(on.candidates(AgentId{0}).size());
}

template <bool Shipped = false>
void BM_NegotiationRound(benchmark::State& state) {
    if (!ready<Shipped>(state)) {
        return;
    }
    Fixture& f = fixture();
    const onboard::OnboardEnvironment on = harness::onboard_view_of(*f.env, *f.map);
    const onboard::LearnedWorldModel model(world_of<Shipped>(f));
    const onboard::LinkSafeModel<onboard::LearnedWorldModel> guarded(model);
    const nn::LearnedElection election = Shipped ? shipped_election() : learned_election();
    NegotiationParams params;
    params.rounds = 1;
    params.seed = 1;
    params.fallback = Fallback::keep_base;  // as the planner: its fallback step is not timed here
    Negotiator<onboard::OnboardEnvironment, onboard::LinkSafeModel<onboard::LearnedWorldModel>,
               nn::LearnedElection>
        negotiator;
    NegotiationResult<swarm::Trajectory> result;
    negotiator.run(on, guarded, election, params, result);  // warm the caches
    for (auto _ : state) {
        negotiator.run(on, guarded, election, params, result);
        benchmark::DoNotOptimize(result.plan);
    }
    state.counters["kbit"] = static_cast<double>(result.traffic.total_bits()) / 1e3;
    state.counters["commits"] = static_cast<double>(result.commits.size());
}

void BM_LearnedScoring(benchmark::State& state) {
    Fixture& f = fixture();
    const onboard::OnboardEnvironment on = harness::onboard_view_of(*f.env, *f.map);
    const onboard::LearnedWorldModel model(f.world);
    CandidateScores out;
    for (auto _ : state) {
        for (std::size_t i = 0; i < on.agent_count(); ++i) {
            model.score(onboard::agent_view(on, agent_at(i)), {}, out);
            benchmark::DoNotOptimize(out.scores().data());
        }
    }
}

void BM_OracleRound(benchmark::State& state) {
    Fixture& f = fixture();
    NegotiationParams params;
    params.rounds = 1;
    swarm::WonderOracleMethod<swarm::ConnectivityAwarePolicy> method(
        params, swarm::ConnectivityAwarePolicy{}, true);
    swarm::DecisionContext ctx;
    (void)method.decide(*f.env, ctx);  // warm the gain-map cache
    for (auto _ : state) {
        const swarm::Decision d = method.decide(*f.env, ctx);
        benchmark::DoNotOptimize(d.plan);
    }
}

}  // namespace

BENCHMARK(BM_LearnedRound<learned_election, true>)
    ->Name("LearnedRound")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LearnedRound<greedy_election, true>)
    ->Name("GreedyElectionRound")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LearnedRound<greedy_election, false>)
    ->Name("LearnedRoundNoGuard")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NegotiationRound<>)->Name("NegotiationRound")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LearnedRound<shipped_election, true, true>)
    ->Name("LearnedRoundShipped")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NegotiationRound<true>)
    ->Name("NegotiationRoundShipped")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LearnedScoring)->Name("LearnedScoring")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OracleRound)->Name("OracleRound")->Unit(benchmark::kMillisecond);
