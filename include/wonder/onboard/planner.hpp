//! @file planner.hpp
//! @brief OnboardPlanner: one synchronisation step of a deployable WONDER, from the UAVs' views
//! to the joint plan (`alg:inference_proposal_election`): the negotiation over the A2A graph
//! with a world model and an election, then the fallbacks of the UAVs left uncommitted.
//!
//! 1. Negotiation (wonder::Negotiator) on the OnboardEnvironment with the world model behind the
//!    link guard (link_guard.hpp: a candidate that would leave this UAV or one of its children
//!    without a link to a lower hop count is excluded, so it is never proposed) and the given
//!    election Policy.
//! 2. Fallbacks. A UAV that did not commit takes its best local proposal under the commits it
//!    knows (the paper's joint plan, `subsec:wonder_overview`), with one change that keeps the
//!    guard's guarantee: the uncommitted UAVs choose root-first, by hop count then id, and each
//!    announces its choice to its neighbours (one announcement packet, counted in the traffic),
//!    so a UAV's link check sees the plans its parent and the other lower-hop neighbours have just
//!    chosen. A UAV's context for its
//!    fallback is the commits within K_dep subgraph hops (what the protocol told it) plus the
//!    announced fallbacks of its neighbours.
//! The planner is a function of the views, the messages and the seed: it never sees a radio
//! field or an evaluator (it cannot: onboard/ does not include them).
#ifndef WONDER_ONBOARD_PLANNER_HPP
#define WONDER_ONBOARD_PLANNER_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <optional>
#include <span>
#include <type_traits>
#include <vector>

#include <wonder/concepts/observer.hpp>
#include <wonder/concepts/policy.hpp>
#include <wonder/concepts/world_model.hpp>
#include <wonder/core/ordering.hpp>
#include <wonder/core/params.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/negotiation/codec.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/onboard/link_guard.hpp>
#include <wonder/onboard/onboard_environment.hpp>

namespace wonder::onboard {

//! What one synchronisation step planned, and what it cost on air.
struct OnboardPlan {
    JointPlan plan;
    NegotiationResult<swarm::Trajectory> negotiation;  //!< commits, rounds, traffic
    std::size_t fallback_moves = 0;                    //!< uncommitted UAVs that do not hover
    std::size_t fallback_announcements = 0;
    std::size_t fallback_bits = 0;  //!< bits of the fallback announcements
    //! Proposals excluded by the link guard in the fallback step (every one is counted once).
    std::size_t guarded = 0;
    //! Bits of learned messages outside the negotiation (MAGI's, onboard/magi_planner.hpp).
    std::size_t message_bits = 0;

    [[nodiscard]] std::size_t total_bits() const noexcept {
        return negotiation.traffic.total_bits() + fallback_bits + message_bits;
    }
};

//! Planner options.
struct PlannerOptions {
    NegotiationParams negotiation;  //!< K_c, K_dep, R (`tab:training_params`); seed per call
    bool guard = true;              //!< the link guard (off only for ablations and tests)
    //! Negotiate over faulty A2A links (negotiation/faulty_transport.hpp), seeded per call.
    std::optional<LinkFaults> link_faults;
};

//! A deployable WONDER planner over a world model and an election (file comment). Keeps its
//! Negotiator between calls; one planner serves one thread.
template <class Model, class Pol>
requires WorldModel<Model, OnboardEnvironment> && Policy<Pol, swarm::Trajectory>
class OnboardPlanner {
public:
    OnboardPlanner(const Model& model, Pol policy, PlannerOptions options = {})
        : model_(&model), guarded_(model), policy_(std::move(policy)), options_(options) {
        options_.negotiation.validate();
        if (options_.guard && options_.negotiation.k_dep == 0) {
            wonder::detail::fail(ErrorCode::invalid_argument,
                                 "the link guard needs K_dep >= 1 (simultaneous commits of "
                                 "neighbours would go unchecked)");
        }
    }

    //! The joint plan of the swarm at its current state; `seed` is the round-indexed election
    //! seed every UAV shares. `observer` sees every negotiation round (concepts/observer.hpp).
    template <class Obs = NullObserver>
    requires Observer<std::remove_cvref_t<Obs>, swarm::Trajectory>
    [[nodiscard]] OnboardPlan plan(const OnboardEnvironment& env,
                                   std::uint64_t seed,
                                   Obs&& observer = Obs{}) {
        OnboardPlan out;
        NegotiationParams params = options_.negotiation;
        params.seed = seed;
        params.fallback = Fallback::keep_base;  // fallbacks below, root-first
        NegotiationOptions links;
        links.link_faults = options_.link_faults;
        links.link_seed = derive_seed(seed, 0x11A4ULL);
        if (options_.guard) {
            guarded_negotiator_.run(env, guarded_, policy_, params, out.negotiation, observer,
                                    links);
        } else {
            plain_negotiator_.run(env, *model_, policy_, params, out.negotiation, observer, links);
        }
        const Partition& partition =
            options_.guard ? guarded_negotiator_.partition() : plain_negotiator_.partition();
        assemble(env, partition, out);
        return out;
    }

