//! @file centralised.hpp
//! @brief The negotiation computed centrally from Algorithm 1, with no messages: the oracle the
//! protocol is tested against.
//!
//! Written from the paper's loop (`alg:inference_proposal_election`) and SPEC §1's rules, with
//! global data and none of the protocol's machinery: each round ranks every proposing agent's
//! whole feasible set by one full sort, takes subgraph Top-K_c, forms each subgraph's view as
//! Top-K_c of the pools of all subgraphs within K_dep hops (by breadth-first distance), elects,
//! and commits a proposal when every subgraph within K_dep hops of its home elected it. A
//! subgraph's context holds the commits from subgraphs within K_dep hops of it.
#ifndef WONDER_REFERENCE_CENTRALISED_HPP
#define WONDER_REFERENCE_CENTRALISED_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <type_traits>
#include <vector>

#include <wonder/concepts/observer.hpp>
#include <wonder/concepts/policy.hpp>
#include <wonder/concepts/world_model.hpp>
#include <wonder/core/graph.hpp>
#include <wonder/core/ordering.hpp>
#include <wonder/core/params.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/negotiation/local_view.hpp>
#include <wonder/negotiation/outcome.hpp>
#include <wonder/negotiation/partition.hpp>

namespace wonder::reference {

template <Environment E, class Model, class Pol, class Obs = NullObserver>
requires WorldModel<Model, E> && Policy<Pol, trajectory_t<E>> &&
         Observer<std::remove_cvref_t<Obs>, trajectory_t<E>>
NegotiationResult<trajectory_t<E>> negotiate_centralised(const E& env,
                                                         const Model& model,
                                                         const Pol& policy,
                                                         const Partition& partition,
                                                         const NegotiationParams& params,
                                                         Obs&& observer = Obs{}) {
    using T = trajectory_t<E>;
    params.validate();
    const std::size_t n = env.agent_count();
    const std::size_t subgraphs = partition.subgraph_count();
    const auto distance = partition.subgraph_graph().all_distances();
    auto within = [&](std::size_t a, std::size_t b) {
        return distance[a][b] != Graph::unreachable && distance[a][b] <= params.k_dep;
    };

    std::vector<LocalKnowledge<E>> agents;
    for (std::size_t i = 0; i < n; ++i) {
        agents.push_back(local_knowledge(env, agent_at(i), partition));
    }
    std::vector<bool> committed(n, false);
    std::vector<std::optional<Commit<T>>> commit_of(n);
    std::vector<bool> ended(subgraphs, false);
    std::vector<std::vector<Commit<T>>> context(subgraphs);
    NegotiationResult<T> result;
    CandidateScores scores;

    // Every candidate of agent i as a proposal, ranked by the one total order.
    auto rank_all = [&](std::size_t i) {
        const auto& local = agents[i];
        std::vector<Proposal<T>> ranked;
        if (local.candidates.empty()) {
            return ranked;
        }
        scores.reset(local.candidates.size(), model.latent_dim(), 0);
        model.score(local.view(), std::span<const Commit<T>>(context[local.subgraph.index()]),
                    scores);
        scores.check(local.agent);
        for (std::size_t k = 0; k < local.candidates.size(); ++k) {
            if (excluded_score(scores.score(k))) {
                continue;  // never proposed, never a fallback
            }
            const auto latent = scores.latent(k);
            ranked.push_back({local.agent, CandidateIndex{static_cast<std::uint32_t>(k)},
                              scores.score(k), local.candidates[k],
                              std::vector<float>(latent.begin(), latent.end())});
        }
        std::sort(ranked.begin(), ranked.end(), RankOrder{});
        return ranked;
    };
    auto truncate = [&](std::vector<Proposal<T>>& items) {
        std::sort(items.begin(), items.end(), RankOrder{});
        if (items.size() > params.k_c) {
            items.resize(params.k_c);
        }
    };

    for (std::uint32_t round = 1; round <= params.rounds; ++round) {
        bool anyone = false;
        for (std::size_t i = 0; i < n; ++i) {
            anyone = anyone || (!committed[i] && !ended[agents[i].subgraph.index()]);
        }
        if (!anyone) {
            break;
        }
        RoundRecord<T> record;
        record.round = round;
        record.local.resize(n);
        // Local Top-K_c of every proposing agent.
        for (std::size_t i = 0; i < n; ++i) {
            if (committed[i] || ended[agents[i].subgraph.index()]) {
                continue;
            }
            record.local[i] = rank_all(i);
            if (record.local[i].size() > params.k_c) {
                record.local[i].resize(params.k_c);
            }
        }
        // Subgraph reduction.
        record.pools.resize(subgraphs);
        for (std::size_t i = 0; i < n; ++i) {
            auto& pool = record.pools[agents[i].subgraph.index()];
            pool.insert(pool.end(), record.local[i].begin(), record.local[i].end());
        }
        for (auto& pool : record.pools) {
            truncate(pool);
        }
        // Relay-bounded aggregation.
        record.views.resize(subgraphs);
        for (std::size_t s = 0; s < subgraphs; ++s) {
            for (std::size_t m = 0; m < subgraphs; ++m) {
                if (within(s, m)) {
                    record.views[s].insert(record.views[s].end(), record.pools[m].begin(),
                                           record.pools[m].end());
                }
            }
            truncate(record.views[s]);
        }
        // Election per subgraph.
        record.votes.resize(subgraphs);
        const ElectionInfo info{round, static_cast<std::uint32_t>(params.rounds),
                                derive_seed(params.seed, round)};
        std::vector<bool> ending(subgraphs, false);
        for (std::size_t s = 0; s < subgraphs; ++s) {
            const auto& view = record.views[s];
            if (ended[s] || view.empty()) {
                continue;
            }
            const Election election = policy.elect(std::span<const Proposal<T>>(view),
                                                   std::span<const Commit<T>>(context[s]), info);
            if (election.is_end()) {
                record.votes[s] = {VoteKind::end, {}};
                ending[s] = true;
            } else {
                if (election.index() >= view.size()) {
                    detail::fail(ErrorCode::model_error, "policy elected position ",
                                 election.index(), " of a pool of ", view.size());
                }
                record.votes[s] = {VoteKind::proposal, view[election.index()].key()};
            }
        }
        // Commit rule: every subgraph within K_dep hops of the home elects it (or abstains).
        for (std::size_t s = 0; s < subgraphs; ++s) {
            const SubgraphVote vote = record.votes[s];
            if (vote.kind != VoteKind::proposal ||
                partition.subgraph_of(vote.key.agent).index() != s) {
                continue;
            }
            bool unanimous = true;
            for (std::size_t m = 0; m < subgraphs; ++m) {
                if (within(s, m) && record.votes[m].kind == VoteKind::proposal &&
                    record.votes[m].key != vote.key) {
                    unanimous = false;
                }
            }
            if (!unanimous) {
                continue;
            }
            const auto& view = record.views[s];
            const auto winner = std::find_if(view.begin(), view.end(),
                                             [&](const auto& p) { return p.key() == vote.key; });
            record.commits.push_back(
                {winner->agent, winner->candidate, winner->trajectory, round, winner->score});
        }
        std::sort(record.commits.begin(), record.commits.end(),
                  [](const auto& a, const auto& b) { return a.key() < b.key(); });
        if constexpr (!std::is_same_v<std::remove_cvref_t<Obs>, NullObserver>) {
            observer.on_round(record);
        }
        for (const auto& commit : record.commits) {
            const std::size_t home = partition.subgraph_of(commit.agent).index();
            for (std::size_t m = 0; m < subgraphs; ++m) {
                if (within(home, m)) {
                    context[m].push_back(commit);
                }
            }
            committed[commit.agent.index()] = true;
            commit_of[commit.agent.index()] = commit;
            result.commits.push_back(commit);
        }
        for (std::size_t s = 0; s < subgraphs; ++s) {
            ended[s] = ended[s] || ending[s];
        }
        result.rounds_run = round;
    }

    // Joint plan: commits, then the fallback for agents still uncommitted.
    result.plan = JointPlan(n);
    result.source.assign(n, PlanSource::base);
    bool any_active = false;
    bool all_active_ended = true;
    for (std::size_t i = 0; i < n; ++i) {
        const AgentId agent = agent_at(i);
        if (committed[i]) {
            result.plan.assign(agent, commit_of[i]->candidate);
            result.source[i] = PlanSource::committed;
            continue;
        }
        any_active = true;
        all_active_ended = all_active_ended && ended[agents[i].subgraph.index()];
        if (params.fallback == Fallback::best_local && !agents[i].candidates.empty()) {
            const auto ranked = rank_all(i);
            if (!ranked.empty()) {  // else every candidate was excluded: the base plan
                result.plan.assign(agent, ranked.front().candidate);
                result.source[i] = PlanSource::best_local;
            }
        } else if (params.fallback == Fallback::hover) {
            if (!agents[i].hover) {
                detail::fail(ErrorCode::invalid_argument,
                             "Fallback::hover needs an environment with hover_candidate(); "
                             "agent ",
                             agent, " has none");
            }
            result.plan.assign(agent, *agents[i].hover);
            result.source[i] = PlanSource::hover;
        }
    }
    result.status = negotiation_status(any_active, all_active_ended, result.rounds_run);
    observer.on_finish(result);
    return result;
}

}  // namespace wonder::reference

#endif  // WONDER_REFERENCE_CENTRALISED_HPP
