//! @file commit_safety.hpp
//! @brief Checks a finished negotiation against the protocol's safety promises, from the agents'
//! own states: nobody commits twice, no context names a commit its owner did not make, and two
//! commits of one round lie more than K_dep subgraph hops apart.
//!
//! For tests and link-fault experiments: it reads every agent (a global view no agent has).
#ifndef WONDER_NEGOTIATION_COMMIT_SAFETY_HPP
#define WONDER_NEGOTIATION_COMMIT_SAFETY_HPP

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <wonder/core/ids.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/negotiation/partition.hpp>

namespace wonder {

//! Violations found; all zero for a safe run.
struct CommitSafety {
    std::size_t double_commits = 0;   ///< commits of an agent beyond its first
    std::size_t phantom_commits = 0;  ///< context entries whose owner committed otherwise or not
    std::size_t close_pairs = 0;      ///< same-round commit pairs within K_dep subgraph hops
    [[nodiscard]] bool ok() const noexcept {
        return double_commits == 0 && phantom_commits == 0 && close_pairs == 0;
    }
};

//! Subgraph hop distances from `from` (no_path where unreachable).
inline constexpr std::size_t no_path = static_cast<std::size_t>(-1);
inline void subgraph_hops(const Partition& partition,
                          SubgraphId from,
                          std::vector<std::size_t>& hops) {
    const Graph& graph = partition.subgraph_graph();
    hops.assign(partition.subgraph_count(), no_path);
    std::vector<std::uint32_t> frontier{from.value()};
    hops[from.index()] = 0;
    for (std::size_t i = 0; i < frontier.size(); ++i) {
        for (const std::uint32_t t : graph.neighbours(frontier[i])) {
            if (hops[t] == no_path) {
                hops[t] = hops[frontier[i]] + 1;
                frontier.push_back(t);
            }
        }
    }
}

//! `agents`: the driver's agents after the run (SyncDriver::agents()); `commits`: the result's.
template <class Agent, class Trajectory>
[[nodiscard]] CommitSafety check_commit_safety(std::span<const Agent> agents,
                                               const Partition& partition,
                                               std::size_t k_dep,
                                               std::span<const Commit<Trajectory>> commits) {
    CommitSafety safety;
    std::vector<std::size_t> times(agents.size(), 0);
    for (const auto& commit : commits) {
        if (times[commit.agent.index()]++ > 0) {
            ++safety.double_commits;
        }
    }
    for (const Agent& agent : agents) {
        for (const auto& known : agent.context()) {
            const auto& owner = agents[known.agent.index()].own_commit();
            if (!owner || owner->candidate != known.candidate) {
                ++safety.phantom_commits;
            }
        }
    }
    std::vector<std::size_t> hops;
    for (std::size_t a = 0; a < commits.size(); ++a) {
        subgraph_hops(partition, partition.subgraph_of(commits[a].agent), hops);
        for (std::size_t b = a + 1; b < commits.size(); ++b) {
            if (commits[b].round != commits[a].round) {
                continue;
            }
            const std::size_t d = hops[partition.subgraph_of(commits[b].agent).index()];
            if (d != no_path && d <= k_dep) {
                ++safety.close_pairs;
            }
        }
    }
    return safety;
}

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_COMMIT_SAFETY_HPP
