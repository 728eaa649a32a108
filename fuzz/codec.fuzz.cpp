// libFuzzer target: the packet codec (negotiation/codec.hpp) on received bytes, decoded the way
// an Agent decodes its inbox (agent.hpp decode_*_into): a header, then `count` proposals, votes
// or announcements by the header's kind, and the NaN-score check on proposals.
//
// Input: byte 0 picks the trajectory type (low 2 bits) and the latent width (next 3 bits);
// byte 1 sets how many bits the packet claims (the low 3 bits are taken off the full bytes,
// bit 3 claims one byte more than it carries); the rest is the packet. A packet that decodes
// must also encode back to exactly the bits it was read from.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <vector>

#include <wonder/core/bits.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/negotiation/codec.hpp>
#include <wonder/swarm/mobility.hpp>

#include "fuzz_support.hpp"

namespace {

//! Aborts unless the first writer.bit_count() bits of `bytes` are the writer's bits.
void expect_same_bits(std::span<const std::byte> bytes, const wonder::BitWriter& writer) {
    const std::size_t n = writer.bit_count();
    wonder::BitReader original(bytes, n);
    wonder::BitReader again(writer.bytes(), n);
    for (std::size_t left = n; left > 0;) {
        const unsigned width = left >= 64 ? 64U : static_cast<unsigned>(left);
        if (original.read(width) != again.read(width)) {
            std::fprintf(stderr, "a decoded packet encodes to other bits\n");
            std::abort();
        }
        left -= width;
    }
}

template <class T>
void decode(std::span<const std::byte> bytes, std::size_t bits, std::size_t latent_dim) {
    const wonder::PacketCodec<T> codec(latent_dim);
    wonder::BitReader reader(bytes, bits);
    const wonder::MessageHeader header = codec.read_header(reader);
    wonder::BitWriter writer;
    codec.write_header(writer, header.kind, header.round, header.count);
    switch (header.kind) {
        case wonder::MessageKind::local:
        case wonder::MessageKind::relay:
        case wonder::MessageKind::forward: {
            // One reused proposal, as the agent's ProposalBuffer reuses its slots: a count of
            // 65535 must not cost 65535 allocations before the truncation is noticed.
            wonder::Proposal<T> proposal;
            for (std::size_t i = 0; i < header.count; ++i) {
                codec.read_proposal(reader, proposal);
                if (std::isnan(proposal.score)) {
                    wonder::detail::fail(wonder::ErrorCode::protocol_error, "received a NaN score");
                }
                (void)codec.write_proposal(writer, proposal);
            }
            break;
        }
        case wonder::MessageKind::vote:
            for (std::size_t i = 0; i < header.count; ++i) {
                codec.write_vote(writer, codec.read_vote(reader));
            }
            break;
        case wonder::MessageKind::announce:
            for (std::size_t i = 0; i < header.count; ++i) {
                wonder::Commit<T> commit;
                codec.read_announcement(reader, commit);
                codec.write_announcement(writer, commit);
            }
            break;
    }
    expect_same_bits(bytes, writer);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 2) {
        return 0;
    }
    const std::size_t latent_dim = (data[0] >> 2U) & 7U;
    const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data + 2), size - 2);
    std::size_t bits = bytes.size() * 8;
    bits -= std::min<std::size_t>(bits, data[1] & 7U);
    if ((data[1] & 8U) != 0) {
        bits += 8;
    }
    wonder::fuzz::expect_clear_error([&] {
        switch (data[0] & 3U) {
            case 0:
                decode<wonder::swarm::Trajectory>(bytes, bits, latent_dim);
                break;
            case 1:
                decode<std::int32_t>(bytes, bits, latent_dim);
                break;
            case 2:
                decode<std::vector<std::int16_t>>(bytes, bits, latent_dim);
                break;
            default:
                decode<std::array<double, 2>>(bytes, bits, latent_dim);
                break;
        }
    });
    return 0;
}
