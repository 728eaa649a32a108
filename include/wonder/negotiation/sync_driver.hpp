//! @file sync_driver.hpp
//! @brief Runs the agents' schedule slot by slot over any Transport and assembles the plan.
//!
//! The driver is the simulator's stand-in for time: it tells every agent which slot it is,
//! passes each transmission to the Transport and each inbox back. It never reads an agent's
//! messages and never gives an agent anything but its own LocalKnowledge. The only global fact
//! it uses is whether any agent will still propose, to skip rounds in which nothing would be
//! sent (an idle round changes no state). A round is always slots_per_round(params) slots, so a
//! negotiation ends within R times that whatever the links do. A driver keeps its agents and
//! buffers between runs, so repeated negotiations (one per synchronisation step) allocate nothing
//! once warm.
#ifndef WONDER_NEGOTIATION_SYNC_DRIVER_HPP
#define WONDER_NEGOTIATION_SYNC_DRIVER_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include <wonder/concepts/observer.hpp>
#include <wonder/concepts/transport.hpp>
#include <wonder/config.hpp>
#include <wonder/negotiation/agent.hpp>
#include <wonder/negotiation/partition.hpp>

namespace wonder {

template <Environment E, class Model, class Pol>
requires WorldModel<Model, E> && Policy<Pol, trajectory_t<E>>
class SyncDriver {
public:
    using Trajectory = trajectory_t<E>;
    using Agent = NegotiationAgent<E, Model, Pol>;

    //! Negotiates over `transport`, whose links must be the environment's A2A graph, and
    //! writes the outcome into `result` (reusing its storage).
    template <Transport T, class Obs>
    requires Observer<Obs, Trajectory>
    void run(T& transport,
             const E& env,
             const Model& model,
             const Pol& policy,
             const Partition& partition,
             const NegotiationParams& params,
             Obs& observer,
             NegotiationResult<Trajectory>& result) {
        params.validate();
        if (partition.agent_count() != env.agent_count()) {
            detail::fail(ErrorCode::invalid_input, "partition covers ", partition.agent_count(),
                         " agents but the environment has ", env.agent_count());
        }
        codec_ = PacketCodec<Trajectory>(model.latent_dim());
        agents_.resize(env.agent_count());
        for (std::size_t i = 0; i < agents_.size(); ++i) {
            agents_[i].prepare(env, agent_at(i), partition, model, policy, params, codec_);
        }
        result.commits.clear();
        result.traffic = Traffic{};
        result.rounds_run = 0;
        result.incomplete_rounds.assign(agents_.size(), 0);
        result.stale_messages = 0;
        for (std::uint32_t round = 1; round <= params.rounds; ++round) {
            const bool anyone_proposing = std::any_of(agents_.begin(), agents_.end(),
                                                      [](const Agent& a) { return a.proposing(); });
            if (!anyone_proposing) {
                break;
            }
            run_round(transport, partition, params, observer, round, result);
        }
        finish(observer, result);
    }

    //! The agents of the last run, for inspection.
    [[nodiscard]] std::span<const Agent> agents() const noexcept { return agents_; }

private:
    template <class Obs>
    static constexpr bool recording = !std::is_same_v<Obs, NullObserver>;

    template <Transport T>
    void slot(T& transport, Phase phase) {
        for (Agent& agent : agents_) {
            if (auto message = agent.send(phase)) {
                transport.send(agent.id(), message->to, message->bytes, message->bits);
                const auto k = static_cast<std::size_t>(message->kind);
                round_traffic_.transmissions[k] += 1;
                round_traffic_.deliveries[k] += message->to.size();
                round_traffic_.bits_sent[k] += message->bits;
                round_traffic_.proposals_sent[k] += message->proposals;
                round_traffic_.proposal_bits_sent[k] += message->proposal_bits;
            }
        }
        transport.deliver();
        for (Agent& agent : agents_) {
            agent.receive(phase, transport.inbox(agent.id()));
        }
    }

