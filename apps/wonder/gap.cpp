// `wonder gap`: the composition-gap experiment of fig:residual_curve (pairwise G^CF, D_r,
// eta_r, the Assumption 1 and Theorem 1 checks) at synchronisation states.
#include <algorithm>
#include <chrono>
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
#include "item_sweep.hpp"
#include "mpi_world.hpp"
#include "render.hpp"
#include "sweep.hpp"

// Pixel and table arithmetic mixes counts and coordinates throughout; explicit casts on every
// line would bury it, and no value here comes near 2^53.
#pragma GCC diagnostic ignored "-Wconversion"

namespace wonder_cli {
namespace {

namespace fs = std::filesystem;
namespace dg = wonder::diagnostics;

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
    std::string shard = "0/1";
    bool resume = false;
    bool json = false;
    bool quiet = false;
};

//! Runs the diagnostics at the method's first `states` decision states, then delegates. Each
//! state's findings become one record (instance_json), so that the experiment's outputs are
//! a function of the records in a fixed order whichever process drew them (item_sweep.hpp).
class GapProbe final : public Method {
public:
    GapProbe(std::unique_ptr<Method> inner,
             std::size_t states,
             std::size_t seq_rounds,
             dg::ActiveRule rule,
             Json& instances)
        : inner_(std::move(inner)),
          states_(states),
          seq_rounds_(seq_rounds),
          rule_(rule),
          instances_(&instances) {}

    Decision decide(RadioEnvironment& env, const DecisionContext& ctx) override {
        if (ctx.decision < states_) {
            instances_->push_back(probe(env));
        }
        return inner_->decide(env, ctx);
    }

private:
    [[nodiscard]] Json probe(RadioEnvironment& env) const {
        const wonder::JointPlan base(env.agent_count());
        const auto set = dg::counterfactual_best(env, env, base);
        dg::PairGapOptions po;
        po.active.rule = rule_;
        Json pair_relative = Json::array();
        Json pair_absolute = Json::array();
        for (const auto& p : dg::pair_gaps(env, env, set, po)) {
            if (const auto r = p.value.relative()) {
                pair_relative.push_back(number_json(100.0 * *r));
            }
            pair_absolute.push_back(number_json(p.value.gap));
        }
        Json swarm = nullptr;
        if (const auto r = dg::composition_gap(env, set).relative()) {
            swarm = number_json(100.0 * *r);
        }
        dg::SequentialOptions so;
        so.rounds = seq_rounds_;
        const auto trace = dg::sequential_plan(env, env, base, so);
        Json advantage = Json::array();
        for (const double d : trace.advantage) {
            advantage.push_back(number_json(d));
        }
        Json rounds = Json::array();
        for (const auto& round : trace.rounds) {
            rounds.push_back({{"eta", round.eta ? number_json(*round.eta) : Json(nullptr)},
                              {"a1", round.assumption1},
                              {"a2", round.assumption2},
                              {"rec", round.recursion},
                              {"concl", round.conclusion}});
        }
        return {{"pair_relative", pair_relative},
                {"pair_absolute", pair_absolute},
                {"swarm_relative", swarm},
                {"advantage", advantage},
                {"rounds", rounds}};
    }

    std::unique_ptr<Method> inner_;
    std::size_t states_;
    std::size_t seq_rounds_;
    dg::ActiveRule rule_;
    Json* instances_;
};

//! The experiment's aggregates, from the records of its states in order.
struct GapSink {
    std::vector<double> pair_relative;
    std::vector<double> pair_absolute;
    std::vector<double> swarm_relative;
    dg::AdvantageAggregator advantage;
    std::vector<std::vector<double>> eta;                 // by round
    std::vector<std::size_t> a1, a2, rec, concl, rounds;  // counts by round
    std::size_t instances = 0;

