//! @file agent_driver.hpp
//! @brief Runs ONE agent's schedule slot by slot over a Transport: the driver of an agent that
//! lives in its own process, on its own UAV, and knows nothing of the others but their packets.
//!
//! SyncDriver (sync_driver.hpp) drives every agent of one process. AgentDriver runs the same
//! phase sequence for one agent, through NegotiationAgent's public API only:
//!
//! | step | what the driver does |
//! |---|---|
//! | round start | `begin_round(r)` |
//! | each slot of `schedule()` (1 + 6 K_dep a round, in SyncDriver's order) | `send(phase)` to the transport, `deliver()`, `receive(phase, inbox(self))` |
//! | after the relay slots | `elect()` |
//! | after the vote slots | `decide()` |
//! | after the announce slots | `end_round()` |
//!
//! SyncDriver stops as soon as no agent of the swarm will propose: a global fact no single agent
//! can know. AgentDriver therefore always runs all R rounds. A round in which nobody proposes
//! sends nothing and changes no state (no pool, so no relay, every subgraph abstains, nothing
//! commits, End stays End), so plan and traffic are those of SyncDriver. What an agent can
//! report is the last round it started as a proposer (`AgentOutcome::proposing_rounds`); since
//! proposing only ever stops, SyncDriver's `rounds_run` is the maximum of that over the swarm,
//! and `swarm_outcome()` rebuilds the whole NegotiationResult from the agents' outcomes.
//!
//! The transport's `deliver()` is where slots meet: over the in-memory transport all agents of
//! a process step together (`send_slot` / `receive_slot`, one call per agent per slot); over a
//! socket transport each agent's `deliver()` closes the slot when it has heard every neighbour.
#ifndef WONDER_NEGOTIATION_AGENT_DRIVER_HPP
#define WONDER_NEGOTIATION_AGENT_DRIVER_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <wonder/concepts/transport.hpp>
#include <wonder/config.hpp>
#include <wonder/error.hpp>
#include <wonder/negotiation/agent.hpp>
#include <wonder/negotiation/codec.hpp>
#include <wonder/negotiation/outcome.hpp>
#include <wonder/negotiation/partition.hpp>

namespace wonder {

//! What one agent knows at the end of a negotiation: its entry of the joint plan and what it
//! sent. Traffic counts its own transmissions, exactly as SyncDriver counts them.
template <class Trajectory>
struct AgentOutcome {
    AgentId agent;
    std::optional<CandidateIndex> choice;  ///< its plan entry (none: the base plan)
    PlanSource source = PlanSource::base;
    std::optional<Commit<Trajectory>> commit;  ///< set when it committed
    bool active = true;                        ///< never committed
    bool ended = false;                        ///< its subgraph elected End
    std::uint32_t proposing_rounds = 0;        ///< the last round it started as a proposer
    Traffic traffic;                           ///< its transmissions, by kind
    std::size_t delivered_bits = 0;            ///< Σ bits × recipients of its transmissions
    std::size_t slots = 0;                     ///< slots it took part in
};

template <Environment E, class Model, class Pol>
requires WorldModel<Model, E> && Policy<Pol, trajectory_t<E>>
class AgentDriver {
public:
    using Trajectory = trajectory_t<E>;
    using Agent = NegotiationAgent<E, Model, Pol>;

    AgentDriver() = default;
    // The agent points into codec_: moving the driver would leave it dangling.
    AgentDriver(const AgentDriver&) = delete;
    AgentDriver& operator=(const AgentDriver&) = delete;

