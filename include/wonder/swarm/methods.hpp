//! @file methods.hpp
//! @brief The closed-loop methods of `sec:experiments` behind one interface, in an open registry
//! (name -> factory) that users extend with their own (the learned JEPA/PPO methods of a later
//! issue register here the same way).
//!
//! A Method is asked for a Decision at every decision state of an episode (episode.hpp): the
//! lattice positions of the swarm for the next one or more steps. Built-in methods:
//! - `flocking`: the warm-up heuristic (`eq:warmup_dispatch`) continued, one step at a time.
//! - `parallel-exhausted`, `sequential-exhausted`: oracle references (full swarm, true field,
//!   exact J), re-decided at every step over the five primitive actions (`eq:warmup_dispatch`'s
//!   action space): parallel = every UAV's best action with the others hovering, all applied at
//!   once; sequential = UAVs visited in index order, each committing its best action given the
//!   actions already committed this step. "Exhausted" is exhaustive search over a UAV's action
//!   space with the oracle; one step is the finest granularity the simulator has.
//! - `stacca`: the STACCA-style parallel counterfactual plan at every synchronisation step: every
//!   UAV's best H-step counterfactual against the hover base, applied together
//!   (diagnostics::parallel_plan, `eq:ParallelGain`).
//! - `wonder-oracle`: WONDER with the oracle world model (exact Δμ), proposals negotiated over
//!   the A2A graph through wonder::Negotiator (K_c = 3, K_dep = 2, R = 3, best-local fallback),
//!   with the connectivity guard below.
//! - `wonder-oracle-r1`: the same with R = 1 (`w/o Multi-Round Negotiation`).
//! - `wonder-oracle-greedy`: deterministic reduction only (`w/o Election Module`): the greedy
//!   election of reference::GreedyPolicy on the same proposals, and no guard.
//!
//! How WONDER keeps gateway connectivity C = 1 (`eq:constrained_deployment_problem`'s hard
//! constraint): two layers, both oracle checks with RadioEnvironment::evaluate, whose
//! connectivity is the minimum over the plan's H steps.
//! 1. Election (what the paper's election module adds over deterministic reduction). The oracle
//!    model's latent z carries, after the seven normalised Δμ, an eighth entry ΔC = C_min(context
//!    ⊕ candidate) − C_min(context). ConnectivityAwarePolicy elects the best-ranked proposal with
//!    a positive score and ΔC ≥ 0, and ends the negotiation when none is left. It reads only the
//!    proposal packets, as an on-board election would.
//! 2. Assembly. The joint plan (commits plus the uncommitted agents' best-local fallbacks) can
//!    still break C: two commits more than K_dep subgraph hops apart were each checked without
//!    the other, and fallbacks are never checked. If evaluate(plan) shows C_min below the target
//!    min(1, C now), the plan is rebuilt greedily from hovering: commits in (round, agent)
//!    order, then fallbacks in agent order, each kept only if the plan stays at the target.
//!    Hovering keeps the current state, so the target is always reachable: once C = 1 holds at a
//!    synchronisation state, it holds at every later step.
#ifndef WONDER_SWARM_METHODS_HPP
#define WONDER_SWARM_METHODS_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <wonder/concepts/policy.hpp>
#include <wonder/concepts/world_model.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/core/ordering.hpp>
#include <wonder/core/params.hpp>
#include <wonder/core/plan.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/diagnostics/counterfactual.hpp>
#include <wonder/error.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/physics/metrics.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/reference/oracle_model.hpp>
#include <wonder/swarm/flocking.hpp>
#include <wonder/swarm/mobility.hpp>
#include <wonder/swarm/radio_environment.hpp>

