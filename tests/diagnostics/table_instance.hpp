// Test helper for the diagnostics tests: an Environment + PlanEvaluator whose balanced score J
// is an explicit table over every joint state, so the tests can compute every quantity again
// by brute force, independently of the library.
#ifndef WONDER_TESTS_DIAGNOSTICS_TABLE_INSTANCE_HPP
#define WONDER_TESTS_DIAGNOSTICS_TABLE_INSTANCE_HPP

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <utility>
#include <vector>

#include <wonder/concepts/environment.hpp>
#include <wonder/concepts/plan_evaluator.hpp>
#include <wonder/concepts/world_model.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/core/rng.hpp>

namespace diag_test {

using wonder::AgentId;
using wonder::CandidateIndex;
using wonder::JointPlan;

//! A joint state: per agent -1 (base plan) or a candidate index.
using State = std::vector<int>;

class TableInstance {
public:
    using Trajectory = std::uint16_t;

    //! `score(state)` gives J for every joint state; it is tabulated once.
    TableInstance(std::vector<std::size_t> candidate_counts,
                  const std::function<double(const State&)>& score)
        : counts_(std::move(candidate_counts)) {
        std::size_t states = 1;
        for (const std::size_t k : counts_) {
            states *= k + 1;
        }
        table_.resize(states);
        State state(counts_.size(), -1);
        for (std::size_t code = 0; code < states; ++code) {
            std::size_t rest = code;
            for (std::size_t i = 0; i < counts_.size(); ++i) {
                state[i] = static_cast<int>(rest % (counts_[i] + 1)) - 1;
                rest /= counts_[i] + 1;
            }
            table_[code] = score(state);
        }
        candidates_.resize(counts_.size());
        for (std::size_t i = 0; i < counts_.size(); ++i) {
            for (std::size_t k = 0; k < counts_[i]; ++k) {
                candidates_[i].push_back(static_cast<Trajectory>(k));
            }
        }
        neighbours_.resize(counts_.size());
    }

    void connect(std::size_t a, std::size_t b) {
        neighbours_[a].push_back(wonder::agent_at(b));
        neighbours_[b].push_back(wonder::agent_at(a));
    }

    [[nodiscard]] std::size_t agent_count() const { return counts_.size(); }
    [[nodiscard]] const std::vector<Trajectory>& candidates(AgentId agent) const {
        return candidates_[agent.index()];
    }
    [[nodiscard]] const std::vector<AgentId>& neighbours(AgentId agent) const {
        return neighbours_[agent.index()];
    }

    //! J of a joint state, straight from the table.
    [[nodiscard]] double j(const State& state) const {
        std::size_t code = 0;
        std::size_t stride = 1;
        for (std::size_t i = 0; i < counts_.size(); ++i) {
            code += static_cast<std::size_t>(state[i] + 1) * stride;
            stride *= counts_[i] + 1;
        }
        return table_[code];
    }

    [[nodiscard]] static State state_of(const JointPlan& plan) {
        State state(plan.agent_count(), -1);
        for (std::size_t i = 0; i < plan.agent_count(); ++i) {
            if (const auto c = plan.choice(wonder::agent_at(i))) {
                state[i] = static_cast<int>(c->value());
            }
        }
        return state;
    }

    [[nodiscard]] wonder::PlanValue evaluate(const JointPlan& plan) const {
        ++evaluations;
        return wonder::PlanValue{j(state_of(plan)), 1.0, {j(state_of(plan))}};
    }

    [[nodiscard]] std::size_t candidate_count(std::size_t agent) const { return counts_[agent]; }

