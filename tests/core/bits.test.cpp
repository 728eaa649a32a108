// Bit-exact writer/reader, and the trajectory codecs built on them.
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/bits.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/core/trajectory_codec.hpp>

using namespace wonder;

TEST_CASE("fields of any width round-trip and the bit count is exact") {
    for (std::uint64_t seed = 0; seed < 50; ++seed) {
        CAPTURE(seed);
        Rng rng(seed);
        BitWriter writer;
        std::vector<std::pair<std::uint64_t, unsigned>> fields;
        std::size_t total = 0;
        for (int i = 0; i < 40; ++i) {
            const auto width = static_cast<unsigned>(1 + rng.below(64));
            const std::uint64_t mask = width == 64 ? ~0ULL : ((1ULL << width) - 1);
            const std::uint64_t value = rng() & mask;
            writer.write(value, width);
            fields.emplace_back(value, width);
            total += width;
        }
        CHECK(writer.bit_count() == total);
        CHECK(writer.bytes().size() == (total + 7) / 8);
        BitReader reader(writer.bytes(), writer.bit_count());
        for (const auto& [value, width] : fields) {
            CHECK(reader.read(width) == value);
        }
        CHECK(reader.remaining() == 0);
    }
}

TEST_CASE("the wire layout is least significant bit first, bit k in byte k / 8") {
    // Independent reference: the stream built one bit at a time.
    for (std::uint64_t seed = 0; seed < 50; ++seed) {
        CAPTURE(seed);
        Rng rng(derive_seed(seed, 3));
        BitWriter writer;
        std::vector<bool> expected;
        for (int i = 0; i < 40; ++i) {
            const auto width = static_cast<unsigned>(1 + rng.below(64));
            const std::uint64_t value = rng();  // high bits beyond `width` must be dropped
            writer.write(value, width);
            for (unsigned b = 0; b < width; ++b) {
                expected.push_back(((value >> b) & 1U) != 0);
            }
        }
        const auto bytes = writer.bytes();
        REQUIRE(bytes.size() == (expected.size() + 7) / 8);
        for (std::size_t k = 0; k < bytes.size() * 8; ++k) {
            const bool bit = ((std::to_integer<unsigned>(bytes[k / 8]) >> (k % 8)) & 1U) != 0;
            CAPTURE(k);
            REQUIRE(bit == (k < expected.size() && expected[k]));  // padding bits are 0
        }
    }
}

TEST_CASE("reading past the end is a protocol error, not garbage") {
    BitWriter writer;
    writer.write(5, 3);
    BitReader reader(writer.bytes(), writer.bit_count());
    CHECK_THROWS_WITH_AS(reader.read(4), doctest::Contains("truncated packet"), Error);
    CHECK_THROWS_AS(BitReader(writer.bytes(), 9), Error);
}

enum class Action : std::uint8_t { north, east, south, west, hover };

TEST_CASE("trajectory codecs round-trip with their natural widths") {
    BitWriter writer;
    const std::array<Action, 5> path{Action::north, Action::east, Action::hover, Action::west,
                                     Action::south};
    TrajectoryCodec<std::array<Action, 5>>::encode(writer, path);
    CHECK(writer.bit_count() == 40);
    const std::vector<std::int16_t> offsets{-3, 7, 0};
    TrajectoryCodec<std::vector<std::int16_t>>::encode(writer, offsets);
    CHECK(writer.bit_count() == 40 + 16 + 48);
    const std::pair<float, double> point{1.5F, -2.25};
    TrajectoryCodec<std::pair<float, double>>::encode(writer, point);
    CHECK(writer.bit_count() == 104 + 96);

    BitReader reader(writer.bytes(), writer.bit_count());
    CHECK(TrajectoryCodec<std::array<Action, 5>>::decode(reader) == path);
    CHECK(TrajectoryCodec<std::vector<std::int16_t>>::decode(reader) == offsets);
    CHECK(TrajectoryCodec<std::pair<float, double>>::decode(reader) == point);
    static_assert(EncodableTrajectory<std::array<std::int32_t, 2>>);
    static_assert(!EncodableTrajectory<std::string>);
}
