//! @file params.hpp
//! @brief Negotiation parameters (K_c, K_dep, R, fallback, seed) and their validation.
#ifndef WONDER_CORE_PARAMS_HPP
#define WONDER_CORE_PARAMS_HPP

#include <cstddef>
#include <cstdint>

#include <wonder/error.hpp>

namespace wonder {

//! What an agent that is still uncommitted after the last round executes.
enum class Fallback {
    best_local,  ///< its best local proposal under the context it knows at the end (the paper)
    hover,       ///< the Environment's hover candidate (needs `hover_candidate(i)`)
    keep_base,   ///< no choice: the evaluator's base plan stands for that agent
};

[[nodiscard]] constexpr const char* to_string(Fallback fallback) noexcept {
    switch (fallback) {
        case Fallback::best_local:
            return "best_local";
        case Fallback::hover:
            return "hover";
        case Fallback::keep_base:
            return "keep_base";
    }
    return "?";
}

//! What evidence the home of an elected proposal needs before it commits (agent.hpp).
enum class CommitRule {
    //! The paper's rule on a reliable channel: commit when every vote heard is for the proposal;
    //! a subgraph that ends or abstains sends nothing. Cheapest, but a lost vote reads as
    //! consent, so over lossy links two commits can land within K_dep hops.
    silent_consent,
    //! For lossy links: every agent sends a ballot (its election, End or abstain, tagged with its
    //! id), and only the owner of the proposal commits, once it holds the ballot of every agent
    //! within K_dep subgraph hops that precedes it in the round's order (agent.hpp) and no ballot
    //! it holds is for another proposal. Same plans as silent_consent
    //! on a reliable channel; costs two extra slots a round and ballots instead of votes.
    every_ballot,
};

[[nodiscard]] constexpr const char* to_string(CommitRule rule) noexcept {
    switch (rule) {
        case CommitRule::silent_consent:
            return "silent_consent";
        case CommitRule::every_ballot:
            return "every_ballot";
    }
    return "?";
}

//! Parameters of one negotiation (`tab:training_params`). Defaults are the paper's.
struct NegotiationParams {
    std::size_t k_c = 3;     ///< proposals kept by every Top-K reduction (K_c >= 1)
    std::size_t k_dep = 2;   ///< relay depth in subgraph hops (K_dep >= 0)
    std::size_t rounds = 3;  ///< round limit R (R = 0 runs no round: only the fallback)
    Fallback fallback = Fallback::best_local;
    std::uint64_t seed = 0;  ///< shared seed from which stochastic policies draw, per round
    CommitRule commit_rule = CommitRule::silent_consent;

    //! Throws wonder::Error naming the first parameter out of range.
    void validate() const {
        if (k_c == 0) {
            detail::fail(ErrorCode::invalid_argument,
                         "NegotiationParams: k_c must be at least 1 (got 0)");
        }
        if (k_c > 65535) {
            detail::fail(ErrorCode::invalid_argument,
                         "NegotiationParams: k_c must be at most 65535 (got ", k_c, ")");
        }
        if (k_dep > 1024) {
            detail::fail(ErrorCode::invalid_argument,
                         "NegotiationParams: k_dep must be at most 1024 (got ", k_dep, ")");
        }
        if (rounds > 65535) {
            detail::fail(ErrorCode::invalid_argument,
                         "NegotiationParams: rounds must be at most 65535 (got ", rounds, ")");
        }
    }
};

}  // namespace wonder

#endif  // WONDER_CORE_PARAMS_HPP
