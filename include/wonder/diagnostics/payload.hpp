//! @file payload.hpp
//! @brief The closed-form payload model of `app:comm` / `tab:comm`, in exact integer bits, and
//! a side-by-side view of what a negotiation run really sent (negotiation/outcome.hpp Traffic).
//!
//! The model, per synchronisation round of H steps, with subgraph sizes q_s (Σ q_s = N), S
//! subgraphs and b bits per float:
//! - local exchange: every step, every member of a subgraph sends its vector to every other
//!   member, so H · Σ_s q_s (q_s − 1) messages (5 · 24 = 120 for sizes 3, 4, 3);
//! - STACCA: those messages carry F_local floats (32), MAGI: F_magi floats (64), Full
//!   Connection: a raw W × H_map RSRP map (350 × 350);
//! - WONDER: the STACCA local exchange plus, in each of R negotiation rounds, N · K_c local
//!   proposals and S · K_c · K_dep relayed ones, F_prop floats each (the paper's
//!   3 × [(10 × 3) + (3 × 3 × 2)] × 32). Each proposal counts as one message: 120 + 3 · 48 = 264.
//! The paper's "3 × 3 × 2" has S = K_c = 3; we read it as S · K_c · K_dep (each subgraph relays
//! its K_c-pool across K_dep hops), the reading under which the counts are upper bounds.
#ifndef WONDER_DIAGNOSTICS_PAYLOAD_HPP
#define WONDER_DIAGNOSTICS_PAYLOAD_HPP

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <wonder/error.hpp>
#include <wonder/negotiation/outcome.hpp>

namespace wonder::detail {

//! a · b, throwing instead of wrapping.
[[nodiscard]] inline std::uint64_t payload_mul(std::uint64_t a, std::uint64_t b) {
    if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) {
        fail(ErrorCode::invalid_argument, "payload: ", a, " x ", b, " overflows 64 bits");
    }
    return a * b;
}

//! a + b, throwing instead of wrapping.
[[nodiscard]] inline std::uint64_t payload_add(std::uint64_t a, std::uint64_t b) {
    if (b > std::numeric_limits<std::uint64_t>::max() - a) {
        fail(ErrorCode::invalid_argument, "payload: ", a, " + ", b, " overflows 64 bits");
    }
    return a + b;
}

}  // namespace wonder::detail

namespace wonder::diagnostics {

//! Inputs of the `app:comm` payload model. Defaults are the paper's setting (`tab:params`,
//! `tab:training_params`).
struct PayloadSetting {
    std::uint64_t agents = 10;                              ///< N
    std::vector<std::uint64_t> subgraph_sizes = {3, 4, 3};  ///< q_s; must sum to N
    std::uint64_t steps_per_round = 5;                      ///< H: steps per synchronisation round
    std::uint64_t rounds = 3;                               ///< R: negotiation rounds
    std::uint64_t k_c = 3;                                  ///< K_c
    std::uint64_t k_dep = 2;                                ///< K_dep
    std::uint64_t floats_per_proposal = 32;                 ///< F_prop
    std::uint64_t floats_per_local_vector = 32;             ///< F_local (STACCA and WONDER)
    std::uint64_t magi_floats = 64;                         ///< F_magi
    std::uint64_t map_width = 350;                          ///< raw RSRP map cells, x
    std::uint64_t map_height = 350;                         ///< raw RSRP map cells, y
    std::uint64_t bits_per_float = 32;                      ///< b (float32)
    std::uint64_t a2a_rate_bits_per_second = 80'000'000;    ///< nominal A2A rate (80 Mbit/s)
    std::uint64_t step_duration_ms = 1000;                  ///< one deployment step (1 s)

