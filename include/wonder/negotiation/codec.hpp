//! @file codec.hpp
//! @brief Encodes protocol messages to bits and back, reporting their exact length.
//!
//! Layout (little-endian bit order, see core/bits.hpp):
//! - header: kind (8 bits), round (16 bits), item count (16 bits) = 40 bits;
//! - proposal (`eq:proposal_packet`): agent id (32), candidate index (32), score (binary32),
//!   latent (latent_dim × binary32), trajectory (its TrajectoryCodec);
//! - vote: agent id (32), candidate index (32);
//! - ballot (CommitRule::every_ballot): voter id (32), vote kind (8), agent id (32), candidate
//!   index (32) = 104 bits; the key fields are zero unless the kind is `proposal`;
//! - announcement: agent id (32), candidate index (32), score (binary32), trajectory.
//! Ids are sent at full width so the format does not depend on the swarm size.
#ifndef WONDER_NEGOTIATION_CODEC_HPP
#define WONDER_NEGOTIATION_CODEC_HPP

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <wonder/core/bits.hpp>
#include <wonder/core/proposal.hpp>
#include <wonder/core/trajectory_codec.hpp>
#include <wonder/error.hpp>
#include <wonder/negotiation/outcome.hpp>

namespace wonder {

//! Decoded message header.
struct MessageHeader {
    MessageKind kind = MessageKind::local;
    std::uint32_t round = 0;
    std::size_t count = 0;
};

//! One agent's election of one round, as CommitRule::every_ballot floods it.
struct Ballot {
    AgentId voter;
    SubgraphVote vote;
    friend bool operator==(const Ballot&, const Ballot&) = default;
};

//! Encoder/decoder of the protocol's messages for trajectories of type T.
template <EncodableTrajectory T>
class PacketCodec {
public:
    static constexpr std::size_t header_bits = 40;
    static constexpr std::size_t vote_bits = 64;
    static constexpr std::size_t ballot_bits = 104;

    explicit PacketCodec(std::size_t latent_dim) : latent_dim_(latent_dim) {}

    [[nodiscard]] std::size_t latent_dim() const noexcept { return latent_dim_; }

    void write_header(BitWriter& writer,
                      MessageKind kind,
                      std::uint32_t round,
                      std::size_t count) const {
        writer.write(static_cast<std::uint64_t>(kind), 8);
        writer.write(round, 16);
        writer.write(count, 16);
    }

    [[nodiscard]] MessageHeader read_header(BitReader& reader) const {
        MessageHeader header;
        const auto kind = reader.read(8);
        if (kind >= message_kind_count) {
            detail::fail(ErrorCode::protocol_error, "unknown message kind ", kind);
        }
        header.kind = static_cast<MessageKind>(kind);
        header.round = static_cast<std::uint32_t>(reader.read(16));
        header.count = reader.read(16);
        return header;
    }

    //! Writes one proposal; returns the bits it took.
    std::size_t write_proposal(BitWriter& writer, const Proposal<T>& proposal) const {
        if (proposal.latent.size() != latent_dim_) {
            detail::fail(ErrorCode::model_error, "proposal of agent ", proposal.agent,
                         " has a latent of ", proposal.latent.size(), " floats, expected ",
                         latent_dim_);
        }
        const std::size_t start = writer.bit_count();
        writer.write(proposal.agent.value(), 32);
        writer.write(proposal.candidate.value(), 32);
        writer.write_float(proposal.score);
        for (const float value : proposal.latent) {
            writer.write_float(value);
        }
        TrajectoryCodec<T>::encode(writer, proposal.trajectory);
        return writer.bit_count() - start;
    }

    void read_proposal(BitReader& reader, Proposal<T>& out) const {
        out.agent = AgentId{static_cast<AgentId::rep_type>(reader.read(32))};
        out.candidate = CandidateIndex{static_cast<CandidateIndex::rep_type>(reader.read(32))};
        out.score = reader.read_float();
        out.latent.resize(latent_dim_);
        for (float& value : out.latent) {
            value = reader.read_float();
        }
        out.trajectory = TrajectoryCodec<T>::decode(reader);
    }

    void write_vote(BitWriter& writer, ProposalKey key) const {
        writer.write(key.agent.value(), 32);
        writer.write(key.candidate.value(), 32);
    }

    [[nodiscard]] ProposalKey read_vote(BitReader& reader) const {
        ProposalKey key;
        key.agent = AgentId{static_cast<AgentId::rep_type>(reader.read(32))};
        key.candidate = CandidateIndex{static_cast<CandidateIndex::rep_type>(reader.read(32))};
        return key;
    }

    void write_ballot(BitWriter& writer, const Ballot& ballot) const {
        writer.write(ballot.voter.value(), 32);
        writer.write(static_cast<std::uint64_t>(ballot.vote.kind), 8);
        const bool has_key = ballot.vote.kind == VoteKind::proposal;
        writer.write(has_key ? ballot.vote.key.agent.value() : 0U, 32);
        writer.write(has_key ? ballot.vote.key.candidate.value() : 0U, 32);
    }

    [[nodiscard]] Ballot read_ballot(BitReader& reader) const {
        Ballot ballot;
        ballot.voter = AgentId{static_cast<AgentId::rep_type>(reader.read(32))};
        const auto kind = reader.read(8);
        if (kind > static_cast<std::uint64_t>(VoteKind::abstain)) {
            detail::fail(ErrorCode::protocol_error, "unknown ballot kind ", kind, " from agent ",
                         ballot.voter);
        }
        ballot.vote.kind = static_cast<VoteKind>(kind);
        ballot.vote.key.agent = AgentId{static_cast<AgentId::rep_type>(reader.read(32))};
        ballot.vote.key.candidate =
            CandidateIndex{static_cast<CandidateIndex::rep_type>(reader.read(32))};
        return ballot;
    }

    void write_announcement(BitWriter& writer, const Commit<T>& commit) const {
        writer.write(commit.agent.value(), 32);
        writer.write(commit.candidate.value(), 32);
        writer.write_float(commit.score);
        TrajectoryCodec<T>::encode(writer, commit.trajectory);
    }

    void read_announcement(BitReader& reader, Commit<T>& out) const {
        out.agent = AgentId{static_cast<AgentId::rep_type>(reader.read(32))};
        out.candidate = CandidateIndex{static_cast<CandidateIndex::rep_type>(reader.read(32))};
        out.score = reader.read_float();
        out.trajectory = TrajectoryCodec<T>::decode(reader);
    }

    //! Bits one proposal packet takes (the payload unit of `app:comm`).
    [[nodiscard]] std::size_t proposal_bits(const Proposal<T>& proposal) const {
        BitWriter scratch;
        return write_proposal(scratch, proposal);
    }

private:
    std::size_t latent_dim_;
};

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_CODEC_HPP
