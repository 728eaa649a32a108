//! @file transport.hpp
//! @brief wonder::zmq::ZmqTransport: the protocol's Transport over ZeroMQ sockets, for one agent
//! per process (or per thread, or per UAV), with slots closed by what the neighbours sent.
//!
//! One ZmqTransport serves one agent. It binds a PULL socket at the agent's endpoint and connects
//! a PUSH socket to each one-hop neighbour's endpoint. The slot protocol needs no shared clock:
//!
//! | step | what happens |
//! |---|---|
//! | `send(self, to, bytes, bits)` | the transmission is kept for the recipients in `to` (each must be a neighbour) |
//! | `deliver()` | sends every neighbour exactly one ZeroMQ message for this slot (its transmissions to that neighbour, possibly none: an end-of-slot marker), then waits until it has one message of this slot from every neighbour |
//! | `inbox(self)` | what the neighbours sent this slot, in sender order, bit-exact |
//!
//! A neighbour can be at most one slot ahead (it cannot close slot s + 1 without this agent's
//! message of slot s + 1), so messages of the next slot are kept for it; anything else (an
//! unknown sender, a non-neighbour, a second message for one slot, a slot too far ahead or
//! behind, a malformed frame) is a protocol_error naming the sender. Every wait is bounded:
//! `deliver()` fails after `slot_timeout` with a protocol_error naming the agent, the slot and
//! every neighbour not heard from (stopped, crashed or never started). In the first slot that
//! wait includes the neighbours' start-up: processes may start in any order, since ZeroMQ
//! queues what is sent to an endpoint that is not bound yet.
//!
//! Wire format, all integers little-endian. One ZeroMQ message per (sender, recipient, slot):
//! - part 0, 24 bytes: magic `WZMQ`, version (u16) = 1, reserved (u16) = 0, sender (u32),
//!   transmission count c (u32), slot (u64, 0-based count of deliver() calls);
//! - parts 1..c, one per transmission: its length in bits (u64), then its ceil(bits / 8) bytes.
//!   The bytes are the codec's packet unchanged: what crosses the socket is what the in-memory
//!   transport carries, so the payload accounting counts the same bits.
#ifndef WONDER_ZMQ_TRANSPORT_HPP
#define WONDER_ZMQ_TRANSPORT_HPP

#include <algorithm>
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <iterator>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <zmq.hpp>
#include <zmq_addon.hpp>

#include <wonder/concepts/transport.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/error.hpp>

namespace wonder::zmq {

//! Timeouts of a ZmqTransport.
struct ZmqTransportOptions {
    //! Longest wait in one deliver() for the neighbours' messages (and for a send to be queued).
    std::chrono::milliseconds slot_timeout{10000};
    //! How long closing the transport may wait to hand its last messages to the sockets' peers.
    std::chrono::milliseconds linger{10000};
};

//! What a ZmqTransport did, for measurements and tests.
struct ZmqTransportStats {
    std::size_t slots = 0;               ///< deliver() calls that completed
    std::size_t transmissions_sent = 0;  ///< send() calls
    std::size_t bits_sent = 0;           ///< Σ bits × recipients of the transmissions
    std::size_t bits_received = 0;       ///< Σ bits of the transmissions heard
    std::size_t messages_sent = 0;       ///< ZeroMQ messages (one per neighbour per slot)
    std::size_t wire_bytes_sent = 0;     ///< bytes of those messages, framing included
    std::chrono::nanoseconds waited{0};  ///< time spent in deliver() waiting for neighbours
    std::chrono::nanoseconds longest_wait{0};
};

//! The endpoint of `agent` under `base`: `tcp://host:port` gives `tcp://host:(port + agent)`,
//! anything else (`ipc:///dir/agent-`) gets the agent id appended.
[[nodiscard]] inline std::string endpoint_of(const std::string& base, AgentId agent) {
    if (base.rfind("tcp://", 0) == 0) {
        const std::size_t colon = base.rfind(':');
        if (colon == std::string::npos || colon < 6 || colon + 1 == base.size() ||
            base.find_first_not_of("0123456789", colon + 1) != std::string::npos) {
            detail::fail(ErrorCode::invalid_argument, "endpoint base '", base,
                         "' is not tcp://host:port");
        }
        const unsigned long port = std::stoul(base.substr(colon + 1));
        if (port + agent.index() > 65535 || port == 0) {
            detail::fail(ErrorCode::invalid_argument, "endpoint base '", base, "' gives agent ",
                         agent, " port ", port + agent.index(), ", outside 1..65535");
        }
        return base.substr(0, colon + 1) + std::to_string(port + agent.index());
    }
    if (base.rfind("ipc://", 0) != 0 && base.rfind("inproc://", 0) != 0) {
        detail::fail(ErrorCode::invalid_argument, "endpoint base '", base,
                     "' is neither tcp://host:port, ipc://path nor inproc://name");
    }
    return base + std::to_string(agent.value());
}

class ZmqTransport {
public:
    static constexpr std::array<std::byte, 4> magic{std::byte{'W'}, std::byte{'Z'}, std::byte{'M'},
                                                    std::byte{'Q'}};
    static constexpr std::uint16_t version = 1;
    static constexpr std::size_t header_bytes = 24;