    //! Throws wonder::Error naming the first inconsistent input (sizes not summing to N, a zero
    //! subgraph, H, float width or rate of zero, a product that overflows 64 bits).
    void validate() const {
        std::uint64_t total = 0;
        for (const std::uint64_t q : subgraph_sizes) {
            if (q == 0) {
                wonder::detail::fail(ErrorCode::invalid_argument, "payload: a subgraph of size 0");
            }
            total += q;
        }
        if (total != agents) {
            wonder::detail::fail(ErrorCode::invalid_argument, "payload: subgraph sizes sum to ",
                                 total, " but there are ", agents, " agents");
        }
        if (steps_per_round == 0 || bits_per_float == 0 || a2a_rate_bits_per_second == 0 ||
            step_duration_ms == 0) {
            wonder::detail::fail(
                ErrorCode::invalid_argument,
                "payload: H, bits per float, A2A rate and step duration must be > 0");
        }
        if (k_c == 0) {
            wonder::detail::fail(ErrorCode::invalid_argument, "payload: K_c must be >= 1");
        }
    }
};

//! One row of `tab:comm`.
struct PayloadRow {
    std::string entry;  ///< method
    std::string scope;  ///< what the messages carry
    std::uint64_t messages = 0;
    std::uint64_t floats = 0;
    std::uint64_t bits = 0;
};

//! The whole `tab:comm` plus the ratios quoted with it.
struct PayloadTable {
    std::uint64_t local_transmissions = 0;       ///< Σ q(q − 1) per step (24)
    PayloadRow stacca;                           ///< 120 messages, 122 880 bit
    PayloadRow magi;                             ///< 120 messages, 245 760 bit
    PayloadRow wonder;                           ///< 264 messages, 270 336 bit
    PayloadRow full;                             ///< 120 messages, 470 400 000 bit
    std::uint64_t wonder_proposal_messages = 0;  ///< 144
    std::uint64_t wonder_proposal_bits = 0;      ///< 147 456
    std::uint64_t round_capacity_bits = 0;       ///< rate · H · step duration (400 000 000)

    //! WONDER's share of the round capacity (6.7584e-4, printed as 0.0676 %).
    [[nodiscard]] double wonder_share() const noexcept {
        return static_cast<double>(wonder.bits) / static_cast<double>(round_capacity_bits);
    }
    //! Full Connection over WONDER (1.74e3).
    [[nodiscard]] double full_over_wonder() const noexcept {
        return static_cast<double>(full.bits) / static_cast<double>(wonder.bits);
    }
};

//! The `tab:comm` rows for `setting` (`app:comm`), in exact integer bits. Throws wonder::Error
//! via PayloadSetting::validate.
[[nodiscard]] inline PayloadTable payload_table(const PayloadSetting& setting = {}) {
    using wonder::detail::payload_add;
    using wonder::detail::payload_mul;
    setting.validate();
    PayloadTable table;
    for (const std::uint64_t q : setting.subgraph_sizes) {
        table.local_transmissions = payload_add(table.local_transmissions, payload_mul(q, q - 1));
    }
    const std::uint64_t local_messages =
        payload_mul(setting.steps_per_round, table.local_transmissions);
    const auto row = [&](const char* entry, const char* scope, std::uint64_t messages,
                         std::uint64_t floats_each) {
        PayloadRow out{entry, scope, messages, payload_mul(messages, floats_each), 0};
        out.bits = payload_mul(out.floats, setting.bits_per_float);
        return out;
    };
    table.stacca = row("STACCA", "Local vectors", local_messages, setting.floats_per_local_vector);
    table.magi = row("MAGI", "Neighborhood Message", local_messages, setting.magi_floats);
    table.full = row("Full Connection", "Full Radio Map (raw)", local_messages,
                     payload_mul(setting.map_width, setting.map_height));

    const auto subgraphs = static_cast<std::uint64_t>(setting.subgraph_sizes.size());
    const std::uint64_t per_round =
        payload_add(payload_mul(setting.agents, setting.k_c),
                    payload_mul(payload_mul(subgraphs, setting.k_c), setting.k_dep));
    table.wonder_proposal_messages = payload_mul(setting.rounds, per_round);
    const std::uint64_t proposal_floats =
        payload_mul(table.wonder_proposal_messages, setting.floats_per_proposal);
    table.wonder_proposal_bits = payload_mul(proposal_floats, setting.bits_per_float);
    table.wonder = PayloadRow{"WONDER", "Local + proposal",
                              payload_add(table.stacca.messages, table.wonder_proposal_messages),
                              payload_add(table.stacca.floats, proposal_floats),
                              payload_add(table.stacca.bits, table.wonder_proposal_bits)};

    // rate [bit/s] · H · duration [ms] / 1000, exact because the product is formed first.
    table.round_capacity_bits =
        payload_mul(payload_mul(setting.a2a_rate_bits_per_second, setting.steps_per_round),
                    setting.step_duration_ms) /
        1000;
    if (table.round_capacity_bits == 0) {
        wonder::detail::fail(ErrorCode::invalid_argument, "payload: the round capacity is 0 bit");
    }
    return table;
}

//! `bits` in kbit (1 kbit = 1000 bit) as an exact decimal without trailing zeros:
//! 122880 -> "122.88", 270336 -> "270.336", 470400000 -> "470400".
[[nodiscard]] inline std::string format_kbit(std::uint64_t bits) {
    std::string out = std::to_string(bits / 1000);
    std::uint64_t fraction = bits % 1000;
    if (fraction != 0) {
        std::string digits = std::to_string(fraction);
        digits.insert(0, 3 - digits.size(), '0');
        while (digits.back() == '0') {
            digits.pop_back();
        }
        out += '.';
        out += digits;
    }
    return out;
}

//! numerator / denominator · 100 rounded half-up to `decimals` places, from integers only:
//! (270336, 400000000, 4) -> "0.0676".
[[nodiscard]] inline std::string format_percent(std::uint64_t numerator,
                                                std::uint64_t denominator,
                                                unsigned decimals) {
    using wonder::detail::payload_mul;
    if (denominator == 0) {
        wonder::detail::fail(ErrorCode::invalid_argument, "format_percent: denominator 0");
    }
    if (decimals > 15) {
        wonder::detail::fail(ErrorCode::invalid_argument, "format_percent: at most 15 decimals");
    }
    std::uint64_t scale = 100;
    for (unsigned d = 0; d < decimals; ++d) {
        scale *= 10;
    }
    const std::uint64_t scaled = payload_mul(numerator, scale);
    const std::uint64_t rounded =
        scaled / denominator + ((scaled % denominator) * 2 >= denominator);
    std::uint64_t unit = 1;
    for (unsigned d = 0; d < decimals; ++d) {
        unit *= 10;
    }
    std::string out = std::to_string(rounded / unit);
    if (decimals > 0) {
        std::string digits = std::to_string(rounded % unit);
        digits.insert(0, decimals - digits.size(), '0');
        out += '.';
        out += digits;
    }
    return out;
}

//! What a run sent next to the closed form (`app:comm`: "besides the formula, count what a real
//! run sends"). Measured counts come from a NegotiationResult's Traffic, per message kind; the
//! closed form's two proposal terms are split so each can be compared with the kind it models:
//! N·K_c per round with MessageKind::local, S·K_c·K_dep per round with MessageKind::relay. The
//! protocol also sends kinds the paper does not count (forwards inside a subgraph, votes,
//! announcements), so the totals are not expected to match the closed form.
struct MeasuredPayload {
    std::array<std::uint64_t, message_kind_count> proposals{};      ///< proposals, by kind
    std::array<std::uint64_t, message_kind_count> proposal_bits{};  ///< their packet bits
    std::array<std::uint64_t, message_kind_count> transmissions{};  ///< multicasts, by kind
    std::array<std::uint64_t, message_kind_count> bits{};           ///< all bits, headers included
    std::uint64_t total_bits = 0;                                   ///< everything on air
    std::uint64_t total_transmissions = 0;
    std::uint64_t closed_form_local_proposals = 0;  ///< R · N · K_c
    std::uint64_t closed_form_relay_proposals = 0;  ///< R · S · K_c · K_dep
    std::uint64_t closed_form_proposal_bits = 0;    ///< (both terms) · F_prop · b