namespace wonder::swarm {

// The swarm layer stands on the physics layer and names its types unqualified.
using namespace wonder::physics;

//! Where the episode is when a method decides.
struct DecisionContext {
    std::size_t step = 0;       //!< t of the state the decision starts from
    std::size_t decision = 0;   //!< 0-based index of this decision within the method phase
    std::size_t remaining = 0;  //!< steps left in the episode (>= 1)
    std::uint64_t seed = 0;     //!< derived from the episode seed and the decision index
};

//! What a decision did besides moving the swarm (for records and tables).
struct DecisionStats {
    bool negotiated = false;      //!< a WONDER negotiation ran
    std::size_t commits = 0;      //!< proposals committed by the negotiation
    std::size_t rounds = 0;       //!< negotiation rounds run
    std::size_t proposals = 0;    //!< proposal packets sent
    std::size_t bits = 0;         //!< every bit on air (headers included)
    std::size_t moved = 0;        //!< UAVs whose plan entry is not the base (hover)
    std::size_t evaluations = 0;  //!< exact plan evaluations the method made (oracle cost)
    bool repaired = false;        //!< the connectivity guard rebuilt the plan
    std::size_t dropped = 0;      //!< plan entries the guard dropped
    double planned_score = std::numeric_limits<double>::quiet_NaN();  //!< J of the plan
    double planned_connectivity = 1.0;  //!< min-over-steps C of the plan
};

//! A method's answer: the swarm's positions after each of the next steps.
struct Decision {
    std::vector<std::vector<LatticePoint>> steps;  //!< >= 1 entries of N points
    JointPlan plan;                                //!< the plan behind them, when there is one
    DecisionStats stats;
};

//! A closed-loop method: asked for a Decision at every decision state of an episode. One object
//! serves one episode (it may keep state between decisions); create a fresh one per episode.
class Method {
public:
    virtual ~Method() = default;
    //! The next steps from the environment's current state.
    [[nodiscard]] virtual Decision decide(RadioEnvironment& env, const DecisionContext& ctx) = 0;
};

//! Options every factory receives; a method uses what applies to it.
struct MethodOptions {
    NegotiationParams negotiation;  //!< K_c, K_dep, R, fallback (`tab:training_params`)
    FlockingParams flocking;        //!< for `flocking`
    //! Negotiate over faulty A2A links (negotiation/faulty_transport.hpp), seeded per decision;
    //! the negotiating methods honour it.
    std::optional<LinkFaults> link_faults;
};

//! Builds a method from options.
using MethodFactory = std::function<std::unique_ptr<Method>(const MethodOptions&)>;

//! An open name -> factory registry.
class MethodRegistry {
public:
    struct Entry {
        std::string name;
        std::string description;
        MethodFactory factory;
    };

    //! Registers a method. Throws wonder::Error on an empty name, a name already taken or an
    //! empty factory.
    void add(std::string name, std::string description, MethodFactory factory) {
        if (name.empty()) {
            wonder::detail::fail(ErrorCode::invalid_argument, "method name must not be empty");
        }
        if (!factory) {
            wonder::detail::fail(ErrorCode::invalid_argument, "method '", name,
                                 "' has an empty factory");
        }
        if (contains(name)) {
            wonder::detail::fail(ErrorCode::invalid_argument, "method '", name,
                                 "' is already registered");
        }
        entries_.push_back(Entry{std::move(name), std::move(description), std::move(factory)});
    }

    [[nodiscard]] bool contains(const std::string& name) const {
        return std::any_of(entries_.begin(), entries_.end(),
                           [&](const Entry& e) { return e.name == name; });
    }

    //! A new method. Throws wonder::Error naming the unknown method and the known ones.
    [[nodiscard]] std::unique_ptr<Method> create(const std::string& name,
                                                 const MethodOptions& options = {}) const {
        for (const Entry& e : entries_) {
            if (e.name == name) {
                return e.factory(options);
            }
        }
        wonder::detail::fail(ErrorCode::invalid_argument, "unknown method '", name,
                             "' (known: ", joined_names(), ")");
    }

    //! Registered methods in registration order.
    [[nodiscard]] const std::vector<Entry>& entries() const noexcept { return entries_; }