    //! Serves agent `self`, whose one-hop neighbours are `neighbours`; `endpoint(a)` names the
    //! address agent a binds (the same function in every process). Binds at once, so a bad or
    //! busy endpoint fails here. With `context`, shares it (inproc:// needs one context).
    ZmqTransport(AgentId self,
                 std::span<const AgentId> neighbours,
                 const std::function<std::string(AgentId)>& endpoint,
                 ZmqTransportOptions options = {},
                 ::zmq::context_t* context = nullptr)
        : self_(self),
          neighbours_(neighbours.begin(), neighbours.end()),
          options_(options),
          context_(context) {
        if (context_ == nullptr) {
            context_ = &own_context_.emplace(1);
        }
        if (options_.slot_timeout.count() <= 0) {
            detail::fail(ErrorCode::invalid_argument,
                         "ZmqTransport: slot_timeout must be positive (got ",
                         options_.slot_timeout.count(), " ms)");
        }
        std::sort(neighbours_.begin(), neighbours_.end());
        if (std::adjacent_find(neighbours_.begin(), neighbours_.end()) != neighbours_.end() ||
            std::binary_search(neighbours_.begin(), neighbours_.end(), self_)) {
            detail::fail(ErrorCode::invalid_input, "ZmqTransport: agent ", self_,
                         "'s neighbour list repeats an agent or names itself");
        }
        const auto linger = static_cast<int>(options_.linger.count());
        const auto timeout = static_cast<int>(options_.slot_timeout.count());
        pull_ = ::zmq::socket_t(*context_, ::zmq::socket_type::pull);
        pull_.set(::zmq::sockopt::linger, linger);
        own_endpoint_ = endpoint(self_);
        try {
            pull_.bind(own_endpoint_);
        } catch (const ::zmq::error_t& e) {
            detail::fail(ErrorCode::io_error, "agent ", self_, " cannot bind ", own_endpoint_, ": ",
                         e.what());
        }
        pushes_.reserve(neighbours_.size());
        for (const AgentId j : neighbours_) {
            ::zmq::socket_t push(*context_, ::zmq::socket_type::push);
            push.set(::zmq::sockopt::linger, linger);
            push.set(::zmq::sockopt::sndtimeo, timeout);
            const std::string address = endpoint(j);
            try {
                push.connect(address);
            } catch (const ::zmq::error_t& e) {
                detail::fail(ErrorCode::io_error, "agent ", self_, " cannot connect to agent ", j,
                             " at ", address, ": ", e.what());
            }
            pushes_.push_back(std::move(push));
        }
        heard_.assign(neighbours_.size(), false);
        early_heard_.assign(neighbours_.size(), false);
    }

    ZmqTransport(const ZmqTransport&) = delete;
    ZmqTransport& operator=(const ZmqTransport&) = delete;

