//! @file ordering.hpp
//! @brief The one total order on proposals and the Top-K built on it.
//!
//! Determinism is a protocol requirement (SPEC §1): the same proposals must reduce to the same
//! pool whatever order messages arrive in. Every reduction therefore ranks by
//! (score descending, agent id ascending, candidate index ascending) and nothing else. Keys are
//! unique, so the order is total and Top-K of a union equals Top-K of the union of Top-Ks.
#ifndef WONDER_CORE_ORDERING_HPP
#define WONDER_CORE_ORDERING_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <wonder/core/proposal.hpp>

namespace wonder {

//! True when a ranks strictly before b. Scores must not be NaN (agents reject NaN scores).
[[nodiscard]] constexpr bool ranks_before(float score_a,
                                          ProposalKey key_a,
                                          float score_b,
                                          ProposalKey key_b) noexcept {
    if (score_a != score_b) {
        return score_a > score_b;
    }
    return key_a < key_b;
}

//! Comparator on anything with `score` and `key()`.
struct RankOrder {
    template <class A, class B>
    constexpr bool operator()(const A& a, const B& b) const noexcept {
        return ranks_before(a.score, a.key(), b.score, b.key());
    }
};

//! Keeps the best k of `items` in rank order; drops duplicate keys first.
//! Stable against input order: the result depends only on the set of items.
template <class T>
void keep_top_k(std::vector<T>& items, std::size_t k) {
    std::sort(items.begin(), items.end(), RankOrder{});
    items.erase(std::unique(items.begin(), items.end(),
                            [](const T& a, const T& b) { return a.key() == b.key(); }),
                items.end());
    if (items.size() > k) {
        items.resize(k);
    }
}

//! True when a world model excluded the candidate: a score of minus infinity (see
//! concepts/world_model.hpp). Excluded candidates are never ranked, proposed or fallen back on.
[[nodiscard]] inline bool excluded_score(float score) noexcept {
    return score == -std::numeric_limits<float>::infinity();
}

//! Indices of the best k scores among `scores` (candidate c has key (agent, c)), in rank order,
//! leaving out excluded candidates (score -inf), so fewer than k come back when fewer than k are
//! left. Ties break by lower candidate index. Uses a partial sort: O(n log k).
inline void top_k_indices(const std::vector<float>& scores,
                          std::size_t k,
                          std::vector<std::size_t>& out) {
    out.clear();
    for (std::size_t i = 0; i < scores.size(); ++i) {
        if (!excluded_score(scores[i])) {
            out.push_back(i);
        }
    }
    const std::size_t keep = std::min(k, out.size());
    std::partial_sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(keep), out.end(),
                      [&scores](std::size_t a, std::size_t b) {
                          return scores[a] != scores[b] ? scores[a] > scores[b] : a < b;
                      });
    out.resize(keep);
}

}  // namespace wonder

#endif  // WONDER_CORE_ORDERING_HPP
