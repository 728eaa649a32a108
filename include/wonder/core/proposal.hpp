//! @file proposal.hpp
//! @brief The proposal packet of `eq:proposal_packet` (agent, trajectory, latent, score) and the
//! commitment record that the committed context is made of.
#ifndef WONDER_CORE_PROPOSAL_HPP
#define WONDER_CORE_PROPOSAL_HPP

#include <compare>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <wonder/core/ids.hpp>

namespace wonder {

//! Identity of a proposal: whose, and which of its candidates. Two proposals with the same key
//! are the same proposal, however many relay paths brought them.
struct ProposalKey {
    AgentId agent;
    CandidateIndex candidate;
    friend constexpr auto operator<=>(const ProposalKey&, const ProposalKey&) = default;
};

//! One proposal as it crosses the air. The score is IEEE binary32, the width it is sent with;
//! every ranking uses this value, so sender and receivers order proposals identically.
template <class Trajectory>
struct Proposal {
    AgentId agent;
    CandidateIndex candidate;
    float score = 0.0F;
    Trajectory trajectory{};
    std::vector<float> latent;  ///< the world model's latent z (may be empty)

    [[nodiscard]] ProposalKey key() const noexcept { return {agent, candidate}; }

    friend bool operator==(const Proposal&, const Proposal&) = default;
};

//! A trajectory committed in some round: an element of the committed context.
template <class Trajectory>
struct Commit {
    AgentId agent;
    CandidateIndex candidate;
    Trajectory trajectory{};
    std::uint32_t round = 0;  ///< 1-based round in which it committed
    float score = 0.0F;       ///< the score it was elected with

    [[nodiscard]] ProposalKey key() const noexcept { return {agent, candidate}; }

    friend bool operator==(const Commit&, const Commit&) = default;
};

}  // namespace wonder

#endif  // WONDER_CORE_PROPOSAL_HPP
