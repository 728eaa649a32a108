//! @file greedy_policy.hpp
//! @brief The greedy election: the best proposal of the pool, or End when none improves.
#ifndef WONDER_REFERENCE_GREEDY_POLICY_HPP
#define WONDER_REFERENCE_GREEDY_POLICY_HPP

#include <cstddef>
#include <span>

#include <wonder/concepts/policy.hpp>
#include <wonder/core/ordering.hpp>

namespace wonder::reference {

//! Elects the proposal that ranks first (score, then agent id, then candidate index) if its
//! score is above `threshold` (0: commit only improving moves), else End Negotiation. This is
//! the paper's "w/o Election Module" ablation: deterministic reduction only.
struct GreedyPolicy {
    float threshold = 0.0F;

    template <class Trajectory>
    [[nodiscard]] Election elect(std::span<const Proposal<Trajectory>> pool,
                                 std::span<const Commit<Trajectory>> /*context*/,
                                 const ElectionInfo& /*info*/) const {
        if (pool.empty()) {
            return Election::end();
        }
        std::size_t best = 0;
        for (std::size_t i = 1; i < pool.size(); ++i) {
            if (RankOrder{}(pool[i], pool[best])) {
                best = i;
            }
        }
        return pool[best].score > threshold ? Election::pick(best) : Election::end();
    }
};

}  // namespace wonder::reference

#endif  // WONDER_REFERENCE_GREEDY_POLICY_HPP