    mutable std::size_t evaluations = 0;

private:
    std::vector<std::size_t> counts_;
    std::vector<double> table_;
    std::vector<std::vector<Trajectory>> candidates_;
    std::vector<std::vector<AgentId>> neighbours_;
};

//! The 3-agent toy the tests work out by hand. Every agent has candidates 0 and 1; with s_i the
//! state of agent i (b = base), J = 10 + Σ u_i(s_i) + Σ_{i<j} w_ij(s_i, s_j), where
//!   u_0(0) = 4, u_0(1) = 3;  u_1(0) = 2, u_1(1) = 5;  u_2(0) = 1, u_2(1) = 3;  u_i(b) = 0;
//!   w_01(0,1) = −3, w_01(1,1) = −1;  w_02(0,1) = −2, w_02(1,0) = −1;  w_12(1,1) = −4;
//! and every other w is 0 (in particular every w involving a base state).
inline TableInstance hand_toy() {
    return TableInstance({2, 2, 2}, [](const State& s) {
        const double u[3][2] = {{4, 3}, {2, 5}, {1, 3}};
        double total = 10.0;
        for (std::size_t i = 0; i < 3; ++i) {
            if (s[i] >= 0) {
                total += u[i][s[i]];
            }
        }
        const auto is = [&](std::size_t i, int value) {
            return s[i] == value;
        };
        total += (is(0, 0) && is(1, 1)) ? -3.0 : 0.0;
        total += (is(0, 1) && is(1, 1)) ? -1.0 : 0.0;
        total += (is(0, 0) && is(2, 1)) ? -2.0 : 0.0;
        total += (is(0, 1) && is(2, 0)) ? -1.0 : 0.0;
        total += (is(1, 1) && is(2, 1)) ? -4.0 : 0.0;
        return total;
    });
}

//! A seeded random instance: 1..max_agents agents with 0..max_candidates candidates each, J an
//! integer-valued table (additive part plus random interactions of both signs), so every sum
//! the diagnostics form is exact in double.
inline TableInstance random_instance(std::uint64_t seed,
                                     std::size_t max_agents = 5,
                                     std::size_t max_candidates = 3) {
    wonder::Rng rng(seed);
    const std::size_t n = 1 + rng.below(max_agents);
    std::vector<std::size_t> counts(n);
    for (auto& k : counts) {
        // Mostly non-empty feasible sets, sometimes empty (an edge case the diagnostics handle).
        k = rng.below(8) == 0 ? 0 : 1 + rng.below(max_candidates);
    }
    std::vector<std::vector<double>> unary(n);
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t k = 0; k < counts[i]; ++k) {
            unary[i].push_back(static_cast<double>(rng.below(21)) - 8.0);
        }
    }
    const std::uint64_t table_seed = wonder::derive_seed(seed, 7);
    const double offset = static_cast<double>(rng.below(41)) - 20.0;
    TableInstance instance(counts, [&](const State& s) {
        double total = offset;
        std::size_t code = 0;
        for (std::size_t i = 0; i < n; ++i) {
            if (s[i] >= 0) {
                total += unary[i][s[i]];
            }
            code = code * 5 + static_cast<std::size_t>(s[i] + 1);
        }
        // Interaction: a hash of the whole state, so every joint move may interact.
        wonder::Rng interaction(wonder::derive_seed(table_seed, code));
        total += static_cast<double>(interaction.below(9)) - 4.0;
        return total;
    });
    for (std::size_t a = 0; a < n; ++a) {
        for (std::size_t b = a + 1; b < n; ++b) {
            if (rng.below(2) == 0) {
                instance.connect(a, b);
            }
        }
    }
    return instance;
}

//! A WorldModel over a TableInstance: score = J(base ⊕ context ⊕ (i, k)) − J(base ⊕ context),
//! optionally distorted by `noise` (a seeded integer perturbation per candidate) to make misses.
class TableModel {
public:
    TableModel(const TableInstance& instance,
               JointPlan base,
               double noise = 0.0,
               std::uint64_t seed = 0)
        : instance_(&instance), base_(std::move(base)), noise_(noise), seed_(seed) {}

    [[nodiscard]] std::size_t latent_dim() const { return 1; }

    void score(const wonder::AgentView<TableInstance>& view,
               std::span<const wonder::Commit<TableInstance::Trajectory>> context,
               wonder::CandidateScores& out) const {
        JointPlan plan = base_;
        for (const auto& commit : context) {
            plan.assign(commit.agent, commit.candidate);
        }
        const double before = instance_->j(TableInstance::state_of(plan));
        for (std::size_t k = 0; k < view.candidates.size(); ++k) {
            const CandidateIndex candidate{static_cast<CandidateIndex::rep_type>(k)};
            double gain =
                instance_->j(TableInstance::state_of(plan.with(view.agent, candidate))) - before;
            if (noise_ != 0.0) {
                wonder::Rng rng(wonder::derive_seed(seed_, view.agent.value(), k, context.size()));
                gain += noise_ * (static_cast<double>(rng.below(21)) - 10.0);
            }
            out.score(k) = static_cast<float>(gain);
            out.latent(k)[0] = static_cast<float>(gain);
        }
    }

private:
    const TableInstance* instance_;
    JointPlan base_;
    double noise_;
    std::uint64_t seed_;
};

static_assert(wonder::Environment<TableInstance>);
static_assert(wonder::PlanEvaluator<const TableInstance>);
static_assert(wonder::WorldModel<TableModel, TableInstance>);

}  // namespace diag_test

#endif  // WONDER_TESTS_DIAGNOSTICS_TABLE_INSTANCE_HPP
