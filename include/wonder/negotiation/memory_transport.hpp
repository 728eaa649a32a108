//! @file memory_transport.hpp
//! @brief The simulator's Transport: synchronous slots over the one-hop A2A graph, in memory.
//!
//! It enforces what a radio would: a transmission reaches only one-hop neighbours of its sender
//! (anything else throws). For tests it can shuffle every inbox's arrival order from a seed,
//! which must change nothing (the protocol's determinism requirement).
#ifndef WONDER_NEGOTIATION_MEMORY_TRANSPORT_HPP
#define WONDER_NEGOTIATION_MEMORY_TRANSPORT_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <wonder/concepts/transport.hpp>
#include <wonder/core/graph.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>

namespace wonder {

class InMemoryTransport {
public:
    InMemoryTransport() = default;
    explicit InMemoryTransport(const Graph& a2a) { reset(a2a); }

    //! Serves a new graph (or the same graph after it changed): empties every inbox and stops
    //! shuffling, keeping storage.
    void reset(const Graph& a2a) {
        graph_ = &a2a;
        inboxes_.resize(a2a.vertex_count());
        for (auto& inbox : inboxes_) {
            inbox.clear();
        }
        pending_.clear();
        pending_bytes_.clear();
        current_bytes_.clear();
        shuffle_ = false;
        slot_ = 0;
    }

    //! Shuffle every inbox at each deliver() with draws keyed by (seed, slot, agent).
    void shuffle_arrivals(std::uint64_t seed) {
        shuffle_ = true;
        shuffle_seed_ = seed;
    }

    //! One transmission from `from`, heard by every agent in `to`.
    void send(AgentId from,
              std::span<const AgentId> to,
              std::span<const std::byte> bytes,
              std::size_t bits) {
        if (graph_ == nullptr || from.index() >= graph_->vertex_count()) {
            detail::fail(ErrorCode::protocol_error, "transmission from unknown agent ", from);
        }
        for (const AgentId recipient : to) {
            if (recipient.index() >= graph_->vertex_count() ||
                !graph_->adjacent(from.index(), recipient.index())) {
                detail::fail(ErrorCode::protocol_error, "agent ", from, " cannot reach agent ",
                             recipient, ": not a one-hop A2A neighbour");
            }
        }
        const std::size_t offset = pending_bytes_.size();
        pending_bytes_.insert(pending_bytes_.end(), bytes.begin(), bytes.end());
        for (const AgentId recipient : to) {
            pending_.push_back({recipient, from, offset, bytes.size(), bits});
        }
    }

    //! Ends the slot: pending transmissions become the inboxes, previous inboxes are dropped.
    void deliver() {
        std::swap(current_bytes_, pending_bytes_);
        pending_bytes_.clear();
        for (auto& inbox : inboxes_) {
            inbox.clear();
        }
        for (const Pending& message : pending_) {
            inboxes_[message.to.index()].push_back(
                {message.from,
                 std::span<const std::byte>(current_bytes_).subspan(message.offset, message.size),
                 message.bits});
        }
        pending_.clear();
        if (shuffle_) {
            for (std::size_t agent = 0; agent < inboxes_.size(); ++agent) {
                Rng rng(derive_seed(shuffle_seed_, slot_, agent));
                auto& inbox = inboxes_[agent];
                for (std::size_t i = inbox.size(); i > 1; --i) {
                    std::swap(inbox[i - 1], inbox[rng.below(i)]);
                }
            }
        }
        ++slot_;
    }

    //! What `agent` heard in the last slot.
    [[nodiscard]] std::span<const ReceivedMessage> inbox(AgentId agent) const {
        return inboxes_[agent.index()];
    }

private:
    struct Pending {
        AgentId to;
        AgentId from;
        std::size_t offset;
        std::size_t size;
        std::size_t bits;
    };

    const Graph* graph_ = nullptr;
    std::vector<std::vector<ReceivedMessage>> inboxes_;
    std::vector<Pending> pending_;
    std::vector<std::byte> pending_bytes_;
    std::vector<std::byte> current_bytes_;
    bool shuffle_ = false;
    std::uint64_t shuffle_seed_ = 0;
    std::uint64_t slot_ = 0;
};

static_assert(Transport<InMemoryTransport>);

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_MEMORY_TRANSPORT_HPP
