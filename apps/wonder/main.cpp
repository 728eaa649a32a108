// The wonder program: restoration episodes (run), the closed-loop table (eval), the
// composition-gap experiment (gap), the payload table (payload) and scene tools (scene).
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

#include "common.hpp"
#ifdef WONDER_HAVE_LEARNED
#include "train.hpp"
#endif
#include "render.hpp"

// Pixel and table arithmetic mixes counts and coordinates throughout; explicit casts on every
// line would bury it, and no value here comes near 2^53.
#pragma GCC diagnostic ignored "-Wconversion"

namespace wonder_cli {
namespace {

namespace fs = std::filesystem;
namespace dg = wonder::diagnostics;

// ---- run ----------------------------------------------------------------------------------------

struct RunOptions {
    SceneOptions scene;
    EpisodeOptions episode;
    std::string method = "wonder-oracle";
    std::uint64_t seed = 0;
    std::string out = "wonder-out";
    bool json = false;
    bool no_png = false;
    bool quiet = false;
    long long panel_every = 5;
    bool list = false;
};

int cmd_run(const RunOptions& o) {
    const MethodRegistry registry = method_registry(o.episode);
    if (o.list) {
        for (const auto& e : registry.entries()) {
            std::printf("%-22s %s\n", e.name.c_str(), e.description.c_str());
        }
        return 0;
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
    const auto on_step = [&](const StepRecord& s, std::size_t total) {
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
    std::printf("| **balanced score J** | %.4f | **%.4f** | |\n\n", w.metrics.score,
                f.metrics.score);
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

// ---- eval ---------------------------------------------------------------------------------------

struct EvalOptions {
    SceneOptions scene;  // cell / size apply to the generated split scenes
    EpisodeOptions episode;
    std::vector<std::string> methods;
    std::string split = "test";
    long long scenes = 0;
    std::string seeds = "0-5";
    std::string out = "wonder-eval";
    bool json = false;
    bool quiet = false;
};

//! The columns of tab:ablation_results, from a final state.
struct Column {
    const char* name;
    const char* format;
    double (*value)(const EpisodeResult&);
};

const std::vector<Column>& columns() {
    static const std::vector<Column> c = {
        {"Coverage Area (%)", "%.1f",
         [](const EpisodeResult& e) {
             return 100 * e.final_state().metrics.raw[0];
         }},
        {"Mean Rate (Mbps)", "%.1f",
         [](const EpisodeResult& e) {
             return 1e-6 * e.final_state().metrics.raw[3];
         }},
        {"5% Edge Rate (Mbps)", "%.4f",
         [](const EpisodeResult& e) {
             return 1e-6 * e.final_state().metrics.rate_p5;
         }},
        {"SINR Coverage (%)", "%.1f",
         [](const EpisodeResult& e) {
             return 100 * e.final_state().metrics.raw[2];
         }},
        {"Mean SINR (dB)", "%.2f",
         [](const EpisodeResult& e) {
             return e.final_state().metrics.mean_sinr_db;
         }},
        {"Mean Interference (dBm)", "%.2f",
         [](const EpisodeResult& e) {
             return mw_to_dbm(e.final_state().metrics.raw[6]);
         }},
        {"Norm. Interference (%)", "%.1f",
         [](const EpisodeResult& e) {
             return 100 * e.final_state().metrics.normalised[6];
         }},
        {"Jain Fairness (%)", "%.1f",
         [](const EpisodeResult& e) {
             return 100 * e.final_state().metrics.raw[4];
         }},
        {"Connectivity (%)", "%.1f",
         [](const EpisodeResult& e) {
             return 100 * e.final_state().connectivity;
         }},
        {"C=1 at every sync (%)", "%.1f",
         [](const EpisodeResult& e) {
             return e.connected_at_every_sync() ? 100.0 : 0.0;
         }},
        {"Balanced Score", "%.4f",
         [](const EpisodeResult& e) {
             return e.final_state().metrics.score;
         }},
    };
    return c;
}

int cmd_eval(const EvalOptions& o) {
    const MethodRegistry registry = method_registry(o.episode);
    std::vector<std::string> methods = o.methods;
    if (methods.empty()) {
        for (const auto& e : registry.entries()) {
            methods.push_back(e.name);
        }
    }
    for (const auto& m : methods) {
        check_method(registry, m);
    }
    o.episode.validate();
    if (!o.scene.file.empty()) {
        o.scene.validate();
    }
    const auto scene_count = EpisodeOptions::count(o.scenes, "--scenes", 0, 1000);
    std::vector<std::uint64_t> scene_seeds;
    if (o.scene.file.empty()) {
        scene_seeds = split_scene_seeds(o.split, scene_count);
    } else {
        scene_seeds = {0};
    }
    const auto seeds = parse_seed_list(o.seeds);
    make_dir(o.out);
    const std::size_t total = scene_seeds.size() * seeds.size() * methods.size();
    Progress progress(!o.quiet);
    std::map<std::string, std::vector<std::vector<double>>> values;  // method -> column -> values
    for (const auto& m : methods) {
        values[m].assign(columns().size(), {});
    }
    std::string episodes_csv = "scene,seed,method";
    for (const auto& c : columns()) {
        episodes_csv += std::string(",\"") + c.name + "\"";
    }
    episodes_csv += ",seconds\n";
    Json episodes = Json::array();
    std::size_t done = 0;
    for (const auto scene_seed : scene_seeds) {
        SceneOptions so = o.scene;
        so.city_seed = scene_seed;
        progress.show(done, total, "scene " + std::to_string(scene_seed));
        // One environment per scene: every method and seed shares its gain-map cache.
        RadioEnvironment env(make_scene(so), o.episode.env_params());
        for (const auto seed : seeds) {
            for (const auto& m : methods) {
                const double t0 = progress.seconds();
                const auto r = run_episode(
                    env, registry, m, o.episode.config(seed), o.episode.method_options(),
                    [&](const StepRecord& s, std::size_t) {
                        progress.show(done, total,
                                      env.scene().name + " seed " + std::to_string(seed) + " " + m +
                                          " t=" + std::to_string(s.step));
                    });
                ++done;
                Json row{{"scene", r.scene},
                         {"seed", seed},
                         {"method", m},
                         {"seconds", progress.seconds() - t0}};
                episodes_csv += r.scene + "," + std::to_string(seed) + "," + m;
                for (std::size_t c = 0; c < columns().size(); ++c) {
                    const double v = columns()[c].value(r);
                    values[m][c].push_back(v);
                    row[columns()[c].name] = v;
                    episodes_csv += ',';
                    episodes_csv += fmt("%.6g", v);
                }
                episodes_csv += "," + fmt("%.2f", progress.seconds() - t0) + "\n";
                episodes.push_back(row);
                // Keep partial results on disk so a long run can be read while it goes on.
                write_text(fs::path(o.out) / "episodes.csv", episodes_csv);
            }
        }
    }
    progress.finish();
    std::string md = "| Method |";
    std::string sep = "|---|";
    std::string csv = "method";
    for (const auto& c : columns()) {
        md += std::string(" ") + c.name + " |";
        sep += "---|";
        csv += std::string(",\"") + c.name + " mean\",\"" + c.name + " ci95\"";
    }
    md += "\n" + sep + "\n";
    csv += ",episodes\n";
    Json table = Json::array();
    for (const auto& m : methods) {
        md += "| " + m + " |";
        csv += m;
        Json row{{"method", m}};
        std::size_t n = 0;
        for (std::size_t c = 0; c < columns().size(); ++c) {
            const Stat s = stat_of(values[m][c]);
            n = s.n;
            md += " " + fmt_stat(s, columns()[c].format) + " |";
            csv += "," + fmt("%.6g", s.mean) + "," + fmt("%.6g", s.half);
            row[columns()[c].name] =
                Json{{"mean", s.mean}, {"ci95", std::isnan(s.half) ? Json(nullptr) : Json(s.half)}};
        }
        row["episodes"] = n;
        csv += "," + std::to_string(n) + "\n";
        md += "\n";
        table.push_back(row);
    }
    std::string caption =
        "Closed-loop evaluation: " + std::to_string(scene_seeds.size()) + " scene(s) of the " +
        (o.scene.file.empty() ? o.split : o.scene.file) + " split x " +
        std::to_string(seeds.size()) +
        " seed(s); mean ± 95 % CI half-width over episodes; final state t=" +
        std::to_string(o.episode.config(0).warmup_steps + o.episode.config(0).method_steps) +
        ".\n\n";
    write_text(fs::path(o.out) / "table.md", caption + md);
    write_text(fs::path(o.out) / "table.csv", csv);
    const Json all{{"split", o.split},   {"scenes", scene_seeds}, {"seeds", seeds},
                   {"methods", methods}, {"table", table},        {"episodes", episodes}};
    write_text(fs::path(o.out) / "table.json", all.dump(1) + "\n");
    if (o.json) {
        std::cout << all.dump(2) << "\n";
    } else {
        std::cout << caption << md << "\nwrote "
                  << (fs::path(o.out) / "table.{md,csv,json}").string() << " and episodes.csv in "
                  << fmt("%.1f", progress.seconds()) << " s\n";
    }
    return 0;
}

// ---- gap ----------------------------------------------------------------------------------------

struct GapOptions {
    SceneOptions scene;
    EpisodeOptions episode;
    std::string method = "wonder-oracle";
    std::string split = "test";
    long long scenes = 6;
    std::string seeds = "0-1";
    long long states = 6;
    long long seq_rounds = 5;
    std::string active = "improving";
    std::string out = "wonder-gap";
    bool json = false;
    bool quiet = false;
};

//! Runs the diagnostics at the method's first `states` decision states, then delegates.
class GapProbe final : public Method {
public:
    struct Sink {
        std::vector<double> pair_relative;
        std::vector<double> pair_absolute;
        std::vector<double> swarm_relative;
        dg::AdvantageAggregator advantage;
        std::vector<std::vector<double>> eta;                 // by round
        std::vector<std::size_t> a1, a2, rec, concl, rounds;  // counts by round
        std::size_t instances = 0;
    };

    GapProbe(std::unique_ptr<Method> inner,
             std::size_t states,
             std::size_t seq_rounds,
             dg::ActiveRule rule,
             Sink& sink)
        : inner_(std::move(inner)),
          states_(states),
          seq_rounds_(seq_rounds),
          rule_(rule),
          sink_(&sink) {}

    Decision decide(RadioEnvironment& env, const DecisionContext& ctx) override {
        if (ctx.decision < states_) {
            probe(env);
        }
        return inner_->decide(env, ctx);
    }

private:
    void probe(RadioEnvironment& env) {
        const wonder::JointPlan base(env.agent_count());
        const auto set = dg::counterfactual_best(env, env, base);
        dg::PairGapOptions po;
        po.active.rule = rule_;
        for (const auto& p : dg::pair_gaps(env, env, set, po)) {
            if (const auto r = p.value.relative()) {
                sink_->pair_relative.push_back(100.0 * *r);
            }
            sink_->pair_absolute.push_back(p.value.gap);
        }
        const auto whole = dg::composition_gap(env, set);
        if (const auto r = whole.relative()) {
            sink_->swarm_relative.push_back(100.0 * *r);
        }
        dg::SequentialOptions so;
        so.rounds = seq_rounds_;
        const auto trace = dg::sequential_plan(env, env, base, so);
        sink_->advantage.add(trace);
        const std::size_t R = trace.rounds.size();
        sink_->eta.resize(std::max(sink_->eta.size(), R));
        for (auto* v : {&sink_->a1, &sink_->a2, &sink_->rec, &sink_->concl, &sink_->rounds}) {
            v->resize(std::max(v->size(), R), 0);
        }
        for (std::size_t r = 0; r < R; ++r) {
            const auto& round = trace.rounds[r];
            if (round.eta) {
                sink_->eta[r].push_back(*round.eta);
            }
            sink_->a1[r] += round.assumption1 ? 1U : 0U;
            sink_->a2[r] += round.assumption2 ? 1U : 0U;
            sink_->rec[r] += round.recursion ? 1U : 0U;
            sink_->concl[r] += round.conclusion ? 1U : 0U;
            sink_->rounds[r] += 1;
        }
        ++sink_->instances;
    }

    std::unique_ptr<Method> inner_;
    std::size_t states_;
    std::size_t seq_rounds_;
    dg::ActiveRule rule_;
    Sink* sink_;
};

double median_of(std::vector<double> v) {
    if (v.empty()) {
        return std::nan("");
    }
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int cmd_gap(const GapOptions& o) {
    const MethodRegistry registry = method_registry(o.episode);
    check_method(registry, o.method);
    o.episode.validate();
    dg::ActiveRule rule = dg::ActiveRule::improving;
    if (o.active == "moving") {
        rule = dg::ActiveRule::moving;
    } else if (o.active == "any") {
        rule = dg::ActiveRule::any;
    } else if (o.active != "improving") {
        fail(ErrorCode::invalid_argument, "--active must be improving, moving or any (got '",
             o.active, "')");
    }
    const auto states = EpisodeOptions::count(o.states, "--states", 1, 100000);
    const auto seq_rounds = EpisodeOptions::count(o.seq_rounds, "--seq-rounds", 1, 1000);
    const auto scene_count = EpisodeOptions::count(o.scenes, "--scenes", 0, 1000);
    if (!o.scene.file.empty()) {
        o.scene.validate();
    }
    const auto scene_seeds = o.scene.file.empty() ? split_scene_seeds(o.split, scene_count)
                                                  : std::vector<std::uint64_t>{0};
    const auto seeds = parse_seed_list(o.seeds);
    make_dir(o.out);
    GapProbe::Sink sink;
    Progress progress(!o.quiet);
    const std::size_t total = scene_seeds.size() * seeds.size();
    std::size_t done = 0;
    for (const auto scene_seed : scene_seeds) {
        SceneOptions so = o.scene;
        so.city_seed = scene_seed;
        RadioEnvironment env(make_scene(so), o.episode.env_params());
        for (const auto seed : seeds) {
            GapProbe probe(registry.create(o.method, o.episode.method_options()), states,
                           seq_rounds, rule, sink);
            (void)run_episode(env, probe, o.episode.config(seed), o.method,
                              [&](const StepRecord& s, std::size_t) {
                                  progress.show(done, total,
                                                env.scene().name + " seed " + std::to_string(seed) +
                                                    " t=" + std::to_string(s.step) + " states " +
                                                    std::to_string(sink.instances));
                              });
            ++done;
        }
    }
    progress.finish();
    const auto pairs = dg::summarise_gaps(sink.pair_relative);
    const auto abs_pairs = dg::summarise_gaps(sink.pair_absolute);
    Json dr = Json::array();
    std::vector<double> mean, lower, upper;
    std::string md;
    md += "Composition-gap experiment (fig:residual_curve): " + std::to_string(scene_seeds.size()) +
          " scene(s) x " + std::to_string(seeds.size()) + " seed(s), " +
          std::to_string(sink.instances) + " synchronisation states (the first " +
          std::to_string(states) + " decision states of " + o.method + " episodes).\n\n";
    md += "Pairwise G^CF over active pairs (active = " + o.active +
          "): " + std::to_string(pairs.count) + " pairs, " +
          fmt("%.1f", 100 * pairs.share_positive) + " % positive, mean " + fmt("%.3f", pairs.mean) +
          " %, median " + fmt("%.3f", pairs.median) + " % of |J(base)| (absolute: mean " +
          fmt("%.3g", abs_pairs.mean) + ", median " + fmt("%.3g", abs_pairs.median) + ").\n";
    if (!sink.swarm_relative.empty()) {
        const auto sw = dg::summarise_gaps(sink.swarm_relative);
        md += "Whole-swarm G^CF: " + fmt("%.1f", 100 * sw.share_positive) + " % positive, mean " +
              fmt("%.3f", sw.mean) + " %, median " + fmt("%.3f", sw.median) + " %.\n";
    }
    md +=
        "\n| r | D_r mean | 95 % CI | n | eta_r mean | eta_r median | Assumption 1 (G_r>=0) | "
        "Assumption 2 (0<eta<=1) | recursion | conclusion "
        "|\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (std::size_t r = 0; r < sink.advantage.round_count(); ++r) {
        const auto ci = sink.advantage.interval(r);
        const double half = std::isfinite(ci.half_width) ? ci.half_width : 0.0;
        mean.push_back(ci.mean);
        lower.push_back(ci.mean - half);
        upper.push_back(ci.mean + half);
        Json row{{"r", r}, {"mean", ci.mean}, {"ci95", half}, {"n", ci.count}};
        std::string eta_mean = "", eta_med = "", a1 = "", a2 = "", rec = "", con = "";
        if (r < sink.rounds.size() && sink.rounds[r] > 0) {
            const double n = static_cast<double>(sink.rounds[r]);
            const Stat e = stat_of(sink.eta[r]);
            eta_mean = fmt("%.3f", e.mean);
            eta_med = fmt("%.3f", median_of(sink.eta[r]));
            a1 = fmt("%.1f %%", 100 * sink.a1[r] / n);
            a2 = fmt("%.1f %%", 100 * sink.a2[r] / n);
            rec = fmt("%.1f %%", 100 * sink.rec[r] / n);
            con = fmt("%.1f %%", 100 * sink.concl[r] / n);
            row["eta_mean"] = e.mean;
            row["eta_median"] = median_of(sink.eta[r]);
            row["eta_defined"] = sink.eta[r].size();
            row["assumption1_rate"] = sink.a1[r] / n;
            row["assumption2_rate"] = sink.a2[r] / n;
            row["recursion_rate"] = sink.rec[r] / n;
            row["conclusion_rate"] = sink.concl[r] / n;
        }
        md += "| " + std::to_string(r) + " | " + fmt("%.5f", ci.mean) + " | [" +
              fmt("%.5f", ci.mean - half) + ", " + fmt("%.5f", ci.mean + half) + "] | " +
              std::to_string(ci.count) + " | " + eta_mean + " | " + eta_med + " | " + a1 + " | " +
              a2 + " | " + rec + " | " + con + " |\n";
        dr.push_back(row);
    }
    md +=
        "\n(eta_r, the assumptions, recursion and conclusion of row r belong to round r -> r+1.)\n";
    histogram_figure(sink.pair_relative, 30, "Pairwise composition gap G^CF over active UAV pairs",
                     "G^CF / |J(base)|  (%)",
                     std::to_string(pairs.count) + " pairs, " +
                         fmt("%.1f %% positive, mean ", 100 * pairs.share_positive) +
                         fmt("%.3f %%, ", pairs.mean) + fmt("median %.3f %%", pairs.median))
        .write_png(fs::path(o.out) / "pair_gap_histogram.png");
    band_figure(mean, lower, upper, "D_r = J(Seq_r) - J(Parallel), mean and 95% CI",
                "negotiation round r", "D_r (balanced score)")
        .write_png(fs::path(o.out) / "advantage_curve.png");
    const Json all{{"states", sink.instances},
                   {"pairs",
                    {{"count", pairs.count},
                     {"share_positive", pairs.share_positive},
                     {"mean_percent", pairs.mean},
                     {"median_percent", pairs.median},
                     {"absolute_mean", abs_pairs.mean},
                     {"absolute_median", abs_pairs.median}}},
                   {"advantage", dr},
                   {"pair_relative_percent", sink.pair_relative},
                   {"method", o.method},
                   {"active", o.active}};
    write_text(fs::path(o.out) / "gap.md", md);
    write_text(fs::path(o.out) / "gap.json", all.dump(1) + "\n");
    if (o.json) {
        std::cout << all.dump(2) << "\n";
    } else {
        std::cout << md << "\nwrote " << o.out << "/{gap.md,gap.json,pair_gap_histogram.png,"
                  << "advantage_curve.png} in " << fmt("%.1f", progress.seconds()) << " s\n";
    }
    return 0;
}

// ---- payload ------------------------------------------------------------------------------------

struct PayloadOptions {
    dg::PayloadSetting setting;
    std::string subgraphs = "3,4,3";
    bool json = false;
};

int cmd_payload(PayloadOptions o) {
    o.setting.subgraph_sizes.clear();
    for (const double v : parse_numbers(o.subgraphs, "--subgraphs")) {
        if (!(v >= 1.0) || v != std::floor(v)) {
            fail(ErrorCode::invalid_argument, "--subgraphs: sizes must be positive integers (got ",
                 v, ")");
        }
        o.setting.subgraph_sizes.push_back(static_cast<std::uint64_t>(v));
    }
    const auto t = dg::payload_table(o.setting);
    const dg::PayloadRow* rows[] = {&t.stacca, &t.magi, &t.wonder, &t.full};
    const std::string share = dg::format_percent(t.wonder.bits, t.round_capacity_bits, 4);
    if (o.json) {
        Json j = Json::array();
        for (const auto* r : rows) {
            j.push_back({{"entry", r->entry},
                         {"scope", r->scope},
                         {"messages", r->messages},
                         {"bits", r->bits},
                         {"kbit", dg::format_kbit(r->bits)}});
        }
        std::cout << Json{{"rows", j},
                          {"wonder_proposal_messages", t.wonder_proposal_messages},
                          {"wonder_proposal_kbit", dg::format_kbit(t.wonder_proposal_bits)},
                          {"round_capacity_bits", t.round_capacity_bits},
                          {"wonder_share_percent", share},
                          {"full_over_wonder", t.full_over_wonder()}}
                         .dump(2)
                  << "\n";
        return 0;
    }
    std::printf(
        "Payload per synchronisation round (tab:comm; N = %llu, subgraphs %s, R = %llu, "
        "K_c = %llu, K_dep = %llu)\n\n",
        static_cast<unsigned long long>(o.setting.agents), o.subgraphs.c_str(),
        static_cast<unsigned long long>(o.setting.rounds),
        static_cast<unsigned long long>(o.setting.k_c),
        static_cast<unsigned long long>(o.setting.k_dep));
    std::printf("| Entry | Scope | No. of Messages | Payload (kbit) |\n|---|---|---|---|\n");
    for (const auto* r : rows) {
        std::printf("| %s | %s | %llu | %s |\n", r->entry.c_str(), r->scope.c_str(),
                    static_cast<unsigned long long>(r->messages), dg::format_kbit(r->bits).c_str());
    }
    std::printf(
        "\nWONDER proposals: %llu messages, %s kbit; share of the %s kbit round capacity: "
        "%s %%; Full Connection / WONDER = %.3g\n",
        static_cast<unsigned long long>(t.wonder_proposal_messages),
        dg::format_kbit(t.wonder_proposal_bits).c_str(),
        dg::format_kbit(t.round_capacity_bits).c_str(), share.c_str(), t.full_over_wonder());
    std::printf(
        "(measured traffic of real negotiations: `wonder run` reports bits on air per "
        "decision)\n");
    return 0;
}

// ---- scene --------------------------------------------------------------------------------------

struct SceneCmdOptions {
    SceneOptions scene;
    std::string obj;
    std::string png;
    bool json = false;
};

void write_obj(const Scene& s, const fs::path& path) {
    std::string text = "# wonder scene " + s.name + ": building surfaces, z up, metres\n";
    for (const auto& v : s.mesh.vertices) {
        text += "v " + fmt("%.3f", v[0]) + " " + fmt("%.3f", v[1]) + " " + fmt("%.3f", v[2]) + "\n";
    }
    Material current = Material::concrete;
    bool first = true;
    for (std::size_t t = 0; t < s.mesh.size(); ++t) {
        if (first || s.mesh.triangle_material[t] != current) {
            current = s.mesh.triangle_material[t];
            text += std::string("usemtl ") + to_string(current) + "\n";
            first = false;
        }
        const auto& tri = s.mesh.triangles[t];
        text += "f " + std::to_string(tri[0] + 1) + " " + std::to_string(tri[1] + 1) + " " +
                std::to_string(tri[2] + 1) + "\n";
    }
    write_text(path, text);
}

int cmd_scene(const SceneCmdOptions& o) {
    LoadReport report;
    const Scene s = make_scene(o.scene, &report);
    const auto b = s.bounds();
    std::vector<double> heights;
    std::map<std::string, std::size_t> materials;
    for (const auto& bd : s.buildings) {
        heights.push_back(bd.height);
        materials[to_string(bd.material)]++;
    }
    const Lattice lattice(s);
    std::size_t feasible = 0;
    for (std::int32_t y = 0; y < lattice.ny(); ++y) {
        for (std::int32_t x = 0; x < lattice.nx(); ++x) {
            feasible += lattice.feasible({x, y}) ? 1U : 0U;
        }
    }
    const double mean_h = heights.empty() ? 0.0 : stat_of(heights).mean;
    Json j{{"name", s.name},
           {"buildings", s.buildings.size()},
           {"triangles", s.mesh.size()},
           {"grid", {{"nx", s.grid.nx}, {"ny", s.grid.ny}, {"cell_m", s.grid.cell}}},
           {"service_cells", s.grid.service_count()},
           {"bounds", {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}}},
           {"max_height_m", s.max_height()},
           {"mean_building_height_m", mean_h},
           {"materials", materials},
           {"gateway", {s.gateway[0], s.gateway[1]}},
           {"lattice", {{"nx", lattice.nx()}, {"ny", lattice.ny()}, {"feasible", feasible}}}};
    if (!o.obj.empty()) {
        write_obj(s, o.obj);
        j["wrote_obj"] = o.obj;
    }
    if (!o.png.empty()) {
        const double size = 700;
        Image img(static_cast<std::size_t>(size + 260), static_cast<std::size_t>(size + 60));
        draw_map(img, s, {}, nullptr, A2aParams{}.backhaul_radius, 20, 40, size,
                 s.name + fmt(": %.0f m window, buildings darker = taller", s.grid.width()) +
                     fmt(" (tallest %.0f m)", s.max_height()),
                 ColourScale{});
        img.draw_text(size + 40, 60, "red square: gateway", colours::black);
        img.draw_text(size + 40, 76, "red circle: 150 m backhaul", colours::black);
        img.write_png(o.png);
        j["wrote_png"] = o.png;
    }
    if (o.json) {
        std::cout << j.dump(2) << "\n";
        return 0;
    }
    std::printf(
        "scene %s\n  buildings %zu, triangles %zu, grid %zu x %zu cells of %.1f m, service "
        "cells %zu (%.1f %%)\n",
        s.name.c_str(), s.buildings.size(), s.mesh.size(), s.grid.nx, s.grid.ny, s.grid.cell,
        s.grid.service_count(),
        100.0 * s.grid.service_count() / std::max<std::size_t>(1, s.grid.cell_count()));
    std::printf(
        "  bounds x [%.1f, %.1f] y [%.1f, %.1f] z [%.1f, %.1f] m; tallest %.1f m, mean "
        "building %.1f m\n",
        b.min.x, b.max.x, b.min.y, b.max.y, b.min.z, b.max.z, s.max_height(), mean_h);
    std::printf("  materials:");
    for (const auto& [k, v] : materials) {
        std::printf(" %s %zu", k.c_str(), v);
    }
    std::printf("\n  gateway (%.1f, %.1f); flight lattice %d x %d, %zu feasible points\n",
                s.gateway[0], s.gateway[1], lattice.nx(), lattice.ny(), feasible);
    if (!o.obj.empty()) {
        std::printf("  wrote %s\n", o.obj.c_str());
    }
    if (!o.png.empty()) {
        std::printf("  wrote %s\n", o.png.c_str());
    }
    return 0;
}

}  // namespace
}  // namespace wonder_cli

int main(int argc, char** argv) {
    using namespace wonder_cli;
    CLI::App app{"wonder: WONDER negotiation on the RadioDynamics city simulator"};
    app.set_version_flag("--version", std::to_string(WONDER_VERSION_MAJOR) + "." +
                                          std::to_string(WONDER_VERSION_MINOR) + "." +
                                          std::to_string(WONDER_VERSION_PATCH));
    app.require_subcommand(0, 1);

    RunOptions run;
    auto* run_cmd = app.add_subcommand(
        "run",
        "one restoration episode: warm-up, then a method; table, JSON and PNG panels "
        "(default: WONDER (oracle) on the embedded city)");
    run.scene.add_to(*run_cmd);
    run.episode.add_to(*run_cmd);
    run_cmd->add_option("--method,-m", run.method, "method (see --list-methods)")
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

    EvalOptions eval;
    auto* eval_cmd = app.add_subcommand(
        "eval",
        "methods x scenes x seeds on a split: the tab:ablation_results table (Markdown, "
        "CSV, JSON)");
    eval.scene.add_to(*eval_cmd);
    eval.episode.add_to(*eval_cmd);
    eval_cmd->add_option("--methods", eval.methods, "methods (default: all registered)")
        ->delimiter(',');
    eval_cmd->add_option("--split", eval.split, "train, validation or test")->capture_default_str();
    eval_cmd->add_option("--scenes", eval.scenes, "first N scenes of the split (0: all)")
        ->capture_default_str();
    eval_cmd->add_option("--seeds", eval.seeds, "episode seeds, e.g. 0-5 or 0,3")
        ->capture_default_str();
    eval_cmd->add_option("--out,-o", eval.out, "output directory")->capture_default_str();
    eval_cmd->add_flag("--json", eval.json, "print the JSON instead of the Markdown table");
    eval_cmd->add_flag("--quiet,-q", eval.quiet, "no progress bar");

    GapOptions gap;
    auto* gap_cmd = app.add_subcommand(
        "gap",
        "composition-gap experiment (fig:residual_curve): pairwise G^CF, D_r, eta_r, "
        "Assumption 1 and Theorem 1 checks at synchronisation states");
    gap.scene.add_to(*gap_cmd);
    gap.episode.add_to(*gap_cmd);
    gap_cmd->add_option("--method,-m", gap.method, "method driving the episodes")
        ->capture_default_str();
    gap_cmd->add_option("--split", gap.split, "train, validation or test")->capture_default_str();
    gap_cmd->add_option("--scenes", gap.scenes, "first N scenes of the split (0: all)")
        ->capture_default_str();
    gap_cmd->add_option("--seeds", gap.seeds, "episode seeds")->capture_default_str();
    gap_cmd->add_option("--states", gap.states, "decision states analysed per episode (first K)")
        ->capture_default_str();
    gap_cmd->add_option("--seq-rounds", gap.seq_rounds, "rounds of the sequential plan (r = 1..)")
        ->capture_default_str();
    gap_cmd->add_option("--active", gap.active, "active rule: improving, moving or any")
        ->capture_default_str();
    gap_cmd->add_option("--out,-o", gap.out, "output directory")->capture_default_str();
    gap_cmd->add_flag("--json", gap.json, "print JSON");
    gap_cmd->add_flag("--quiet,-q", gap.quiet, "no progress bar");

    PayloadOptions payload;
    auto* payload_cmd =
        app.add_subcommand("payload", "payload per synchronisation round (tab:comm, app:comm)");
    payload_cmd->add_option("--agents", payload.setting.agents, "N")->capture_default_str();
    payload_cmd->add_option("--subgraphs", payload.subgraphs, "subgraph sizes, e.g. 3,4,3")
        ->capture_default_str();
    payload_cmd->add_option("--rounds", payload.setting.rounds, "R")->capture_default_str();
    payload_cmd->add_option("--k-c", payload.setting.k_c, "K_c")->capture_default_str();
    payload_cmd->add_option("--k-dep", payload.setting.k_dep, "K_dep")->capture_default_str();
    payload_cmd->add_flag("--json", payload.json, "print JSON");

#ifdef WONDER_HAVE_LEARNED
    TrainOptions train;
    auto* train_cmd = app.add_subcommand(
        "train",
        "pretrain the JEPA world model (alg:wonder_training stage 1) on the oracle's metric "
        "changes at the synchronisation states of a behaviour's episodes; writes a model file");
    train.scene.add_to(*train_cmd);
    train.episode.add_to(*train_cmd);
    train_cmd->add_option("--split", train.split, "train, validation or test")
        ->capture_default_str();
    train_cmd->add_option("--scenes", train.scenes, "first N scenes of the split (0: all)")
        ->capture_default_str();
    train_cmd->add_option("--seeds", train.seeds, "episode seeds")->capture_default_str();
    train_cmd->add_option("--behaviour", train.behaviour, "method whose episodes give the states")
        ->capture_default_str();
    train_cmd
        ->add_option("--variant", train.variant,
                     "jepa, or dr (w/o JEPA: no alignment loss; load with --dr-model)")
        ->capture_default_str();
    train_cmd
        ->add_option("--contexts", train.contexts,
                     "random committed contexts per UAV and state, besides the empty one")
        ->capture_default_str();
    train_cmd->add_option("--epochs", train.epochs, "passes over the samples")
        ->capture_default_str();
    train_cmd->add_option("--latent", train.latent, "latent dimension of z")->capture_default_str();
    train_cmd->add_option("--hidden", train.hidden, "hidden width of the four networks")
        ->capture_default_str();
    train_cmd->add_option("--lr", train.learning_rate, "Adam learning rate")->capture_default_str();
    train_cmd
        ->add_option("--batch-groups", train.batch_groups,
                     "(UAV, state, context) groups per mini-batch")
        ->capture_default_str();
    train_cmd->add_option("--seed", train.seed, "initialisation, contexts and shuffling")
        ->check(non_negative())
        ->capture_default_str();
    train_cmd->add_option("--out,-o", train.out, "output directory")->capture_default_str();
    train_cmd->add_flag("--json", train.json, "print the summary as JSON");
    train_cmd->add_flag("--quiet,-q", train.quiet, "no progress bar");
#endif

    SceneCmdOptions scene;
    auto* scene_cmd =
        app.add_subcommand("scene", "inspect a scene; window it; write it as OBJ or a PNG map");
    scene.scene.add_to(*scene_cmd);
    scene_cmd->add_option("--obj", scene.obj, "write the building mesh as Wavefront OBJ");
    scene_cmd->add_option("--png", scene.png, "write a PNG map (heights, gateway, backhaul)");
    scene_cmd->add_flag("--json", scene.json, "print JSON");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    try {
        if (*eval_cmd) {
            return cmd_eval(eval);
        }
        if (*gap_cmd) {
            return cmd_gap(gap);
        }
        if (*payload_cmd) {
            return cmd_payload(payload);
        }
        if (*scene_cmd) {
            return cmd_scene(scene);
        }
#ifdef WONDER_HAVE_LEARNED
        if (*train_cmd) {
            return cmd_train(train);
        }
#endif
        // `wonder` alone runs the default episode, like `wonder run`.
        return cmd_run(run);
    } catch (const wonder::Error& e) {
        std::cerr << "\nwonder: error: " << e.what() << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "\nwonder: error: " << e.what() << "\n";
        return 1;
    }
}
