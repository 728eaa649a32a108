//! @file negotiate.hpp
//! @brief One call to run a WONDER negotiation as a protocol between agents.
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
#include <vector>

#include <wonder/concepts/observer.hpp>
#include <wonder/negotiation/agent.hpp>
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
};

//! The partition a negotiation uses: the options', else the Environment's, else the
//! deterministic clique partition of the A2A graph. Throws if a given one does not fit.
template <Environment E>
[[nodiscard]] Partition choose_partition(const E& env,
                                         const Graph& a2a,
                                         const NegotiationOptions& options) {
    if (options.partition) {
        options.partition->validate_against(a2a);
        return *options.partition;
    }
    if constexpr (PartitionedEnvironment<E>) {
        const Partition& partition = env.partition();
        partition.validate_against(a2a);
        return partition;
    }
    return Partition::cliques(a2a);
}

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
        params.validate();
        using Agent = NegotiationAgent<E, Model, Pol>;
        const PacketCodec<trajectory_t<E>> codec(model.latent_dim());
        std::vector<Agent> agents;
        agents.reserve(env.agent_count());
        for (std::size_t i = 0; i < env.agent_count(); ++i) {
            agents.emplace_back(local_knowledge(env, agent_at(i), partition), model, policy, params,
                                codec);
        }
        SyncDriver<E, Model, Pol, T, std::remove_reference_t<Obs>> driver(agents, partition, params,
                                                                          transport, observer);
        return driver.run();
    }

//! Runs the negotiation in memory over the environment's one-hop A2A graph.
template <Environment E, class Model, class Pol, class Obs = NullObserver>
    requires WorldModel<Model, E> && Policy<Pol, trajectory_t<E>> &&
        Observer<std::remove_cvref_t<Obs>, trajectory_t<E>>
            NegotiationResult<trajectory_t<E>> negotiate(const E& env,
                                                         const Model& model,
                                                         const Pol& policy,
                                                         const NegotiationParams& params,
                                                         Obs&& observer = Obs{},
                                                         const NegotiationOptions& options = {}) {
        params.validate();
        const Graph a2a = a2a_graph(env);
        const Partition partition = choose_partition(env, a2a, options);
        InMemoryTransport transport(a2a);
        if (options.shuffle_arrivals) {
            transport.shuffle_arrivals(options.shuffle_seed);
        }
        return negotiate_over(transport, env, model, policy, partition, params,
                              std::forward<Obs>(observer));
    }

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_NEGOTIATE_HPP
