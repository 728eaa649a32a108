//! @file outcome.hpp
//! @brief Status enums, traffic counters and the per-round and final records of a negotiation.
#ifndef WONDER_NEGOTIATION_OUTCOME_HPP
#define WONDER_NEGOTIATION_OUTCOME_HPP

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <wonder/core/plan.hpp>
#include <wonder/core/proposal.hpp>

namespace wonder {

//! Why a negotiation stopped.
enum class NegotiationStatus {
    round_limit,    ///< R rounds ran
    ended,          ///< every subgraph elected End Negotiation (or had already)
    all_committed,  ///< no active agent was left
};

[[nodiscard]] constexpr const char* to_string(NegotiationStatus status) noexcept {
    switch (status) {
        case NegotiationStatus::round_limit:
            return "round_limit";
        case NegotiationStatus::ended:
            return "ended";
        case NegotiationStatus::all_committed:
            return "all_committed";
    }
    return "?";
}

//! The status rule: all_committed when no agent is left active, ended when every active agent's
//! subgraph elected End in one of the rounds that ran, round_limit otherwise.
[[nodiscard]] constexpr NegotiationStatus negotiation_status(bool any_active,
                                                             bool all_active_ended,
                                                             std::size_t rounds_run) noexcept {
    if (!any_active) {
        return NegotiationStatus::all_committed;
    }
    return all_active_ended && rounds_run > 0 ? NegotiationStatus::ended
                                              : NegotiationStatus::round_limit;
}

//! Where an agent's entry in the final plan came from.
enum class PlanSource : std::uint8_t {
    committed,   ///< elected and committed in some round
    best_local,  ///< fallback: its best local proposal under the final context
    hover,       ///< fallback: the hover candidate
    base,        ///< no choice: the base plan (keep_base, or nothing feasible)
};

//! A subgraph's election in one round.
enum class VoteKind : std::uint8_t {
    proposal,  ///< elected a proposal of its pool
    end,       ///< elected End Negotiation this round (the subgraph stops from now on)
    abstain,   ///< had already ended, so took no part
};

struct SubgraphVote {
    VoteKind kind = VoteKind::abstain;
    ProposalKey key{};  ///< the elected proposal when kind == proposal
    friend bool operator==(const SubgraphVote&, const SubgraphVote&) = default;
};

//! Kinds of message the protocol sends, for the traffic counters.
enum class MessageKind : std::uint8_t {
    local = 0,     ///< an agent's local Top-K to its subgraph
    relay = 1,     ///< a subgraph pool crossing a subgraph border (one relay hop)
    forward = 2,   ///< relayed proposals re-broadcast inside the receiving subgraph
    vote = 3,      ///< election results on their way to the proposals' home subgraphs
    announce = 4,  ///< committed trajectories on their way to the agents that re-score
};
inline constexpr std::size_t message_kind_count = 5;

[[nodiscard]] constexpr const char* to_string(MessageKind kind) noexcept {
    switch (kind) {
        case MessageKind::local:
            return "local";
        case MessageKind::relay:
            return "relay";
        case MessageKind::forward:
            return "forward";
        case MessageKind::vote:
            return "vote";
        case MessageKind::announce:
            return "announce";
    }
    return "?";
}

//! What crossed the air, per message kind. A transmission is one multicast; a delivery is one
//! recipient hearing it. Proposal counts and bits are the `eq:proposal_packet` payload only;
//! `bits_sent` adds message headers, so it is the exact on-air total. The paper's accounting
//! (`app:comm`) counts local and relay proposals; forwards are the re-broadcast inside a
//! subgraph that a one-hop radio needs and the paper's idealised count leaves out.
struct Traffic {
    std::array<std::size_t, message_kind_count> transmissions{};
    std::array<std::size_t, message_kind_count> deliveries{};
    std::array<std::size_t, message_kind_count> bits_sent{};
    std::array<std::size_t, message_kind_count> proposals_sent{};
    std::array<std::size_t, message_kind_count> proposal_bits_sent{};

