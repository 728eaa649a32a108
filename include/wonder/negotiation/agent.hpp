//! @file agent.hpp
//! @brief One agent of the negotiation protocol: a state machine from inbox to outbox.
//!
//! A round (`alg:inference_proposal_election`, one iteration of its loop) is a fixed schedule of
//! synchronous slots that every agent knows, so no agent needs a clock from anyone else:
//!
//! | stage | slots | what an agent sends |
//! |---|---|---|
//! | local Top-K | 1 | an active agent multicasts its local Top-K_c to its subgraph |
//! | relay, hop h = 1..K_dep | 2 per hop | *cross*: a border agent sends its subgraph's pool to its neighbours in other subgraphs; *intra*: an agent that heard something new forwards it to its subgraph |
//! | election | 0 | every member elects on the (identical) subgraph pool |
//! | votes, K_dep hops | 2 per hop | the proposals elected nearby, flooded K_dep subgraph hops |
//! | decision | 0 | the home subgraph of an elected proposal commits it if every vote it heard is for it |
//! | announcement, K_dep hops | 2 per hop | committed trajectories, flooded K_dep subgraph hops |
//!
//! After the relay every member of subgraph l holds Top-K_c of the pools of all subgraphs within
//! K_dep hops of l (Top-K of a union equals Top-K of the union of Top-Ks under one total order).
//! The commit rule of SPEC §1 follows: a proposal commits when every subgraph within K_dep hops
//! of its home elects it (subgraphs that elect End this round, or ended before, abstain). Two
//! commits of one round are thus more than K_dep hops apart. An agent's committed context is the
//! commits announced within K_dep hops of its subgraph, in (round, agent) order.
//!
//! A subgraph that elects End stops proposing for the rest of the negotiation but keeps relaying.
//! A subgraph whose pool is empty abstains that round without ending.
//!
//! **Faulty links.** A message may be lost, late, duplicated or reordered. Every message carries
//! its kind and round, so an agent drops one that belongs to another round or slot kind (counted
//! in ViewGaps::stale_messages) instead of taking it as current; duplicates vanish in the
//! de-duplicating reductions. Late messages of the same round and kind are still true facts of
//! that round (a pool, a vote, a commit from within range) and are used. What an agent can tell
//! it missed goes into its ViewGaps. Under CommitRule::silent_consent a lost vote reads as
//! consent, so lossy links can produce commits closer than K_dep hops, or a commit announced by a
//! home peer that the owner never made. CommitRule::every_ballot closes both holes at the price of
//! liveness: every agent sends a ballot (its election, End or abstain) in an extra slot to its
//! subgraph before the vote hops, and the *owner alone* commits its proposal p when it holds a
//! ballot from every agent within K_dep subgraph hops that precedes it in the round's
//! ballot_priority order and no ballot it holds is for another proposal. If q (home B) commits
//! too in that round and its owner comes later, that owner held the ballot of p's owner, which is
//! p, so q = p (and symmetrically): two commits of one round stay more than K_dep hops apart
//! whatever is lost. The owner announces its commit to its subgraph in an extra slot before the
//! announcement hops, so no agent's context names a commit its owner did not make. A missing
//! ballot blocks every commit whose owner needs it: safety over liveness.
//!
//! **Drop-out and join.** An agent that stops transmitting mid-negotiation (its radio dies) is, to
//! the others, a run of lost messages: under every_ballot no agent within K_dep subgraph hops of
//! it that comes after it in a round's ballot order commits in that round (their plan entries
//! come from the fallback unless a later round lets them), while commits farther away go on; the
//! silent agent may still commit by itself, unannounced. Under silent_consent it is simply absent
//! from the votes. An agent that joins does so between negotiations: the next negotiation's
//! Environment lists it and the driver prepares one more agent; nothing is carried from one
//! negotiation to the next, so it takes part from round 1 like any other. An agent unknown to the
//! Environment cannot join mid-negotiation (the Transport rejects its packets).
#ifndef WONDER_NEGOTIATION_AGENT_HPP
#define WONDER_NEGOTIATION_AGENT_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include <wonder/concepts/policy.hpp>
#include <wonder/concepts/transport.hpp>
#include <wonder/concepts/world_model.hpp>
#include <wonder/config.hpp>
#include <wonder/core/ordering.hpp>
#include <wonder/core/params.hpp>
#include <wonder/core/proposal_buffer.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/negotiation/codec.hpp>
#include <wonder/negotiation/local_view.hpp>
#include <wonder/negotiation/outcome.hpp>

