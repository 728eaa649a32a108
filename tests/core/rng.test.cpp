// The counter-based generator: replayable, keyed, and roughly uniform.
#include <array>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>

using namespace wonder;

TEST_CASE("derived seeds depend on every key and replay exactly") {
    CHECK(derive_seed(1, 2, 3) == derive_seed(1, 2, 3));
    CHECK(derive_seed(1, 2, 3) != derive_seed(1, 3, 2));
    CHECK(derive_seed(1, 2) != derive_seed(2, 2));
    Rng a(42);
    Rng b(42);
    for (int i = 0; i < 100; ++i) {
        CHECK(a() == b());
    }
}

TEST_CASE("below() and uniform() stay in range and fill their buckets evenly") {
    Rng rng(7);
    std::array<int, 10> buckets{};
    for (int i = 0; i < 100000; ++i) {
        const auto value = rng.below(10);
        REQUIRE(value < 10);
        ++buckets[value];
        const double u = rng.uniform();
        REQUIRE(u >= 0.0);
        REQUIRE(u < 1.0);
    }
    for (const int count : buckets) {
        CHECK(count > 9500);  // expected 10000, sd ≈ 95
        CHECK(count < 10500);
    }
}
