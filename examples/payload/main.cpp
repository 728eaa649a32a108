// Prints the payload table of the paper's Appendix A (tab:comm) for a given swarm: messages and
// exact kbit per synchronisation round for STACCA, MAGI, WONDER and Full Connection, WONDER's
// share of the nominal A2A round capacity, and Full Connection over WONDER. Defaults are the
// paper's setting, which gives 122.88 / 245.76 / 270.336 (147.456) / 470400 kbit.
#include <cstdint>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <wonder/diagnostics/payload.hpp>
#include <wonder/error.hpp>

namespace {

std::vector<std::uint64_t> parse_sizes(const std::string& text) {
    std::vector<std::uint64_t> sizes;
    std::stringstream in(text);
    std::string part;
    while (std::getline(in, part, ',')) {
        std::size_t used = 0;
        unsigned long long value = 0;
        try {
            value = std::stoull(part, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != part.size() || part.find('-') != std::string::npos) {
            wonder::detail::fail(wonder::ErrorCode::invalid_argument, "--subgraphs: '", part,
                                 "' is not a positive integer (expected e.g. \"3,4,3\")");
        }
        sizes.push_back(value);
    }
    if (sizes.empty()) {
        wonder::detail::fail(wonder::ErrorCode::invalid_argument, "--subgraphs is empty");
    }
    return sizes;
}

std::string ratio(double value) {
    std::ostringstream out;
    out << std::setprecision(3) << std::scientific << value;
    return out.str();
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Closed-form payload per synchronisation round (paper, Appendix A, tab:comm)"};
    wonder::diagnostics::PayloadSetting setting;
    std::string subgraphs = "3,4,3";
    bool json = false;
    app.add_option("--agents", setting.agents, "N")->capture_default_str();
    app.add_option("--subgraphs", subgraphs, "subgraph sizes, comma separated (sum = N)")
        ->capture_default_str();
    app.add_option("--rounds", setting.rounds, "negotiation rounds R")->capture_default_str();
    app.add_option("--k-c", setting.k_c, "K_c")->capture_default_str();
    app.add_option("--k-dep", setting.k_dep, "K_dep")->capture_default_str();
    app.add_option("--floats-per-proposal", setting.floats_per_proposal, "floats per proposal")
        ->capture_default_str();
    app.add_option("--floats-per-local-vector", setting.floats_per_local_vector,
                   "floats per STACCA / WONDER local vector")
        ->capture_default_str();
    app.add_option("--steps", setting.steps_per_round, "steps H per synchronisation round")
        ->capture_default_str();
    app.add_flag("--json", json, "print one JSON object instead of the table");
    CLI11_PARSE(app, argc, argv);

    try {
        setting.subgraph_sizes = parse_sizes(subgraphs);
        const auto table = wonder::diagnostics::payload_table(setting);
        using wonder::diagnostics::format_kbit;
        using wonder::diagnostics::format_percent;
        const std::string share = format_percent(table.wonder.bits, table.round_capacity_bits, 4);
        const wonder::diagnostics::PayloadRow* rows[] = {&table.stacca, &table.magi, &table.wonder,
                                                         &table.full};
        if (json) {
            std::cout << "{\"local_transmissions\": " << table.local_transmissions
                      << ", \"rows\": [";
            for (std::size_t r = 0; r < 4; ++r) {
                std::cout << (r == 0 ? "" : ", ") << "{\"entry\": \"" << rows[r]->entry
                          << "\", \"scope\": \"" << rows[r]->scope
                          << "\", \"messages\": " << rows[r]->messages
                          << ", \"bits\": " << rows[r]->bits
                          << ", \"kbit\": " << format_kbit(rows[r]->bits) << "}";
            }
            std::cout << "], \"wonder_proposal_messages\": " << table.wonder_proposal_messages
                      << ", \"wonder_proposal_bits\": " << table.wonder_proposal_bits
                      << ", \"wonder_proposal_kbit\": " << format_kbit(table.wonder_proposal_bits)
                      << ", \"round_capacity_bits\": " << table.round_capacity_bits
                      << ", \"wonder_share_percent\": " << share
                      << ", \"full_over_wonder\": " << table.full_over_wonder() << "}\n";
            return 0;
        }
        std::cout << "Payload per synchronisation round (N = " << setting.agents << ", subgraphs "
                  << subgraphs << ", H = " << setting.steps_per_round << ", R = " << setting.rounds
                  << ", K_c = " << setting.k_c << ", K_dep = " << setting.k_dep << ")\n";
        std::cout << "  local exchange: " << table.local_transmissions
                  << " directed transmissions per step\n\n";
        std::printf("  %-16s %-22s %10s %14s\n", "Entry", "Scope", "Messages", "Payload (kbit)");
        for (const auto* row : rows) {
            std::printf("  %-16s %-22s %10llu %14s\n", row->entry.c_str(), row->scope.c_str(),
                        static_cast<unsigned long long>(row->messages),
                        format_kbit(row->bits).c_str());
        }
        std::cout << "\n  WONDER proposals: " << table.wonder_proposal_messages << " messages, "
                  << format_kbit(table.wonder_proposal_bits) << " kbit\n"
                  << "  WONDER share of the "
                  << (table.round_capacity_bits % 1000 == 0
                          ? format_kbit(table.round_capacity_bits / 1000) + " Mbit"
                          : format_kbit(table.round_capacity_bits) + " kbit")
                  << " round capacity: " << share << " %\n"
                  << "  Full Connection / WONDER: " << ratio(table.full_over_wonder()) << "\n";
    } catch (const wonder::Error& e) {
        std::cerr << "error: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