namespace wonder {

//! The synchronous slots of a round (see the table above).
enum class Phase : std::uint8_t {
    local,
    relay_cross,
    relay_intra,
    vote_cross,
    vote_intra,
    announce_cross,
    announce_intra,
    vote_own,      ///< CommitRule::every_ballot: each agent's own ballot to its subgraph
    announce_own,  ///< CommitRule::every_ballot: an owner's commit to its subgraph
};

//! CommitRule::every_ballot: the order in which owners need each other's ballots in round
//! `round`. An owner needs the ballot of every agent within range that comes before it; for two
//! owners within range of each other the later one then holds the earlier one's ballot, which
//! names the earlier one's own proposal, and so refuses: one ballot per pair is enough for
//! safety, and each owner waits for about half its range. Drawn from the shared seed and the
//! round, so every agent computes the same order and none is always last.
[[nodiscard]] constexpr std::uint64_t ballot_priority(std::uint64_t seed,
                                                      std::uint32_t round,
                                                      AgentId agent) noexcept {
    return derive_seed(seed, 0xBA11077ULL, round, agent.value());
}

//! Slots one round takes: the bound a negotiation of R rounds stays within is R times this.
[[nodiscard]] constexpr std::size_t slots_per_round(const NegotiationParams& params) noexcept {
    const std::size_t extra = params.commit_rule == CommitRule::every_ballot ? 2 : 0;
    return 1 + 6 * params.k_dep + extra;
}

//! The message kind each phase carries.
[[nodiscard]] constexpr MessageKind message_kind(Phase phase) noexcept {
    switch (phase) {
        case Phase::local:
            return MessageKind::local;
        case Phase::relay_cross:
            return MessageKind::relay;
        case Phase::relay_intra:
            return MessageKind::forward;
        case Phase::vote_cross:
        case Phase::vote_intra:
        case Phase::vote_own:
            return MessageKind::vote;
        case Phase::announce_cross:
        case Phase::announce_intra:
        case Phase::announce_own:
            return MessageKind::announce;
    }
    return MessageKind::local;
}

//! What an agent transmits in one slot; spans stay valid until its next send().
struct OutgoingMessage {
    MessageKind kind = MessageKind::local;
    std::span<const AgentId> to;
    std::span<const std::byte> bytes;
    std::size_t bits = 0;
    std::size_t proposals = 0;      ///< proposal packets inside (local, relay, forward)
    std::size_t proposal_bits = 0;  ///< bits of those packets, headers excluded
};

template <Environment E, class Model, class Pol>
requires WorldModel<Model, E> && Policy<Pol, trajectory_t<E>>
class NegotiationAgent {
public:
    using Trajectory = trajectory_t<E>;

    NegotiationAgent() = default;

    //! Readies the agent for a new negotiation: refreshes its local knowledge from `env` and
    //! forgets the previous negotiation. Buffers keep their storage, so a warm agent allocates
    //! nothing per negotiation unless the swarm grew.
    void prepare(const E& env,
                 AgentId agent,
                 const Partition& partition,
                 const Model& model,
                 const Pol& policy,
                 const NegotiationParams& params,
                 const PacketCodec<Trajectory>& codec) {
        refresh_local_knowledge(local_, env, agent, partition);
        swarm_size_ = static_cast<std::size_t>(env.agent_count());
        model_ = &model;
        policy_ = &policy;
        params_ = params;
        codec_ = &codec;
        round_ = 0;
        ended_ = false;
        ending_ = false;
        committed_this_round_ = false;
        own_commit_.reset();
        context_.clear();
        scored_context_size_ = no_scores;
        if (params.commit_rule == CommitRule::every_ballot) {
            agents_in_range(partition, params.k_dep);
        } else {
            range_.clear();
        }
    }

