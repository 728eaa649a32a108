// The bit count of the visibility layer against a bit-by-bit loop (the layer's rings against
// brute-force line of sight are tested in deployment_input.test.cpp, beside their features).
#include <cstdint>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/onboard/visibility.hpp>

using namespace wonder;
using namespace wonder::onboard;

TEST_CASE("bit_count counts the set bits of a word") {
    const std::uint64_t seed = derive_seed(75, 1);
    CAPTURE(seed);
    Rng rng(seed);
    std::vector<std::uint64_t> words{0, ~std::uint64_t{0}, std::uint64_t{1} << 63, 1};
    for (int i = 0; i < 200; ++i) {
        words.push_back(rng() & rng());  // sparse words as well as dense ones
        words.push_back(rng());
    }
    std::size_t total = 0;
    for (const std::uint64_t w : words) {
        CAPTURE(w);
        std::size_t loop = 0;
        for (int b = 0; b < 64; ++b) {
            loop += (w >> b) & 1U;
        }
        CHECK(bit_count(w) == loop);
        total += loop;
    }
    CHECK(count_bits(words) == total);
}
