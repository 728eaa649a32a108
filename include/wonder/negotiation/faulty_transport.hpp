//! @file faulty_transport.hpp
//! @brief A Transport decorator that makes links lossy, late, duplicating and reordering, from a
//! seed, and can silence an agent from some slot on (a drop-out).
//!
//! It wraps any Transport and decides each delivery (one recipient of one transmission) on its
//! own: lost with probability `loss`; otherwise late with probability `delay` by 1 to
//! `max_delay_slots` whole slots (uniform), else in its own slot; and, if delivered, heard twice
//! with probability `duplicate`. With `reorder_arrivals` every slot's deliveries reach the inner
//! transport in a seeded random order. Faults are per directed link (`set_link`) over a default
//! for all links. Every draw comes from `derive_seed(seed, slot, transmission, recipient)`, so a
//! run is a pure function of the seed and the sequence of calls.
//!
//! With no faults configured, no silenced agent and no reordering, every call is forwarded
//! unchanged: the decorator then gives exactly the wrapped transport's result (tested).
//!
//! The driver counts traffic where agents transmit, so bits on air are unaffected by what the
//! links lose; a duplicate is the link's doing, not another transmission. `stats()` counts what
//! the links did to deliveries.
#ifndef WONDER_NEGOTIATION_FAULTY_TRANSPORT_HPP
#define WONDER_NEGOTIATION_FAULTY_TRANSPORT_HPP

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <span>
#include <utility>
#include <vector>

#include <wonder/concepts/transport.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/core/rng.hpp>
#include <wonder/error.hpp>

namespace wonder {

//! Faults of one directed link. Probabilities are per delivery.
struct LinkFaults {
    double loss = 0.0;                  ///< the delivery is lost
    double delay = 0.0;                 ///< a delivery that is not lost arrives late ...
    std::uint32_t max_delay_slots = 0;  ///< ... by 1..max_delay_slots slots (0: never late)
    double duplicate = 0.0;  ///< a delivered message is heard twice (the copy in the same slot)

    [[nodiscard]] bool none() const noexcept {
        return loss == 0.0 && (delay == 0.0 || max_delay_slots == 0) && duplicate == 0.0;
    }

    //! Throws wonder::Error naming the first value out of range.
    void validate() const {
        auto check = [](double p, const char* name) {
            if (!(p >= 0.0 && p <= 1.0)) {  // also rejects NaN
                detail::fail(ErrorCode::invalid_argument, "LinkFaults: ", name,
                             " must be a probability in [0, 1] (got ", p, ")");
            }
        };
        check(loss, "loss");
        check(delay, "delay");
        check(duplicate, "duplicate");
        if (max_delay_slots > 1024) {
            detail::fail(ErrorCode::invalid_argument,
                         "LinkFaults: max_delay_slots must be at most 1024 (got ", max_delay_slots,
                         ")");
        }
    }
};

//! What the links did, in deliveries (one recipient of one transmission).
struct LinkFaultStats {
    std::size_t deliveries = 0;  ///< deliveries the agents asked for
    std::size_t lost = 0;        ///< lost on a lossy link
    std::size_t silenced = 0;    ///< never left a silenced (dropped-out) agent
    std::size_t delayed = 0;     ///< arrived (or will arrive) one or more slots late
    std::size_t duplicated = 0;  ///< arrived twice
    friend bool operator==(const LinkFaultStats&, const LinkFaultStats&) = default;
};

template <Transport Inner>
class FaultyTransport {
public:
    //! Wraps `inner` (which must outlive the decorator) with `faults` on every link.
    explicit FaultyTransport(Inner& inner, std::uint64_t seed = 0, LinkFaults faults = {})
        : inner_(&inner), seed_(seed) {
        set_all_links(faults);
    }

    //! Faults of every link without its own setting.
    void set_all_links(const LinkFaults& faults) {
        faults.validate();
        default_ = faults;
    }

    //! Faults of the directed link from -> to only.
    void set_link(AgentId from, AgentId to, const LinkFaults& faults) {
        faults.validate();
        links_[{from.value(), to.value()}] = faults;
    }

    //! Shuffle the order in which each slot's deliveries arrive.
    void reorder_arrivals(bool on = true) noexcept { reorder_ = on; }

    //! Drop-out: nothing `agent` transmits from slot `from_slot` on reaches anyone (it still
    //! hears). Slots count deliver() calls since construction or reset().
    void silence(AgentId agent, std::uint64_t from_slot = 0) {
        silenced_[agent.value()] = from_slot;
    }