    //! Readies agent `agent` for a negotiation. `env` needs to answer only for this agent (its
    //! candidates, neighbours, observation); `partition` must be the swarm's, the same in every
    //! agent's process. Model and policy must outlive the run.
    void start(const E& env,
               AgentId agent,
               const Model& model,
               const Pol& policy,
               const Partition& partition,
               const NegotiationParams& params) {
        params.validate();
        if (agent.index() >= partition.agent_count()) {
            detail::fail(ErrorCode::invalid_argument, "agent ", agent,
                         " is not in the partition of ", partition.agent_count(), " agents");
        }
        if (partition.agent_count() != env.agent_count()) {
            detail::fail(ErrorCode::invalid_input, "partition covers ", partition.agent_count(),
                         " agents but the environment has ", env.agent_count());
        }
        params_ = params;
        build_schedule();
        codec_ = PacketCodec<Trajectory>(model.latent_dim());
        agent_.prepare(env, agent, partition, model, policy, params, codec_);
        outcome_ = AgentOutcome<Trajectory>{};
        outcome_.agent = agent;
        round_ = 0;
        slot_ = 0;
        finished_ = params.rounds == 0;
        if (!finished_) {
            begin_round(1);
        }
        if (finished_) {
            finish();
        }
    }

    //! True once every slot of the R rounds ran (outcome() is then final).
    [[nodiscard]] bool finished() const noexcept { return finished_; }
    //! The current round (1-based) and phase.
    [[nodiscard]] std::uint32_t round() const noexcept { return round_; }
    [[nodiscard]] Phase phase() const noexcept {
        return slot_ < schedule_.size() ? schedule_[slot_] : Phase::local;  // local: finished
    }
    //! The slots of one round, in order; elect() runs after the first elect_after() of them,
    //! decide() after the first decide_after(), end_round() after all.
    [[nodiscard]] std::span<const Phase> schedule() const noexcept { return schedule_; }
    [[nodiscard]] std::size_t elect_after() const noexcept { return elect_after_; }
    [[nodiscard]] std::size_t decide_after() const noexcept { return decide_after_; }
    //! Slots of the whole negotiation: R rounds of schedule().size() slots.
    [[nodiscard]] std::size_t total_slots() const noexcept {
        return params_.rounds * schedule_.size();
    }

    //! First half of a slot: hands this agent's transmission, if any, to the transport.
    template <Transport T>
    void send_slot(T& transport) {
        require_running("send_slot");
        if (auto message = agent_.send(phase())) {
            transport.send(agent_.id(), message->to, message->bytes, message->bits);
            const auto k = static_cast<std::size_t>(message->kind);
            Traffic& traffic = outcome_.traffic;
            traffic.transmissions[k] += 1;
            traffic.deliveries[k] += message->to.size();
            traffic.bits_sent[k] += message->bits;
            traffic.proposals_sent[k] += message->proposals;
            traffic.proposal_bits_sent[k] += message->proposal_bits;
            outcome_.delivered_bits += message->bits * message->to.size();
        }
    }

    //! Second half of a slot, after the transport's deliver(): reads the inbox, runs the
    //! zero-slot stages that follow (election, decision, end of round) and moves on.
    template <Transport T>
    void receive_slot(T& transport) {
        require_running("receive_slot");
        agent_.receive(phase(), transport.inbox(agent_.id()));
        ++outcome_.slots;
        ++slot_;
        if (slot_ == elect_after_) {
            agent_.elect();
        }
        if (slot_ == decide_after_) {
            agent_.decide();
        }
        if (slot_ == schedule_.size()) {
            agent_.end_round();
            if (round_ == params_.rounds) {
                finished_ = true;
                finish();
                return;
            }
            begin_round(round_ + 1);
        }
    }

    //! Runs the whole negotiation over a transport that serves this agent alone (its
    //! deliver() closes the slot for this agent). Exactly total_slots() slots.
    template <Transport T>
    const AgentOutcome<Trajectory>& run(T& transport) {
        if (schedule_.empty()) {
            detail::fail(ErrorCode::invalid_argument, "AgentDriver::run before start()");
        }
        const std::size_t limit = total_slots();
        for (std::size_t i = 0; i < limit && !finished_; ++i) {
            send_slot(transport);
            transport.deliver();
            receive_slot(transport);
        }
        WONDER_ASSERT(finished_, "AgentDriver::run ended before the last slot");
        return outcome_;
    }

    //! The agent's result; final once finished().
    [[nodiscard]] const AgentOutcome<Trajectory>& outcome() const noexcept { return outcome_; }
    //! The agent itself, for inspection.
    [[nodiscard]] const Agent& agent() const noexcept { return agent_; }

private:
    void require_running(const char* what) const {
        if (finished_) {
            detail::fail(ErrorCode::protocol_error, "AgentDriver::", what, " for agent ",
                         agent_.id(), " after its last slot");
        }
    }

