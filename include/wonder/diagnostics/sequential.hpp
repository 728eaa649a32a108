//! @file sequential.hpp
//! @brief The ideal sequential plan Seq_r of `sec:empirical_analysis`, its advantage
//! D_r = J(Seq_r) − J(Parallel) (`thm:ideal`), the round-wise gap G_r and recovery fraction η_r,
//! and per-round checks of `ass:pos_gap`, `ass:round_gain` and Theorem 1. Also a mean and 95 %
//! confidence interval of D_r over many instances (`fig:residual_curve`, right).
//!
//! Which checks are identities: with η_r measured as (J(Seq_{r+1}) − J(Seq_r)) / G_r, the
//! recursion D_{r+1} ≥ D_r + η_r G_r holds with equality by construction, so checking it with
//! the raw η would prove nothing. The recursion is therefore checked with η clamped to [0, 1]
//! (the closure of Assumption 2's (0, 1]); it is then an empirical statement, equivalent to
//! "not (G_r > 0 and the round lost score) and not (G_r < 0 and it lost more than |G_r|)".
//! Assumption 1 (G_r ≥ 0), Assumption 2 (0 < η_r ≤ 1) and the monotone conclusion
//! (G_r ≥ 0 ⇒ D_{r+1} ≥ D_r) are empirical. Given both assumptions, the conclusion follows by
//! arithmetic, which the tests confirm round by round.
#ifndef WONDER_DIAGNOSTICS_SEQUENTIAL_HPP
#define WONDER_DIAGNOSTICS_SEQUENTIAL_HPP

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include <wonder/concepts/environment.hpp>
#include <wonder/concepts/plan_evaluator.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/diagnostics/composition_gap.hpp>
#include <wonder/diagnostics/counterfactual.hpp>
#include <wonder/error.hpp>

