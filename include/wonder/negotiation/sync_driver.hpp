//! @file sync_driver.hpp
//! @brief Runs the agents' schedule slot by slot over any Transport and assembles the plan.
//!
//! The driver is the simulator's stand-in for time: it tells every agent which slot it is,
//! passes each transmission to the Transport and each inbox back. It never reads an agent's
//! messages and never gives an agent anything but its own LocalKnowledge. The only global fact
//! it uses is whether any agent will still propose, to skip rounds in which nothing would be
//! sent (an idle round changes no state).
#ifndef WONDER_NEGOTIATION_SYNC_DRIVER_HPP
#define WONDER_NEGOTIATION_SYNC_DRIVER_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include <wonder/concepts/observer.hpp>
#include <wonder/concepts/transport.hpp>
#include <wonder/config.hpp>
#include <wonder/negotiation/agent.hpp>
#include <wonder/negotiation/partition.hpp>

namespace wonder {

//! Drives one negotiation of `agents` over `transport`.
template <Environment E, class Model, class Pol, Transport T, class Obs>
    requires Observer<std::remove_cvref_t<Obs>, trajectory_t<E>>
class SyncDriver {
public:
    using Trajectory = trajectory_t<E>;
    using Agent = NegotiationAgent<E, Model, Pol>;

    SyncDriver(std::vector<Agent>& agents,
               const Partition& partition,
               const NegotiationParams& params,
               T& transport,
               Obs& observer)
        : agents_(&agents),
          partition_(&partition),
          params_(params),
          transport_(&transport),
          observer_(&observer) {}

    NegotiationResult<Trajectory> run() {
        NegotiationResult<Trajectory> result;
        for (std::uint32_t round = 1; round <= params_.rounds; ++round) {
            const bool anyone_proposing = std::any_of(agents_->begin(), agents_->end(),
                                                      [](const Agent& a) { return a.proposing(); });
            if (!anyone_proposing) {
                break;
            }
            run_round(round, result);
        }
        finish(result);
        return result;
    }

private:
    static constexpr bool recording = !std::is_same_v<std::remove_cvref_t<Obs>, NullObserver>;

    void slot(Phase phase) {
        for (Agent& agent : *agents_) {
            if (auto message = agent.send(phase)) {
                transport_->send(agent.id(), message->to, message->bytes, message->bits);
                const auto k = static_cast<std::size_t>(message->kind);
                round_traffic_.transmissions[k] += 1;
                round_traffic_.deliveries[k] += message->to.size();
                round_traffic_.bits_sent[k] += message->bits;
                round_traffic_.proposals_sent[k] += message->proposals;
                round_traffic_.proposal_bits_sent[k] += message->proposal_bits;
            }
        }
        transport_->deliver();
        for (Agent& agent : *agents_) {
            agent.receive(phase, transport_->inbox(agent.id()));
        }
    }

    void run_round(std::uint32_t round, NegotiationResult<Trajectory>& result) {
        round_traffic_ = Traffic{};
        for (Agent& agent : *agents_) {
            agent.begin_round(round);
        }
        slot(Phase::local);
        if constexpr (recording) {
            for (Agent& agent : *agents_) {
                agent.snapshot_pool();
            }
        }
        for (std::size_t hop = 0; hop < params_.k_dep; ++hop) {
            slot(Phase::relay_cross);
            slot(Phase::relay_intra);
        }
        for (Agent& agent : *agents_) {
            agent.elect();
        }
        for (std::size_t hop = 0; hop < params_.k_dep; ++hop) {
            slot(Phase::vote_cross);
            slot(Phase::vote_intra);
        }
        for (Agent& agent : *agents_) {
            agent.decide();
        }
        for (std::size_t hop = 0; hop < params_.k_dep; ++hop) {
            slot(Phase::announce_cross);
            slot(Phase::announce_intra);
        }
        std::vector<Commit<Trajectory>> commits;
        for (Agent& agent : *agents_) {
            if (agent.committed_this_round()) {
                commits.push_back(*agent.own_commit());
            }
        }
        if constexpr (recording) {
            observer_->on_round(make_record(round, commits));
        }
        for (Agent& agent : *agents_) {
            agent.end_round();
        }
        result.commits.insert(result.commits.end(), commits.begin(), commits.end());
        result.traffic += round_traffic_;
        result.rounds_run = round;
    }

    RoundRecord<Trajectory> make_record(std::uint32_t round,
                                        const std::vector<Commit<Trajectory>>& commits) const {
        RoundRecord<Trajectory> record;
        record.round = round;
        record.traffic = round_traffic_;
        record.commits = commits;
        for (const Agent& agent : *agents_) {
            const auto local = agent.local_proposals();
            record.local.emplace_back(local.begin(), local.end());
        }
        const std::size_t subgraphs = partition_->subgraph_count();
        record.pools.resize(subgraphs);
        record.views.resize(subgraphs);
        record.votes.resize(subgraphs);
        for (std::size_t s = 0; s < subgraphs; ++s) {
            const auto members = partition_->members(SubgraphId{static_cast<std::uint32_t>(s)});
            const Agent& first = (*agents_)[members.front().index()];
            record.pools[s].assign(first.reduced_pool().begin(), first.reduced_pool().end());
            record.views[s].assign(first.pool().begin(), first.pool().end());
            record.votes[s] = first.vote();
            for (const AgentId member : members) {
                const Agent& other = (*agents_)[member.index()];
                WONDER_ASSERT(
                    std::ranges::equal(other.pool(), first.pool()) && other.vote() == first.vote(),
                    "members of one subgraph disagree on its pool or vote");
            }
        }
        return record;
    }

    void finish(NegotiationResult<Trajectory>& result) {
        const std::size_t n = agents_->size();
        result.plan = JointPlan(n);
        result.source.assign(n, PlanSource::base);
        bool any_active = false;
        bool all_active_ended = true;
        for (Agent& agent : *agents_) {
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
        if (!any_active) {
            result.status = NegotiationStatus::all_committed;
        } else if (all_active_ended && result.rounds_run > 0) {
            result.status = NegotiationStatus::ended;
        } else {
            result.status = NegotiationStatus::round_limit;
        }
        observer_->on_finish(result);
    }

    std::vector<Agent>* agents_;
    const Partition* partition_;
    NegotiationParams params_;
    T* transport_;
    Obs* observer_;
    Traffic round_traffic_;
};

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_SYNC_DRIVER_HPP
