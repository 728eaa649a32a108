// `wonder recall`: fig:Stage1_Ensemble_Recall as the paper measures it (training/recall.hpp):
// along the ideal sequential rule over R rounds at the synchronisation states of episodes on the
// validation and test scenes, does the union of the UAVs' local Top-K_c under a learned world
// model hold the round's counterfactual-best action; K_c = 1..5, JEPA against DR, local and
// after the reductions, with 95 % scene-bootstrap intervals. Writes recall.csv, recall.json and
// recall.png.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <wonder/harness/learned_methods.hpp>
#include <wonder/training/recall.hpp>

#include "commands.hpp"
#include "common.hpp"
#include "item_sweep.hpp"
#include "mpi_world.hpp"
#include "render.hpp"
#include "sweep.hpp"

namespace wonder_cli {
namespace {

struct RecallOptions {
    SceneOptions scene;
    EpisodeOptions episode;
    std::string splits = "validation,test";
    long long scenes = 0;  //!< first N scenes of each split (0: all)
    std::string seeds = "0";
    std::string method = "wonder-oracle";  //!< the episodes whose states are examined
    long long states = 6;
    std::string out = "wonder-recall";
    std::string shard = "0/1";
    bool resume = false;
    bool json = false;
    bool quiet = false;
};

Image recall_figure(
    const std::vector<std::string>& labels,
    const std::vector<std::string>& splits,
    const std::vector<std::vector<std::vector<wonder::training::RecallEstimate>>>& local) {
    Image img(760, 460);
    img.draw_text(20, 12, "Recall of retained Top-K_c proposals (union of local Top-K_c)",
                  colours::black, 2);
    const double l = 90, t = 60, w = 600, h = 320;
    draw_axes(img, l, t, w, h, 1, 5, 0, 1, "K_c", "recall", 4, 5, "%.0f", "%.1f");
    const std::vector<Rgb> colour{colours::red, colours::blue, Rgb{60, 160, 90}, colours::orange};
    const auto X = [&](double k) {
        return l + w * (k - 1) / 4.0;
    };
    const auto Y = [&](double v) {
        return t + h - h * v;
    };
    std::string legend;
    for (std::size_t m = 0; m < labels.size(); ++m) {
        for (std::size_t s = 0; s < splits.size(); ++s) {
            const Rgb c = colour[m % colour.size()];
            const auto& e = local[m][s];
            for (std::size_t k = 0; k < e.size(); ++k) {
                img.draw_line(X(k + 1.0), Y(e[k].lo), X(k + 1.0), Y(e[k].hi), c, 1.0);
                if (k + 1 < e.size()) {
                    img.draw_line(X(k + 1.0), Y(e[k].recall), X(k + 2.0), Y(e[k + 1].recall), c,
                                  s == 0 ? 2.0 : 1.0);
                }
            }
        }
        legend += (m == 0 ? "" : ", ") + labels[m] + (m == 0 ? " red" : m == 1 ? " blue" : "");
    }
    img.draw_text(l + 10, t + h + 36,
                  legend + "; thick: " + splits.front() +
                      (splits.size() > 1 ? ", thin: " + splits.back() : "") +
                      "; bars: 95 % scene bootstrap",
                  colours::dark_grey);
    return img;
}

//! What the records of a recall sweep depend on (item_sweep.hpp).
Json recall_identity(const RecallOptions& o,
                     const std::vector<std::string>& splits,
                     const std::vector<std::string>& labels,
                     const std::vector<std::string>& model_files,
                     std::size_t rounds,
                     std::size_t states) {
    Json id = episode_identity(o.scene, o.episode, {o.method});
    Json models = Json::array();
    for (std::size_t m = 0; m < labels.size(); ++m) {
        models.push_back({{"label", labels[m]}, {"digest", file_digest(model_files[m])}});
    }
    id["recall_models"] = models;
    id["splits"] = splits;
    id["scenes"] = o.scenes;
    id["seeds"] = parse_seed_list(o.seeds);
    id["seeds_text"] = o.seeds;
    id["method"] = o.method;
    id["rounds_R"] = rounds;
    id["states"] = states;
    return id;
}

int cmd_recall(const RecallOptions& o) {
    using namespace wonder::training;
    o.episode.validate();
    o.scene.validate();
    if (!o.scene.file.empty()) {
        fail(ErrorCode::invalid_argument, "--scene: recall runs on the generated split cities");
    }
    const auto scene_count = EpisodeOptions::count(o.scenes, "--scenes", 0, 1000);
    const auto states = EpisodeOptions::count(o.states, "--states", 1, 1000);
    const auto seeds = parse_seed_list(o.seeds);
    const MethodRegistry registry = method_registry(o.episode, o.scene.cell);
    check_method(registry, o.method);
    const std::string fingerprint =
        wonder::harness::simulator_fingerprint(o.episode.env_params(), o.scene.cell);
    // The models: JEPA (the wonder model file) and DR, as found.
    std::vector<std::string> labels;
    std::vector<std::string> files;
    std::vector<wonder::harness::LearnedBundle> bundles;
    using wonder::harness::ModelRole;
    for (const auto& [label, role] :
         {std::pair{"JEPA", ModelRole::wonder}, std::pair{"DR", ModelRole::direct_ranking}}) {
        if (auto b = load_learned(o.episode, role, fingerprint)) {
            labels.push_back(label);
            files.push_back(o.episode.model_path(role).string());
            bundles.push_back(*b);
        }
    }
    if (bundles.empty()) {
        fail(ErrorCode::invalid_argument,
             "no world model found: give --model and/or --dr-model, "
             "or --models with wonder.wnn / wonder-dr.wnn");
    }
    std::vector<const wonder::nn::JepaWorldModel*> models;
    for (const auto& b : bundles) {
        models.push_back(b.world.get());
    }
    std::vector<std::string> splits;
    {
        std::string rest = o.splits;
        while (!rest.empty()) {
            const auto comma = rest.find(',');
            splits.push_back(rest.substr(0, comma));
            rest = comma == std::string::npos ? "" : rest.substr(comma + 1);
        }
    }
    struct Work {
        std::string split;
        std::uint64_t scene = 0;
        std::uint64_t seed = 0;
    };
    std::vector<Work> work;  // the items: split, then scene, then seed
    for (const auto& split : splits) {
        for (const auto scene : split_scene_seeds(split, scene_count)) {
            for (const auto seed : seeds) {
                work.push_back({split, scene, seed});
            }
        }
    }
    const std::size_t rounds = EpisodeOptions::count(o.episode.rounds, "--rounds", 1, 64);
    const ItemSweepSpec spec{"recall",
                             recall_identity(o, splits, labels, files, rounds, states),
                             work.size(),
                             o.out,
                             parse_shard(o.shard),
                             o.resume};
    const ItemResults results = run_item_sweep(
        spec,
        [&](std::size_t i) {
            SceneOptions so = o.scene;
            so.city_seed = work[i].scene;
            RadioEnvironment env(make_scene(so), o.episode.env_params());
            auto method = registry.create(o.method, o.episode.method_options());
            std::vector<RecallRecord> records;
            measure_recall(env, *method, o.episode.config(work[i].seed), models, rounds, states,
                           work[i].split, work[i].scene, records);
            Json rows = Json::array();
            for (const RecallRecord& r : records) {
                rows.push_back({r.model, r.state, r.round, r.local_rank, r.global_rank, r.active});
            }
            return Json{{"split", work[i].split},
                        {"scene_seed", work[i].scene},
                        {"seed", work[i].seed},
                        {"records", rows}};
        },
        [&](std::size_t i) {
            return work[i].split + " scene " + std::to_string(work[i].scene) + " seed " +
                   std::to_string(work[i].seed);
        },
        o.quiet);
    if (MpiWorld::get().rank() != 0) {
        return 0;
    }
    if (spec.folder.count > 1) {
        std::cout << "shard " << spec.folder.text() << " of the recall sweep: " << results.size()
                  << " of its items in " << o.out
                  << "/items.jsonl; `wonder merge` combines the shards\n";
        return 0;
    }
    const SweepOutputs outputs = write_recall_outputs(o.out, spec.identity, results);
    std::cout << (o.json ? outputs.json.dump(2) + "\n" : outputs.markdown);
    return 0;
}

}  // namespace

//! Writes recall.csv, recall.json and recall.png of a recall sweep from its items' results in
//! item order; returns the Markdown table and the JSON.
SweepOutputs write_recall_outputs(const std::filesystem::path& out,
                                  const Json& id,
                                  const ItemResults& results) {
    using namespace wonder::training;
    std::vector<RecallRecord> records;
    for (const auto& [k, result] : results) {
        for (const auto& row : result.at("records")) {
            RecallRecord r;
            r.split = result.at("split").get<std::string>();
            r.scene_seed = result.at("scene_seed").get<std::uint64_t>();
            r.episode_seed = result.at("seed").get<std::uint64_t>();
            r.model = row.at(0).get<std::size_t>();
            r.state = row.at(1).get<std::size_t>();
            r.round = row.at(2).get<std::size_t>();
            r.local_rank = row.at(3).get<std::size_t>();
            r.global_rank = row.at(4).get<std::size_t>();
            r.active = row.at(5).get<std::size_t>();
            records.push_back(std::move(r));
        }
    }
    std::vector<std::string> labels;
    for (const auto& m : id.at("recall_models")) {
        labels.push_back(m.at("label").get<std::string>());
    }
    const auto splits = id.at("splits").get<std::vector<std::string>>();
    const auto rounds = id.at("rounds_R").get<std::size_t>();
    const auto states = id.at("states").get<std::size_t>();
    // Tables.
    std::string csv = "split,model,k_c,rounds,recall,lo,hi,recall_after_reductions,lo_r,hi_r\n";
    Json json{{"method", id.at("method")},
              {"rounds_R", rounds},
              {"states_per_episode", states},
              {"seeds", id.at("seeds_text")},
              {"results", Json::array()}};
    std::vector<std::vector<std::vector<RecallEstimate>>> local(
        labels.size(), std::vector<std::vector<RecallEstimate>>(splits.size()));
    for (std::size_t m = 0; m < labels.size(); ++m) {
        for (std::size_t s = 0; s < splits.size(); ++s) {
            for (std::size_t k = 1; k <= 5; ++k) {
                const RecallEstimate a = recall_estimate(records, splits[s], m, k, false, k);
                const RecallEstimate b = recall_estimate(records, splits[s], m, k, true, 100 + k);
                local[m][s].push_back(a);
                csv += splits[s] + "," + labels[m] + "," + std::to_string(k) + "," +
                       std::to_string(a.rounds) + "," + fmt("%.4f", a.recall) + "," +
                       fmt("%.4f", a.lo) + "," + fmt("%.4f", a.hi) + "," + fmt("%.4f", b.recall) +
                       "," + fmt("%.4f", b.lo) + "," + fmt("%.4f", b.hi) + "\n";
                json["results"].push_back({{"split", splits[s]},
                                           {"model", labels[m]},
                                           {"k_c", k},
                                           {"rounds", a.rounds},
                                           {"recall", a.recall},
                                           {"ci95", {a.lo, a.hi}},
                                           {"recall_after_reductions", b.recall},
                                           {"ci95_after_reductions", {b.lo, b.hi}}});
            }
        }
    }
    write_text(out / "recall.csv", csv);
    write_text(out / "recall.json", json.dump(2) + "\n");
    recall_figure(labels, splits, local).write_png(out / "recall.png");
    std::string md =
        "| split | model | K_c | rounds | recall (95 % CI) | after reductions (95 % CI) |\n"
        "|---|---|---|---|---|---|\n";
    for (const auto& r : json["results"]) {
        md += "| " + r["split"].get<std::string>() + " | " + r["model"].get<std::string>() + " | " +
              std::to_string(r["k_c"].get<int>()) + " | " + std::to_string(r["rounds"].get<int>()) +
              " | " + fmt("%.3f", r["recall"].get<double>()) + " (" +
              fmt("%.3f", r["ci95"][0].get<double>()) + "-" +
              fmt("%.3f", r["ci95"][1].get<double>()) + ") | " +
              fmt("%.3f", r["recall_after_reductions"].get<double>()) + " (" +
              fmt("%.3f", r["ci95_after_reductions"][0].get<double>()) + "-" +
              fmt("%.3f", r["ci95_after_reductions"][1].get<double>()) + ") |\n";
    }
    md += "wrote " + out.string() + "/recall.csv, recall.json, recall.png\n";
    return {md, json};
}

Command add_recall_command(CLI::App& app) {
    auto options = std::make_shared<RecallOptions>();
    RecallOptions& recall = *options;
    auto* cmd = app.add_subcommand(
        "recall",
        "fig:Stage1_Ensemble_Recall: union-Top-K_c recall of the learned world models along the "
        "sequential rule on validation and test scenes, K_c = 1..5, with 95 % intervals");
    recall.scene.add_to(*cmd);
    recall.episode.add_to(*cmd);
    cmd->add_option("--splits", recall.splits, "splits, comma-separated")->capture_default_str();
    cmd->add_option("--scenes", recall.scenes, "first N scenes of each split (0: all)")
        ->capture_default_str();
    cmd->add_option("--seeds", recall.seeds, "episode seeds")->capture_default_str();
    cmd->add_option("--method,-m", recall.method, "method whose episodes give the states")
        ->capture_default_str();
    cmd->add_option("--states", recall.states, "synchronisation states examined per episode")
        ->capture_default_str();
    cmd->add_option("--out,-o", recall.out, "output directory")->capture_default_str();
    cmd->add_option("--shard", recall.shard,
                    "run shard i of N (i/N): the i-th of N contiguous blocks of the (split, "
                    "scene, seed) items; `wonder merge` combines the N folders")
        ->capture_default_str();
    cmd->add_flag("--resume", recall.resume,
                  "keep the episodes already in --out (same sweep and shard) and run the rest");
    cmd->add_flag("--json", recall.json, "print JSON");
    cmd->add_flag("--quiet,-q", recall.quiet, "no progress bar");
    return {cmd, [options] {
                return cmd_recall(*options);
            }};
}

}  // namespace wonder_cli
