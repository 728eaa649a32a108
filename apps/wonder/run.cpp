// `wonder run`: one restoration episode (warm-up, then a method) with its summary table,
// per-step JSON and the fig:evolution panels.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <wonder/diagnostics/composition_gap.hpp>
#include <wonder/diagnostics/counterfactual.hpp>
#include <wonder/diagnostics/payload.hpp>
#include <wonder/diagnostics/sequential.hpp>
#include <wonder/version.hpp>

#include "commands.hpp"
#include "common.hpp"
#include "render.hpp"

// Pixel and table arithmetic mixes counts and coordinates throughout; explicit casts on every
// line would bury it, and no value here comes near 2^53.
#pragma GCC diagnostic ignored "-Wconversion"

namespace wonder_cli {
namespace {

namespace fs = std::filesystem;
namespace dg = wonder::diagnostics;

struct RunOptions {
    SceneOptions scene;
    EpisodeOptions episode;
    std::string method;  //!< empty: default_method (the learned WONDER when shipped)
    std::uint64_t seed = 0;
    std::string out = "wonder-out";
    bool json = false;
    bool no_png = false;
    bool quiet = false;
    long long panel_every = 5;
    bool list = false;
};

int cmd_run(const RunOptions& options) {
    const MethodRegistry registry = method_registry(options.episode, options.scene.cell);
    if (options.list) {
        for (const auto& e : registry.entries()) {
            std::printf("%-22s %s\n", e.name.c_str(), e.description.c_str());
        }
        return 0;
    }
    RunOptions o = options;
    if (o.method.empty()) {
        o.method = default_method(registry);
    }
    check_method(registry, o.method);
    o.episode.validate();
    o.scene.validate();
    const auto every = EpisodeOptions::count(o.panel_every, "--panel-every", 1, 100000);
    const EpisodeConfig config = o.episode.config(o.seed);
    const MethodOptions mopts = o.episode.method_options();
    Progress progress(!o.quiet);
    progress.show(0, 1, "building scene");
    RadioEnvironment env(make_scene(o.scene), o.episode.env_params());
    make_dir(o.out);
    std::vector<Panel> panels;
    // Share of service cells no UAV reaches at all (no path of any kind), per step.
    std::vector<double> dark(config.warmup_steps + config.method_steps + 1, 0.0);
    const auto on_step = [&](const StepRecord& s, std::size_t total) {
        if (s.step < dark.size()) {
            const auto t = env.field().total();
            dark[s.step] = t.empty() ? 0.0
                                     : static_cast<double>(std::count(t.begin(), t.end(), 0.0)) /
                                           static_cast<double>(t.size());
        }
        char tail[96];
        std::snprintf(tail, sizeof tail, "t=%zu %s J=%.4f C=%.2f", s.step, to_string(s.phase),
                      s.metrics.score, s.connectivity);
        progress.show(s.step, total, tail);
        if (!o.no_png && s.step % every == 0) {
            panels.push_back(Panel{s, rsrp_grid(env)});
        }
    };
    EpisodeResult result = run_episode(env, registry, o.method, config, mopts, on_step);
    progress.finish();
    const double seconds = progress.seconds();
    // Decision stats live on the states they were made at; copy them into the panels too.
    for (auto& p : panels) {
        p.state = result.steps[p.state.step];
    }
    const Json j = episode_json(result);
    write_text(fs::path(o.out) / "episode.json", j.dump(1) + "\n");
    std::string png;
    if (!o.no_png) {
        png = (fs::path(o.out) / "evolution.png").string();
        const std::string title = "wonder run: " + result.method + " on " + result.scene +
                                  ", seed " + std::to_string(o.seed);
        evolution_figure(env.scene(), panels, result, env.params().a2a.backhaul_radius, title)
            .write_png(png);
    }
    std::size_t decisions = 0, repaired = 0, bits = 0, commits = 0;
    for (const auto& s : result.steps) {
        if (s.decision) {
            ++decisions;
            repaired += s.stats.repaired ? 1U : 0U;
            bits += s.stats.bits;
            commits += s.stats.commits;
        }
    }
    const auto& f = result.final_state();
    const auto& w = result.steps[config.warmup_steps];
    if (o.json) {
        Json s{{"scene", result.scene},
               {"method", result.method},
               {"seed", o.seed},
               {"seconds", seconds},
               {"after_warmup", metrics_json(w.metrics)},
               {"final", metrics_json(f.metrics)},
               {"connected_at_every_sync", result.connected_at_every_sync()},
               {"min_sync_connectivity", result.min_sync_connectivity()},
               {"decisions", decisions},
               {"commits", commits},
               {"guard_repairs", repaired},
               {"bits_on_air", bits},
               {"propagation", env.params().a2g.propagation.summary()},
               {"dark_share_after_warmup", dark[w.step]},
               {"dark_share_final", dark[f.step]},
               {"episode_json", (fs::path(o.out) / "episode.json").string()},
               {"png", png}};
        std::cout << s.dump(2) << "\n";
        return 0;
    }
    std::printf("wonder run: %s on %s (seed %llu, %zu UAVs, %zu warm-up + %zu steps) in %.1f s\n\n",
                result.method.c_str(), result.scene.c_str(),
                static_cast<unsigned long long>(o.seed), config.uavs, config.warmup_steps,
                config.method_steps, seconds);
    std::printf("| metric | after warm-up (t=%zu) | final (t=%zu) | final normalised |\n", w.step,
                f.step);
    std::printf("|---|---|---|---|\n");
    const auto row = [&](const char* name, double a, double b, double n, const char* unit,
                         double scale) {
        std::printf("| %s | %.4g %s | %.4g %s | %.4f |\n", name, a * scale, unit, b * scale, unit,
                    n);
    };
    row("mu1 RSRP coverage", w.metrics.raw[0], f.metrics.raw[0], f.metrics.normalised[0], "%", 100);
    row("mu2 mean SINR", w.metrics.raw[1], f.metrics.raw[1], f.metrics.normalised[1], "dB", 1);
    row("mu3 SINR coverage", w.metrics.raw[2], f.metrics.raw[2], f.metrics.normalised[2], "%", 100);
    row("mu4 mean rate", w.metrics.raw[3], f.metrics.raw[3], f.metrics.normalised[3], "Mbit/s",
        1e-6);
    row("mu5 Jain fairness", w.metrics.raw[4], f.metrics.raw[4], f.metrics.normalised[4], "", 1);
    row("mu6 connectivity C", w.metrics.raw[5], f.metrics.raw[5], f.metrics.normalised[5], "", 1);
    std::printf("| mu7 mean interference | %.2f dBm | %.2f dBm | %.4f |\n",
                mw_to_dbm(w.metrics.raw[6]), mw_to_dbm(f.metrics.raw[6]), f.metrics.normalised[6]);
    std::printf("| 5th-percentile rate | %.4g Mbit/s | %.4g Mbit/s | |\n", w.metrics.rate_p5 * 1e-6,
                f.metrics.rate_p5 * 1e-6);
    std::printf("| service cells with no signal path | %.2f %% | %.2f %% | |\n",
                100.0 * dark[w.step], 100.0 * dark[f.step]);
    std::printf("| **balanced score J** | %.4f | **%.4f** | |\n\n", w.metrics.score,
                f.metrics.score);
    std::printf("propagation: %s\n", env.params().a2g.propagation.summary().c_str());
    std::printf("C = 1 at every synchronisation state: %s (min %.2f)\n",
                result.connected_at_every_sync() ? "yes" : "NO", result.min_sync_connectivity());
    std::printf(
        "decisions %zu, commits %zu, guard repairs %zu, bits on air %zu (%.1f kbit per "
        "decision)\n",
        decisions, commits, repaired, bits,
        decisions ? 1e-3 * static_cast<double>(bits) / static_cast<double>(decisions) : 0.0);
    std::printf("wrote %s%s%s\n", (fs::path(o.out) / "episode.json").string().c_str(),
                png.empty() ? "" : " and ", png.c_str());
    return 0;
}

}  // namespace

Command add_run_command(CLI::App& app) {
    auto options = std::make_shared<RunOptions>();
    RunOptions& run = *options;
    auto* run_cmd = app.add_subcommand(
        "run",
        "one restoration episode: warm-up, then a method; table, JSON and PNG panels "
        "(default: the learned WONDER on the embedded city)");
    run.scene.add_to(*run_cmd);
    run.episode.add_to(*run_cmd);
    run_cmd
        ->add_option("--method,-m", run.method,
                     "method (see --list-methods); default: wonder, the learned method with "
                     "the shipped weights (wonder-oracle when they are missing)")
        ->capture_default_str();
    run_cmd->add_option("--seed", run.seed, "episode seed (initial cluster, elections)")
        ->check(non_negative())
        ->capture_default_str();
    run_cmd->add_option("--out,-o", run.out, "output directory")->capture_default_str();
    run_cmd->add_option("--panel-every", run.panel_every, "steps between PNG panels")
        ->capture_default_str();
    run_cmd->add_flag("--json", run.json, "print a JSON summary instead of the table");
    run_cmd->add_flag("--no-png", run.no_png, "skip the PNG");
    run_cmd->add_flag("--quiet,-q", run.quiet, "no progress bar");
    run_cmd->add_flag("--list-methods", run.list, "list the registered methods and exit");
    return {run_cmd, [options] {
                return cmd_run(*options);
            }};
}

}  // namespace wonder_cli