    [[nodiscard]] AgentId id() const noexcept { return local_.agent; }
    [[nodiscard]] SubgraphId subgraph() const noexcept { return local_.subgraph; }
    //! Not yet committed.
    [[nodiscard]] bool active() const noexcept { return !own_commit_.has_value(); }
    //! Its subgraph has elected End Negotiation.
    [[nodiscard]] bool ended() const noexcept { return ended_; }
    //! Will propose in the next round.
    [[nodiscard]] bool proposing() const noexcept { return active() && !ended_; }

    //! Starts round `round` (1-based).
    void begin_round(std::uint32_t round) {
        round_ = round;
        local_proposals_.clear();
        stash_.clear();
        pool_.clear();
        vote_ = SubgraphVote{};
        votes_heard_.clear();
        vote_stash_.clear();
        round_commits_.clear();
        commit_stash_.clear();
        committed_this_round_ = false;
        ballots_.clear();
        ballot_stash_.clear();
        gaps_.clear();
    }

    [[nodiscard]] bool ballots() const noexcept {
        return params_.commit_rule == CommitRule::every_ballot;
    }

    //! Writes this slot's transmission, if the agent has one.
    [[nodiscard]] std::optional<OutgoingMessage> send(Phase phase) {
        writer_.clear();
        switch (phase) {
            case Phase::local:
                if (!proposing()) {
                    return std::nullopt;
                }
                rank_local_candidates();
                pool_.assign(local_proposals_);
                return proposals_to(local_.subgraph_peers, phase, local_proposals_);
            case Phase::relay_cross:
                return proposals_to(local_.other_subgraph_neighbours, phase, pool_);
            case Phase::relay_intra: {
                // Forward only what would enter the pool: peers already hold the pool itself.
                scratch_.assign(pool_);
                scratch_.append_all(stash_);
                scratch_.keep_top_k(params_.k_c);
                forward_.clear();
                for (const auto& proposal : scratch_) {
                    if (!pool_.contains(proposal.key())) {
                        forward_.push_back(proposal);
                    }
                }
                return proposals_to(local_.subgraph_peers, phase, forward_);
            }
            case Phase::vote_own:
                return ballots_to(local_.subgraph_peers, phase, ballots_);
            case Phase::vote_cross:
                if (ballots()) {
                    return ballots_to(local_.other_subgraph_neighbours, phase, ballots_);
                }
                return votes_to(local_.other_subgraph_neighbours, phase, votes_heard_);
            case Phase::vote_intra:
                if (ballots()) {
                    return ballots_to(local_.subgraph_peers, phase, new_ballots());
                }
                return votes_to(local_.subgraph_peers, phase, new_votes());
            case Phase::announce_own:
                return commits_to(local_.subgraph_peers, phase, round_commits_);
            case Phase::announce_cross:
                return commits_to(local_.other_subgraph_neighbours, phase, round_commits_);
            case Phase::announce_intra:
                return commits_to(local_.subgraph_peers, phase, new_commits());
        }
        return std::nullopt;
    }

    //! Reads what the agent heard in this slot.
    template <std::ranges::input_range Inbox>
    void receive(Phase phase, const Inbox& inbox) {
        switch (phase) {
            case Phase::local:
                senders_.clear();
                decode_proposals_into(inbox, phase, pool_, &senders_);
                pool_.keep_top_k(params_.k_c);
                note_silent_peers();
                break;
            case Phase::relay_cross:
                decode_proposals_into(inbox, phase, stash_);
                break;
            case Phase::relay_intra:
                pool_.append_all(stash_);
                stash_.clear();
                decode_proposals_into(inbox, phase, pool_);
                pool_.keep_top_k(params_.k_c);
                break;
            case Phase::vote_own:
                decode_ballots_into(inbox, phase, ballots_);
                sort_unique_ballots(ballots_);
                break;
            case Phase::vote_cross:
                if (ballots()) {
                    decode_ballots_into(inbox, phase, ballot_stash_);
                    break;
                }
                decode_votes_into(inbox, phase, vote_stash_);
                break;
            case Phase::vote_intra:
                if (ballots()) {
                    ballots_.insert(ballots_.end(), ballot_stash_.begin(), ballot_stash_.end());
                    ballot_stash_.clear();
                    decode_ballots_into(inbox, phase, ballots_);
                    sort_unique_ballots(ballots_);
                    break;
                }
                votes_heard_.insert(votes_heard_.end(), vote_stash_.begin(), vote_stash_.end());
                vote_stash_.clear();
                decode_votes_into(inbox, phase, votes_heard_);
                sort_unique(votes_heard_);
                break;
            case Phase::announce_own:
                decode_commits_into(inbox, phase, round_commits_);
                sort_unique_commits(round_commits_);
                break;
            case Phase::announce_cross:
                decode_commits_into(inbox, phase, commit_stash_);
                break;
            case Phase::announce_intra:
                round_commits_.insert(round_commits_.end(), commit_stash_.begin(),
                                      commit_stash_.end());
                commit_stash_.clear();
                decode_commits_into(inbox, phase, round_commits_);
                sort_unique_commits(round_commits_);
                break;
        }
    }

