//! @file policy.hpp
//! @brief Policy: the election, from a pool of proposals to one proposal or End Negotiation.
//!
//! Required expressions, for `const P& policy`, `std::span<const Proposal<T>> pool`,
//! `std::span<const Commit<T>> context` and `const ElectionInfo& info`:
//! | expression | result | why |
//! |---|---|---|
//! | `policy.elect(pool, context, info)` | `Election` | an index into `pool`, or End |
//!
//! `elect` is const and must be a function of its arguments only: every subgraph that holds
//! the same pool must elect the same proposal, or the commit rule would never fire. A
//! stochastic policy draws from `info.seed`, which is shared by all agents and indexed by round.
#ifndef WONDER_CONCEPTS_POLICY_HPP
#define WONDER_CONCEPTS_POLICY_HPP

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include <wonder/core/proposal.hpp>

namespace wonder {

//! The election output χ_r: a proposal of the pool, or End Negotiation.
class Election {
public:
    //! End Negotiation.
    [[nodiscard]] static constexpr Election end() noexcept { return Election{}; }
    //! Elect `pool[index]`.
    [[nodiscard]] static constexpr Election pick(std::size_t index) noexcept {
        Election election;
        election.index_ = index;
        return election;
    }

    [[nodiscard]] constexpr bool is_end() const noexcept { return !index_.has_value(); }
    //! The elected pool position; only when !is_end().
    [[nodiscard]] constexpr std::size_t index() const noexcept { return *index_; }

    friend constexpr bool operator==(const Election&, const Election&) = default;

private:
    std::optional<std::size_t> index_;
};

//! What an election may know besides the pool and the context.
struct ElectionInfo {
    std::uint32_t round = 1;        ///< 1-based round
    std::uint32_t round_limit = 1;  ///< R
    std::uint64_t seed = 0;  ///< shared by every agent in this round (derive_seed(seed, round))
};

template <class P, class Trajectory>
concept Policy = requires(const P& policy,
                          std::span<const Proposal<Trajectory>> pool,
                          std::span<const Commit<Trajectory>> context,
                          const ElectionInfo& info) {
    { policy.elect(pool, context, info) } -> std::same_as<Election>;
};

}  // namespace wonder

#endif  // WONDER_CONCEPTS_POLICY_HPP