    //! SyncDriver's round (sync_driver.hpp, run_round): the local slot, K_dep relay hops, the
    //! election, K_dep vote hops, the decision, K_dep announcement hops; two slots a hop.
    void build_schedule() {
        schedule_.clear();
        schedule_.push_back(Phase::local);
        for (std::size_t hop = 0; hop < params_.k_dep; ++hop) {
            schedule_.push_back(Phase::relay_cross);
            schedule_.push_back(Phase::relay_intra);
        }
        elect_after_ = schedule_.size();
        // The ballot rule's own slots, where SyncDriver has them (agent.hpp, CommitRule).
        const bool ballots = params_.commit_rule == CommitRule::every_ballot;
        if (ballots) {
            schedule_.push_back(Phase::vote_own);
        }
        for (std::size_t hop = 0; hop < params_.k_dep; ++hop) {
            schedule_.push_back(Phase::vote_cross);
            schedule_.push_back(Phase::vote_intra);
        }
        decide_after_ = schedule_.size();
        if (ballots) {
            schedule_.push_back(Phase::announce_own);
        }
        for (std::size_t hop = 0; hop < params_.k_dep; ++hop) {
            schedule_.push_back(Phase::announce_cross);
            schedule_.push_back(Phase::announce_intra);
        }
    }

    void begin_round(std::uint32_t round) {
        round_ = round;
        slot_ = 0;
        if (agent_.proposing()) {
            outcome_.proposing_rounds = round;
        }
        agent_.begin_round(round);
    }

    void finish() {
        const auto [choice, source] = agent_.final_choice();
        outcome_.choice = choice;
        outcome_.source = source;
        outcome_.commit = agent_.own_commit();
        outcome_.active = agent_.active();
        outcome_.ended = agent_.ended();
    }

    Agent agent_;
    NegotiationParams params_;
    PacketCodec<Trajectory> codec_{0};
    AgentOutcome<Trajectory> outcome_;
    std::vector<Phase> schedule_;
    std::size_t elect_after_ = 0;
    std::size_t decide_after_ = 0;
    std::uint32_t round_ = 0;
    std::size_t slot_ = 0;  ///< position in schedule_
    bool finished_ = true;
};

//! The swarm's NegotiationResult from every agent's outcome, as SyncDriver would have written it
//! (commits by (round, agent), rounds_run and status by the rules of outcome.hpp). Throws when
//! an agent is missing or appears twice.
template <class Trajectory>
[[nodiscard]] NegotiationResult<Trajectory> swarm_outcome(
    std::span<const AgentOutcome<Trajectory>> agents) {
    NegotiationResult<Trajectory> result;
    const std::size_t n = agents.size();
    result.plan.reset_all(n);
    result.source.assign(n, PlanSource::base);
    std::vector<bool> seen(n, false);
    bool any_active = false;
    bool all_active_ended = true;
    for (const auto& agent : agents) {
        const std::size_t i = agent.agent.index();
        if (i >= n || seen[i]) {
            detail::fail(ErrorCode::invalid_input, "outcome of agent ", agent.agent,
                         i >= n ? " is outside the swarm of " : " appears twice among ", n,
                         " agents");
        }
        seen[i] = true;
        if (agent.choice) {
            result.plan.assign(agent.agent, *agent.choice);
        }
        result.source[i] = agent.source;
        if (agent.commit) {
            result.commits.push_back(*agent.commit);
        }
        if (agent.active) {
            any_active = true;
            all_active_ended = all_active_ended && agent.ended;
        }
        result.rounds_run = std::max<std::size_t>(result.rounds_run, agent.proposing_rounds);
        result.traffic += agent.traffic;
    }
    std::sort(result.commits.begin(), result.commits.end(), [](const auto& a, const auto& b) {
        return a.round != b.round ? a.round < b.round : a.agent < b.agent;
    });
    result.status = negotiation_status(any_active, all_active_ended, result.rounds_run);
    return result;
}

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_AGENT_DRIVER_HPP