    //! Records the subgraph pool after local reduction (for observers) before relay changes it.
    void snapshot_pool() { pool_after_reduction_.assign(pool_); }

    //! Elects on the subgraph's pool (all members hold the same pool, so all agree).
    void elect() {
        elect_on_pool();
        if (ballots()) {
            ballots_.clear();
            ballots_.push_back({local_.agent, vote_});
        }
    }

private:
    void elect_on_pool() {
        votes_heard_.clear();
        if (ended_) {
            vote_ = {VoteKind::abstain, {}};
            return;
        }
        if (pool_.empty()) {
            vote_ = {VoteKind::abstain, {}};
            return;
        }
        const ElectionInfo info{round_, static_cast<std::uint32_t>(params_.rounds),
                                derive_seed(params_.seed, round_)};
        const Election election =
            policy_->elect(pool_.view(), std::span<const Commit<Trajectory>>(context_), info);
        if (election.is_end()) {
            vote_ = {VoteKind::end, {}};
            ending_ = true;
            return;
        }
        if (election.index() >= pool_.size()) {
            detail::fail(ErrorCode::model_error, "policy elected position ", election.index(),
                         " of a pool of ", pool_.size());
        }
        elected_ = pool_[election.index()];
        vote_ = {VoteKind::proposal, elected_.key()};
        votes_heard_.push_back(elected_.key());
    }

public:
    //! Applies the commit rule once the votes of K_dep hops have arrived.
    void decide() {
        round_commits_.clear();
        if (ballots()) {
            decide_on_ballots();
            return;
        }
        if (vote_.kind != VoteKind::proposal) {
            return;
        }
        const AgentId owner = vote_.key.agent;
        const bool home =
            owner == local_.agent ||
            std::binary_search(local_.subgraph_peers.begin(), local_.subgraph_peers.end(), owner);
        const bool unanimous = votes_heard_.size() == 1 && votes_heard_.front() == vote_.key;
        if (!home || !unanimous) {
            return;
        }
        if (owner == local_.agent && own_commit_) {
            return;  // cannot happen once stale packets are dropped; never commit twice
        }
        Commit<Trajectory> commit{elected_.agent, elected_.candidate, elected_.trajectory, round_,
                                  elected_.score};
        if (owner == local_.agent) {
            own_commit_ = commit;
            committed_this_round_ = true;
        }
        round_commits_.push_back(std::move(commit));
    }

    //! Adds the round's announced commits to the context and applies End.
    void end_round() {
        sort_unique_commits(round_commits_);
        context_.insert(context_.end(), round_commits_.begin(), round_commits_.end());
        if (ending_) {
            ended_ = true;
        }
    }

