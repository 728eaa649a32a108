//! @file rng.hpp
//! @brief Counter-based random numbers keyed by (seed, round, agent): no global state, replayable.
//!
//! Every random draw in wonder derives from an explicit seed. `derive_seed` mixes a seed with
//! any number of integer keys (round, agent, purpose), so draws for one agent in one round never
//! depend on how many draws other agents made (SplitMix64 finaliser, Steele et al. 2014).
#ifndef WONDER_CORE_RNG_HPP
#define WONDER_CORE_RNG_HPP

#include <cstdint>
#include <limits>

namespace wonder {

namespace detail {
[[nodiscard]] constexpr std::uint64_t splitmix64(std::uint64_t x) noexcept {
    x += 0x9E3779B97F4A7C15ULL;
    x = (x ^ (x >> 30U)) * 0xBF58476D1CE4E5B9ULL;
    x = (x ^ (x >> 27U)) * 0x94D049BB133111EBULL;
    return x ^ (x >> 31U);
}
}  // namespace detail

//! A seed for one purpose, derived from a parent seed and integer keys.
template <class... Keys>
[[nodiscard]] constexpr std::uint64_t derive_seed(std::uint64_t seed, Keys... keys) noexcept {
    std::uint64_t state = detail::splitmix64(seed);
    ((state = detail::splitmix64(state ^ static_cast<std::uint64_t>(keys))), ...);
    return state;
}

//! A small, fast generator (SplitMix64 stream) satisfying UniformRandomBitGenerator, so it
//! works with <random> distributions and std::shuffle.
class Rng {
public:
    using result_type = std::uint64_t;

    constexpr explicit Rng(std::uint64_t seed) noexcept : state_(seed) {}

    [[nodiscard]] static constexpr result_type min() noexcept { return 0; }
    [[nodiscard]] static constexpr result_type max() noexcept {
        return std::numeric_limits<result_type>::max();
    }

    constexpr result_type operator()() noexcept {
        state_ += 0x9E3779B97F4A7C15ULL;
        std::uint64_t z = state_;
        z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
        return z ^ (z >> 31U);
    }

    //! Uniform double in [0, 1) from the top 53 bits.
    constexpr double uniform() noexcept {
        return static_cast<double>((*this)() >> 11U) * (1.0 / 9007199254740992.0);
    }

    //! Uniform integer in [0, bound), bound > 0 (Lemire's multiply-shift; bias below 2^-64·bound).
    constexpr std::uint64_t below(std::uint64_t bound) noexcept {
        __extension__ using Wide = unsigned __int128;  // GCC/Clang; -Wpedantic knows it is ours
        return static_cast<std::uint64_t>((static_cast<Wide>((*this)()) * bound) >> 64U);
    }

private:
    std::uint64_t state_;
};

}  // namespace wonder

#endif  // WONDER_CORE_RNG_HPP
