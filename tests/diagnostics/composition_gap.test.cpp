// Tests of diagnostics/composition_gap.hpp: G^CF for the swarm, the active set and every active
// pair on the hand toy (worked out below) and against brute force; the summary statistics.
#include <cmath>
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/diagnostics/composition_gap.hpp>

#include "diagnostics/table_instance.hpp"

namespace wd = wonder::diagnostics;
using diag_test::State;
using diag_test::TableInstance;
using wonder::AgentId;
using wonder::CandidateIndex;
using wonder::JointPlan;

TEST_CASE("G^CF of the hand toy, for the swarm and every active pair") {
    const TableInstance toy = diag_test::hand_toy();
    const wd::CounterfactualSet set = wd::counterfactual_best(toy, toy, JointPlan(3));
    // τ^CF = (0, 1, 1) with gains 4, 5, 3 (see counterfactual.test.cpp); J(base) = 10.
    // Swarm: Σ Δ = 12; J(parallel) − J(base) = 13 − 10 = 3; G^CF(N) = 12 − 3 = 9.
    const wd::CompositionGap swarm = wd::composition_gap(toy, set);
    CHECK(swarm.sum_of_gains == 12.0);
    CHECK(swarm.joint_gain == 3.0);
    CHECK(swarm.joint_score == 13.0);
    CHECK(swarm.gap == 9.0);
    CHECK(swarm.agents == 3);
    REQUIRE(swarm.relative());
    CHECK(*swarm.relative() == doctest::Approx(0.9));

    // Every agent improves alone, so all three are active and the active-set gap is the swarm's.
    CHECK(wd::active_agents(set) == std::vector<AgentId>{AgentId{0}, AgentId{1}, AgentId{2}});
    const auto active = wd::active_agents(set);
    CHECK(wd::composition_gap(toy, set, active).gap == 9.0);

    // Pairs, each against J(base) = 10:
    //   {0,1}: 4 + 5 − [J(0,1,b) − 10] = 9 − [10 + 4 + 5 − 3 − 10] = 9 − 6 = 3
    //   {0,2}: 4 + 3 − [J(0,b,1) − 10] = 7 − [10 + 4 + 3 − 2 − 10] = 7 − 5 = 2
    //   {1,2}: 5 + 3 − [J(b,1,1) − 10] = 8 − [10 + 5 + 3 − 4 − 10] = 8 − 4 = 4
    const std::vector<wd::PairGap> pairs = wd::pair_gaps(toy, toy, set);
    REQUIRE(pairs.size() == 3);
    CHECK(pairs[0].first == AgentId{0});
    CHECK(pairs[0].second == AgentId{1});
    CHECK(pairs[0].value.gap == 3.0);
    CHECK(pairs[1].second == AgentId{2});
    CHECK(pairs[1].value.gap == 2.0);
    CHECK(pairs[2].first == AgentId{1});
    CHECK(pairs[2].value.gap == 4.0);
    // Relative to |J(base)| = 10: 0.3, 0.2, 0.4 — mean 0.3, median 0.3, all positive.
    const std::vector<double> relative = wd::relative_gaps(pairs);
    const wd::GapSummary summary = wd::summarise_gaps(relative);
    CHECK(summary.count == 3);
    CHECK(summary.share_positive == 1.0);
    CHECK(summary.mean == doctest::Approx(0.3));
    CHECK(summary.median == doctest::Approx(0.3));
}

TEST_CASE("active-pair rules and scopes") {
    // Agent 0 improves (gain 2), agent 1's best move loses 1, agent 2 holds its base candidate
    // already and its best is that same candidate (gain 0), agent 3 has nothing feasible.
    const TableInstance instance({1, 1, 2, 0}, [](const State& s) {
        double total = 0.0;
        total += s[0] == 0 ? 2.0 : 0.0;
        total += s[1] == 0 ? -1.0 : 0.0;
        total += s[2] == 1 ? -1.0 : 0.0;
        return total;
    });
    JointPlan base(4);
    base.assign(AgentId{2}, CandidateIndex{0});
    const wd::CounterfactualSet set = wd::counterfactual_best(instance, instance, base);
    CHECK(wd::active_agents(set) == std::vector<AgentId>{AgentId{0}});
    CHECK(wd::active_agents(set, {wd::ActiveRule::moving, 0.0}) ==
          std::vector<AgentId>{AgentId{0}, AgentId{1}});
    CHECK(wd::active_agents(set, {wd::ActiveRule::any, 0.0}) ==
          std::vector<AgentId>{AgentId{0}, AgentId{1}, AgentId{2}});
    CHECK(wd::active_agents(set, {wd::ActiveRule::improving, 2.0}).empty());
    CHECK(wd::pair_gaps(instance, instance, set).empty());
    CHECK(wd::pair_gaps(instance, instance, set, {{wd::ActiveRule::any, 0.0}}).size() == 3);

    // Only neighbours: connect 0-2 only.
    TableInstance linked = instance;
    linked.connect(0, 2);
    const auto neighbour_pairs = wd::pair_gaps(
        linked, linked, set, {{wd::ActiveRule::any, 0.0}, wd::PairScope::a2a_neighbours});
    REQUIRE(neighbour_pairs.size() == 1);
    CHECK(neighbour_pairs[0].first == AgentId{0});
    CHECK(neighbour_pairs[0].second == AgentId{2});
    // An empty subset has gap 0 and J(base) = 0 leaves the relative gap undefined.
    const wd::CompositionGap none = wd::composition_gap(instance, set, std::span<const AgentId>{});
    CHECK(none.gap == 0.0);
    CHECK(none.agents == 0);
    CHECK_FALSE(none.relative());
}