    //! The agent's entry of the joint plan after the last round.
    [[nodiscard]] std::pair<std::optional<CandidateIndex>, PlanSource> final_choice() {
        if (own_commit_) {
            return {own_commit_->candidate, PlanSource::committed};
        }
        switch (params_.fallback) {
            case Fallback::best_local:
                if (local_.candidates.empty()) {
                    return {std::nullopt, PlanSource::base};
                }
                // The context only grows, so an unchanged size means the last scores still hold.
                if (scored_context_size_ != context_.size()) {
                    score_candidates();
                }
                top_k_indices(scores_.scores(), 1, order_);
                if (order_.empty()) {  // the model excluded every candidate
                    return {std::nullopt, PlanSource::base};
                }
                return {CandidateIndex{static_cast<CandidateIndex::rep_type>(order_.front())},
                        PlanSource::best_local};
            case Fallback::hover:
                if (!local_.hover) {
                    detail::fail(ErrorCode::invalid_argument,
                                 "Fallback::hover needs an environment with hover_candidate(); "
                                 "agent ",
                                 local_.agent, " has none");
                }
                return {local_.hover, PlanSource::hover};
            case Fallback::keep_base:
                return {std::nullopt, PlanSource::base};
        }
        return {std::nullopt, PlanSource::base};
    }

    // ---- inspection, for records and tests --------------------------------------------------
    [[nodiscard]] std::span<const Proposal<Trajectory>> local_proposals() const {
        return local_proposals_.view();
    }
    [[nodiscard]] std::span<const Proposal<Trajectory>> reduced_pool() const {
        return pool_after_reduction_.view();
    }
    [[nodiscard]] std::span<const Proposal<Trajectory>> pool() const { return pool_.view(); }
    [[nodiscard]] SubgraphVote vote() const { return vote_; }
    [[nodiscard]] std::span<const Commit<Trajectory>> context() const { return context_; }
    [[nodiscard]] const std::optional<Commit<Trajectory>>& own_commit() const {
        return own_commit_;
    }
    [[nodiscard]] bool committed_this_round() const noexcept { return committed_this_round_; }
    //! What this round's view lacked, as far as this agent can tell.
    [[nodiscard]] const ViewGaps& gaps() const noexcept { return gaps_; }

private:
    //! every_ballot: the owner commits its elected proposal once every agent in range has a
    //! ballot here and none is for another proposal. Every agent notes the ballots it lacks.
    void decide_on_ballots() {
        // Any ballot heard for another proposal vetoes (two ballots of one voter cannot both be
        // true, so a second one vetoes too).
        bool conflict = false;
        for (const Ballot& ballot : ballots_) {
            conflict = conflict || (ballot.vote.kind == VoteKind::proposal && ballot.vote != vote_);
        }
        bool blocked = false;
        const std::uint64_t mine_first = ballot_priority(params_.seed, round_, local_.agent);
        auto ballot = ballots_.begin();
        for (const AgentId voter : range_) {
            while (ballot != ballots_.end() && ballot->voter < voter) {
                ++ballot;
            }
            if (ballot == ballots_.end() || ballot->voter != voter) {
                gaps_.missing_ballots.push_back(voter);
                blocked = blocked || ballot_priority(params_.seed, round_, voter) < mine_first;
            }
        }
        const bool mine = vote_.kind == VoteKind::proposal && vote_.key.agent == local_.agent;
        if (!mine || own_commit_ || conflict || blocked) {
            return;
        }
        own_commit_ = Commit<Trajectory>{elected_.agent, elected_.candidate, elected_.trajectory,
                                         round_, elected_.score};
        committed_this_round_ = true;
        round_commits_.push_back(*own_commit_);
    }

    //! Every agent of the subgraphs within `k_dep` hops of this agent's, sorted: the voters
    //! whose ballots an owner needs. Agents know the partition (every agent computes it from
    //! the A2A graph, partition.hpp), so this needs nothing from the others.
    void agents_in_range(const Partition& partition, std::size_t k_dep) {
        const Graph& subgraphs = partition.subgraph_graph();
        hops_.assign(partition.subgraph_count(), no_hops);
        frontier_.clear();
        frontier_.push_back(local_.subgraph.value());
        hops_[local_.subgraph.index()] = 0;
        for (std::size_t i = 0; i < frontier_.size(); ++i) {
            const std::uint32_t s = frontier_[i];
            if (hops_[s] == k_dep) {
                continue;
            }
            for (const std::uint32_t t : subgraphs.neighbours(s)) {
                if (hops_[t] == no_hops) {
                    hops_[t] = hops_[s] + 1;
                    frontier_.push_back(t);
                }
            }
        }
        range_.clear();
        for (const std::uint32_t s : frontier_) {
            const auto members = partition.members(SubgraphId{s});
            range_.insert(range_.end(), members.begin(), members.end());
        }
        std::sort(range_.begin(), range_.end());
    }