    [[nodiscard]] static std::size_t sum(const std::array<std::size_t, message_kind_count>& a) {
        std::size_t total = 0;
        for (const std::size_t value : a) {
            total += value;
        }
        return total;
    }
    [[nodiscard]] std::size_t total_transmissions() const { return sum(transmissions); }
    [[nodiscard]] std::size_t total_bits() const { return sum(bits_sent); }
    [[nodiscard]] std::size_t total_proposals() const { return sum(proposals_sent); }
    [[nodiscard]] std::size_t total_proposal_bits() const { return sum(proposal_bits_sent); }

    Traffic& operator+=(const Traffic& other) {
        for (std::size_t k = 0; k < message_kind_count; ++k) {
            transmissions[k] += other.transmissions[k];
            deliveries[k] += other.deliveries[k];
            bits_sent[k] += other.bits_sent[k];
            proposals_sent[k] += other.proposals_sent[k];
            proposal_bits_sent[k] += other.proposal_bits_sent[k];
        }
        return *this;
    }
    friend bool operator==(const Traffic&, const Traffic&) = default;
};

//! What one agent's view of one round lacked, as far as the agent itself can tell. Over a
//! reliable channel every list is empty and the count zero (but see silent_peers).
struct ViewGaps {
    //! Subgraph peers that this agent expected to send their local Top-K (not committed as far
    //! as it knows, its subgraph not ended) and did not hear. A peer without any feasible or
    //! admissible candidate is silent by right and shows here too.
    std::vector<AgentId> silent_peers;
    //! CommitRule::every_ballot only: agents within K_dep subgraph hops whose ballot did not
    //! arrive, so nothing this agent owns could commit this round.
    std::vector<AgentId> missing_ballots;
    //! Well-formed messages of another round or another slot's kind (late deliveries), dropped.
    std::size_t stale_messages = 0;

    [[nodiscard]] bool complete() const noexcept {
        return silent_peers.empty() && missing_ballots.empty() && stale_messages == 0;
    }
    void clear() noexcept {
        silent_peers.clear();
        missing_ballots.clear();
        stale_messages = 0;
    }
    friend bool operator==(const ViewGaps&, const ViewGaps&) = default;
};

//! Everything observable about one round, for Observers, tests and experiments.
template <class Trajectory>
struct RoundRecord {
    std::uint32_t round = 0;
    //! Local Top-K_c of every agent that proposed (empty for the others), by agent.
    std::vector<std::vector<Proposal<Trajectory>>> local;
    //! Subgraph pools after deterministic reduction, by subgraph.
    std::vector<std::vector<Proposal<Trajectory>>> pools;
    //! Each subgraph's view after relay-bounded aggregation, by subgraph.
    std::vector<std::vector<Proposal<Trajectory>>> views;
    //! Each subgraph's election, by subgraph.
    std::vector<SubgraphVote> votes;
    //! What committed this round, ordered by agent id.
    std::vector<Commit<Trajectory>> commits;
    //! What the round sent (zero for the centralised reference).
    Traffic traffic;
    //! What each agent's view lacked, by agent (empty for the centralised reference). Under
    //! link faults the members of a subgraph may disagree; `pools`, `views` and `votes` are then
    //! those of the subgraph's lowest-id member.
    std::vector<ViewGaps> gaps;
};

//! The outcome of one negotiation: the joint plan and how it came about.
template <class Trajectory>
struct NegotiationResult {
    JointPlan plan;
    std::vector<PlanSource> source;           ///< by agent
    std::vector<Commit<Trajectory>> commits;  ///< ordered by (round, agent)
    std::size_t rounds_run = 0;
    NegotiationStatus status = NegotiationStatus::round_limit;
    Traffic traffic;  ///< zero for the centralised reference
    //! By agent: rounds in which its view lacked something it could tell (ViewGaps not
    //! complete); all zero over a reliable channel where every agent has a candidate.
    std::vector<std::uint32_t> incomplete_rounds;
    //! Late or misplaced messages the agents dropped, in total.
    std::size_t stale_messages = 0;
};

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_OUTCOME_HPP