    [[nodiscard]] const Partition& partition() const noexcept {
        return options_.guard ? guarded_negotiator_.partition() : plain_negotiator_.partition();
    }
    [[nodiscard]] const PlannerOptions& options() const noexcept { return options_; }
    [[nodiscard]] const Pol& policy() const noexcept { return policy_; }
    [[nodiscard]] Pol& policy() noexcept { return policy_; }

private:
    void assemble(const OnboardEnvironment& env, const Partition& partition, OnboardPlan& out) {
        const std::size_t n = env.agent_count();
        out.plan = out.negotiation.plan;
        std::vector<bool> committed(n, false);
        for (const auto& c : out.negotiation.commits) {
            committed[c.agent.index()] = true;
        }
        // Root-first order of the uncommitted UAVs.
        std::vector<std::size_t> order;
        for (std::size_t i = 0; i < n; ++i) {
            if (!committed[i]) {
                order.push_back(i);
            }
        }
        std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
            const auto ha = env.view(agent_at(a)).hops;
            const auto hb = env.view(agent_at(b)).hops;
            return ha != hb ? ha < hb : a < b;
        });
        const auto distance = partition.subgraph_graph().all_distances();
        const std::size_t k_dep = options_.negotiation.k_dep;
        std::vector<std::optional<Commit<swarm::Trajectory>>> fallback(n);
        const PacketCodec<swarm::Trajectory> codec(model_->latent_dim());
        std::vector<Commit<swarm::Trajectory>> context;
        std::vector<std::size_t> ranked;
        for (const std::size_t i : order) {
            const AgentId agent = agent_at(i);
            const auto& candidates = env.candidates(agent);
            if (candidates.empty()) {
                continue;
            }
            const std::size_t home = partition.subgraph_of(agent).index();
            context.clear();
            for (const auto& c : out.negotiation.commits) {
                const std::size_t from = partition.subgraph_of(c.agent).index();
                if (distance[home][from] != Graph::unreachable && distance[home][from] <= k_dep) {
                    context.push_back(c);
                }
            }
            for (const AgentId j : env.neighbours(agent)) {
                if (fallback[j.index()]) {
                    context.push_back(*fallback[j.index()]);
                }
            }
            const auto& neighbours = env.neighbours(agent);
            const AgentView<OnboardEnvironment> view =
                agent_view(env, agent, partition.subgraph_of(agent));
            scores_.reset(candidates.size(), model_->latent_dim(), 0);
            if (options_.guard) {
                guarded_.score(view, context, scores_);
            } else {
                model_->score(view, context, scores_);
            }
            scores_.check(agent);
            for (std::size_t k = 0; k < scores_.size(); ++k) {
                out.guarded += scores_.excluded(k) ? 1 : 0;
            }
            top_k_indices(scores_.scores(), 1, ranked);
            const auto hover = env.hover_candidate(agent);
            std::optional<CandidateIndex> choice;
            if (!ranked.empty()) {
                choice = CandidateIndex{static_cast<CandidateIndex::rep_type>(ranked.front())};
            } else {
                choice = hover;  // the guard admits hovering; without a guard nothing is excluded
            }
            if (!choice) {
                continue;
            }
            out.plan.assign(agent, *choice);
            Commit<swarm::Trajectory> announced{agent, *choice, candidates[choice->index()], 0,
                                                scores_.score(choice->index())};
            fallback[i] = announced;
            if (choice != hover) {
                ++out.fallback_moves;
            }
            // One announcement to the neighbours (a radio multicast), header included.
            if (!neighbours.empty()) {
                BitWriter writer;
                codec.write_header(writer, MessageKind::announce, 0, 1);
                codec.write_announcement(writer, announced);
                ++out.fallback_announcements;
                out.fallback_bits += writer.bit_count();
            }
        }
    }

    const Model* model_;
    LinkSafeModel<Model> guarded_;
    Pol policy_;
    PlannerOptions options_;
    Negotiator<OnboardEnvironment, LinkSafeModel<Model>, Pol> guarded_negotiator_;
    Negotiator<OnboardEnvironment, Model, Pol> plain_negotiator_;
    CandidateScores scores_;
};

}  // namespace wonder::onboard

#endif  // WONDER_ONBOARD_PLANNER_HPP
