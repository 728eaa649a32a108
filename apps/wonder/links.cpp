// `wonder links`: the negotiation over lossy A2A links (docs/robustness.md, "Faulty links"). For
// every loss rate and both commit rules it runs seeded negotiations on the reference swarms (toy
// coverage swarms with their exact J, synthetic lattices with a learned-size model) over
// FaultyTransport and counts what broke: commits closer than K_dep subgraph hops, commits named
// in a context that their owner never made, double commits, and the slot bound. No simulator.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <wonder/draw/image.hpp>
#include <wonder/negotiation/commit_safety.hpp>
#include <wonder/negotiation/faulty_transport.hpp>
#include <wonder/negotiation/negotiate.hpp>
#include <wonder/reference/greedy_policy.hpp>
#include <wonder/reference/oracle_model.hpp>
#include <wonder/reference/synthetic_environment.hpp>
#include <wonder/reference/toy_environment.hpp>

#include "commands.hpp"

namespace wonder_cli {
namespace {

namespace ref = wonder::reference;
using wonder::ErrorCode;
using wonder::detail::fail;

//! "0,5,10" -> {0, 5, 10}; anything else is refused with the option named. (Not common.hpp's
//! parse_numbers: this command needs none of the simulator that header brings in.)
std::vector<double> parse_percentages(const std::string& text) {
    std::vector<double> out;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t end = std::min(text.find(',', start), text.size());
        const std::string part = text.substr(start, end - start);
        std::size_t used = 0;
        double value = 0.0;
        try {
            value = std::stod(part, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != part.size() || !(value >= 0.0 && value <= 100.0)) {
            fail(ErrorCode::invalid_argument, "--losses: '", part,
                 "' is not a percentage in [0, 100] (expected e.g. 0,5,10,20,30)");
        }
        out.push_back(value);
        start = end + 1;
    }
    return out;
}

struct LinksOptions {
    long long negotiations = 1000;
    std::string losses = "0,5,10,20,30";
    std::uint64_t seed = 0;
    std::string csv;
    std::string png;
};

//! One row of the sweep, for the plot.
struct Point {
    std::size_t family;
    wonder::CommitRule rule;
    double loss;
    double unsafe_share;
    double commits_per_run;
};

//! Two panels over the loss rate: runs with a broken promise, and commits per negotiation; one
//! line per swarm family (solid toy, thin synthetic) and commit rule (red silent_consent, blue
//! every_ballot).
void plot(const std::vector<Point>& points, const std::string& path) {
    namespace dw = wonder::draw;
    dw::Image img(980, 420);
    img.draw_text(20, 12, "Negotiation over lossy links (wonder links)", dw::colours::black, 2);
    double max_loss = 0.0;
    double max_commits = 0.0;
    for (const Point& p : points) {
        max_loss = std::max(max_loss, p.loss);
        max_commits = std::max(max_commits, p.commits_per_run);
    }
    max_loss = max_loss > 0.0 ? max_loss : 1.0;
    max_commits = max_commits > 0.0 ? max_commits : 1.0;
    const double w = 380, h = 260, t = 70;
    const double lefts[] = {80, 560};
    const char* labels[] = {"runs with a broken promise (%)", "commits per negotiation"};
    for (int panel = 0; panel < 2; ++panel) {
        const double l = lefts[panel];
        const double top_value = panel == 0 ? 100.0 : max_commits;
        img.draw_line(l, t + h, l + w, t + h, dw::colours::black);
        img.draw_line(l, t, l, t + h, dw::colours::black);
        for (int i = 0; i <= 5; ++i) {
            char text[32];
            const double py = t + h - h * i / 5.0;
            img.draw_line(l, py, l + w, py, dw::colours::light_grey);
            std::snprintf(text, sizeof text, panel == 0 ? "%.0f" : "%.1f", top_value * i / 5.0);
            img.draw_text(l - 8 - dw::Image::text_width(text), py - 3, text, dw::colours::black);
            const double px = l + w * i / 5.0;
            std::snprintf(text, sizeof text, "%.0f", 100.0 * max_loss * i / 5.0);
            img.draw_text(px - dw::Image::text_width(text) / 2, t + h + 7, text,
                          dw::colours::black);
        }
        img.draw_text(l + w / 2 - 40, t + h + 22, "link loss (%)", dw::colours::black);
        img.draw_text(l, t - 14, labels[panel], dw::colours::black);
        for (std::size_t a = 0; a + 1 < points.size(); ++a) {
            const Point& p = points[a];
            const Point& q = points[a + 1];
            if (p.family != q.family || p.rule != q.rule) {
                continue;
            }
            const double pv = panel == 0 ? 100.0 * p.unsafe_share : p.commits_per_run;
            const double qv = panel == 0 ? 100.0 * q.unsafe_share : q.commits_per_run;
            const dw::Rgb colour =
                p.rule == wonder::CommitRule::silent_consent ? dw::colours::red : dw::colours::blue;
            img.draw_line(l + w * p.loss / max_loss, t + h - h * pv / top_value,
                          l + w * q.loss / max_loss, t + h - h * qv / top_value, colour,
                          p.family == 0 ? 2.5 : 1.0);
        }
    }
    img.draw_text(80, t + h + 44,
                  "red: silent_consent, blue: every_ballot; thick: toy swarms, thin: synthetic "
                  "lattices",
                  dw::colours::dark_grey);
    img.write_png(path);
}

struct Tally {
    std::size_t runs = 0;
    std::size_t unsafe_runs = 0;
    std::size_t close_pairs = 0;
    std::size_t phantoms = 0;
    std::size_t doubles = 0;
    std::size_t commits = 0;
    std::size_t agents = 0;
    std::size_t incomplete_agent_rounds = 0;
    std::size_t agent_rounds = 0;
    std::size_t over_bound = 0;
    std::size_t stale = 0;
    double j_ratio_sum = 0.0;  // toy only: J(plan over faulty links) / J(plan over reliable ones)
    std::size_t j_runs = 0;
};

//! One negotiation over faulty links; adds what happened to `tally`.
template <class E, class Model>
wonder::JointPlan negotiate_once(const E& env,
                                 const Model& model,
                                 const wonder::NegotiationParams& params,
                                 double loss,
                                 std::uint64_t seed,
                                 Tally& tally) {
    using Driver = wonder::SyncDriver<E, Model, ref::GreedyPolicy>;
    const wonder::Graph graph = wonder::a2a_graph(env);
    const wonder::Partition partition = wonder::Partition::cliques(graph);
    wonder::InMemoryTransport memory(graph);
    wonder::LinkFaults faults;
    faults.loss = loss;
    wonder::FaultyTransport<wonder::InMemoryTransport> links(memory, seed, faults);
    Driver driver;
    wonder::NegotiationResult<wonder::trajectory_t<E>> result;
    wonder::NullObserver none;
    driver.run(links, env, model, ref::GreedyPolicy{}, partition, params, none, result);
    const auto safety = wonder::check_commit_safety<typename Driver::Agent>(
        driver.agents(), partition, params.k_dep,
        std::span<const wonder::Commit<wonder::trajectory_t<E>>>(result.commits));
    tally.runs += 1;
    tally.unsafe_runs += safety.ok() ? 0 : 1;
    tally.close_pairs += safety.close_pairs;
    tally.phantoms += safety.phantom_commits;
    tally.doubles += safety.double_commits;
    tally.commits += result.commits.size();
    tally.agents += env.agent_count();
    for (const std::uint32_t r : result.incomplete_rounds) {
        tally.incomplete_agent_rounds += r;
    }
    tally.agent_rounds += env.agent_count() * result.rounds_run;
    tally.over_bound += links.slot() > params.rounds * wonder::slots_per_round(params) ? 1 : 0;
    tally.stale += result.stale_messages;
    return result.plan;
}

int cmd_links(const LinksOptions& o) {
    if (o.negotiations < 1 || o.negotiations > 10000000) {
        fail(ErrorCode::invalid_argument, "--negotiations must be in 1..10000000 (got ",
             o.negotiations, ")");
    }
    std::vector<double> losses;
    for (const double percent : parse_percentages(o.losses)) {
        losses.push_back(percent / 100.0);
    }
    const wonder::CommitRule rules[] = {wonder::CommitRule::silent_consent,
                                        wonder::CommitRule::every_ballot};
    const char* families[] = {"toy", "synthetic"};
    std::vector<Point> points;
    const ref::SyntheticModel synthetic_model(28);  // 1024-bit proposals, the paper's 32 floats
    std::ofstream csv;
    if (!o.csv.empty()) {
        csv.open(o.csv);
        if (!csv) {
            fail(ErrorCode::io_error, "cannot write ", o.csv);
        }
        csv << "family,rule,loss,runs,unsafe_runs,close_pairs,phantom_commits,double_commits,"
               "commits_per_run,committed_share,incomplete_view_share,over_bound,stale,j_ratio\n";
    }
    std::printf(
        "| swarms | commit rule | loss | runs | unsafe runs | close pairs | phantom | "
        "double | commits/run | committed | incomplete views | over bound | J / J(0) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (std::size_t f = 0; f < 2; ++f) {
        for (const wonder::CommitRule rule : rules) {
            for (const double loss : losses) {
                Tally tally;
                for (long long i = 0; i < o.negotiations; ++i) {
                    const auto index = static_cast<std::uint64_t>(i);
                    wonder::Rng rng(wonder::derive_seed(o.seed, f, index));
                    wonder::NegotiationParams params;  // K_c 3, K_dep 2, R 3
                    params.commit_rule = rule;
                    params.seed = rng();
                    const std::uint64_t link_seed = wonder::derive_seed(
                        o.seed, f, index, static_cast<std::uint64_t>(loss * 1e6));
                    if (f == 0) {
                        const auto topology = static_cast<ref::ToyTopology>(rng.below(3));
                        const ref::ToyEnvironment env(ref::ToyInstance::random(
                            rng(), 10 + rng.below(31), topology, 2 + rng.below(5)));
                        const ref::OracleModel model(env);
                        const auto plan =
                            negotiate_once(env, model, params, loss, link_seed, tally);
                        Tally reliable;
                        const auto base = negotiate_once(env, model, params, 0.0, 0, reliable);
                        const double j0 = env.evaluate(base).score;
                        if (j0 > 0.0) {
                            tally.j_ratio_sum += env.evaluate(plan).score / j0;
                            tally.j_runs += 1;
                        }
                    } else {
                        const ref::SyntheticEnvironment env(10 + rng.below(51), 3 + rng.below(6),
                                                            rng());
                        (void)negotiate_once(env, synthetic_model, params, loss, link_seed, tally);
                    }
                }
                const double runs = static_cast<double>(tally.runs);
                const double j =
                    tally.j_runs > 0 ? tally.j_ratio_sum / static_cast<double>(tally.j_runs) : 0.0;
                const double committed =
                    static_cast<double>(tally.commits) / static_cast<double>(tally.agents);
                const double incomplete = tally.agent_rounds > 0
                                              ? static_cast<double>(tally.incomplete_agent_rounds) /
                                                    static_cast<double>(tally.agent_rounds)
                                              : 0.0;
                std::printf(
                    "| %s | %s | %.0f %% | %zu | %zu (%.1f %%) | %zu | %zu | %zu | %.2f | "
                    "%.1f %% | %.1f %% | %zu | %s |\n",
                    families[f], wonder::to_string(rule), loss * 100.0, tally.runs,
                    tally.unsafe_runs, 100.0 * static_cast<double>(tally.unsafe_runs) / runs,
                    tally.close_pairs, tally.phantoms, tally.doubles,
                    static_cast<double>(tally.commits) / runs, 100.0 * committed,
                    100.0 * incomplete, tally.over_bound,
                    f == 0 ? std::to_string(j).substr(0, 5).c_str() : "-");
                std::fflush(stdout);
                points.push_back({f, rule, loss, static_cast<double>(tally.unsafe_runs) / runs,
                                  static_cast<double>(tally.commits) / runs});
                if (csv) {
                    csv << families[f] << ',' << wonder::to_string(rule) << ',' << loss << ','
                        << tally.runs << ',' << tally.unsafe_runs << ',' << tally.close_pairs << ','
                        << tally.phantoms << ',' << tally.doubles << ','
                        << static_cast<double>(tally.commits) / runs << ',' << committed << ','
                        << incomplete << ',' << tally.over_bound << ',' << tally.stale << ','
                        << (f == 0 ? j : 0.0) << '\n';
                }
            }
        }
    }
    if (!o.png.empty()) {
        plot(points, o.png);
    }
    return 0;
}

}  // namespace

Command add_links_command(CLI::App& app) {
    auto options = std::make_shared<LinksOptions>();
    CLI::App* cmd = app.add_subcommand(
        "links", "negotiations over lossy A2A links: safety of both commit rules per loss rate");
    cmd->add_option("--negotiations", options->negotiations,
                    "negotiations per swarm family, commit rule and loss rate")
        ->capture_default_str();
    cmd->add_option("--losses", options->losses, "loss rates in percent, e.g. 0,5,10,20,30")
        ->capture_default_str();
    cmd->add_option("--seed", options->seed, "seed of the swarms and links")->capture_default_str();
    cmd->add_option("--csv", options->csv, "also write the table as CSV to this file");
    cmd->add_option("--png", options->png, "also plot it to this PNG file");
    return {cmd, [options] {
                return cmd_links(*options);
            }};
}

}  // namespace wonder_cli