    void add(const Json& instance) {
        for (const auto& v : instance.at("pair_relative")) {
            pair_relative.push_back(json_number(v, "gap record"));
        }
        for (const auto& v : instance.at("pair_absolute")) {
            pair_absolute.push_back(json_number(v, "gap record"));
        }
        if (!instance.at("swarm_relative").is_null()) {
            swarm_relative.push_back(json_number(instance.at("swarm_relative"), "gap record"));
        }
        dg::SequentialTrace trace;
        for (const auto& v : instance.at("advantage")) {
            trace.advantage.push_back(json_number(v, "gap record"));
        }
        advantage.add(trace);
        const auto& by_round = instance.at("rounds");
        const std::size_t R = by_round.size();
        eta.resize(std::max(eta.size(), R));
        for (auto* v : {&a1, &a2, &rec, &concl, &rounds}) {
            v->resize(std::max(v->size(), R), 0);
        }
        for (std::size_t r = 0; r < R; ++r) {
            const auto& round = by_round[r];
            if (!round.at("eta").is_null()) {
                eta[r].push_back(json_number(round.at("eta"), "gap record"));
            }
            a1[r] += round.at("a1").get<bool>() ? 1U : 0U;
            a2[r] += round.at("a2").get<bool>() ? 1U : 0U;
            rec[r] += round.at("rec").get<bool>() ? 1U : 0U;
            concl[r] += round.at("concl").get<bool>() ? 1U : 0U;
            rounds[r] += 1;
        }
        ++instances;
    }
};

double median_of(std::vector<double> v) {
    if (v.empty()) {
        return std::nan("");
    }
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

//! What the states of a gap sweep depend on (item_sweep.hpp).
Json gap_identity(const GapOptions& o,
                  const std::vector<std::uint64_t>& scene_seeds,
                  const std::vector<std::uint64_t>& seeds) {
    Json id = episode_identity(o.scene, o.episode, {o.method});
    id["split"] = o.scene.file.empty() ? o.split : o.scene.file;
    id["scene_seeds"] = scene_seeds;
    id["seeds"] = seeds;
    id["method"] = o.method;
    id["states"] = o.states;
    id["seq_rounds"] = o.seq_rounds;
    id["active"] = o.active;
    return id;
}

}  // namespace

//! Writes gap.md, gap.json and the figures of a gap sweep from its items' results, replayed in
//! item order; returns the Markdown and the JSON.
GapOutputs write_gap_outputs(const std::filesystem::path& out,
                             const Json& id,
                             const ItemResults& results) {
    namespace fs = std::filesystem;
    GapSink sink;
    for (const auto& [k, result] : results) {
        for (const auto& instance : result.at("instances")) {
            sink.add(instance);
        }
    }
    const auto method = id.at("method").get<std::string>();
    const auto active = id.at("active").get<std::string>();
    const auto states = id.at("states").get<std::size_t>();
    const auto pairs = dg::summarise_gaps(sink.pair_relative);
    const auto abs_pairs = dg::summarise_gaps(sink.pair_absolute);
    Json dr = Json::array();
    std::vector<double> mean, lower, upper;
    std::string md;
    md += "Composition-gap experiment (fig:residual_curve): " +
          std::to_string(id.at("scene_seeds").size()) + " scene(s) x " +
          std::to_string(id.at("seeds").size()) + " seed(s), " + std::to_string(sink.instances) +
          " synchronisation states (the first " + std::to_string(states) + " decision states of " +
          method + " episodes).\n\n";
    md += "Pairwise G^CF over active pairs (active = " + active +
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
        .write_png(out / "pair_gap_histogram.png");
    band_figure(mean, lower, upper, "D_r = J(Seq_r) - J(Parallel), mean and 95% CI",
                "negotiation round r", "D_r (balanced score)")
        .write_png(out / "advantage_curve.png");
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
                   {"method", method},
                   {"active", active}};
    write_text(out / "gap.md", md);
    write_text(out / "gap.json", all.dump(1) + "\n");
    return {md, all};
}

namespace {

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
    // Items: (scene, seed) in scene-major order, so a block of them shares scenes.
    ItemSweepSpec spec{"gap",
                       gap_identity(o, scene_seeds, seeds),
                       scene_seeds.size() * seeds.size(),
                       o.out,
                       parse_shard(o.shard),
                       o.resume};
    const auto started = std::chrono::steady_clock::now();
    std::unique_ptr<RadioEnvironment> env;  // the last item's scene: its gain-map cache stays warm
    std::size_t env_scene = 0;
    const auto label = [&](std::size_t k) {
        return "scene " + std::to_string(scene_seeds[k / seeds.size()]) + " seed " +
               std::to_string(seeds[k % seeds.size()]);
    };
    const ItemResults results = run_item_sweep(
        spec,
        [&](std::size_t k) {
            const std::size_t si = k / seeds.size();
            if (!env || env_scene != si) {
                SceneOptions so = o.scene;
                so.city_seed = scene_seeds[si];
                env = std::make_unique<RadioEnvironment>(make_scene(so), o.episode.env_params());
                env_scene = si;
            }
            Json instances = Json::array();
            GapProbe probe(registry.create(o.method, o.episode.method_options()), states,
                           seq_rounds, rule, instances);
            const auto seed = seeds[k % seeds.size()];
            (void)run_episode(*env, probe, o.episode.config(seed), o.method);
            return Json{{"scene", env->scene().name}, {"seed", seed}, {"instances", instances}};
        },
        label, o.quiet);
    if (MpiWorld::get().rank() != 0) {
        return 0;
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (spec.folder.count > 1) {
        std::cout << "shard " << spec.folder.text() << " of the gap sweep: " << results.size()
                  << " of its items in " << o.out << "/items.jsonl in " << fmt("%.1f", seconds)
                  << " s; `wonder merge` combines the shards\n";
        return 0;
    }
    const GapOutputs outputs = write_gap_outputs(o.out, spec.identity, results);
    if (o.json) {
        std::cout << outputs.json.dump(2) << "\n";
    } else {
        std::cout << outputs.markdown << "\nwrote " << o.out
                  << "/{gap.md,gap.json,pair_gap_histogram.png,"
                  << "advantage_curve.png} in " << fmt("%.1f", seconds) << " s\n";
    }
    return 0;
}

}  // namespace

Command add_gap_command(CLI::App& app) {
    auto options = std::make_shared<GapOptions>();
    GapOptions& gap = *options;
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
    gap_cmd
        ->add_option("--shard", gap.shard,
                     "run shard i of N (i/N): the i-th of N contiguous blocks of the (scene, "
                     "seed) items; `wonder merge` combines the N folders")
        ->capture_default_str();
    gap_cmd->add_flag("--resume", gap.resume,
                      "keep the episodes already in --out (same sweep and shard) and run the rest");
    gap_cmd->add_flag("--json", gap.json, "print JSON");
    gap_cmd->add_flag("--quiet,-q", gap.quiet, "no progress bar");
    return {gap_cmd, [options] {
                return cmd_gap(*options);
            }};
}

}  // namespace wonder_cli
