// ProposalBuffer::keep_top_k is the Top-K the protocol runs; check it against brute force on
// tie-heavy inputs with duplicate keys, and check that it never releases a slot's storage.
#include <algorithm>
#include <tuple>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/proposal_buffer.hpp>
#include <wonder/core/rng.hpp>

using namespace wonder;

TEST_CASE("ProposalBuffer::keep_top_k equals brute force with ties and duplicates") {
    for (std::uint64_t seed = 0; seed < 500; ++seed) {
        CAPTURE(seed);
        Rng rng(seed);
        std::vector<Proposal<int>> items;
        const std::size_t count = rng.below(40);
        // Odd seeds: 9 keys, each heard many times, so the head keep_top_k sorts first often
        // holds fewer than k distinct keys and it must sort everything.
        const bool heavy = seed % 2 == 1;
        for (std::size_t i = 0; i < count; ++i) {
            Proposal<int> p;
            p.agent = AgentId{static_cast<std::uint32_t>(rng.below(heavy ? 3 : 5))};
            p.candidate = CandidateIndex{static_cast<std::uint32_t>(rng.below(heavy ? 3 : 4))};
            // One key, one score (as in the protocol); three levels make ties common.
            p.score = static_cast<float>((p.agent.value() * 7 + p.candidate.value()) % 3);
            p.trajectory = static_cast<int>(p.agent.value() * 10 + p.candidate.value());
            p.latent.assign(4, static_cast<float>(p.trajectory));
            items.push_back(p);
            if (heavy) {
                const std::size_t copies = rng.below(8);
                for (std::size_t c = 0; c < copies; ++c) {
                    items.push_back(p);
                }
            } else if (rng.below(4) == 0) {
                items.push_back(items[rng.below(items.size())]);  // heard over a second path
            }
        }
        const std::size_t k = 1 + rng.below(heavy ? 9 : 6);

        std::vector<Proposal<int>> expected = items;
        std::sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) {
            return std::make_tuple(-a.score, a.agent.value(), a.candidate.value()) <
                   std::make_tuple(-b.score, b.agent.value(), b.candidate.value());
        });
        expected.erase(std::unique(expected.begin(), expected.end(),
                                   [](const auto& a, const auto& b) { return a.key() == b.key(); }),
                       expected.end());
        expected.resize(std::min(k, expected.size()));

        ProposalBuffer<int> buffer;
        buffer.push_back(Proposal<int>{});  // stale contents from an earlier round
        buffer.clear();
        buffer.append_all(items);
        buffer.keep_top_k(k);
        REQUIRE(buffer.size() == expected.size());
        for (std::size_t i = 0; i < expected.size(); ++i) {
            CHECK(buffer[i] == expected[i]);  // whole proposal, latent and trajectory included
        }
    }
}

TEST_CASE("a warm ProposalBuffer reuses its slots' storage") {
    ProposalBuffer<int> buffer;
    for (std::uint32_t i = 0; i < 6; ++i) {
        Proposal<int>& p = buffer.append();
        p.agent = AgentId{i};
        p.score = static_cast<float>(i % 2);
        p.latent.assign(32, 1.0F);
    }
    std::vector<const float*> storage;
    for (const auto& p : buffer) {
        storage.push_back(p.latent.data());
    }
    buffer.keep_top_k(3);
    buffer.clear();
    for (std::uint32_t i = 0; i < 6; ++i) {
        buffer.append().latent.assign(32, 2.0F);
    }
    // Every latent buffer is one of the original six: nothing was freed and reallocated.
    for (const auto& p : buffer) {
        CHECK(std::find(storage.begin(), storage.end(), p.latent.data()) != storage.end());
    }
}