    //! "a, b, c".
    [[nodiscard]] std::string joined_names() const {
        std::string out;
        for (const Entry& e : entries_) {
            out += out.empty() ? e.name : ", " + e.name;
        }
        return out;
    }

private:
    std::vector<Entry> entries_;
};

// ---- Oracle world model and elections ----------------------------------------------------------

//! Latent width of ConnectivityOracle: seven normalised Δμ and ΔC_min.
inline constexpr std::size_t oracle_latent_dim = metric_count + 1;

//! The oracle world model over a RadioEnvironment: υ = ΔJ exactly (`eq:target_metric_change`),
//! z = (Δ norm μ_1..μ_7, ΔC_min), where C_min is the plan's minimum connectivity over its H
//! steps. Δ are taken against base ⊕ context (the commits the agent knows of).
class ConnectivityOracle : public reference::OracleModel<RadioEnvironment> {
public:
    explicit ConnectivityOracle(RadioEnvironment& env)
        : OracleModel(env,
                      JointPlan(env.agent_count()),
                      reference::OracleLatent::metrics_and_connectivity) {}
};

//! The connectivity-aware election of WONDER (oracle): the best-ranked proposal whose score
//! exceeds `threshold` and whose latent says it does not lower the plan's minimum connectivity
//! (z[7] >= 0); End Negotiation when there is none. A deterministic function of the pool.
struct ConnectivityAwarePolicy {
    float threshold = 0.0F;

    template <class Trajectory>
    [[nodiscard]] Election elect(std::span<const Proposal<Trajectory>> pool,
                                 std::span<const Commit<Trajectory>> /*context*/,
                                 const ElectionInfo& /*info*/) const {
        std::optional<std::size_t> best;
        for (std::size_t i = 0; i < pool.size(); ++i) {
            const auto& p = pool[i];
            const bool keeps_links =
                p.latent.size() > metric_count && p.latent[metric_count] >= -1e-6F;
            if (!keeps_links || !(p.score > threshold)) {
                continue;
            }
            if (!best || RankOrder{}(p, pool[*best])) {
                best = i;
            }
        }
        return best ? Election::pick(*best) : Election::end();
    }
};

namespace detail {

//! Positions after each of the plan's steps.
inline std::vector<std::vector<LatticePoint>> steps_of(const RadioEnvironment& env,
                                                       const JointPlan& plan) {
    return env.plan_steps(plan);
}

//! UAVs whose plan entry is a non-hover candidate.
inline std::size_t moved_count(const RadioEnvironment& env, const JointPlan& plan) {
    std::size_t moved = 0;
    for (std::size_t i = 0; i < plan.agent_count(); ++i) {
        const auto c = plan.choice(agent_at(i));
        if (c && env.hover_candidate(agent_at(i)) != c) {
            ++moved;
        }
    }
    return moved;
}

//! Indices of the candidates of UAV i that make one primitive move and then hover (and the
//! hover candidate): the five-action space expressed in the H-step feasible set.
inline std::vector<CandidateIndex> single_step_candidates(const RadioEnvironment& env,
                                                          std::size_t i) {
    std::vector<CandidateIndex> out;
    const auto& set = env.candidates(agent_at(i));
    for (std::size_t k = 0; k < set.size(); ++k) {
        const Trajectory& tau = set[k];
        bool ok = true;
        for (std::size_t s = 1; s < tau.length; ++s) {
            ok = ok && tau.actions[s] == Action::hover;
        }
        if (ok) {
            out.push_back(CandidateIndex{static_cast<CandidateIndex::rep_type>(k)});
        }
    }
    return out;
}

}  // namespace detail

// ---- Built-in methods -------------------------------------------------------------------------

//! `flocking`: the warm-up heuristic continued (`eq:warmup_dispatch`).
class FlockingMethod final : public Method {
public:
    explicit FlockingMethod(FlockingParams params) : params_(params) { params_.validate(); }

    [[nodiscard]] Decision decide(RadioEnvironment& env, const DecisionContext&) override {
        Flocking flock(env.lattice(), env.links(), env.scene().gateway, params_);
        std::vector<LatticePoint> next(env.positions().begin(), env.positions().end());
        flock.step(next);
        Decision d;
        d.steps.push_back(std::move(next));
        d.plan = JointPlan(env.agent_count());
        return d;
    }

private:
    FlockingParams params_;
};

//! `parallel-exhausted` / `sequential-exhausted`: per-step oracle search over the five actions
//! (file comment).
class ExhaustedMethod final : public Method {
public:
    explicit ExhaustedMethod(bool sequential) : sequential_(sequential) {}

