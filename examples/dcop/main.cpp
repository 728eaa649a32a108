// Solves a DCOP written in pyDCOP's extensional-constraint YAML with repeated WONDER
// negotiations: the oracle world model scores each value by the exact drop in cost, the greedy
// policy commits only improving moves, uncommitted variables keep their value, and every
// negotiation's plan is the next one's base. Prints the final cost, the work done, what went on
// air, and whether the result is 1-optimal (checked by brute force over single-variable
// changes).
#include <cstdint>
#include <exception>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

#include <wonder/error.hpp>

#include "dcop_problem.hpp"

namespace {

std::string json_string(const std::string& text) {
    std::ostringstream out;
    out << '"';
    for (const char c : text) {
        switch (c) {
            case '"':
                out << "\\\"";
                break;
            case '\\':
                out << "\\\\";
                break;
            case '\n':
                out << "\\n";
                break;
            default:
                if (static_cast<unsigned char>(c) < 0x20) {
                    out << "\\u00"
                        << "0123456789abcdef"[(c >> 4) & 0xF] << "0123456789abcdef"[c & 0xF];
                } else {
                    out << c;
                }
        }
    }
    out << '"';
    return out.str();
}

std::string values_of(const dcop::Problem& problem, const dcop::Assignment& assignment, bool json) {
    std::ostringstream out;
    out << '[';
    for (std::size_t i = 0; i < assignment.size(); ++i) {
        const std::string& value = problem.variable(i).domain[assignment[i]];
        out << (i == 0 ? "" : ", ") << (json ? json_string(value) : value);
    }
    out << ']';
    return out.str();
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Solve a pyDCOP extensional-constraint DCOP with WONDER negotiations"};
    std::string file;
    dcop::SolveOptions options;
    std::uint64_t seed = 0;
    bool json = false;
    bool exhaustive = false;
    app.add_option("--file", file, "DCOP in pyDCOP YAML")->required();
    app.add_option("--rounds", options.params.rounds, "negotiation rounds R per negotiation")
        ->capture_default_str();
    app.add_option("--k-c", options.params.k_c, "proposals kept per Top-K (K_c)")
        ->capture_default_str();
    app.add_option("--k-dep", options.params.k_dep, "relay depth in subgraph hops (K_dep)")
        ->capture_default_str();
    app.add_option("--max-negotiations", options.max_negotiations,
                   "stop after this many negotiations")
        ->capture_default_str();
    auto* seed_option = app.add_option(
        "--seed", seed,
        "random initial assignment from this seed (default: initial_value, else the first value)");
    app.add_flag("--json", json, "print one JSON object instead of text");
    app.add_flag("--exhaustive", exhaustive,
                 "also find the optimum by enumerating every assignment (small problems only)");
    CLI11_PARSE(app, argc, argv);

    // Costs are printed in full (default precision would round 1234567 to 1.23457e+06).
    std::cout << std::setprecision(15);
    try {
        const dcop::Problem problem = dcop::Problem::load(file);
        const std::optional<std::uint64_t> initial_seed =
            seed_option->count() > 0 ? std::optional<std::uint64_t>(seed) : std::nullopt;
        const dcop::Assignment initial = problem.initial_assignment(initial_seed);
        const dcop::SolveResult result = dcop::solve(problem, initial, options);
        const bool one_optimal = problem.is_one_optimal(result.final);
        std::optional<dcop::ExhaustiveResult> optimum;
        if (exhaustive) {
            optimum = problem.exhaustive_optimum();
        }
        const char* measure = problem.objective() == dcop::Objective::min ? "cost" : "utility";
        if (json) {
            std::cout << "{\"file\": " << json_string(file) << ", \"objective\": \""
                      << (problem.objective() == dcop::Objective::min ? "min" : "max")
                      << "\", \"variables\": " << problem.variable_count()
                      << ", \"constraints\": " << problem.constraints().size()
                      << ", \"initial_cost\": " << result.initial_cost
                      << ", \"final_cost\": " << result.final_cost
                      << ", \"negotiations\": " << result.negotiations
                      << ", \"rounds\": " << result.rounds << ", \"commits\": " << result.commits
                      << ", \"messages\": " << result.traffic.total_transmissions()
                      << ", \"bits\": " << result.traffic.total_bits()
                      << ", \"proposal_bits\": " << result.traffic.total_proposal_bits()
                      << ", \"fixed_point\": " << (result.fixed_point ? "true" : "false")
                      << ", \"one_optimal\": " << (one_optimal ? "true" : "false")
                      << ", \"assignment\": " << values_of(problem, result.final, true);
            if (optimum) {
                std::cout << ", \"optimum\": " << optimum->best_cost;
            }
            std::cout << "}\n";
        } else {
            std::cout << "problem       " << (problem.name().empty() ? file : problem.name())
                      << " (" << problem.variable_count() << " variables, "
                      << problem.constraints().size() << " constraints, objective "
                      << (problem.objective() == dcop::Objective::min ? "min" : "max") << ")\n"
                      << "initial " << measure << "  " << result.initial_cost << "\n"
                      << "final " << measure << "    " << result.final_cost << "\n"
                      << "negotiations  " << result.negotiations
                      << (result.fixed_point ? " (fixed point reached)" : " (cap reached)") << "\n"
                      << "rounds        " << result.rounds << "\n"
                      << "commits       " << result.commits << "\n"
                      << "messages      " << result.traffic.total_transmissions() << "\n"
                      << "bits          " << result.traffic.total_bits() << " (proposals "
                      << result.traffic.total_proposal_bits() << ")\n"
                      << "1-optimal     "
                      << (one_optimal ? "yes (no single-variable change improves it)"
                                      : "no (a single-variable change improves it)")
                      << "\n"
                      << "assignment    " << values_of(problem, result.final, false) << "\n";
            if (optimum) {
                std::cout << "optimum       " << optimum->best_cost << " (exhaustive over "
                          << optimum->assignments << " assignments)\n";
            }
        }
    } catch (const wonder::Error& e) {
        std::cerr << "dcop: " << e.what() << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "dcop: " << file << ": " << e.what() << "\n";
        return 1;
    }
    return 0;
}
