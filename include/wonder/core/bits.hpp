//! @file bits.hpp
//! @brief Bit-exact writer and reader: packets are measured in bits, not rounded to bytes.
#ifndef WONDER_CORE_BITS_HPP
#define WONDER_CORE_BITS_HPP

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include <wonder/error.hpp>

namespace wonder {

//! Appends fields of 1..64 bits, least significant bit first, into a byte buffer.
//!
//! The buffer is kept longer than the bytes written, with every byte past the last bit zero,
//! so that a field is ORed in with one 8-byte load and store and no resize per call.
class BitWriter {
public:
    //! Starts a fresh buffer, keeping its capacity.
    void clear() noexcept {
        std::fill_n(buffer_.begin(), used_bytes(), std::byte{0});
        bits_ = 0;
    }

    //! Appends the low `width` bits of `value` (1 <= width <= 64).
    void write(std::uint64_t value, unsigned width) {
        if (width < 64) {
            value &= (std::uint64_t{1} << width) - 1;
        }
        const std::size_t first = bits_ / 8;
        const unsigned offset = bits_ % 8;
        // A field touches bytes first .. first + 8 (a ninth when it starts mid-byte and is
        // wider than 64 - offset).
        if (buffer_.size() < first + 9) {
            buffer_.resize(std::max<std::size_t>(first + 9, 2 * buffer_.size()));  // zeros
        }
        bits_ += width;
        if constexpr (std::endian::native == std::endian::little) {
            std::uint64_t word = 0;
            std::memcpy(&word, buffer_.data() + first, sizeof(word));
            word |= value << offset;
            std::memcpy(buffer_.data() + first, &word, sizeof(word));
            if (offset + width > 64) {
                buffer_[first + 8] |= std::byte{static_cast<unsigned char>(value >> (64 - offset))};
            }
        } else {
            std::size_t at = first;
            unsigned shift = offset;
            while (width > 0) {
                const unsigned take = std::min(8U - shift, width);
                buffer_[at] |= std::byte{static_cast<unsigned char>((value << shift) & 0xFFU)};
                value >>= take;
                width -= take;
                shift = 0;
                ++at;
            }
        }
    }

    void write_float(float value) { write(std::bit_cast<std::uint32_t>(value), 32); }
    void write_double(double value) { write(std::bit_cast<std::uint64_t>(value), 64); }

    //! Exact number of bits written.
    [[nodiscard]] std::size_t bit_count() const noexcept { return bits_; }
    //! The bytes written: ceil(bit_count() / 8), the unused bits of the last one zero.
    [[nodiscard]] std::span<const std::byte> bytes() const noexcept {
        return {buffer_.data(), used_bytes()};
    }

private:
    [[nodiscard]] std::size_t used_bytes() const noexcept { return (bits_ + 7) / 8; }

    std::vector<std::byte> buffer_;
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

    //! Reads `width` bits (1 <= width <= 64).
    std::uint64_t read(unsigned width) {
        if (position_ + width > bit_count_) {
            detail::fail(ErrorCode::protocol_error, "truncated packet: wanted ", width,
                         " bits at bit ", position_, " of ", bit_count_);
        }
        const std::size_t first = position_ / 8;
        const unsigned offset = position_ % 8;
        position_ += width;
        std::uint64_t value = 0;
        if constexpr (std::endian::native == std::endian::little) {
            // One word from `first` (fewer bytes at the end of the packet), and a ninth byte
            // when the field starts mid-byte and is wider than 64 - offset.
            const std::size_t n = std::min<std::size_t>(8, bytes_.size() - first);
            std::uint64_t word = 0;
            std::memcpy(&word, bytes_.data() + first, n);
            value = word >> offset;
            if (offset + width > 64) {
                value |= std::to_integer<std::uint64_t>(bytes_[first + 8]) << (64 - offset);
            }
        } else {
            unsigned filled = 0;
            std::size_t at = first;
            unsigned shift = offset;
            while (filled < width) {
                const unsigned take = std::min(8U - shift, width - filled);
                const auto byte = std::to_integer<std::uint64_t>(bytes_[at]);
                value |= ((byte >> shift) & ((std::uint64_t{1} << take) - 1)) << filled;
                filled += take;
                shift = 0;
                ++at;
            }
        }
        return width < 64 ? value & ((std::uint64_t{1} << width) - 1) : value;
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