    [[nodiscard]] Decision decide(RadioEnvironment& env, const DecisionContext&) override {
        const std::size_t n = env.agent_count();
        Decision d;
        JointPlan base(n);
        JointPlan plan(n);
        double base_score = env.evaluate(base).score;
        ++d.stats.evaluations;
        for (std::size_t i = 0; i < n; ++i) {
            const JointPlan& against = sequential_ ? plan : base;
            double best = base_score;
            std::optional<CandidateIndex> pick;
            for (const CandidateIndex k : detail::single_step_candidates(env, i)) {
                const double s = env.evaluate(against.with(agent_at(i), k)).score;
                ++d.stats.evaluations;
                // Strictly better than hovering: a UAV with nothing to gain stays.
                if (s > best + 1e-12) {
                    best = s;
                    pick = k;
                }
            }
            if (pick) {
                plan.assign(agent_at(i), *pick);
                if (sequential_) {
                    base_score = best;
                }
            }
        }
        const PlanValue v = env.evaluate(plan);
        d.stats.planned_score = v.score;
        d.stats.planned_connectivity = v.connectivity;
        d.stats.moved = detail::moved_count(env, plan);
        auto steps = detail::steps_of(env, plan);
        d.steps.push_back(steps.empty() ? std::vector<LatticePoint>(env.positions().begin(),
                                                                    env.positions().end())
                                        : steps.front());
        d.plan = std::move(plan);
        return d;
    }

private:
    bool sequential_;
};

//! `stacca`: the STACCA-style parallel counterfactual plan at every synchronisation step.
class ParallelCounterfactualMethod final : public Method {
public:
    [[nodiscard]] Decision decide(RadioEnvironment& env, const DecisionContext&) override {
        const JointPlan base(env.agent_count());
        const auto set = diagnostics::counterfactual_best(env, env, base);
        Decision d;
        d.plan = diagnostics::parallel_plan(set);
        const PlanValue v = env.evaluate(d.plan);
        d.stats.evaluations = 2;
        for (const auto& g : set.gains) {
            d.stats.evaluations += g.size();
        }
        d.stats.planned_score = v.score;
        d.stats.planned_connectivity = v.connectivity;
        d.stats.moved = detail::moved_count(env, d.plan);
        d.steps = detail::steps_of(env, d.plan);
        return d;
    }
};

namespace detail {

//! The Decision of a finished negotiation: its plan, through the connectivity guard (file
//! comment, layer 2) when `guard` is set, with the negotiation's statistics. `evaluations` is
//! what the world model spent (exact evaluations; 0 for a learned one).
[[nodiscard]] inline Decision negotiated_decision(RadioEnvironment& env,
                                                  const NegotiationResult<Trajectory>& result,
                                                  std::size_t evaluations,
                                                  bool guard) {
    const std::size_t n = env.agent_count();
    Decision d;
    d.stats.negotiated = true;
    d.stats.commits = result.commits.size();
    d.stats.rounds = result.rounds_run;
    d.stats.proposals = result.traffic.total_proposals();
    d.stats.bits = result.traffic.total_bits();
    d.plan = result.plan;
    PlanValue v = env.evaluate(d.plan);
    ++evaluations;
    const double target = std::min(1.0, env.network().connectivity);
    if (guard && v.connectivity < target - 1e-12) {
        d.stats.repaired = true;
        JointPlan rebuilt(n);
        std::vector<std::size_t> order;
        std::vector<bool> seen(n, false);
        for (const auto& c : result.commits) {
            order.push_back(c.agent.index());
            seen[c.agent.index()] = true;
        }
        for (std::size_t i = 0; i < n; ++i) {
            if (!seen[i] && d.plan.has_choice(agent_at(i))) {
                order.push_back(i);
            }
        }
        for (const std::size_t i : order) {
            JointPlan trial = rebuilt.with(agent_at(i), *d.plan.choice(agent_at(i)));
            const PlanValue tv = env.evaluate(trial);
            ++evaluations;
            if (tv.connectivity >= target - 1e-12) {
                rebuilt = std::move(trial);
            } else {
                ++d.stats.dropped;
            }
        }
        d.plan = std::move(rebuilt);
        v = env.evaluate(d.plan);
        ++evaluations;
    }
    d.stats.evaluations = evaluations;
    d.stats.planned_score = v.score;
    d.stats.planned_connectivity = v.connectivity;
    d.stats.moved = moved_count(env, d.plan);
    d.steps = steps_of(env, d.plan);
    return d;
}

}  // namespace detail

//! WONDER with the oracle world model, over wonder::Negotiator; `Pol` is the election. With
//! `guard`, the assembled plan goes through the connectivity guard (file comment, layer 2).
template <class Pol>
class WonderOracleMethod final : public Method {
public:
    WonderOracleMethod(NegotiationParams params,
                       Pol policy,
                       bool guard,
                       std::optional<LinkFaults> link_faults = std::nullopt)
        : params_(params), policy_(policy), guard_(guard) {
        params_.validate();
        options_.link_faults = link_faults;
    }

