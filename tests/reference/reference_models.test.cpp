// The toy environment, oracle model and greedy policy against hand computation.
#include <vector>

#include <doctest/doctest.h>

#include <wonder/reference/greedy_policy.hpp>
#include <wonder/reference/oracle_model.hpp>
#include <wonder/reference/toy_environment.hpp>

using namespace wonder;
using namespace wonder::reference;

namespace {

// Two agents on a line, three targets. Agent 0 at (0,0) may move to (3,0); agent 1 at (10,0)
// may move to (5,0). Coverage radius 1, link radius 2, pair bonus 0.2, unit weights.
ToyEnvironment two_agents() {
    ToyInstance instance;
    instance.position = {{0, 0}, {10, 0}};
    instance.candidates = {{{0, 0}, {3, 0}}, {{10, 0}, {5, 0}}};
    instance.links = {{0, 1}};
    instance.targets = {{{0, 0}, 1.0}, {{4, 0}, 1.0}, {{10, 0}, 1.0}};
    return ToyEnvironment(instance);
}

}  // namespace

TEST_CASE("toy evaluation equals hand computation") {
    const ToyEnvironment env = two_agents();
    JointPlan plan(2);
    // Base: (0,0) covers target 0, (10,0) covers target 2: coverage 2/3, agents 10 apart.
    auto value = env.evaluate(plan);
    CHECK(value.metrics[0] == doctest::Approx(2.0 / 3.0));
    CHECK(value.metrics[1] == 0.0);
    CHECK(value.score == doctest::Approx(2.0 / 3.0));
    // Agent 0 to (3,0): covers target 1 (distance 1), loses target 0: still 2/3.
    value = env.evaluate(plan.with(agent_at(0), CandidateIndex{1}));
    CHECK(value.score == doctest::Approx(2.0 / 3.0));
    // Both move: (3,0) and (5,0) cover only target 1, but are 2 apart: 1/3 + 0.2 · 1.
    plan.assign(agent_at(0), CandidateIndex{1});
    plan.assign(agent_at(1), CandidateIndex{1});
    value = env.evaluate(plan);
    CHECK(value.metrics[0] == doctest::Approx(1.0 / 3.0));
    CHECK(value.metrics[1] == 1.0);
    CHECK(value.score == doctest::Approx(1.0 / 3.0 + 0.2));
    CHECK(env.hover_candidate(agent_at(1)) == CandidateIndex{0});
    CHECK_THROWS_AS(env.evaluate(JointPlan(3)), Error);
}

TEST_CASE("oracle scores are exact ΔJ under the committed context") {
    const ToyEnvironment env = two_agents();
    const OracleModel model(env);
    CHECK(model.latent_dim() == 2);
    const AgentView<ToyEnvironment> view{
        agent_at(1), SubgraphId{0}, env.candidates(agent_at(1)), env.neighbours(agent_at(1)), {}};
    CandidateScores scores;
    model.score(view, {}, scores);
    REQUIRE(scores.size() == 2);
    CHECK(scores.score(0) == 0.0F);
    // Alone, agent 1 moving to (5,0) covers target 1 (4,0) but loses target 2: ΔJ = 0.
    CHECK(scores.score(1) == doctest::Approx(0.0));
    // After agent 0 committed (3,0), agent 1 at (5,0) keeps target 1 covered twice and earns
    // the pair bonus while losing target 2: ΔJ = (1/3 + 0.2) − (2/3) = −2/15.
    const std::vector<Commit<ToyCell>> context{{agent_at(0), CandidateIndex{1}, {3, 0}, 1, 0.0F}};
    model.score(view, context, scores);
    CHECK(scores.score(1) == doctest::Approx(-2.0 / 15.0));
    CHECK(scores.latent(1)[0] == doctest::Approx(-1.0 / 3.0));
    CHECK(scores.latent(1)[1] == doctest::Approx(1.0));
}

TEST_CASE("greedy elects the best positive proposal, else End") {
    using P = Proposal<int>;
    const std::vector<P> pool{{AgentId{2}, CandidateIndex{0}, 0.5F, 0, {}},
                              {AgentId{1}, CandidateIndex{4}, 0.5F, 0, {}},
                              {AgentId{3}, CandidateIndex{1}, 0.1F, 0, {}}};
    const GreedyPolicy greedy;
    // Tie on 0.5: the lower agent id wins, wherever it stands in the pool.
    CHECK(greedy.elect<int>(pool, {}, {}) == Election::pick(1));
    const std::vector<P> nothing_good{{AgentId{0}, CandidateIndex{0}, 0.0F, 0, {}}};
    CHECK(greedy.elect<int>(nothing_good, {}, {}).is_end());
    CHECK(greedy.elect<int>(std::span<const P>{}, {}, {}).is_end());
}