    [[nodiscard]] AgentId self() const noexcept { return self_; }
    [[nodiscard]] std::span<const AgentId> neighbours() const noexcept { return neighbours_; }
    [[nodiscard]] const std::string& endpoint() const noexcept { return own_endpoint_; }
    [[nodiscard]] const ZmqTransportStats& stats() const noexcept { return stats_; }

    //! One transmission of this transport's agent, heard by every agent in `to` this slot.
    void send(AgentId from,
              std::span<const AgentId> to,
              std::span<const std::byte> bytes,
              std::size_t bits) {
        if (from != self_) {
            detail::fail(ErrorCode::protocol_error, "the ZmqTransport of agent ", self_,
                         " cannot send for agent ", from);
        }
        if (bits > bytes.size() * 8) {
            detail::fail(ErrorCode::protocol_error, "agent ", self_, " sends ", bits, " bits in ",
                         bytes.size(), " bytes");
        }
        Outgoing& out = outgoing_.emplace_back();
        out.bits = bits;
        out.bytes.assign(bytes.begin(),
                         bytes.begin() + static_cast<std::ptrdiff_t>((bits + 7) / 8));
        for (const AgentId recipient : to) {
            const std::size_t j = neighbour_position(recipient);
            if (j == neighbours_.size()) {
                outgoing_.pop_back();
                detail::fail(ErrorCode::protocol_error, "agent ", self_, " cannot reach agent ",
                             recipient, ": not a one-hop A2A neighbour");
            }
            out.recipients.push_back(j);
        }
        ++stats_.transmissions_sent;
        stats_.bits_sent += bits * to.size();
    }

    //! Closes the slot: one message to every neighbour, then one from every neighbour.
    void deliver() {
        try {
            close_slot();
        } catch (const ::zmq::error_t& e) {  // e.g. a signal interrupting a wait
            detail::fail(ErrorCode::io_error, "agent ", self_, ", slot ", slot_,
                         ": ZeroMQ error: ", e.what());
        }
    }

    //! What this transport's agent heard in the last slot, by sender.
    [[nodiscard]] std::span<const ReceivedMessage> inbox(AgentId agent) const {
        if (agent != self_) {
            detail::fail(ErrorCode::protocol_error, "the ZmqTransport of agent ", self_,
                         " holds no inbox of agent ", agent);
        }
        return inbox_;
    }

private:
    void close_slot() {
        for (std::size_t j = 0; j < neighbours_.size(); ++j) {
            send_slot_message(j);
        }
        outgoing_.clear();

        // The previous inbox is dropped; what arrived early for this slot becomes its start.
        inbox_.clear();
        received_.clear();
        std::swap(received_, early_messages_);
        early_messages_.clear();
        heard_.swap(early_heard_);
        std::fill(early_heard_.begin(), early_heard_.end(), false);

        const auto start = std::chrono::steady_clock::now();
        const auto deadline = start + options_.slot_timeout;
        // Each message received settles one (neighbour, slot) pair of this slot or the next, or
        // fails, so at most 2 × degree receives succeed; a receive that times out ends at the
        // deadline. The loop is bounded in count and in time.
        while (!all_heard()) {
            const auto now = std::chrono::steady_clock::now();
            if (now >= deadline) {
                break;
            }
            const auto remaining =
                std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now).count() + 1;
            pull_.set(::zmq::sockopt::rcvtimeo, static_cast<int>(remaining));
            parts_.clear();
            if (::zmq::recv_multipart(pull_, std::back_inserter(parts_))) {
                accept(std::move(parts_));
            }
        }
        const auto waited = std::chrono::steady_clock::now() - start;
        stats_.waited += waited;
        stats_.longest_wait = std::max<std::chrono::nanoseconds>(stats_.longest_wait, waited);
        if (!all_heard()) {
            std::string missing;
            for (std::size_t j = 0; j < neighbours_.size(); ++j) {
                if (!heard_[j]) {
                    missing +=
                        (missing.empty() ? "" : ", ") + std::to_string(neighbours_[j].value());
                }
            }
            detail::fail(ErrorCode::protocol_error, "agent ", self_, ", slot ", slot_,
                         ": no message from neighbour agent(s) ", missing, " within ",
                         options_.slot_timeout.count(), " ms (stopped, crashed or never started?)");
        }
        build_inbox();
        ++slot_;
        ++stats_.slots;
    }