    [[nodiscard]] Decision decide(RadioEnvironment& env, const DecisionContext& ctx) override {
        ConnectivityOracle model(env);
        NegotiationParams params = params_;
        params.seed = ctx.seed;
        options_.link_seed = derive_seed(ctx.seed, 0x11A4ULL);
        negotiator_.run(env, model, policy_, params, result_, NullObserver{}, options_);
        return detail::negotiated_decision(env, result_, model.evaluations(), guard_);
    }

    //! The negotiation result of the last decision.
    [[nodiscard]] const NegotiationResult<Trajectory>& last_result() const noexcept {
        return result_;
    }

private:
    NegotiationParams params_;
    Pol policy_;
    bool guard_;
    NegotiationOptions options_;
    // Reused across the episode's synchronisation steps: a warm Negotiator allocates nothing.
    Negotiator<RadioEnvironment, ConnectivityOracle, Pol> negotiator_;
    NegotiationResult<Trajectory> result_;
};

//! The registry with every built-in method (file comment), in the order tables list them.
[[nodiscard]] inline MethodRegistry builtin_methods() {
    MethodRegistry r;
    r.add("flocking", "the warm-up flocking heuristic continued (eq:warmup_dispatch)",
          [](const MethodOptions& o) { return std::make_unique<FlockingMethod>(o.flocking); });
    r.add("parallel-exhausted",
          "oracle: every step, each UAV's best of the five actions with the others hovering, "
          "applied together",
          [](const MethodOptions&) { return std::make_unique<ExhaustedMethod>(false); });
    r.add("sequential-exhausted",
          "oracle: every step, UAVs in index order each commit their best action given the "
          "earlier ones",
          [](const MethodOptions&) { return std::make_unique<ExhaustedMethod>(true); });
    r.add("stacca", "STACCA-style parallel counterfactual plan every H steps (eq:ParallelGain)",
          [](const MethodOptions&) { return std::make_unique<ParallelCounterfactualMethod>(); });
    r.add("wonder-oracle",
          "WONDER, oracle world model, connectivity-aware election and guard (K_c, K_dep, R)",
          [](const MethodOptions& o) {
              return std::make_unique<WonderOracleMethod<ConnectivityAwarePolicy>>(
                  o.negotiation, ConnectivityAwarePolicy{}, true, o.link_faults);
          });
    r.add("wonder-oracle-r1", "WONDER (oracle) w/o multi-round negotiation: R = 1",
          [](const MethodOptions& o) {
              NegotiationParams p = o.negotiation;
              p.rounds = 1;
              return std::make_unique<WonderOracleMethod<ConnectivityAwarePolicy>>(
                  p, ConnectivityAwarePolicy{}, true, o.link_faults);
          });
    r.add("wonder-oracle-greedy",
          "WONDER (oracle) w/o election module: greedy deterministic reduction, no guard",
          [](const MethodOptions& o) {
              return std::make_unique<WonderOracleMethod<reference::GreedyPolicy>>(
                  o.negotiation, reference::GreedyPolicy{}, false, o.link_faults);
          });
    return r;
}

}  // namespace wonder::swarm

#endif  // WONDER_SWARM_METHODS_HPP
