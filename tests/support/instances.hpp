// Seeded random negotiation instances shared by the core tests. Every instance is a pure
// function of its seed; tests CAPTURE the seed so a failure can be replayed.
#ifndef WONDER_TESTS_SUPPORT_INSTANCES_HPP
#define WONDER_TESTS_SUPPORT_INSTANCES_HPP

#include <cmath>
#include <cstdint>
#include <span>

#include <wonder/core/rng.hpp>
#include <wonder/wonder.hpp>

namespace wonder::test {

//! Parameters and topology of one random protocol instance.
struct InstanceSpec {
    std::uint64_t seed = 0;
    std::size_t agents = 1;
    reference::ToyTopology topology = reference::ToyTopology::chain;
    std::size_t candidates = 1;
    NegotiationParams params;
};

inline const char* topology_name(reference::ToyTopology topology) {
    switch (topology) {
        case reference::ToyTopology::chain:
            return "chain";
        case reference::ToyTopology::grid:
            return "grid";
        case reference::ToyTopology::random:
            return "random";
        case reference::ToyTopology::disconnected:
            return "disconnected";
        case reference::ToyTopology::complete:
            return "complete";
    }
    return "?";
}

//! Spec number `index` of a varied family: N up to 50, every topology, K_c 1..5,
//! K_dep 0..4, R 1..6, 1..6 candidates, all three fallbacks.
inline InstanceSpec varied_spec(std::uint64_t index) {
    Rng rng(derive_seed(0xC0FFEEULL, index));
    InstanceSpec spec;
    spec.seed = derive_seed(17, index);
    spec.agents = 1 + rng.below(50);
    spec.topology = static_cast<reference::ToyTopology>(rng.below(5));
    spec.candidates = 1 + rng.below(6);
    spec.params.k_c = 1 + rng.below(5);
    spec.params.k_dep = rng.below(5);
    spec.params.rounds = 1 + rng.below(6);
    spec.params.fallback = static_cast<Fallback>(rng.below(3));
    spec.params.seed = rng();
    return spec;
}

inline reference::ToyEnvironment make_environment(const InstanceSpec& spec) {
    return reference::ToyEnvironment(
        reference::ToyInstance::random(spec.seed, spec.agents, spec.topology, spec.candidates));
}

//! A softmax election drawing from the shared round seed: stochastic, yet every subgraph with
//! the same pool draws the same proposal. End when the drawn score is not positive.
struct SoftmaxPolicy {
    double temperature = 0.05;

    template <class T>
    Election elect(std::span<const Proposal<T>> pool,
                   std::span<const Commit<T>> /*context*/,
                   const ElectionInfo& info) const {
        if (pool.empty()) {
            return Election::end();
        }
        double total = 0.0;
        for (const auto& p : pool) {
            total += std::exp((p.score - pool.front().score) / temperature);
        }
        Rng rng(info.seed);
        double draw = rng.uniform() * total;
        std::size_t chosen = pool.size() - 1;
        for (std::size_t i = 0; i < pool.size(); ++i) {
            draw -= std::exp((pool[i].score - pool.front().score) / temperature);
            if (draw < 0.0) {
                chosen = i;
                break;
            }
        }
        return pool[chosen].score > 0.0F ? Election::pick(chosen) : Election::end();
    }
};

//! Wraps a world model and rounds its scores to a coarse grid, so many candidates tie.
template <class Inner>
struct QuantisedModel {
    const Inner* inner;
    float step = 0.05F;

    [[nodiscard]] std::size_t latent_dim() const { return inner->latent_dim(); }

    template <Environment E>
    void score(const AgentView<E>& view,
               std::span<const Commit<trajectory_t<E>>> context,
               CandidateScores& out) const {
        inner->score(view, context, out);
        for (std::size_t k = 0; k < out.size(); ++k) {
            out.score(k) = std::round(out.score(k) / step) * step;
        }
    }
};

//! Wraps a world model and excludes (scores -inf) every candidate whose (agent, index) hashes
//! into the excluded share; with `by_context`, the context size enters the hash, so what is
//! excluded changes from round to round.
template <class Inner>
struct ExcludingModel {
    const Inner* inner;
    std::uint64_t seed = 1;
    double share = 0.4;
    bool by_context = true;

    [[nodiscard]] bool excludes(AgentId agent, std::size_t k, std::size_t context_size) const {
        Rng rng(derive_seed(seed, agent.index(), k, by_context ? context_size : 0));
        return rng.uniform() < share;
    }

    [[nodiscard]] std::size_t latent_dim() const { return inner->latent_dim(); }

    template <Environment E>
    void score(const AgentView<E>& view,
               std::span<const Commit<trajectory_t<E>>> context,
               CandidateScores& out) const {
        inner->score(view, context, out);
        for (std::size_t k = 0; k < out.size(); ++k) {
            if (excludes(view.agent, k, context.size())) {
                out.exclude(k);
            }
        }
    }
};

}  // namespace wonder::test

#endif  // WONDER_TESTS_SUPPORT_INSTANCES_HPP