    struct Outgoing {
        std::size_t bits = 0;
        std::vector<std::byte> bytes;
        std::vector<std::size_t> recipients;  ///< positions in neighbours_
    };
    //! One neighbour's message of one slot: its parts, kept while the inbox points into them.
    struct Arrived {
        std::size_t neighbour = 0;
        std::vector<::zmq::message_t> parts;
    };

    [[nodiscard]] std::size_t neighbour_position(AgentId agent) const {
        const auto it = std::lower_bound(neighbours_.begin(), neighbours_.end(), agent);
        return it != neighbours_.end() && *it == agent
                   ? static_cast<std::size_t>(it - neighbours_.begin())
                   : neighbours_.size();
    }

    [[nodiscard]] bool all_heard() const {
        return std::all_of(heard_.begin(), heard_.end(), [](bool h) { return h; });
    }

    template <class Int>
    static void put(std::byte* at, Int value) {
        for (std::size_t b = 0; b < sizeof(Int); ++b) {
            at[b] = static_cast<std::byte>((static_cast<std::uint64_t>(value) >> (8 * b)) & 0xFF);
        }
    }
    template <class Int>
    static Int get(const std::byte* at) {
        std::uint64_t value = 0;
        for (std::size_t b = 0; b < sizeof(Int); ++b) {
            value |= static_cast<std::uint64_t>(at[b]) << (8 * b);
        }
        return static_cast<Int>(value);
    }

    void send_slot_message(std::size_t j) {
        std::uint32_t count = 0;
        for (const Outgoing& out : outgoing_) {
            count += static_cast<std::uint32_t>(
                std::count(out.recipients.begin(), out.recipients.end(), j));
        }
        ::zmq::message_t header(header_bytes);
        auto* h = static_cast<std::byte*>(header.data());
        std::copy(magic.begin(), magic.end(), h);
        put<std::uint16_t>(h + 4, version);
        put<std::uint16_t>(h + 6, 0);
        put<std::uint32_t>(h + 8, self_.value());
        put<std::uint32_t>(h + 12, count);
        put<std::uint64_t>(h + 16, slot_);
        std::size_t bytes = header_bytes;
        const bool more = count > 0;
        send_part(j, header, more);
        std::uint32_t sent = 0;
        for (const Outgoing& out : outgoing_) {
            if (std::find(out.recipients.begin(), out.recipients.end(), j) ==
                out.recipients.end()) {
                continue;
            }
            ::zmq::message_t part(8 + out.bytes.size());
            auto* p = static_cast<std::byte*>(part.data());
            put<std::uint64_t>(p, out.bits);
            std::copy(out.bytes.begin(), out.bytes.end(), p + 8);
            bytes += part.size();
            ++sent;
            send_part(j, part, sent < count);
        }
        ++stats_.messages_sent;
        stats_.wire_bytes_sent += bytes;
    }

    void send_part(std::size_t j, ::zmq::message_t& part, bool more) {
        const auto flags = more ? ::zmq::send_flags::sndmore : ::zmq::send_flags::none;
        if (!pushes_[j].send(part, flags)) {
            detail::fail(ErrorCode::protocol_error, "agent ", self_, ", slot ", slot_,
                         ": could not queue a message for neighbour agent ", neighbours_[j],
                         " within ", options_.slot_timeout.count(), " ms");
        }
    }