    //! Peers expected in the local slot (not committed as far as this agent knows, subgraph not
    //! ended) that were not heard.
    void note_silent_peers() {
        if (ended_) {
            return;
        }
        std::sort(senders_.begin(), senders_.end());
        for (const AgentId peer : local_.subgraph_peers) {
            const bool committed = std::any_of(context_.begin(), context_.end(),
                                               [peer](const auto& c) { return c.agent == peer; });
            if (!committed && !std::binary_search(senders_.begin(), senders_.end(), peer)) {
                gaps_.silent_peers.push_back(peer);
            }
        }
    }

    void score_candidates() {
        const std::size_t count = local_.candidates.size();
        const std::size_t dim = codec_->latent_dim();
        scores_.reset(count, dim, 0);
        model_->score(local_.view(), std::span<const Commit<Trajectory>>(context_), scores_);
        if (scores_.size() != count || scores_.latent_dim() != dim) {
            detail::fail(ErrorCode::model_error, "world model filled ", scores_.size(),
                         " scores of latent width ", scores_.latent_dim(), " for agent ",
                         local_.agent, "; expected ", count, " of width ", dim);
        }
        scores_.check(local_.agent);
        scored_context_size_ = context_.size();
    }

    void rank_local_candidates() {
        local_proposals_.clear();
        if (local_.candidates.empty()) {
            return;
        }
        score_candidates();
        top_k_indices(scores_.scores(), params_.k_c, order_);
        for (const std::size_t k : order_) {
            Proposal<Trajectory>& proposal = local_proposals_.append();
            proposal.agent = local_.agent;
            proposal.candidate = CandidateIndex{static_cast<CandidateIndex::rep_type>(k)};
            proposal.score = scores_.score(k);
            proposal.trajectory = local_.candidates[k];
            const auto latent = scores_.latent(k);
            proposal.latent.assign(latent.begin(), latent.end());
        }
    }

    std::optional<OutgoingMessage> proposals_to(std::span<const AgentId> to,
                                                Phase phase,
                                                const ProposalBuffer<Trajectory>& items) {
        if (to.empty() || items.empty()) {
            return std::nullopt;
        }
        codec_->write_header(writer_, message_kind(phase), round_, items.size());
        std::size_t payload = 0;
        for (const auto& proposal : items) {
            payload += codec_->write_proposal(writer_, proposal);
        }
        return OutgoingMessage{message_kind(phase), to,           writer_.bytes(),
                               writer_.bit_count(), items.size(), payload};
    }

    std::optional<OutgoingMessage> votes_to(std::span<const AgentId> to,
                                            Phase phase,
                                            const std::vector<ProposalKey>& items) {
        if (to.empty() || items.empty()) {
            return std::nullopt;
        }
        codec_->write_header(writer_, message_kind(phase), round_, items.size());
        for (const ProposalKey key : items) {
            codec_->write_vote(writer_, key);
        }
        return OutgoingMessage{message_kind(phase), to, writer_.bytes(), writer_.bit_count(), 0, 0};
    }

    std::optional<OutgoingMessage> commits_to(std::span<const AgentId> to,
                                              Phase phase,
                                              const std::vector<Commit<Trajectory>>& items) {
        if (to.empty() || items.empty()) {
            return std::nullopt;
        }
        codec_->write_header(writer_, message_kind(phase), round_, items.size());
        for (const auto& commit : items) {
            codec_->write_announcement(writer_, commit);
        }
        return OutgoingMessage{message_kind(phase), to, writer_.bytes(), writer_.bit_count(), 0, 0};
    }

    std::optional<OutgoingMessage> ballots_to(std::span<const AgentId> to,
                                              Phase phase,
                                              const std::vector<Ballot>& items) {
        if (to.empty() || items.empty()) {
            return std::nullopt;
        }
        codec_->write_header(writer_, message_kind(phase), round_, items.size());
        for (const Ballot& ballot : items) {
            codec_->write_ballot(writer_, ballot);
        }
        return OutgoingMessage{message_kind(phase), to, writer_.bytes(), writer_.bit_count(), 0, 0};
    }

