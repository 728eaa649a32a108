// A warm Negotiator allocates nothing: every buffer of the protocol keeps its storage between
// rounds and negotiations. Global operator new counts while `counting` is set.
#include <atomic>
#include <cstdlib>
#include <new>

#include <doctest/doctest.h>

#include <wonder/negotiation/negotiate.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/reference/synthetic_environment.hpp>

// GCC 12 flags free() inside a replacement operator delete as mismatched with new; here the
// replacement operator new allocates with malloc, so the pair is matched.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<bool> counting{false};
std::atomic<std::size_t> allocations{0};
}  // namespace

void* operator new(std::size_t size) {
    if (counting.load(std::memory_order_relaxed)) {
        allocations.fetch_add(1, std::memory_order_relaxed);
    }
    if (void* p = std::malloc(size == 0 ? 1 : size)) {
        return p;
    }
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
    std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
    std::free(p);
}

using namespace wonder;
using reference::GreedyPolicy;
using reference::SyntheticEnvironment;
using reference::SyntheticModel;

TEST_CASE("a warm negotiator runs whole negotiations without a heap allocation") {
    for (const std::size_t n : {10U, 57U}) {
        CAPTURE(n);
        const SyntheticEnvironment env(n, 61, 3);
        const SyntheticModel model;
        const GreedyPolicy policy;
        NegotiationParams params;  // K_c = 3, K_dep = 2, R = 3
        Negotiator<SyntheticEnvironment, SyntheticModel, GreedyPolicy> negotiator;
        NegotiationResult<std::uint32_t> result;
        negotiator.run(env, model, policy, params, result);  // warm-up grows every buffer
        negotiator.run(env, model, policy, params, result);
        const auto commits = result.commits;
        const auto traffic = result.traffic;

        allocations = 0;
        counting = true;
        negotiator.run(env, model, policy, params, result);
        counting = false;
        CHECK(allocations.load() == 0);
        // The counted run did real work: same commits and traffic as before.
        CHECK(result.commits == commits);
        CHECK(result.traffic == traffic);
        CHECK(result.commits.size() >= 3);
        CHECK(result.traffic.total_bits() > 0);
    }
}

TEST_CASE("the counter sees allocations, so a zero above means something") {
    allocations = 0;
    counting = true;
    auto* p = new int(3);
    counting = false;
    delete p;
    CHECK(allocations.load() == 1);
}
