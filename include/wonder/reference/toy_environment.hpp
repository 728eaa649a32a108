//! @file toy_environment.hpp
//! @brief A small deterministic Environment + PlanEvaluator whose agents interact, for tests,
//! docs and examples.
//!
//! Agents sit on an integer grid and each may move to one of a few candidate cells. Weighted
//! targets count as covered when some agent is within `coverage_radius` (Chebyshev distance).
//! The balanced score is
//!   J = coverage + pair_bonus · (share of agent pairs within `link_radius` of each other),
//! so agents interact both ways: covering the same target is redundant (submodular, positive
//! composition gap) while moving close together earns the pair bonus (supermodular, negative
//! gap). The A2A graph is given explicitly, independent of positions, so tests can build chains,
//! grids, random and disconnected topologies.
#ifndef WONDER_REFERENCE_TOY_ENVIRONMENT_HPP
#define WONDER_REFERENCE_TOY_ENVIRONMENT_HPP

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <utility>
#include <vector>

#include <wonder/concepts/environment.hpp>
#include <wonder/concepts/plan_evaluator.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>

namespace wonder::reference {

//! A grid cell (x, y).
using ToyCell = std::array<std::int32_t, 2>;

//! A weighted target cell.
struct ToyTarget {
    ToyCell cell{};
    double weight = 1.0;
};

//! Shapes of A2A graph the random generator can build.
enum class ToyTopology { chain, grid, random, disconnected, complete };

//! Everything that defines a toy problem.
struct ToyInstance {
    std::vector<ToyCell> position;                           ///< base position of every agent
    std::vector<std::vector<ToyCell>> candidates;            ///< feasible cells per agent
    std::vector<std::pair<std::size_t, std::size_t>> links;  ///< A2A graph edges
    std::vector<ToyTarget> targets;
    std::int32_t coverage_radius = 1;
    std::int32_t link_radius = 2;
    double pair_bonus = 0.2;

    //! A seeded random instance: `n` agents, up to `candidate_count` candidates each (the
    //! current cell first, so hovering is always feasible), targets scattered over the area.
    [[nodiscard]] static ToyInstance random(std::uint64_t seed,
                                            std::size_t n,
                                            ToyTopology topology,
                                            std::size_t candidate_count) {
        ToyInstance instance;
        Rng rng(derive_seed(seed, 0x70795ULL));
        const auto side = static_cast<std::int32_t>(4 + 2 * n);
        auto coordinate = [&](std::int32_t extent) {
            return static_cast<std::int32_t>(rng.below(static_cast<std::uint64_t>(extent)));
        };
        for (std::size_t i = 0; i < n; ++i) {
            const ToyCell here{coordinate(side), coordinate(side)};
            instance.position.push_back(here);
            std::vector<ToyCell> options{here};
            while (options.size() < candidate_count) {
                const ToyCell next{here[0] + coordinate(7) - 3, here[1] + coordinate(7) - 3};
                bool duplicate = false;
                for (const ToyCell& cell : options) {
                    duplicate = duplicate || cell == next;
                }
                if (!duplicate) {
                    options.push_back(next);
                }
            }
            instance.candidates.push_back(std::move(options));
        }
        const std::size_t target_count = 3 * n + 4;
        for (std::size_t t = 0; t < target_count; ++t) {
            instance.targets.push_back(
                {{coordinate(side), coordinate(side)}, 1.0 + static_cast<double>(rng.below(3))});
        }
        instance.links = random_links(rng, n, topology);
        return instance;
    }

    //! A chain of `n` agents with `candidate_count` candidates each.
    [[nodiscard]] static ToyInstance random_chain(std::size_t n,
                                                  std::size_t candidate_count,
                                                  std::uint64_t seed) {
        return random(seed, n, ToyTopology::chain, candidate_count);
    }

    //! Edges of a seeded graph of the given shape on `n` vertices.
    [[nodiscard]] static std::vector<std::pair<std::size_t, std::size_t>> random_links(
        Rng& rng, std::size_t n, ToyTopology topology) {
        std::vector<std::pair<std::size_t, std::size_t>> edges;
        switch (topology) {
            case ToyTopology::chain:
                for (std::size_t i = 1; i < n; ++i) {
                    edges.emplace_back(i - 1, i);
                }
                break;
            case ToyTopology::grid: {
                std::size_t width = 1;
                while (width * width < n) {
                    ++width;
                }
                for (std::size_t i = 0; i < n; ++i) {
                    if ((i % width) + 1 < width && i + 1 < n) {
                        edges.emplace_back(i, i + 1);
                    }
                    if (i + width < n) {
                        edges.emplace_back(i, i + width);
                    }
                }
                break;
            }
            case ToyTopology::random:
                // A random spanning tree keeps it connected; extra edges make cliques likely.
                for (std::size_t i = 1; i < n; ++i) {
                    edges.emplace_back(rng.below(i), i);
                }
                for (std::size_t i = 0; i < n; ++i) {
                    for (std::size_t j = i + 1; j < n; ++j) {
                        if (rng.uniform() < 3.0 / static_cast<double>(n + 2)) {
                            edges.emplace_back(i, j);
                        }
                    }
                }
                break;
            case ToyTopology::disconnected: {
                // Up to three components (by index third), each a random tree plus chords.
                auto group = [n](std::size_t i) {
                    return i * 3 / std::max<std::size_t>(n, 1);
                };
                for (std::size_t i = 1; i < n; ++i) {
                    std::size_t first = i;
                    while (first > 0 && group(first - 1) == group(i)) {
                        --first;
                    }
                    if (first == i) {
                        continue;
                    }
                    edges.emplace_back(first + rng.below(i - first), i);
                    if (i - first >= 2 && rng.uniform() < 0.4) {
                        edges.emplace_back(first + rng.below(i - first), i);
                    }
                }
                break;
            }
            case ToyTopology::complete:
                for (std::size_t i = 0; i < n; ++i) {
                    for (std::size_t j = i + 1; j < n; ++j) {
                        edges.emplace_back(i, j);
                    }
                }
                break;
        }
        return edges;
    }
};

//! Models Environment, HoverEnvironment and PlanEvaluator over a ToyInstance.
class ToyEnvironment {
public:
    using Trajectory = ToyCell;