namespace wonder::diagnostics {

//! Options of the sequential diagnostic.
struct SequentialOptions {
    std::size_t rounds = 5;  ///< how many commits to make: Seq_0 .. Seq_rounds (the paper: 5)
    //! Absolute slack for the floating-point comparisons of the checks, and the |G_r| under
    //! which G_r counts as zero (η_r is then undefined).
    double tolerance = 1e-9;
};

//! The ideal sequential commit of one round: τ^CF of the remaining agent with the largest
//! Δ^CF(τ_i^CF; base ⊕ committed), ties to the lower agent id.
[[nodiscard]] inline std::optional<CounterfactualChoice> ideal_commit(
    const CounterfactualSet& set) {
    std::optional<CounterfactualChoice> best;
    for (const auto& choice : set.best) {
        // Agents come in increasing id, so strict > keeps the lower id on ties.
        if (choice && (!best || choice->gain > best->gain)) {
            best = choice;
        }
    }
    return best;
}

//! One round r of the sequential construction: from Seq_r to Seq_{r+1}.
struct SequentialRound {
    std::size_t round = 0;  ///< r, from 0
    //! The commit made in round r (joins the committed context of Seq_{r+1}); nullopt when no
    //! remaining agent has a candidate, in which case Seq_{r+1} = Seq_r.
    std::optional<CounterfactualChoice> commit;
    std::size_t remaining = 0;  ///< |N^CF_r|: uncommitted agents with a τ^CF in this round
    double gap = 0.0;           ///< G_r = G^CF(N^CF_r; base ⊕ C_r)
    double gain = 0.0;          ///< J(Seq_{r+1}) − J(Seq_r) = D_{r+1} − D_r
    std::optional<double> eta;  ///< η_r = gain / G_r; nullopt when |G_r| ≤ tolerance
    //! `ass:pos_gap`: G_r ≥ −tolerance.
    bool assumption1 = false;
    //! `ass:round_gain`: 0 < η_r ≤ 1, the upper end as |gain| ≤ |G_r| + tolerance. When η_r is
    //! undefined, the inequality J(Seq_{r+1}) − J(Seq_r) ≥ η G_r = 0 is what is left: gain ≥
    //! −tolerance.
    bool assumption2 = false;
    //! `thm:ideal` recursion with η clamped to [0, 1]: D_{r+1} ≥ D_r + clamp(η_r) G_r − tolerance
    //! (gain ≥ −tolerance when η_r is undefined). Empirical, see the file comment.
    bool recursion = false;
    //! `thm:ideal` conclusion: G_r ≥ −tolerance ⇒ D_{r+1} ≥ D_r − tolerance (vacuous if G_r < 0).
    bool conclusion = false;
    //! The strict half: G_r > tolerance ⇒ D_{r+1} > D_r.
    bool strict_conclusion = false;
};

//! Seq_0 .. Seq_R of one instance with every round's quantities.
struct SequentialTrace {
    double base_score = 0.0;              ///< J(base)
    double parallel_score = 0.0;          ///< J(Parallel) = J(Seq_0)
    std::vector<JointPlan> plans;         ///< Seq_r, r = 0..R
    std::vector<double> scores;           ///< J(Seq_r), r = 0..R
    std::vector<double> advantage;        ///< D_r = J(Seq_r) − J(Parallel), r = 0..R (D_0 = 0)
    std::vector<SequentialRound> rounds;  ///< r = 0..R−1
    //! The committed context after the last round, in commit order.
    std::vector<CounterfactualChoice> commits;
};

//! Clamps a measured η into [0, 1], the closure of Assumption 2's (0, 1].
[[nodiscard]] constexpr double clamp_eta(double eta) noexcept {
    return std::clamp(eta, 0.0, 1.0);
}

//! The ideal sequential plan of `sec:empirical_analysis` from `base`: in round r every
//! uncommitted agent recomputes τ_i^CF under base ⊕ C_r; Seq_r = base ⊕ C_r ⊕ (τ_i^CF)_{i
//! uncommitted}, so Seq_0 is the parallel plan; the agent with the largest gain commits its τ^CF
//! (ties to the lower id). Costs about (R + 1)(Σ_i |feasible set| + 2) plan evaluations.
template <Environment E, PlanEvaluator V>
[[nodiscard]] SequentialTrace sequential_plan(const E& env,
                                              V& evaluator,
                                              const JointPlan& base,
                                              const SequentialOptions& options = {}) {
    if (!(options.tolerance >= 0.0)) {
        wonder::detail::fail(ErrorCode::invalid_argument,
                             "sequential_plan: tolerance must be >= 0 (got ", options.tolerance,
                             ")");
    }
    const double tol = options.tolerance;
    const std::size_t n = env.agent_count();
    SequentialTrace trace;
    JointPlan context = base;  // base ⊕ C_r
    std::vector<bool> committed(n, false);

    // One counterfactual pass per state: it gives Seq_r, G_r and round r's commit at once.
    const auto pass = [&] {
        std::vector<AgentId> remaining;
        for (std::size_t i = 0; i < n; ++i) {
            if (!committed[i]) {
                remaining.push_back(agent_at(i));
            }
        }
        return counterfactual_best(env, evaluator, context, remaining);
    };

    CounterfactualSet set = pass();
    trace.base_score = set.base_score;
    std::vector<CompositionGap> gaps;
    std::vector<std::optional<CounterfactualChoice>> commits;
    for (std::size_t r = 0;; ++r) {
        const CompositionGap gap = composition_gap(evaluator, set);
        trace.plans.push_back(parallel_plan(set));
        trace.scores.push_back(gap.joint_score);
        gaps.push_back(gap);
        if (r == options.rounds) {
            break;
        }
        const auto commit = ideal_commit(set);
        commits.push_back(commit);
        if (commit) {
            context.assign(commit->agent, commit->candidate);
            committed[commit->agent.index()] = true;
            trace.commits.push_back(*commit);
            set = pass();
        }
    }
    trace.parallel_score = trace.scores.front();
    for (const double score : trace.scores) {
        trace.advantage.push_back(score - trace.parallel_score);
    }
    for (std::size_t r = 0; r < options.rounds; ++r) {
        SequentialRound round;
        round.round = r;
        round.commit = commits[r];
        round.remaining = gaps[r].agents;
        round.gap = gaps[r].gap;
        round.gain = trace.scores[r + 1] - trace.scores[r];
        const double g = round.gap;
        const bool gap_zero = std::abs(g) <= tol;
        if (!gap_zero) {
            round.eta = round.gain / g;
        }
        round.assumption1 = g >= -tol;
        if (round.eta) {
            // η ≤ 1 is |gain| ≤ |G_r| (same sign); the slack is taken on that score scale.
            round.assumption2 = *round.eta > 0.0 && std::abs(round.gain) <= std::abs(g) + tol;
            const double bound = trace.advantage[r] + clamp_eta(*round.eta) * g;
            round.recursion = trace.advantage[r + 1] >= bound - tol;
        } else {
            round.assumption2 = round.gain >= -tol;
            round.recursion = round.gain >= -tol;
        }
        round.conclusion = g < -tol || round.gain >= -tol;
        round.strict_conclusion = g <= tol || round.gain > 0.0;
        trace.rounds.push_back(round);
    }
    return trace;
}

//! A sample mean with its two-sided 95 % confidence interval.
struct MeanInterval {
    std::size_t count = 0;
    double mean = 0.0;
    double stddev = 0.0;  ///< sample standard deviation (n − 1); 0 for n = 1
    //! Half-width t·s/√n; +infinity for n = 1, where a sample says nothing about its spread.
    double half_width = 0.0;
    [[nodiscard]] double lower() const noexcept { return mean - half_width; }
    [[nodiscard]] double upper() const noexcept { return mean + half_width; }
};

//! Two-sided 95 % critical value: Student's t with n − 1 degrees of freedom for n < 30, the
//! normal 1.959964 for n ≥ 30 (at n = 30, t_{29} = 2.045 would widen the interval by 4 %; the
//! switch is the conventional large-sample rule and is documented in docs/diagnostics.md).
[[nodiscard]] inline double critical_value_95(std::size_t n) {
    // t_{0.975, df} for df = 1..28.
    static constexpr std::array<double, 28> t = {
        12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624,
        2.306004,  2.262157, 2.228139, 2.200985, 2.178813, 2.160369, 2.144787,
        2.131450,  2.119905, 2.109816, 2.100922, 2.093024, 2.085963, 2.079614,
        2.073873,  2.068658, 2.063899, 2.059539, 2.055529, 2.051831, 2.048407};
    if (n < 2) {
        wonder::detail::fail(ErrorCode::invalid_argument,
                             "critical_value_95: needs at least 2 values (got ", n, ")");
    }
    if (n >= 30) {
        return 1.959964;
    }
    return t[n - 2];
}

//! Mean and 95 % confidence interval of `values` (see critical_value_95). Throws wonder::Error
//! on an empty sample or a NaN.
[[nodiscard]] inline MeanInterval mean_ci95(std::span<const double> values) {
    if (values.empty()) {
        wonder::detail::fail(ErrorCode::invalid_argument, "mean_ci95: empty sample");
    }
    MeanInterval out;
    out.count = values.size();
    double total = 0.0;
    for (const double v : values) {
        if (std::isnan(v)) {
            wonder::detail::fail(ErrorCode::invalid_input, "mean_ci95: NaN in the sample");
        }
        total += v;
    }
    const auto n = static_cast<double>(values.size());
    out.mean = total / n;
    if (values.size() == 1) {
        out.half_width = std::numeric_limits<double>::infinity();
        return out;
    }
    double squares = 0.0;
    for (const double v : values) {
        squares += (v - out.mean) * (v - out.mean);
    }
    out.stddev = std::sqrt(squares / (n - 1.0));
    out.half_width = critical_value_95(values.size()) * out.stddev / std::sqrt(n);
    return out;
}

//! Collects D_r over many instances (scenes, seeds) for `fig:residual_curve` (right).
class AdvantageAggregator {
public:
    //! Adds one instance's D_0 .. D_R. Traces may differ in R; round r averages those that reach
    //! it.
    void add(const SequentialTrace& trace) {
        if (trace.advantage.size() > by_round_.size()) {
            by_round_.resize(trace.advantage.size());
        }
        for (std::size_t r = 0; r < trace.advantage.size(); ++r) {
            by_round_[r].push_back(trace.advantage[r]);
        }
    }

