// Packets round-trip exactly and report their exact size; damaged packets are refused.
#include <array>
#include <cstdint>

#include <doctest/doctest.h>

#include <wonder/negotiation/codec.hpp>

using namespace wonder;

TEST_CASE("proposal, vote and announcement round-trip with the documented bit counts") {
    using Path = std::array<std::uint8_t, 5>;
    const PacketCodec<Path> codec(29);
    Proposal<Path> proposal{AgentId{7}, CandidateIndex{60}, -0.125F, Path{0, 1, 2, 3, 4}, {}};
    proposal.latent.assign(29, 0.5F);
    proposal.latent[3] = -1e-8F;
    BitWriter writer;
    codec.write_header(writer, MessageKind::relay, 3, 2);
    const std::size_t packet = codec.write_proposal(writer, proposal);
    // 32 ids + 32 candidate + 32 score + 29 × 32 latent = 32 binary32 words, plus 5 × 8 path.
    CHECK(packet == 32 * 32 + 40);
    codec.write_vote(writer, proposal.key());
    const Commit<Path> commit{AgentId{7}, CandidateIndex{60}, Path{4, 4, 4, 4, 4}, 3, 0.25F};
    codec.write_announcement(writer, commit);
    CHECK(writer.bit_count() == 40 + packet + 64 + 96 + 40);

    BitReader reader(writer.bytes(), writer.bit_count());
    const MessageHeader header = codec.read_header(reader);
    CHECK(header.kind == MessageKind::relay);
    CHECK(header.round == 3);
    CHECK(header.count == 2);
    Proposal<Path> decoded;
    codec.read_proposal(reader, decoded);
    CHECK(decoded == proposal);
    CHECK(codec.read_vote(reader) == proposal.key());
    Commit<Path> announced;
    codec.read_announcement(reader, announced);
    announced.round = 3;
    CHECK(announced == commit);
    CHECK(reader.remaining() == 0);
}

TEST_CASE("damaged packets are protocol errors") {
    const PacketCodec<std::int32_t> codec(2);
    BitWriter writer;
    writer.write(200, 8);  // no such message kind
    writer.write(0, 32);
    BitReader bad_kind(writer.bytes(), writer.bit_count());
    CHECK_THROWS_WITH_AS((void)codec.read_header(bad_kind),
                         doctest::Contains("unknown message kind"), Error);

    BitWriter short_writer;
    Proposal<std::int32_t> proposal{AgentId{1}, CandidateIndex{0}, 1.0F, 5, {1.0F, 2.0F}};
    codec.write_proposal(short_writer, proposal);
    BitReader truncated(short_writer.bytes(), short_writer.bit_count() - 8);
    Proposal<std::int32_t> out;
    CHECK_THROWS_AS(codec.read_proposal(truncated, out), Error);

    proposal.latent.push_back(3.0F);  // wrong latent width for this codec
    CHECK_THROWS_WITH_AS(codec.write_proposal(short_writer, proposal),
                         doctest::Contains("latent of 3 floats, expected 2"), Error);
}
