//! @file composition_gap.hpp
//! @brief The counterfactual composition gap G^CF(S; base) of `eq:CompositionGap`, for any agent
//! subset (the whole swarm, the active set) and for every active pair, with the summary
//! statistics of `fig:residual_curve` (share positive, mean, median, histogram).
#ifndef WONDER_DIAGNOSTICS_COMPOSITION_GAP_HPP
#define WONDER_DIAGNOSTICS_COMPOSITION_GAP_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <ranges>
#include <span>
#include <vector>

#include <wonder/concepts/environment.hpp>
#include <wonder/concepts/plan_evaluator.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/diagnostics/counterfactual.hpp>
#include <wonder/error.hpp>

namespace wonder::diagnostics {

//! Which agents are *active*, i.e. take part in the pairwise gaps of `fig:residual_curve`.
//! The paper does not define the term; `improving` is our default because an agent whose best
//! counterfactual does not improve J would not move in a STACCA-style parallel step either.
enum class ActiveRule {
    improving,  ///< Δ^CF(τ_i^CF; base) > threshold: the agent's best move alone strictly improves J
    moving,     ///< τ_i^CF differs from the agent's entry in the base plan (no entry counts as
                ///< different)
    any,        ///< every agent with a non-empty feasible set
};

//! How active agents are selected.
struct ActiveOptions {
    ActiveRule rule = ActiveRule::improving;
    double threshold = 0.0;  ///< for ActiveRule::improving: gains must exceed this
};

//! The active agents of `set` under `options`, in increasing id.
[[nodiscard]] inline std::vector<AgentId> active_agents(const CounterfactualSet& set,
                                                        const ActiveOptions& options = {}) {
    std::vector<AgentId> out;
    for (const auto& choice : set.best) {
        if (!choice) {
            continue;
        }
        bool active = false;
        switch (options.rule) {
            case ActiveRule::improving:
                active = choice->gain > options.threshold;
                break;
            case ActiveRule::moving:
                active = set.base.choice(choice->agent) != std::optional{choice->candidate};
                break;
            case ActiveRule::any:
                active = true;
                break;
        }
        if (active) {
            out.push_back(choice->agent);
        }
    }
    return out;
}

//! G^CF(S; base) and its two terms (`eq:CompositionGap`).
struct CompositionGap {
    double sum_of_gains = 0.0;  ///< Σ_{i∈S} Δ^CF(τ_i^CF; base)
    double joint_gain = 0.0;    ///< J(base ⊕ ((i, τ_i^CF))_{i∈S}) − J(base)
    double gap = 0.0;           ///< sum_of_gains − joint_gain
    double base_score = 0.0;    ///< J(base)
    double joint_score = 0.0;  ///< J(base ⊕ ((i, τ_i^CF))_{i∈S}), evaluated (J(base) if S is empty)
    std::size_t agents = 0;  ///< members of S that have a τ^CF (the others add nothing)