    //! Reads a header; a message of another round or kind is late or misplaced (a faulty link):
    //! it is counted and skipped, never taken as current.
    std::optional<MessageHeader> open(BitReader& reader, Phase phase) {
        const MessageHeader header = codec_->read_header(reader);
        if (header.kind != message_kind(phase) || header.round != round_) {
            ++gaps_.stale_messages;
            return std::nullopt;
        }
        return header;
    }

    template <class Inbox>
    void decode_proposals_into(const Inbox& inbox,
                               Phase phase,
                               ProposalBuffer<Trajectory>& out,
                               std::vector<AgentId>* senders = nullptr) {
        for (const ReceivedMessage& message : inbox) {
            BitReader reader(message.bytes, message.bits);
            const auto header = open(reader, phase);
            if (!header) {
                continue;
            }
            if (senders != nullptr) {
                senders->push_back(message.from);
            }
            for (std::size_t i = 0; i < header->count; ++i) {
                Proposal<Trajectory>& proposal = out.append();
                codec_->read_proposal(reader, proposal);
                check_member(proposal.agent, "proposal", message.from);
                if (std::isnan(proposal.score)) {
                    detail::fail(ErrorCode::protocol_error, "agent ", local_.agent,
                                 " received a NaN score from agent ", message.from);
                }
            }
        }
    }

    //! A well-formed packet can still name an agent the swarm does not have; its id would index
    //! the context's per-agent tables, so it is refused by name rather than read past them.
    void check_member(AgentId named, const char* what, AgentId from) const {
        if (named.index() >= swarm_size_) {
            detail::fail(ErrorCode::protocol_error, "agent ", local_.agent, " received a ", what,
                         " naming agent ", named, " from agent ", from, ", but the swarm has ",
                         swarm_size_, " agents");
        }
    }

    template <class Inbox>
    void decode_votes_into(const Inbox& inbox, Phase phase, std::vector<ProposalKey>& out) {
        for (const ReceivedMessage& message : inbox) {
            BitReader reader(message.bytes, message.bits);
            const auto header = open(reader, phase);
            if (!header) {
                continue;
            }
            for (std::size_t i = 0; i < header->count; ++i) {
                const ProposalKey vote = codec_->read_vote(reader);
                check_member(vote.agent, "vote", message.from);
                out.push_back(vote);
            }
        }
    }

    template <class Inbox>
    void decode_commits_into(const Inbox& inbox,
                             Phase phase,
                             std::vector<Commit<Trajectory>>& out) {
        for (const ReceivedMessage& message : inbox) {
            BitReader reader(message.bytes, message.bits);
            const auto header = open(reader, phase);
            if (!header) {
                continue;
            }
            for (std::size_t i = 0; i < header->count; ++i) {
                Commit<Trajectory> commit;
                codec_->read_announcement(reader, commit);
                check_member(commit.agent, "commit", message.from);
                commit.round = round_;
                out.push_back(std::move(commit));
            }
        }
    }

    template <class Inbox>
    void decode_ballots_into(const Inbox& inbox, Phase phase, std::vector<Ballot>& out) {
        for (const ReceivedMessage& message : inbox) {
            BitReader reader(message.bytes, message.bits);
            const auto header = open(reader, phase);
            if (!header) {
                continue;
            }
            for (std::size_t i = 0; i < header->count; ++i) {
                const Ballot ballot = codec_->read_ballot(reader);
                check_member(ballot.voter, "ballot", message.from);
                if (ballot.vote.kind == VoteKind::proposal) {
                    check_member(ballot.vote.key.agent, "ballot", message.from);
                }
                out.push_back(ballot);
            }
        }
    }

    static bool ballot_less(const Ballot& a, const Ballot& b) {
        if (a.voter != b.voter) {
            return a.voter < b.voter;
        }
        if (a.vote.kind != b.vote.kind) {
            return a.vote.kind < b.vote.kind;
        }
        return a.vote.key < b.vote.key;
    }

    static void sort_unique_ballots(std::vector<Ballot>& ballots) {
        std::sort(ballots.begin(), ballots.end(), ballot_less);
        ballots.erase(std::unique(ballots.begin(), ballots.end()), ballots.end());
    }

