//! @file negotiate.hpp
//! @brief Running a WONDER negotiation as a protocol between agents: one call, or a reusable
//! Negotiator for one negotiation per synchronisation step.
//!
//! @code
//! wonder::reference::ToyEnvironment env(instance);          // your Environment
//! wonder::reference::OracleModel model(env);                // your WorldModel
//! wonder::reference::GreedyPolicy policy;                   // your Policy
//! auto result = wonder::negotiate(env, model, policy, wonder::NegotiationParams{});
//! // result.plan: the joint plan; result.traffic: what crossed the air
//! @endcode
#ifndef WONDER_NEGOTIATION_NEGOTIATE_HPP
#define WONDER_NEGOTIATION_NEGOTIATE_HPP

#include <cstdint>
#include <optional>
#include <type_traits>
#include <utility>

#include <wonder/concepts/observer.hpp>
#include <wonder/negotiation/agent.hpp>
#include <wonder/negotiation/faulty_transport.hpp>
#include <wonder/negotiation/memory_transport.hpp>
#include <wonder/negotiation/partition.hpp>
#include <wonder/negotiation/sync_driver.hpp>

namespace wonder {

//! Options that are not negotiation parameters.
struct NegotiationOptions {
    //! Subgraphs to use instead of the Environment's or the clique partition.
    std::optional<Partition> partition;
    //! Shuffle every inbox's arrival order (the result must not change; for tests).
    bool shuffle_arrivals = false;
    std::uint64_t shuffle_seed = 0;
    //! Negotiate over faulty links (faulty_transport.hpp) with these faults on every link,
    //! drawn from `link_seed`; pair with CommitRule::every_ballot to keep commits safe. Such a
    //! run allocates (late deliveries are copied).
    std::optional<LinkFaults> link_faults;
    std::uint64_t link_seed = 0;
};

//! Negotiates in memory over the environment's A2A graph, again and again, keeping the graph,
//! partition, transport, agents and their buffers between runs. With a world model and policy
//! that do not allocate, a warm Negotiator's run allocates nothing (tested with a counting
//! allocator). One Negotiator serves one thread.
template <Environment E, class Model, class Pol>
requires WorldModel<Model, E> && Policy<Pol, trajectory_t<E>>
class Negotiator {
public:
    using Trajectory = trajectory_t<E>;

    template <class Obs = NullObserver>
    requires Observer<std::remove_cvref_t<Obs>, Trajectory>
    void run(const E& env,
             const Model& model,
             const Pol& policy,
             const NegotiationParams& params,
             NegotiationResult<Trajectory>& result,
             Obs&& observer = Obs{},
             const NegotiationOptions& options = {}) {
        params.validate();
        a2a_graph_into(env, graph_);
        const Partition* partition = &partition_;
        if (options.partition) {
            options.partition->validate_against(graph_);
            partition = &*options.partition;
        } else if constexpr (PartitionedEnvironment<E>) {
            env.partition().validate_against(graph_);
            partition = &env.partition();
        } else {
            partition_.rebuild_cliques(graph_);
        }
        transport_.reset(graph_);
        if (options.shuffle_arrivals) {
            transport_.shuffle_arrivals(options.shuffle_seed);
        }
        if (options.link_faults) {
            FaultyTransport<InMemoryTransport> links(transport_, options.link_seed,
                                                     *options.link_faults);
            driver_.run(links, env, model, policy, *partition, params, observer, result);
            return;
        }
        driver_.run(transport_, env, model, policy, *partition, params, observer, result);
    }

    //! The A2A graph and partition of the last run.
    [[nodiscard]] const Graph& graph() const noexcept { return graph_; }
    [[nodiscard]] const Partition& partition() const noexcept { return partition_; }

private:
    Graph graph_;
    Partition partition_;
    InMemoryTransport transport_;
    SyncDriver<E, Model, Pol> driver_;
};

//! Runs the negotiation over any Transport whose links are the environment's A2A graph.
template <Environment E, class Model, class Pol, Transport T, class Obs = NullObserver>
requires WorldModel<Model, E> && Policy<Pol, trajectory_t<E>> &&
         Observer<std::remove_cvref_t<Obs>, trajectory_t<E>>
NegotiationResult<trajectory_t<E>> negotiate_over(T& transport,
                                                  const E& env,
                                                  const Model& model,
                                                  const Pol& policy,
                                                  const Partition& partition,
                                                  const NegotiationParams& params,
                                                  Obs&& observer = Obs{}) {
    SyncDriver<E, Model, Pol> driver;
    NegotiationResult<trajectory_t<E>> result;
    driver.run(transport, env, model, policy, partition, params, observer, result);
    return result;
}

//! Runs one negotiation in memory over the environment's one-hop A2A graph.
template <Environment E, class Model, class Pol, class Obs = NullObserver>
requires WorldModel<Model, E> && Policy<Pol, trajectory_t<E>> &&
         Observer<std::remove_cvref_t<Obs>, trajectory_t<E>>
NegotiationResult<trajectory_t<E>> negotiate(const E& env,
                                             const Model& model,
                                             const Pol& policy,
                                             const NegotiationParams& params,
                                             Obs&& observer = Obs{},
                                             const NegotiationOptions& options = {}) {
    Negotiator<E, Model, Pol> negotiator;
    NegotiationResult<trajectory_t<E>> result;
    negotiator.run(env, model, policy, params, result, std::forward<Obs>(observer), options);
    return result;
}

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_NEGOTIATE_HPP
