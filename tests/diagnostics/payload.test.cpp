// Tests of diagnostics/payload.hpp: the closed form reproduces tab:comm exactly for the paper's
// setting, scales as the formula says, prints from integer bits, and sits beside measured
// traffic.
#include <cstdint>

#include <doctest/doctest.h>

#include <wonder/diagnostics/payload.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/reference/oracle_model.hpp>
#include <wonder/reference/toy_environment.hpp>

namespace wd = wonder::diagnostics;

TEST_CASE("tab:comm for the paper's setting") {
    const wd::PayloadTable table = wd::payload_table();
    // Σ q(q−1) over 3, 4, 3 = 6 + 12 + 6 = 24; × H = 5 → 120 messages.
    CHECK(table.local_transmissions == 24);
    CHECK(table.stacca.messages == 120);
    CHECK(table.magi.messages == 120);
    CHECK(table.full.messages == 120);
    // 120 × 32 floats × 32 bit = 122 880 bit; MAGI doubles the floats.
    CHECK(table.stacca.bits == 122'880);
    CHECK(table.magi.bits == 245'760);
    // 3 × [(10 × 3) + (3 × 3 × 2)] = 144 proposals × 32 × 32 = 147 456 bit; + 122 880 = 270 336.
    CHECK(table.wonder_proposal_messages == 144);
    CHECK(table.wonder_proposal_bits == 147'456);
    CHECK(table.wonder.messages == 264);
    CHECK(table.wonder.bits == 270'336);
    // 120 × 350 × 350 × 32 = 470 400 000 bit.
    CHECK(table.full.bits == 470'400'000);
    CHECK(table.round_capacity_bits == 400'000'000);

    CHECK(wd::format_kbit(table.stacca.bits) == "122.88");
    CHECK(wd::format_kbit(table.magi.bits) == "245.76");
    CHECK(wd::format_kbit(table.wonder.bits) == "270.336");
    CHECK(wd::format_kbit(table.wonder_proposal_bits) == "147.456");
    CHECK(wd::format_kbit(table.full.bits) == "470400");
    CHECK(wd::format_percent(table.wonder.bits, table.round_capacity_bits, 4) == "0.0676");
    CHECK(table.wonder_share() == doctest::Approx(6.7584e-4));
    CHECK(table.full_over_wonder() == doctest::Approx(1740.05).epsilon(1e-5));
}

TEST_CASE("the closed form follows its inputs") {
    wd::PayloadSetting setting;
    setting.agents = 6;
    setting.subgraph_sizes = {2, 4};
    setting.rounds = 2;
    setting.k_c = 1;
    setting.k_dep = 3;
    setting.floats_per_proposal = 10;
    const wd::PayloadTable table = wd::payload_table(setting);
    // Σ q(q−1) = 2 + 12 = 14; × 5 = 70 messages; proposals 2 × (6 × 1 + 2 × 1 × 3) = 24.
    CHECK(table.local_transmissions == 14);
    CHECK(table.stacca.bits == 70ULL * 32 * 32);
    CHECK(table.wonder_proposal_messages == 24);
    CHECK(table.wonder_proposal_bits == 24ULL * 10 * 32);
    CHECK(table.wonder.messages == 94);
    // A single-agent swarm exchanges no local vectors.
    wd::PayloadSetting lone;
    lone.agents = 1;
    lone.subgraph_sizes = {1};
    CHECK(wd::payload_table(lone).stacca.bits == 0);
}

TEST_CASE("bad payload settings are rejected") {
    wd::PayloadSetting setting;
    setting.subgraph_sizes = {3, 4};
    CHECK_THROWS_AS((void)wd::payload_table(setting), wonder::Error);
    setting.subgraph_sizes = {3, 0, 4, 3};
    CHECK_THROWS_AS((void)wd::payload_table(setting), wonder::Error);
    setting = {};
    setting.k_c = 0;
    CHECK_THROWS_AS((void)wd::payload_table(setting), wonder::Error);
    setting = {};
    setting.map_width = 1ULL << 40;
    setting.map_height = 1ULL << 40;
    CHECK_THROWS_AS((void)wd::payload_table(setting), wonder::Error);
    CHECK_THROWS_AS((void)wd::format_percent(1, 0, 2), wonder::Error);
}

TEST_CASE("exact decimal formatting") {
    CHECK(wd::format_kbit(0) == "0");
    CHECK(wd::format_kbit(7) == "0.007");
    CHECK(wd::format_kbit(1050) == "1.05");
    CHECK(wd::format_kbit(1000) == "1");
    CHECK(wd::format_percent(1, 3, 2) == "33.33");
    CHECK(wd::format_percent(2, 3, 0) == "67");
    CHECK(wd::format_percent(1, 8, 1) == "12.5");
}

TEST_CASE("measured traffic beside the closed form") {
    wonder::Traffic traffic;
    const auto local = static_cast<std::size_t>(wonder::MessageKind::local);
    const auto relay = static_cast<std::size_t>(wonder::MessageKind::relay);
    traffic.proposals_sent[local] = 30;
    traffic.proposals_sent[relay] = 12;
    traffic.proposal_bits_sent[local] = 30 * 1024;
    traffic.proposal_bits_sent[relay] = 12 * 1024;
    traffic.bits_sent[local] = 31'000;
    traffic.transmissions[local] = 10;
    const wd::MeasuredPayload measured = wd::measured_payload(traffic);
    CHECK(measured.proposals_of(wonder::MessageKind::local) == 30);
    CHECK(measured.proposals_of(wonder::MessageKind::relay) == 12);
    CHECK(measured.bits_per_proposal() == 1024.0);
    CHECK(measured.total_bits == 31'000);
    CHECK(measured.total_transmissions == 10);
    CHECK(measured.transmissions[local] == 10);
    // Closed form: 3 · 10 · 3 = 90 local, 3 · 3 · 3 · 2 = 54 relayed, 144 · 32 · 32 bit.
    CHECK(measured.closed_form_local_proposals == 90);
    CHECK(measured.closed_form_relay_proposals == 54);
    CHECK(measured.closed_form_proposal_bits == 147'456);
}

TEST_CASE("a protocol run on the paper's 3/4/3 topology beside the closed form") {
    using namespace wonder::reference;
    // Ten agents in cliques {0,1,2}, {3,4,5,6}, {7,8,9}, chained by the links 2-3 and 6-7, so
    // the clique partition has the paper's sizes; eight candidates each, so pools are full.
    ToyInstance instance = ToyInstance::random(5, 10, ToyTopology::chain, 8);
    instance.links.clear();
    const auto clique = [&](std::size_t first, std::size_t size) {
        for (std::size_t a = first; a < first + size; ++a) {
            for (std::size_t b = a + 1; b < first + size; ++b) {
                instance.links.emplace_back(a, b);
            }
        }
    };
    clique(0, 3);
    clique(3, 4);
    clique(7, 3);
    instance.links.emplace_back(2, 3);
    instance.links.emplace_back(6, 7);
    const ToyEnvironment env(instance);
    const OracleModel model(env);
    // A threshold below every score: the policy never ends, so every round runs.
    const GreedyPolicy always{-1e30F};
    for (const std::uint64_t rounds : {1ULL, 3ULL}) {
        CAPTURE(rounds);
        wonder::NegotiationParams params;
        params.rounds = rounds;
        params.fallback = wonder::Fallback::keep_base;
        const auto result = wonder::negotiate(env, model, always, params);
        wd::PayloadSetting setting;
        setting.rounds = rounds;
        const wd::MeasuredPayload measured = wd::measured_payload(result.traffic, setting);
        CHECK(measured.total_bits == result.traffic.total_bits());
        // Round r has N − (r − 1) active agents (one commit per round on this single-view
        // topology), each sending K_c = 3 proposals: the closed form's N·K_c holds for round 1
        // and bounds the rest.
        std::uint64_t expected_local = 0;
        for (std::uint64_t r = 0; r < rounds; ++r) {
            expected_local += (10 - r) * 3;
        }
        CHECK(measured.proposals_of(wonder::MessageKind::local) == expected_local);
        CHECK(measured.proposals_of(wonder::MessageKind::local) <=
              measured.closed_form_local_proposals);
        if (rounds == 1) {
            CHECK(measured.proposals_of(wonder::MessageKind::local) ==
                  measured.closed_form_local_proposals);
        }
    }
}