    //! Ballots heard across the border this hop that the subgraph has not heard yet.
    std::vector<Ballot>& new_ballots() {
        ballot_forward_.clear();
        sort_unique_ballots(ballot_stash_);
        for (const Ballot& ballot : ballot_stash_) {
            if (!std::binary_search(ballots_.begin(), ballots_.end(), ballot, ballot_less)) {
                ballot_forward_.push_back(ballot);
            }
        }
        return ballot_forward_;
    }

    static void sort_unique(std::vector<ProposalKey>& keys) {
        std::sort(keys.begin(), keys.end());
        keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    }

    static void sort_unique_commits(std::vector<Commit<Trajectory>>& commits) {
        std::sort(commits.begin(), commits.end(),
                  [](const auto& a, const auto& b) { return a.key() < b.key(); });
        commits.erase(std::unique(commits.begin(), commits.end(),
                                  [](const auto& a, const auto& b) { return a.key() == b.key(); }),
                      commits.end());
    }

    //! Votes heard across the border this hop that the subgraph has not heard yet.
    std::vector<ProposalKey>& new_votes() {
        vote_forward_.clear();
        sort_unique(vote_stash_);
        for (const ProposalKey key : vote_stash_) {
            if (!std::binary_search(votes_heard_.begin(), votes_heard_.end(), key)) {
                vote_forward_.push_back(key);
            }
        }
        return vote_forward_;
    }

    //! Commits heard across the border this hop that the subgraph has not heard yet.
    std::vector<Commit<Trajectory>>& new_commits() {
        commit_forward_.clear();
        sort_unique_commits(commit_stash_);
        for (const auto& commit : commit_stash_) {
            const bool known =
                std::any_of(round_commits_.begin(), round_commits_.end(),
                            [&commit](const auto& c) { return c.key() == commit.key(); });
            if (!known) {
                commit_forward_.push_back(commit);
            }
        }
        return commit_forward_;
    }

    LocalKnowledge<E> local_;
    const Model* model_ = nullptr;
    const Pol* policy_ = nullptr;
    NegotiationParams params_;
    const PacketCodec<Trajectory>* codec_ = nullptr;
    std::size_t swarm_size_ =
        0;  ///< agents are 0..swarm_size_-1: a packet naming another is refused

    std::uint32_t round_ = 0;
    bool ended_ = false;
    bool ending_ = false;
    bool committed_this_round_ = false;
    std::optional<Commit<Trajectory>> own_commit_;
    std::vector<Commit<Trajectory>> context_;

    // Per-round state; buffers keep their capacity from round to round.
    ProposalBuffer<Trajectory> local_proposals_;
    ProposalBuffer<Trajectory> pool_;
    ProposalBuffer<Trajectory> pool_after_reduction_;
    ProposalBuffer<Trajectory> stash_;
    ProposalBuffer<Trajectory> scratch_;
    ProposalBuffer<Trajectory> forward_;
    Proposal<Trajectory> elected_;
    SubgraphVote vote_;
    std::vector<ProposalKey> votes_heard_;
    std::vector<ProposalKey> vote_stash_;
    std::vector<ProposalKey> vote_forward_;
    std::vector<Commit<Trajectory>> round_commits_;
    std::vector<Commit<Trajectory>> commit_stash_;
    std::vector<Commit<Trajectory>> commit_forward_;
    std::vector<Ballot> ballots_;  ///< sorted by voter
    std::vector<Ballot> ballot_stash_;
    std::vector<Ballot> ballot_forward_;
    std::vector<AgentId> range_;  ///< every_ballot: voters an owner needs, sorted
    std::vector<AgentId> senders_;
    ViewGaps gaps_;
    static constexpr std::size_t no_hops = static_cast<std::size_t>(-1);
    std::vector<std::size_t> hops_;
    std::vector<std::uint32_t> frontier_;

    static constexpr std::size_t no_scores = static_cast<std::size_t>(-1);
    CandidateScores scores_;
    std::size_t scored_context_size_ = no_scores;  ///< context size scores_ were computed under
    std::vector<std::size_t> order_;
    BitWriter writer_;
};

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_AGENT_HPP