    //! Proposals of one kind.
    [[nodiscard]] std::uint64_t proposals_of(MessageKind kind) const noexcept {
        return proposals[static_cast<std::size_t>(kind)];
    }
    //! Measured bits per proposal over every kind (0 when none was sent); compare with F_prop·b.
    [[nodiscard]] double bits_per_proposal() const noexcept {
        std::uint64_t count = 0;
        std::uint64_t payload = 0;
        for (std::size_t k = 0; k < message_kind_count; ++k) {
            count += proposals[k];
            payload += proposal_bits[k];
        }
        return count == 0 ? 0.0 : static_cast<double>(payload) / static_cast<double>(count);
    }
};

//! Puts a run's measured Traffic beside the closed form of `setting`.
[[nodiscard]] inline MeasuredPayload measured_payload(const Traffic& traffic,
                                                      const PayloadSetting& setting = {}) {
    using wonder::detail::payload_mul;
    const PayloadTable table = payload_table(setting);
    MeasuredPayload out;
    for (std::size_t k = 0; k < message_kind_count; ++k) {
        out.proposals[k] = traffic.proposals_sent[k];
        out.proposal_bits[k] = traffic.proposal_bits_sent[k];
        out.transmissions[k] = traffic.transmissions[k];
        out.bits[k] = traffic.bits_sent[k];
    }
    out.total_bits = traffic.total_bits();
    out.total_transmissions = traffic.total_transmissions();
    out.closed_form_local_proposals =
        payload_mul(payload_mul(setting.rounds, setting.agents), setting.k_c);
    out.closed_form_relay_proposals =
        table.wonder_proposal_messages - out.closed_form_local_proposals;
    out.closed_form_proposal_bits = table.wonder_proposal_bits;
    return out;
}

}  // namespace wonder::diagnostics

#endif  // WONDER_DIAGNOSTICS_PAYLOAD_HPP
