//! @file proposal_buffer.hpp
//! @brief A list of proposals that keeps every slot's storage from round to round.
//!
//! Pools are rebuilt every round. A plain std::vector<Proposal> frees a latent's storage
//! whenever it shrinks or is cleared, so every round would allocate again. ProposalBuffer never
//! destroys a slot: clear() only forgets how many are live, Top-K reorders slots by swapping
//! (which exchanges storage, never frees it), and writing into a slot reuses its capacity. Once
//! warm, a negotiation round allocates nothing here.
#ifndef WONDER_CORE_PROPOSAL_BUFFER_HPP
#define WONDER_CORE_PROPOSAL_BUFFER_HPP

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <wonder/core/ordering.hpp>
#include <wonder/core/proposal.hpp>

namespace wonder {

template <class Trajectory>
class ProposalBuffer {
public:
    using value_type = Proposal<Trajectory>;

    [[nodiscard]] std::size_t size() const noexcept { return size_; }
    [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
    [[nodiscard]] value_type& operator[](std::size_t i) noexcept { return slots_[i]; }
    [[nodiscard]] const value_type& operator[](std::size_t i) const noexcept { return slots_[i]; }
    [[nodiscard]] value_type* begin() noexcept { return slots_.data(); }
    [[nodiscard]] value_type* end() noexcept { return slots_.data() + size_; }
    [[nodiscard]] const value_type* begin() const noexcept { return slots_.data(); }
    [[nodiscard]] const value_type* end() const noexcept { return slots_.data() + size_; }
    [[nodiscard]] std::span<const value_type> view() const noexcept { return {begin(), size_}; }
    operator std::span<const value_type>() const noexcept { return view(); }

    //! Forgets the live proposals; their storage stays for reuse.
    void clear() noexcept { size_ = 0; }

    //! A slot at the end to overwrite completely (its old contents are stale).
    value_type& append() {
        if (size_ == slots_.size()) {
            slots_.emplace_back();
        }
        return slots_[size_++];
    }

    void push_back(const value_type& proposal) { append() = proposal; }

    template <class Range>
    void append_all(const Range& proposals) {
        for (const auto& proposal : proposals) {
            push_back(proposal);
        }
    }

    //! Replaces the contents with a copy of `other`, reusing storage.
    void assign(const ProposalBuffer& other) {
        clear();
        append_all(other);
    }

    [[nodiscard]] bool contains(ProposalKey key) const noexcept {
        return std::any_of(begin(), end(), [key](const value_type& p) { return p.key() == key; });
    }

    //! Keeps the best k distinct proposals in rank order (core/ordering.hpp).
    void keep_top_k(std::size_t k) {
        order_.resize(size_);
        for (std::size_t i = 0; i < size_; ++i) {
            order_[i] = static_cast<std::uint32_t>(i);
        }
        std::sort(order_.begin(), order_.end(), [this](std::uint32_t a, std::uint32_t b) {
            return RankOrder{}(slots_[a], slots_[b]);
        });
        // Drop duplicate keys (the same proposal heard over two paths), keep the first k.
        std::size_t kept = 0;
        for (std::size_t i = 0; i < order_.size() && kept < k; ++i) {
            if (kept > 0 && slots_[order_[kept - 1]].key() == slots_[order_[i]].key()) {
                continue;
            }
            order_[kept++] = order_[i];
        }
        order_.resize(kept);
        permute_to_front();
        size_ = kept;
    }

private:
    //! Moves slot order_[i] to position i by swaps, so no storage is released.
    void permute_to_front() {
        // position_[s]: where original slot s currently sits; slot_at_[p]: which original slot is
        // at position p. Swapping keeps both in step.
        position_.resize(size_);
        slot_at_.resize(size_);
        for (std::size_t i = 0; i < size_; ++i) {
            position_[i] = static_cast<std::uint32_t>(i);
            slot_at_[i] = static_cast<std::uint32_t>(i);
        }
        for (std::size_t i = 0; i < order_.size(); ++i) {
            const std::uint32_t from = position_[order_[i]];
            if (from == i) {
                continue;
            }
            using std::swap;
            swap(slots_[i], slots_[from]);
            const std::uint32_t displaced = slot_at_[i];
            slot_at_[from] = displaced;
            position_[displaced] = from;
            slot_at_[i] = order_[i];
            position_[order_[i]] = static_cast<std::uint32_t>(i);
        }
    }

    std::vector<value_type> slots_;
    std::size_t size_ = 0;
    std::vector<std::uint32_t> order_;
    std::vector<std::uint32_t> position_;
    std::vector<std::uint32_t> slot_at_;
};

}  // namespace wonder

#endif  // WONDER_CORE_PROPOSAL_BUFFER_HPP
