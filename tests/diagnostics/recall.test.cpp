// Tests of diagnostics/recall.hpp: the exact model always retains the ideal action; a distorted
// model's ranks and recall agree with a brute-force ranking; tie-breaking follows ordering.hpp.
#include <algorithm>
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/diagnostics/recall.hpp>
#include <wonder/diagnostics/sequential.hpp>
#include <wonder/reference/oracle_model.hpp>

#include "diagnostics/table_instance.hpp"

namespace wd = wonder::diagnostics;
using diag_test::State;
using diag_test::TableInstance;
using diag_test::TableModel;
using wonder::AgentId;
using wonder::CandidateIndex;
using wonder::JointPlan;

TEST_CASE("recall of the hand toy with an exact and an inverted model") {
    const TableInstance toy = diag_test::hand_toy();
    const JointPlan base(3);
    // The ideal sequence commits (1, 1), (0, 1), (2, 0) (sequential.test.cpp).
    wd::RecallOptions options;
    options.rounds = 3;
    options.k_c = 1;
    const wd::RecallResult exact = wd::top_k_recall(toy, toy, TableModel(toy, base), base, options);
    REQUIRE(exact.rounds.size() == 3);
    CHECK(exact.rounds[0].ideal.agent == AgentId{1});
    CHECK(exact.rounds[1].ideal.agent == AgentId{0});
    CHECK(exact.rounds[2].ideal.agent == AgentId{2});
    CHECK(exact.rounds[0].active == 3);
    CHECK(exact.rounds[2].active == 1);
    for (const auto& round : exact.rounds) {
        CHECK(round.local_rank == 0);
        CHECK(round.global_rank == 0);
        CHECK(round.hit);
    }
    CHECK(exact.recall() == 1.0);

    // The library's OracleModel over the same evaluator and base is exact as well.
    wonder::reference::OracleModel oracle(toy, base);
    CHECK(wd::top_k_recall(toy, toy, oracle, base, options).recall() == 1.0);

    // A model that ranks by the negated gain puts the ideal last among its agent's two
    // candidates in round 0 (agent 1: gains 2, 5 → ranks cand 0 first).
    struct Inverted {
        TableModel inner;
        [[nodiscard]] std::size_t latent_dim() const { return 1; }
        void score(const wonder::AgentView<TableInstance>& view,
                   std::span<const wonder::Commit<TableInstance::Trajectory>> context,
                   wonder::CandidateScores& out) const {
            inner.score(view, context, out);
            for (std::size_t k = 0; k < out.size(); ++k) {
                out.score(k) = -out.score(k);
            }
        }
    };
    const wd::RecallResult inverted =
        wd::top_k_recall(toy, toy, Inverted{TableModel(toy, base)}, base, options);
    REQUIRE(inverted.rounds.size() == 3);
    CHECK(inverted.rounds[0].local_rank == 1);
    CHECK_FALSE(inverted.rounds[0].hit);
    // Round 0 under the negated scores: agent 0: −4, −3; agent 1: −2, −5; agent 2: −1, −3.
    // Ahead of the ideal (1, 1) at −5: every other candidate (−4, −3, −2, −1, −3) → rank 5.
    CHECK(inverted.rounds[0].global_rank == 5);
    // Round 2: agent 2 alone, gains 0 (ideal) and −1 → negated 0 and 1 → rank 1.
    CHECK(inverted.rounds[2].local_rank == 1);
    CHECK(inverted.recall_at(2) == 1.0);
    CHECK(inverted.recall_at(1) == inverted.recall());
}

TEST_CASE("equal scores rank by the lower candidate index, then the lower agent id") {
    // Agent 0 and agent 1 each have three candidates; every candidate gains 1 except agent 1's
    // candidate 2, which gains 2 — the ideal action. A flat model scores everything 0.
    const TableInstance instance({3, 3}, [](const State& s) {
        double total = 0.0;
        total += s[0] >= 0 ? 1.0 : 0.0;
        total += s[1] == 2 ? 2.0 : (s[1] >= 0 ? 1.0 : 0.0);
        return total;
    });
    struct Flat {
        [[nodiscard]] std::size_t latent_dim() const { return 0; }
        void score(const wonder::AgentView<TableInstance>& /*view*/,
                   std::span<const wonder::Commit<TableInstance::Trajectory>> /*context*/,
                   wonder::CandidateScores& out) const {
            for (std::size_t k = 0; k < out.size(); ++k) {
                out.score(k) = 0.0F;
            }
        }
    };
    wd::RecallOptions options;
    options.rounds = 1;
    options.k_c = 3;
    const wd::RecallResult result =
        wd::top_k_recall(instance, instance, Flat{}, JointPlan(2), options);
    REQUIRE(result.rounds.size() == 1);
    CHECK(result.rounds[0].ideal.agent == AgentId{1});
    CHECK(result.rounds[0].ideal.candidate == CandidateIndex{2});
    CHECK(result.rounds[0].local_rank == 2);   // behind candidates 0 and 1 of its agent
    CHECK(result.rounds[0].global_rank == 5);  // behind all of agent 0 and two of its own
    CHECK(result.rounds[0].hit);
    CHECK(result.recall_at(2) == 0.0);
}