TEST_CASE("G^CF agrees with brute force on random tables") {
    for (std::uint64_t seed = 0; seed < 300; ++seed) {
        CAPTURE(seed);
        const TableInstance instance = diag_test::random_instance(seed);
        const std::size_t n = instance.agent_count();
        const JointPlan base(n);
        const wd::CounterfactualSet set = wd::counterfactual_best(instance, instance, base);
        const State base_state(n, -1);
        const double j_base = instance.j(base_state);
        // Brute force τ^CF per agent.
        std::vector<int> best(n, -1);
        std::vector<double> best_gain(n, 0.0);
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t k = 0; k < instance.candidate_count(i); ++k) {
                State s = base_state;
                s[i] = static_cast<int>(k);
                const double gain = instance.j(s) - j_base;
                if (best[i] < 0 || gain > best_gain[i]) {
                    best[i] = static_cast<int>(k);
                    best_gain[i] = gain;
                }
            }
        }
        const auto gap_of = [&](const std::vector<std::size_t>& members) {
            State s = base_state;
            double sum = 0.0;
            for (const std::size_t i : members) {
                if (best[i] >= 0) {
                    s[i] = best[i];
                    sum += best_gain[i];
                }
            }
            return sum - (instance.j(s) - j_base);
        };
        std::vector<std::size_t> everyone(n);
        for (std::size_t i = 0; i < n; ++i) {
            everyone[i] = i;
        }
        CHECK(wd::composition_gap(instance, set).gap == gap_of(everyone));
        std::vector<std::size_t> active;
        for (std::size_t i = 0; i < n; ++i) {
            if (best[i] >= 0 && best_gain[i] > 0.0) {
                active.push_back(i);
            }
        }
        const auto active_ids = wd::active_agents(set);
        REQUIRE(active_ids.size() == active.size());
        CHECK(wd::composition_gap(instance, set, active_ids).gap == gap_of(active));
        const auto pairs = wd::pair_gaps(instance, instance, set);
        REQUIRE(pairs.size() == active.size() * (active.size() - (active.empty() ? 0 : 1)) / 2);
        std::size_t p = 0;
        for (std::size_t a = 0; a < active.size(); ++a) {
            for (std::size_t b = a + 1; b < active.size(); ++b, ++p) {
                CHECK(pairs[p].first.index() == active[a]);
                CHECK(pairs[p].second.index() == active[b]);
                CHECK(pairs[p].value.gap == gap_of({active[a], active[b]}));
            }
        }
    }
}

TEST_CASE("summary statistics and histogram") {
    const std::vector<double> values = {-1.0, 0.0, 0.5, 2.0, 3.5};
    const wd::GapSummary summary = wd::summarise_gaps(values, {4, std::nullopt, std::nullopt});
    CHECK(summary.count == 5);
    CHECK(summary.positive == 3);
    CHECK(summary.share_positive == doctest::Approx(0.6));
    CHECK(summary.mean == doctest::Approx(1.0));
    CHECK(summary.median == 0.5);
    CHECK(summary.min == -1.0);
    CHECK(summary.max == 3.5);
    // Bins of width 1.125 over [−1, 3.5]: [−1, 0.125) holds −1 and 0; [0.125, 1.25) holds 0.5;
    // [1.25, 2.375) holds 2; [2.375, 3.5] holds 3.5 (the upper edge belongs to the last bin).
    REQUIRE(summary.histogram.size() == 4);
    CHECK(summary.histogram[0].count == 2);
    CHECK(summary.histogram[1].count == 1);
    CHECK(summary.histogram[2].count == 1);
    CHECK(summary.histogram[3].count == 1);
    CHECK(summary.histogram[3].upper == 3.5);

    // Even count: median is the mean of the middle two; explicit edges count outliers.
    const std::vector<double> even = {4.0, 1.0, 3.0, 2.0};
    const wd::GapSummary clipped = wd::summarise_gaps(even, {2, 1.5, 3.5});
    CHECK(clipped.median == 2.5);
    CHECK(clipped.below == 1);
    CHECK(clipped.above == 1);
    CHECK(clipped.histogram[0].count + clipped.histogram[1].count == 2);

    // Degenerate and empty samples, and bad specifications.
    const std::vector<double> same = {0.25, 0.25};
    const wd::GapSummary flat = wd::summarise_gaps(same);
    REQUIRE(flat.histogram.size() == 1);
    CHECK(flat.histogram[0].count == 2);
    const wd::GapSummary empty = wd::summarise_gaps(std::span<const double>{});
    CHECK(empty.count == 0);
    CHECK(std::isnan(empty.mean));
    CHECK(empty.histogram.empty());
    CHECK_THROWS_AS((void)wd::summarise_gaps(values, {0, std::nullopt, std::nullopt}),
                    wonder::Error);
    CHECK_THROWS_AS((void)wd::summarise_gaps(values, {3, 2.0, 1.0}), wonder::Error);
    const std::vector<double> with_nan = {1.0, std::nan("")};
    CHECK_THROWS_AS((void)wd::summarise_gaps(with_nan), wonder::Error);
}