    explicit ToyEnvironment(ToyInstance instance) : instance_(std::move(instance)) {
        const std::size_t n = instance_.position.size();
        if (instance_.candidates.size() != n) {
            detail::fail(ErrorCode::invalid_input, "toy instance has ", n, " agents but ",
                         instance_.candidates.size(), " candidate lists");
        }
        neighbours_.resize(n);
        for (const auto& [a, b] : instance_.links) {
            if (a >= n || b >= n || a == b) {
                detail::fail(ErrorCode::invalid_input, "toy link (", a, ", ", b,
                             ") is not between two distinct agents of ", n);
            }
            neighbours_[a].push_back(agent_at(b));
            neighbours_[b].push_back(agent_at(a));
        }
        for (auto& list : neighbours_) {
            std::sort(list.begin(), list.end());
            list.erase(std::unique(list.begin(), list.end()), list.end());
        }
        for (const ToyTarget& target : instance_.targets) {
            total_weight_ += target.weight;
        }
    }

    [[nodiscard]] const ToyInstance& instance() const noexcept { return instance_; }

    // ---- Environment ----------------------------------------------------------------------
    [[nodiscard]] std::size_t agent_count() const noexcept { return instance_.position.size(); }
    [[nodiscard]] const std::vector<ToyCell>& candidates(AgentId agent) const {
        return instance_.candidates[agent.index()];
    }
    [[nodiscard]] const std::vector<AgentId>& neighbours(AgentId agent) const {
        return neighbours_[agent.index()];
    }
    //! Staying put is hovering; the generator puts the current cell first when it is feasible.
    [[nodiscard]] std::optional<CandidateIndex> hover_candidate(AgentId agent) const {
        const auto& options = instance_.candidates[agent.index()];
        for (std::size_t k = 0; k < options.size(); ++k) {
            if (options[k] == instance_.position[agent.index()]) {
                return CandidateIndex{static_cast<CandidateIndex::rep_type>(k)};
            }
        }
        return std::nullopt;
    }

    // ---- PlanEvaluator --------------------------------------------------------------------
    //! Metrics: [coverage share, linked-pair share]; J = coverage + pair_bonus · pairs.
    //! Connectivity is always 1: the toy has no backhaul constraint.
    [[nodiscard]] PlanValue evaluate(const JointPlan& plan) const {
        const std::size_t n = agent_count();
        if (plan.agent_count() != n) {
            detail::fail(ErrorCode::invalid_input, "plan covers ", plan.agent_count(),
                         " agents, toy environment has ", n);
        }
        positions_.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            const auto choice = plan.choice(agent_at(i));
            if (choice && choice->index() >= instance_.candidates[i].size()) {
                detail::fail(ErrorCode::invalid_input, "plan gives agent ", i, " candidate ",
                             *choice, " of ", instance_.candidates[i].size());
            }
            positions_[i] =
                choice ? instance_.candidates[i][choice->index()] : instance_.position[i];
        }
        double covered = 0.0;
        for (const ToyTarget& target : instance_.targets) {
            for (const ToyCell& p : positions_) {
                if (chebyshev(p, target.cell) <= instance_.coverage_radius) {
                    covered += target.weight;
                    break;
                }
            }
        }
        std::size_t linked = 0;
        for (std::size_t i = 0; i < n; ++i) {
            for (std::size_t j = i + 1; j < n; ++j) {
                linked += chebyshev(positions_[i], positions_[j]) <= instance_.link_radius ? 1 : 0;
            }
        }
        const double pairs = n > 1 ? static_cast<double>(n * (n - 1) / 2) : 1.0;
        PlanValue value;
        const double coverage = total_weight_ > 0.0 ? covered / total_weight_ : 0.0;
        const double link_share = static_cast<double>(linked) / pairs;
        value.metrics = {coverage, link_share};
        value.score = coverage + instance_.pair_bonus * link_share;
        value.connectivity = 1.0;
        return value;
    }

private:
    static std::int32_t chebyshev(const ToyCell& a, const ToyCell& b) {
        return std::max(std::abs(a[0] - b[0]), std::abs(a[1] - b[1]));
    }

    ToyInstance instance_;
    std::vector<std::vector<AgentId>> neighbours_;
    double total_weight_ = 0.0;
    mutable std::vector<ToyCell> positions_;  // scratch; evaluate() is not thread-safe
};

static_assert(Environment<ToyEnvironment>);
static_assert(HoverEnvironment<ToyEnvironment>);
static_assert(PlanEvaluator<const ToyEnvironment>);

}  // namespace wonder::reference

#endif  // WONDER_REFERENCE_TOY_ENVIRONMENT_HPP