TEST_CASE("recall agrees with a brute-force ranking on random tables") {
    wd::RecallTally tally;
    std::size_t misses = 0;
    for (std::uint64_t seed = 0; seed < 200; ++seed) {
        CAPTURE(seed);
        const TableInstance instance = diag_test::random_instance(seed, 5, 4);
        const std::size_t n = instance.agent_count();
        const JointPlan base(n);
        const TableModel model(instance, base, 0.5, wonder::derive_seed(seed, 3));
        wd::RecallOptions options;
        options.rounds = 3;
        options.k_c = 2;
        const wd::RecallResult result = wd::top_k_recall(instance, instance, model, base, options);
        tally.add(result);
        // The ideal sequence is the sequential diagnostic's.
        wd::SequentialOptions sequential_options;
        sequential_options.rounds = 3;
        const auto trace = wd::sequential_plan(instance, instance, base, sequential_options);
        REQUIRE(result.rounds.size() == trace.commits.size());
        std::vector<wonder::Commit<TableInstance::Trajectory>> context;
        for (std::size_t r = 0; r < result.rounds.size(); ++r) {
            CAPTURE(r);
            const auto& round = result.rounds[r];
            CHECK(round.ideal == trace.commits[r]);
            // Brute force: score every uncommitted agent with the model, rank the ideal.
            std::size_t local_rank = 0;
            std::size_t global_rank = 0;
            float ideal_score = 0.0F;
            std::vector<std::vector<float>> scores(n);
            for (std::size_t i = 0; i < n; ++i) {
                const bool done = std::any_of(context.begin(), context.end(),
                                              [&](const auto& c) { return c.agent.index() == i; });
                if (done || instance.candidate_count(i) == 0) {
                    continue;
                }
                wonder::CandidateScores out;
                out.reset(instance.candidate_count(i), 1, 1);
                const auto& candidates = instance.candidates(wonder::agent_at(i));
                const wonder::AgentView<TableInstance> view{
                    wonder::agent_at(i),
                    wonder::SubgraphId{0},
                    candidates,
                    instance.neighbours(wonder::agent_at(i)),
                    {}};
                model.score(view, context, out);
                scores[i] = out.scores();
            }
            ideal_score = scores[round.ideal.agent.index()][round.ideal.candidate.index()];
            for (std::size_t i = 0; i < n; ++i) {
                for (std::size_t k = 0; k < scores[i].size(); ++k) {
                    const bool before =
                        scores[i][k] > ideal_score ||
                        (scores[i][k] == ideal_score &&
                         std::pair{i, k} <
                             std::pair{round.ideal.agent.index(), round.ideal.candidate.index()});
                    global_rank += before ? 1 : 0;
                    local_rank += (before && i == round.ideal.agent.index()) ? 1 : 0;
                }
            }
            CHECK(round.local_rank == local_rank);
            CHECK(round.global_rank == global_rank);
            CHECK(round.hit == (local_rank < 2));
            misses += round.hit ? 0 : 1;
            context.push_back(
                {round.ideal.agent, round.ideal.candidate,
                 static_cast<TableInstance::Trajectory>(round.ideal.candidate.value()),
                 static_cast<std::uint32_t>(r + 1), static_cast<float>(round.ideal.gain)});
        }
    }
    REQUIRE(tally.recall());
    CHECK(*tally.recall() < 1.0);  // the distortion does cause misses
    CHECK(misses > 0);
    CHECK(tally.hits + misses == tally.rounds);
}

TEST_CASE("recall rejects bad options") {
    const TableInstance toy = diag_test::hand_toy();
    wd::RecallOptions options;
    options.k_c = 0;
    CHECK_THROWS_AS(
        (void)wd::top_k_recall(toy, toy, TableModel(toy, JointPlan(3)), JointPlan(3), options),
        wonder::Error);
    options.k_c = 3;
    options.subgraph_of = {wonder::SubgraphId{0}};
    CHECK_THROWS_AS(
        (void)wd::top_k_recall(toy, toy, TableModel(toy, JointPlan(3)), JointPlan(3), options),
        wonder::Error);
    // No rounds examined: recall is undefined rather than 0 or 1.
    options.subgraph_of.clear();
    options.rounds = 0;
    CHECK_FALSE(
        wd::top_k_recall(toy, toy, TableModel(toy, JointPlan(3)), JointPlan(3), options).recall());
}