    //! G^CF / |J(base)|, the scale of the paper's "mean gap 1.00 %"; nullopt when J(base) = 0.
    [[nodiscard]] std::optional<double> relative() const noexcept {
        if (base_score == 0.0) {
            return std::nullopt;
        }
        return gap / std::abs(base_score);
    }
};

//! G^CF(S; base) for S = `subset` over the counterfactuals of `set` (which must have been
//! computed for S's members). Costs one plan evaluation. An empty S has gap 0.
template <PlanEvaluator V>
[[nodiscard]] CompositionGap composition_gap(V& evaluator,
                                             const CounterfactualSet& set,
                                             std::span<const AgentId> subset) {
    CompositionGap result;
    result.base_score = set.base_score;
    result.joint_score = set.base_score;
    for (const AgentId agent : subset) {
        if (agent.index() >= set.best.size()) {
            wonder::detail::fail(ErrorCode::invalid_argument, "composition_gap: agent ", agent,
                                 " is outside the swarm of ", set.best.size());
        }
        if (const auto& choice = set.best[agent.index()]) {
            result.sum_of_gains += choice->gain;
            ++result.agents;
        }
    }
    if (result.agents > 0) {
        result.joint_score = balanced_score(evaluator, parallel_plan(set, subset));
        result.joint_gain = result.joint_score - set.base_score;
    }
    result.gap = result.sum_of_gains - result.joint_gain;
    return result;
}

//! G^CF(N; base) over every agent that has a τ^CF: the whole-swarm gap.
template <PlanEvaluator V>
[[nodiscard]] CompositionGap composition_gap(V& evaluator, const CounterfactualSet& set) {
    const std::vector<AgentId> agents = set.agents_with_choice();
    return composition_gap(evaluator, set, agents);
}

//! Which pairs of active agents get a pairwise gap.
enum class PairScope {
    all_pairs,       ///< every unordered pair of active agents
    a2a_neighbours,  ///< only pairs that are one-hop A2A neighbours in the Environment
};

//! Which pairs `pair_gaps` measures (`fig:residual_curve`, left): active rule and scope.
struct PairGapOptions {
    ActiveOptions active;
    PairScope scope = PairScope::all_pairs;
};

//! G^CF({i, j}; base) for one pair i < j.
struct PairGap {
    AgentId first;
    AgentId second;
    CompositionGap value;
};

//! G^CF({i, j}; base) for every active pair (`fig:residual_curve`, left): i < j, both active
//! under `options.active`, and within `options.scope`. Costs one evaluation per pair; pairs are
//! listed by (i, j) ascending.
template <Environment E, PlanEvaluator V>
[[nodiscard]] std::vector<PairGap> pair_gaps(const E& env,
                                             V& evaluator,
                                             const CounterfactualSet& set,
                                             const PairGapOptions& options = {}) {
    if (set.best.size() != env.agent_count()) {
        wonder::detail::fail(ErrorCode::invalid_argument, "pair_gaps: the counterfactual set has ",
                             set.best.size(), " agents but the environment has ",
                             env.agent_count());
    }
    const std::vector<AgentId> active = active_agents(set, options.active);
    std::vector<PairGap> out;
    for (std::size_t a = 0; a < active.size(); ++a) {
        for (std::size_t b = a + 1; b < active.size(); ++b) {
            if (options.scope == PairScope::a2a_neighbours) {
                const auto& neighbours = env.neighbours(active[a]);
                if (std::ranges::find(neighbours, active[b]) == std::ranges::end(neighbours)) {
                    continue;
                }
            }
            const AgentId pair[2] = {active[a], active[b]};
            out.push_back(PairGap{active[a], active[b], composition_gap(evaluator, set, pair)});
        }
    }
    return out;
}

//! The relative gaps G^CF / |J(base)| of `pairs`, skipping pairs whose J(base) is 0.
[[nodiscard]] inline std::vector<double> relative_gaps(std::span<const PairGap> pairs) {
    std::vector<double> out;
    out.reserve(pairs.size());
    for (const PairGap& pair : pairs) {
        if (const auto relative = pair.value.relative()) {
            out.push_back(*relative);
        }
    }
    return out;
}

//! The absolute gaps G^CF of `pairs`.
[[nodiscard]] inline std::vector<double> absolute_gaps(std::span<const PairGap> pairs) {
    std::vector<double> out;
    out.reserve(pairs.size());
    for (const PairGap& pair : pairs) {
        out.push_back(pair.value.gap);
    }
    return out;
}

//! One histogram bin [lower, upper); the last bin also holds values equal to its upper edge.
struct HistogramBin {
    double lower = 0.0;
    double upper = 0.0;
    std::size_t count = 0;
};

//! Histogram layout: `bins` equal-width bins over [lower, upper]; either edge defaults to the
//! sample's minimum or maximum.
struct HistogramSpec {
    std::size_t bins = 20;
    std::optional<double> lower;
    std::optional<double> upper;
};

//! Summary of a sample of gaps, as `fig:residual_curve` reports them (82.1 % positive, mean
//! 1.00 %, median 0.73 % in the paper).
struct GapSummary {
    std::size_t count = 0;
    std::size_t positive = 0;     ///< values > 0
    double share_positive = 0.0;  ///< positive / count (0 for an empty sample)
    double mean = 0.0;            ///< NaN for an empty sample
    double median = 0.0;  ///< middle value, or the mean of the two middle ones; NaN if empty
    double min = 0.0;     ///< NaN for an empty sample
    double max = 0.0;     ///< NaN for an empty sample
    std::vector<HistogramBin> histogram;
    std::size_t below = 0;  ///< values under the histogram's lower edge (explicit edges only)
    std::size_t above = 0;  ///< values over the histogram's upper edge (explicit edges only)
};

//! Share positive, mean, median, extremes and a histogram of `values`. Throws wonder::Error on a
//! NaN value, zero bins, or explicit edges with upper < lower. A sample whose values are all
//! equal gets one bin of width zero holding all of them.
[[nodiscard]] inline GapSummary summarise_gaps(std::span<const double> values,
                                               const HistogramSpec& spec = {}) {
    if (spec.bins == 0) {
        wonder::detail::fail(ErrorCode::invalid_argument, "summarise_gaps: bins must be >= 1");
    }
    GapSummary summary;
    summary.count = values.size();
    const double nan = std::nan("");
    if (values.empty()) {
        summary.mean = summary.median = summary.min = summary.max = nan;
        return summary;
    }
    std::vector<double> sorted(values.begin(), values.end());
    double total = 0.0;
    for (const double v : sorted) {
        if (std::isnan(v)) {
            wonder::detail::fail(ErrorCode::invalid_input, "summarise_gaps: NaN in the sample");
        }
        total += v;
        if (v > 0.0) {
            ++summary.positive;
        }
    }
    std::sort(sorted.begin(), sorted.end());
    const std::size_t n = sorted.size();
    summary.share_positive = static_cast<double>(summary.positive) / static_cast<double>(n);
    summary.mean = total / static_cast<double>(n);
    summary.median = n % 2 == 1 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
    summary.min = sorted.front();
    summary.max = sorted.back();

    const double lower = spec.lower.value_or(summary.min);
    const double upper = spec.upper.value_or(summary.max);
    if (upper < lower) {
        wonder::detail::fail(ErrorCode::invalid_argument, "summarise_gaps: histogram upper edge ",
                             upper, " is below its lower edge ", lower);
    }
    if (upper == lower) {
        HistogramBin bin{lower, upper, 0};
        for (const double v : sorted) {
            if (v < lower) {
                ++summary.below;
            } else if (v > upper) {
                ++summary.above;
            } else {
                ++bin.count;
            }
        }
        summary.histogram.push_back(bin);
        return summary;
    }
    const double width = (upper - lower) / static_cast<double>(spec.bins);
    summary.histogram.resize(spec.bins);
    for (std::size_t b = 0; b < spec.bins; ++b) {
        summary.histogram[b].lower = lower + width * static_cast<double>(b);
        summary.histogram[b].upper =
            b + 1 == spec.bins ? upper : lower + width * static_cast<double>(b + 1);
    }
    for (const double v : sorted) {
        if (v < lower) {
            ++summary.below;
            continue;
        }
        if (v > upper) {
            ++summary.above;
            continue;
        }
        auto bin = static_cast<std::size_t>((v - lower) / width);
        bin = std::min(bin, spec.bins - 1);
        // Rounding in the division can land a value one bin off its edges; settle it by the
        // stored edges so that bins and their counts always agree.
        while (bin > 0 && v < summary.histogram[bin].lower) {
            --bin;
        }
        while (bin + 1 < spec.bins && v >= summary.histogram[bin + 1].lower) {
            ++bin;
        }
        ++summary.histogram[bin].count;
    }
    return summary;
}

}  // namespace wonder::diagnostics

#endif  // WONDER_DIAGNOSTICS_COMPOSITION_GAP_HPP