    //! Checks one arrived message and files it under this slot or the next.
    void accept(std::vector<::zmq::message_t>&& parts) {
        const auto& header = parts.front();
        if (header.size() != header_bytes ||
            !std::equal(magic.begin(), magic.end(), static_cast<const std::byte*>(header.data()))) {
            detail::fail(ErrorCode::protocol_error, "agent ", self_, ", slot ", slot_,
                         ": received a message that is not a wonder slot message (", header.size(),
                         "-byte first frame)");
        }
        const auto* h = static_cast<const std::byte*>(header.data());
        const auto v = get<std::uint16_t>(h + 4);
        const AgentId from{get<std::uint32_t>(h + 8)};
        const auto count = get<std::uint32_t>(h + 12);
        const auto slot = get<std::uint64_t>(h + 16);
        if (v != version) {
            detail::fail(ErrorCode::protocol_error, "agent ", self_, ": agent ", from,
                         " speaks slot-message version ", v, ", this build ", version);
        }
        const std::size_t j = neighbour_position(from);
        if (j == neighbours_.size()) {
            detail::fail(ErrorCode::protocol_error, "agent ", self_, ", slot ", slot_,
                         ": message from agent ", from, ", which is not a one-hop neighbour");
        }
        if (count + 1 != parts.size()) {
            detail::fail(ErrorCode::protocol_error, "agent ", self_, ": agent ", from,
                         "'s message of slot ", slot, " announces ", count,
                         " transmissions but carries ", parts.size() - 1);
        }
        for (std::size_t p = 1; p < parts.size(); ++p) {
            const std::size_t size = parts[p].size();
            const std::size_t bits =
                size >= 8 ? get<std::uint64_t>(static_cast<const std::byte*>(parts[p].data())) : 0;
            if (size < 8 || (bits + 7) / 8 != size - 8) {
                detail::fail(ErrorCode::protocol_error, "agent ", self_, ": agent ", from,
                             "'s transmission ", p, " of slot ", slot, " is malformed (", size,
                             " bytes)");
            }
        }
        const bool current = slot == slot_;
        const bool next = slot == slot_ + 1;
        std::vector<bool>& heard = current ? heard_ : early_heard_;
        if ((!current && !next) || heard[j]) {
            detail::fail(ErrorCode::protocol_error, "agent ", self_, ", slot ", slot_,
                         ": unexpected message of slot ", slot, " from agent ", from,
                         heard[j] && (current || next) ? " (a second one)" : "");
        }
        heard[j] = true;
        (current ? received_ : early_messages_).push_back({j, std::move(parts)});
    }

    void build_inbox() {
        std::sort(received_.begin(), received_.end(),
                  [](const Arrived& a, const Arrived& b) { return a.neighbour < b.neighbour; });
        for (const Arrived& arrived : received_) {
            for (std::size_t p = 1; p < arrived.parts.size(); ++p) {
                const auto* data = static_cast<const std::byte*>(arrived.parts[p].data());
                const auto bits = static_cast<std::size_t>(get<std::uint64_t>(data));
                inbox_.push_back({neighbours_[arrived.neighbour],
                                  std::span<const std::byte>(data + 8, arrived.parts[p].size() - 8),
                                  bits});
                stats_.bits_received += bits;
            }
        }
    }

    AgentId self_;
    std::vector<AgentId> neighbours_;
    ZmqTransportOptions options_;
    // Declared before the sockets, so it outlives them: a context waits for its sockets to close.
    std::optional<::zmq::context_t> own_context_;
    ::zmq::context_t* context_ = nullptr;
    ::zmq::socket_t pull_;
    std::vector<::zmq::socket_t> pushes_;
    std::string own_endpoint_;

    std::uint64_t slot_ = 0;
    std::vector<Outgoing> outgoing_;
    std::vector<bool> heard_;
    std::vector<bool> early_heard_;
    std::vector<Arrived> received_;
    std::vector<Arrived> early_messages_;
    std::vector<::zmq::message_t> parts_;
    std::vector<ReceivedMessage> inbox_;
    ZmqTransportStats stats_;
};

static_assert(Transport<ZmqTransport>);

}  // namespace wonder::zmq

#endif  // WONDER_ZMQ_TRANSPORT_HPP
