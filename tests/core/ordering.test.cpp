// The one tie-break order and the Top-K built on it, against brute force on tie-heavy inputs.
#include <algorithm>
#include <tuple>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/ordering.hpp>
#include <wonder/core/rng.hpp>

using namespace wonder;

namespace {

struct Item {
    float score;
    ProposalKey k;
    [[nodiscard]] ProposalKey key() const { return k; }
};

// Brute force: every item, sorted by the documented tuple (−score, agent, candidate).
std::vector<Item> brute_top_k(std::vector<Item> items, std::size_t k) {
    std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
        return std::make_tuple(-a.score, a.k.agent.value(), a.k.candidate.value()) <
               std::make_tuple(-b.score, b.k.agent.value(), b.k.candidate.value());
    });
    std::vector<Item> unique;
    for (const Item& item : items) {
        if (unique.empty() || !(unique.back().k == item.k)) {
            unique.push_back(item);
        }
    }
    unique.resize(std::min(k, unique.size()));
    return unique;
}

}  // namespace

TEST_CASE("keep_top_k equals brute force on inputs full of ties and duplicates") {
    for (std::uint64_t seed = 0; seed < 500; ++seed) {
        CAPTURE(seed);
        Rng rng(seed);
        std::vector<Item> items;
        const std::size_t count = rng.below(40);
        for (std::size_t i = 0; i < count; ++i) {
            // Three score levels, few agents and candidates: ties on score, duplicates of keys.
            items.push_back({static_cast<float>(rng.below(3)),
                             {AgentId{static_cast<std::uint32_t>(rng.below(5))},
                              CandidateIndex{static_cast<std::uint32_t>(rng.below(4))}}});
            if (rng.below(4) == 0 && !items.empty()) {
                items.push_back(items[rng.below(items.size())]);  // same proposal, other path
            }
        }
        // Proposals with one key have one score in the protocol; make the input consistent.
        for (Item& item : items) {
            item.score =
                static_cast<float>((item.k.agent.value() * 7 + item.k.candidate.value()) % 3);
        }
        const std::size_t k = 1 + rng.below(6);
        std::vector<Item> mine = items;
        keep_top_k(mine, k);
        const auto expected = brute_top_k(items, k);
        REQUIRE(mine.size() == expected.size());
        for (std::size_t i = 0; i < mine.size(); ++i) {
            CHECK(mine[i].k == expected[i].k);
        }
        // Arrival order does not matter.
        std::vector<Item> shuffled = items;
        for (std::size_t i = shuffled.size(); i > 1; --i) {
            std::swap(shuffled[i - 1], shuffled[rng.below(i)]);
        }
        keep_top_k(shuffled, k);
        REQUIRE(shuffled.size() == mine.size());
        for (std::size_t i = 0; i < mine.size(); ++i) {
            CHECK(shuffled[i].k == mine[i].k);
        }
    }
}

TEST_CASE("top_k_indices ranks by score then lower index") {
    for (std::uint64_t seed = 0; seed < 300; ++seed) {
        CAPTURE(seed);
        Rng rng(seed);
        std::vector<float> scores(rng.below(30));
        for (float& s : scores) {
            s = static_cast<float>(rng.below(4)) * 0.5F;
        }
        const std::size_t k = rng.below(8);
        std::vector<std::size_t> got;
        top_k_indices(scores, k, got);
        std::vector<std::size_t> all(scores.size());
        for (std::size_t i = 0; i < all.size(); ++i) {
            all[i] = i;
        }
        std::stable_sort(all.begin(), all.end(),
                         [&](std::size_t a, std::size_t b) { return scores[a] > scores[b]; });
        all.resize(std::min(k, all.size()));
        CHECK(got == all);
    }
}

TEST_CASE("ranks_before is a strict total order on distinct keys") {
    const ProposalKey a{AgentId{1}, CandidateIndex{2}};
    const ProposalKey b{AgentId{1}, CandidateIndex{3}};
    const ProposalKey c{AgentId{2}, CandidateIndex{0}};
    CHECK(ranks_before(1.0F, c, 0.5F, a));  // higher score first
    CHECK(ranks_before(1.0F, a, 1.0F, b));  // then lower candidate
    CHECK(ranks_before(1.0F, b, 1.0F, c));  // lower agent before that
    CHECK_FALSE(ranks_before(1.0F, a, 1.0F, a));
}