    //! Number of instances that reached round r.
    [[nodiscard]] std::size_t count(std::size_t r) const noexcept {
        return r < by_round_.size() ? by_round_[r].size() : 0;
    }
    //! Rounds seen: 1 + the largest R added (0 before any add).
    [[nodiscard]] std::size_t round_count() const noexcept { return by_round_.size(); }

    //! Mean and 95 % CI of D_r over the instances; throws if none reached r.
    [[nodiscard]] MeanInterval interval(std::size_t r) const {
        if (count(r) == 0) {
            wonder::detail::fail(ErrorCode::invalid_argument, "AdvantageAggregator: no instance ",
                                 "reached round ", r);
        }
        return mean_ci95(by_round_[r]);
    }

    //! interval(r) for r = 0 .. round_count() − 1.
    [[nodiscard]] std::vector<MeanInterval> intervals() const {
        std::vector<MeanInterval> out;
        for (std::size_t r = 0; r < by_round_.size(); ++r) {
            out.push_back(interval(r));
        }
        return out;
    }

    //! The raw D_r values of every instance that reached round r.
    [[nodiscard]] std::span<const double> values(std::size_t r) const noexcept {
        if (r >= by_round_.size()) {
            return {};
        }
        return by_round_[r];
    }

private:
    std::vector<std::vector<double>> by_round_;
};

}  // namespace wonder::diagnostics

#endif  // WONDER_DIAGNOSTICS_SEQUENTIAL_HPP