    //! Forgets late deliveries, silences and statistics and restarts the slot count with a new
    //! seed; link settings stay. Call between negotiations (and reset the inner transport).
    void reset(std::uint64_t seed) {
        seed_ = seed;
        held_.clear();
        silenced_.clear();
        stats_ = LinkFaultStats{};
        slot_ = 0;
        transmission_ = 0;
    }

    void send(AgentId from,
              std::span<const AgentId> to,
              std::span<const std::byte> bytes,
              std::size_t bits) {
        const std::uint64_t transmission = transmission_++;
        stats_.deliveries += to.size();
        if (const auto it = silenced_.find(from.value());
            it != silenced_.end() && slot_ >= it->second) {
            stats_.silenced += to.size();
            return;
        }
        if (!reorder_ && default_.none() && links_.empty()) {
            inner_->send(from, to, bytes, bits);  // exact pass-through
            return;
        }
        on_time_.clear();
        for (const AgentId recipient : to) {
            const LinkFaults& faults = link(from, recipient);
            Rng rng(derive_seed(seed_, slot_, transmission, recipient.value()));
            if (rng.uniform() < faults.loss) {
                ++stats_.lost;
                continue;
            }
            std::uint64_t late = 0;
            if (faults.max_delay_slots > 0 && rng.uniform() < faults.delay) {
                late = 1 + rng.below(faults.max_delay_slots);
                ++stats_.delayed;
            }
            const int copies = rng.uniform() < faults.duplicate ? 2 : 1;
            stats_.duplicated += copies - 1;
            for (int c = 0; c < copies; ++c) {
                if (late == 0 && c == 0 && !reorder_) {
                    on_time_.push_back(recipient);
                } else {
                    held_.push_back({slot_ + late, from, recipient,
                                     std::vector<std::byte>(bytes.begin(), bytes.end()), bits});
                }
            }
        }
        if (!on_time_.empty()) {
            inner_->send(from, std::span<const AgentId>(on_time_), bytes, bits);
        }
    }

    //! Ends the slot: hands the inner transport what is due now (late deliveries from earlier
    //! slots, copies, and with reordering everything, shuffled), then delivers.
    void deliver() {
        due_.clear();
        for (std::size_t i = 0; i < held_.size(); ++i) {
            if (held_[i].due == slot_) {
                due_.push_back(i);
            }
        }
        if (reorder_) {
            Rng rng(derive_seed(seed_, slot_, std::numeric_limits<std::uint64_t>::max()));
            for (std::size_t i = due_.size(); i > 1; --i) {
                std::swap(due_[i - 1], due_[rng.below(i)]);
            }
        }
        for (const std::size_t i : due_) {
            const Held& message = held_[i];
            inner_->send(message.from, std::span<const AgentId>(&message.to, 1), message.bytes,
                         message.bits);
        }
        std::erase_if(held_, [this](const Held& m) { return m.due == slot_; });
        inner_->deliver();
        ++slot_;
    }

    [[nodiscard]] decltype(auto) inbox(AgentId agent) const { return inner_->inbox(agent); }

    [[nodiscard]] std::uint64_t slot() const noexcept { return slot_; }
    [[nodiscard]] const LinkFaultStats& stats() const noexcept { return stats_; }
    //! Deliveries still on their way (late past the last slot run).
    [[nodiscard]] std::size_t in_flight() const noexcept { return held_.size(); }

private:
    struct Held {
        std::uint64_t due;
        AgentId from;
        AgentId to;
        std::vector<std::byte> bytes;
        std::size_t bits;
    };

    [[nodiscard]] const LinkFaults& link(AgentId from, AgentId to) const {
        if (links_.empty()) {
            return default_;
        }
        const auto it = links_.find({from.value(), to.value()});
        return it == links_.end() ? default_ : it->second;
    }

    Inner* inner_;
    std::uint64_t seed_;
    LinkFaults default_;
    std::map<std::pair<std::uint32_t, std::uint32_t>, LinkFaults> links_;
    std::map<std::uint32_t, std::uint64_t> silenced_;
    bool reorder_ = false;
    std::uint64_t slot_ = 0;
    std::uint64_t transmission_ = 0;
    std::vector<Held> held_;
    std::vector<AgentId> on_time_;
    std::vector<std::size_t> due_;
    LinkFaultStats stats_;
};

}  // namespace wonder

#endif  // WONDER_NEGOTIATION_FAULTY_TRANSPORT_HPP