    template <Transport T, class Obs>
    void run_round(T& transport,
                   const Partition& partition,
                   const NegotiationParams& params,
                   Obs& observer,
                   std::uint32_t round,
                   NegotiationResult<Trajectory>& result) {
        round_traffic_ = Traffic{};
        for (Agent& agent : agents_) {
            agent.begin_round(round);
        }
        slot(transport, Phase::local);
        if constexpr (recording<Obs>) {
            for (Agent& agent : agents_) {
                agent.snapshot_pool();
            }
        }
        for (std::size_t hop = 0; hop < params.k_dep; ++hop) {
            slot(transport, Phase::relay_cross);
            slot(transport, Phase::relay_intra);
        }
        for (Agent& agent : agents_) {
            agent.elect();
        }
        const bool ballots = params.commit_rule == CommitRule::every_ballot;
        if (ballots) {
            slot(transport, Phase::vote_own);
        }
        for (std::size_t hop = 0; hop < params.k_dep; ++hop) {
            slot(transport, Phase::vote_cross);
            slot(transport, Phase::vote_intra);
        }
        for (Agent& agent : agents_) {
            agent.decide();
        }
        if (ballots) {
            slot(transport, Phase::announce_own);
        }
        for (std::size_t hop = 0; hop < params.k_dep; ++hop) {
            slot(transport, Phase::announce_cross);
            slot(transport, Phase::announce_intra);
        }
        const std::size_t first_commit = result.commits.size();
        for (Agent& agent : agents_) {
            if (agent.committed_this_round()) {
                result.commits.push_back(*agent.own_commit());
            }
        }
        for (const Agent& agent : agents_) {
            const ViewGaps& gaps = agent.gaps();
            result.stale_messages += gaps.stale_messages;
            if (!gaps.complete()) {
                result.incomplete_rounds[agent.id().index()] += 1;
            }
        }
        if constexpr (recording<Obs>) {
            observer.on_round(make_record(partition, round, result, first_commit));
        }
        for (Agent& agent : agents_) {
            agent.end_round();
        }
        result.traffic += round_traffic_;
        result.rounds_run = round;
    }

    RoundRecord<Trajectory> make_record(const Partition& partition,
                                        std::uint32_t round,
                                        const NegotiationResult<Trajectory>& result,
                                        std::size_t first_commit) const {
        RoundRecord<Trajectory> record;
        record.round = round;
        record.traffic = round_traffic_;
        record.commits.assign(result.commits.begin() + static_cast<std::ptrdiff_t>(first_commit),
                              result.commits.end());
        for (const Agent& agent : agents_) {
            const auto local = agent.local_proposals();
            record.local.emplace_back(local.begin(), local.end());
            record.gaps.push_back(agent.gaps());
        }
        const std::size_t subgraphs = partition.subgraph_count();
        record.pools.resize(subgraphs);
        record.views.resize(subgraphs);
        record.votes.resize(subgraphs);
        for (std::size_t s = 0; s < subgraphs; ++s) {
            const auto members = partition.members(SubgraphId{static_cast<std::uint32_t>(s)});
            const Agent& first = agents_[members.front().index()];
            record.pools[s].assign(first.reduced_pool().begin(), first.reduced_pool().end());
            record.views[s].assign(first.pool().begin(), first.pool().end());
            // Over faulty links members may disagree (tests check agreement over reliable ones).
            record.votes[s] = first.vote();
        }
        return record;
    }

    template <class Obs>
    void finish(Obs& observer, NegotiationResult<Trajectory>& result) {
        const std::size_t n = agents_.size();
        result.plan.reset_all(n);
        result.source.assign(n, PlanSource::base);
        bool any_active = false;
        bool all_active_ended = true;
        for (Agent& agent : agents_) {
            if (agent.active()) {
                any_active = true;
                all_active_ended = all_active_ended && agent.ended();
            }
            const auto [choice, source] = agent.final_choice();
            if (choice) {
                result.plan.assign(agent.id(), *choice);
            }
            result.source[agent.id().index()] = source;
        }
        result.status = negotiation_status(any_active, all_active_ended, result.rounds_run);
        observer.on_finish(result);
    }

    std::vector<Agent> agents_;
    PacketCodec<Trajectory> codec_{0};
    Traffic round_traffic_;
};

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_SYNC_DRIVER_HPP
