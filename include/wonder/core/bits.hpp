//! @file bits.hpp
//! @brief Bit-exact writer and reader: packets are measured in bits, not rounded to bytes.
#ifndef WONDER_CORE_BITS_HPP
#define WONDER_CORE_BITS_HPP

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <wonder/error.hpp>

namespace wonder {

//! Appends fields of 1..64 bits, least significant bit first, into a byte buffer.
class BitWriter {
public:
    //! Starts a fresh buffer, keeping its capacity.
    void clear() noexcept {
        bytes_.clear();
        bits_ = 0;
    }

    //! Appends the low `width` bits of `value` (1 <= width <= 64), a byte at a time.
    void write(std::uint64_t value, unsigned width) {
        if (width < 64) {
            value &= (std::uint64_t{1} << width) - 1;
        }
        while (width > 0) {
            const unsigned offset = bits_ % 8;
            if (offset == 0) {
                bytes_.push_back(std::byte{0});
            }
            const unsigned take = std::min(8U - offset, width);
            bytes_.back() |= std::byte{static_cast<unsigned char>((value << offset) & 0xFFU)};
            value >>= take;
            width -= take;
            bits_ += take;
        }
    }

    void write_float(float value) { write(std::bit_cast<std::uint32_t>(value), 32); }
    void write_double(double value) { write(std::bit_cast<std::uint64_t>(value), 64); }

    //! Exact number of bits written.
    [[nodiscard]] std::size_t bit_count() const noexcept { return bits_; }
    [[nodiscard]] std::span<const std::byte> bytes() const noexcept { return bytes_; }

private:
    std::vector<std::byte> bytes_;
    std::size_t bits_ = 0;
};

//! Reads what a BitWriter wrote; throws wonder::Error (protocol_error) past the end.
class BitReader {
public:
    BitReader(std::span<const std::byte> bytes, std::size_t bit_count)
        : bytes_(bytes), bit_count_(bit_count) {
        if (bit_count > bytes.size() * 8) {
            detail::fail(ErrorCode::protocol_error, "packet claims ", bit_count,
                         " bits but carries only ", bytes.size() * 8);
        }
    }

    //! Reads `width` bits (1 <= width <= 64), a byte at a time.
    std::uint64_t read(unsigned width) {
        if (position_ + width > bit_count_) {
            detail::fail(ErrorCode::protocol_error, "truncated packet: wanted ", width,
                         " bits at bit ", position_, " of ", bit_count_);
        }
        std::uint64_t value = 0;
        unsigned filled = 0;
        while (filled < width) {
            const unsigned offset = position_ % 8;
            const unsigned take = std::min(8U - offset, width - filled);
            const auto byte = std::to_integer<std::uint64_t>(bytes_[position_ / 8]);
            value |= ((byte >> offset) & ((std::uint64_t{1} << take) - 1)) << filled;
            filled += take;
            position_ += take;
        }
        return value;
    }

    float read_float() { return std::bit_cast<float>(static_cast<std::uint32_t>(read(32))); }
    double read_double() { return std::bit_cast<double>(read(64)); }

    [[nodiscard]] std::size_t remaining() const noexcept { return bit_count_ - position_; }

private:
    std::span<const std::byte> bytes_;
    std::size_t bit_count_;
    std::size_t position_ = 0;
};

}  // namespace wonder

#endif  // WONDER_CORE_BITS_HPP
