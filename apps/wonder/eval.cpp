// `wonder eval`: methods x scenes x seeds on a split, the tab:ablation_results table
// (Markdown, CSV, JSON) with 95 % intervals.
#include <algorithm>
#include <cmath>
#include <compare>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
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
#include "eval_tables.hpp"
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

struct EvalOptions {
    SceneOptions scene;  // cell / size apply to the generated split scenes
    EpisodeOptions episode;
    std::vector<std::string> methods;
    std::string split = "test";
    long long scenes = 0;
    std::string seeds = "0-5";
    std::string out = "wonder-eval";
    std::string shard = "0/1";
    bool resume = false;
    bool json = false;
    bool quiet = false;
};

//! What the episodes of an eval sweep depend on: the split and work items besides what every
//! sweep's episodes depend on (episode_identity).
Json eval_identity(const EvalOptions& o,
                   const std::vector<std::uint64_t>& scene_seeds,
                   const std::vector<std::uint64_t>& seeds,
                   const std::vector<std::string>& methods) {
    Json id = episode_identity(o.scene, o.episode, methods);
    id["split"] = o.scene.file.empty() ? o.split : o.scene.file;
    id["scene_seeds"] = scene_seeds;
    id["seeds"] = seeds;
    id["methods"] = methods;
    return id;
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
    // The folder holds shard `folder` of the sweep; this process runs the block `work` of it:
    // the same without mpirun, rank r of P's block under it (the folder then holds the whole).
    const MpiWorld& world = MpiWorld::get();
    const Shard folder = parse_shard(o.shard);
    if (world.parallel() && folder.count != 1) {
        fail(ErrorCode::invalid_argument,
             "--shard under mpirun: the ranks already split the sweep; use one or the other");
    }
    const Shard work = world.parallel() ? Shard{static_cast<std::size_t>(world.rank()),
                                                static_cast<std::size_t>(world.size())}
                                        : folder;
    const bool root = world.rank() == 0;
    const auto scene_count = EpisodeOptions::count(o.scenes, "--scenes", 0, 1000);
    std::vector<std::uint64_t> scene_seeds;
    if (o.scene.file.empty()) {
        scene_seeds = split_scene_seeds(o.split, scene_count);
    } else {
        scene_seeds = {0};
    }
    const auto seeds = parse_seed_list(o.seeds);
    const fs::path out = o.out;
    const Json id = eval_identity(o, scene_seeds, seeds, methods);
    const Json manifest{{"command", "eval"},
                        {"sweep", id},
                        {"shard", {{"index", folder.index}, {"count", folder.count}}}};
    const fs::path rows_file = out / "episodes.jsonl";
    const fs::path timings_file = out / "timings.csv";
    // Under mpirun every rank appends to files of its own (one writer per file); rank 0
    // combines them at the end. A resumed run reads them all, whatever P wrote them.
    const std::string suffix = world.parallel() ? ".rank-" + std::to_string(world.rank()) : "";
    const fs::path my_rows = world.parallel() ? out / ("episodes" + suffix + ".jsonl") : rows_file;
    const fs::path my_timings =
        world.parallel() ? out / ("timings" + suffix + ".csv") : timings_file;
    // The episodes this folder already holds, when resuming the same sweep and shard.
    EpisodeRows finished;
    if (o.resume && fs::exists(out / "sweep.json")) {
        const Json old = read_manifest(out);
        const std::string diff = first_difference(old.at("sweep"), id);
        if (old.at("command") != "eval" || !diff.empty() || old.at("shard") != manifest["shard"]) {
            fail(ErrorCode::invalid_argument, "--resume: ", out.string(), " holds another sweep (",
                 diff.empty() ? "shard" : diff,
                 " differs); use another --out, or drop --resume to start it again");
        }
        std::vector<fs::path> files{rows_file};
        for (const auto& f : rank_files_of(out, "episodes")) {
            files.push_back(f);
        }
        for (const auto& file : files) {
            for (Json& row : read_json_lines(file)) {
                const EpisodeKey key = key_of(row, id, file.string());
                finished.emplace(key, std::move(row));
            }
        }
    }
    world.barrier();  // every rank has read the folder before rank 0 rewrites it
    if (root) {
        make_dir(out);
        write_text(out / "sweep.json", manifest.dump(1) + "\n");
        // Rewritten from what is kept: drops a last line cut short by an interruption.
        write_text(rows_file, json_lines(finished));
        for (const auto& f : rank_files_of(out, "episodes")) {
            fs::remove(f);
        }
        if (finished.empty() || !fs::exists(timings_file)) {
            write_text(timings_file, "scene,seed,method,seconds\n");
        }
    }
    world.barrier();
    // Work items: (scene, seed) in scene-major order; this process's block of them.
    const std::size_t items = scene_seeds.size() * seeds.size();
    const auto owned = [&](std::size_t si, std::size_t k) {
        return work.owns(si * seeds.size() + k, items);
    };
    const std::size_t total = (work.end(items) - work.begin(items)) * methods.size();
    Progress progress(!o.quiet && root);
    std::size_t done = 0;
    std::string my_timing_lines;
    for (std::size_t si = 0; si < scene_seeds.size(); ++si) {
        bool missing = false;
        for (std::size_t k = 0; k < seeds.size(); ++k) {
            for (std::size_t m = 0; m < methods.size(); ++m) {
                const bool mine = owned(si, k);
                done += mine && finished.contains({si, k, m}) ? 1 : 0;
                missing = missing || (mine && !finished.contains({si, k, m}));
            }
        }
        if (!missing) {
            continue;  // another shard's scene, or resumed with every episode done
        }
        SceneOptions so = o.scene;
        so.city_seed = scene_seeds[si];
        progress.show(done, total, "scene " + std::to_string(scene_seeds[si]));
        // One environment per scene: every method and seed shares its gain-map cache.
        RadioEnvironment env(make_scene(so), o.episode.env_params());
        for (std::size_t k = 0; k < seeds.size(); ++k) {
            const auto seed = seeds[k];
            for (std::size_t mi = 0; mi < methods.size(); ++mi) {
                if (!owned(si, k) || finished.contains({si, k, mi})) {
                    continue;
                }
                const std::string& m = methods[mi];
                if (world.parallel()) {
                    // What mpirun's output shows last for a rank that dies: its work item.
                    // One write, so that the ranks' lines do not interleave.
                    const std::string line = "wonder eval: rank " + std::to_string(world.rank()) +
                                             " of " + std::to_string(world.size()) + ": " +
                                             env.scene().name + " seed " + std::to_string(seed) +
                                             " " + m + "\n";
                    std::cerr.write(line.data(), static_cast<std::streamsize>(line.size()));
                }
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
                         {"scene_seed", scene_seeds[si]},
                         {"seed", seed},
                         {"method", m}};
                for (const auto& c : columns()) {
                    row[c.name] = number_json(c.value(r));
                }
                // On disk at once, so an interrupted sweep resumes after its last episode.
                append_json_line(my_rows, row);
                const std::string timing = r.scene + "," + std::to_string(seed) + "," + m + "," +
                                           fmt("%.2f", progress.seconds() - t0) + "\n";
                std::ofstream(my_timings, std::ios::app) << timing;
                if (world.parallel()) {
                    my_timing_lines += timing;  // for rank 0's timings.csv
                }
                finished.emplace(EpisodeKey{si, k, mi}, std::move(row));
            }
        }
    }
    progress.finish();
    if (world.parallel()) {
        // Rank 0 collects every rank's episodes (whatever the file systems the ranks see).
        EpisodeRows mine;
        for (const auto& [key, row] : finished) {
            if (owned(key.scene, key.seed)) {
                mine.emplace(key, row);
            }
        }
        const auto all_rows = world.gather(json_lines(mine));
        const auto all_timings = world.gather(my_timing_lines);
        if (!root) {
            return 0;
        }
        for (const auto& text : all_rows) {
            std::istringstream lines(text);
            for (std::string line; std::getline(lines, line);) {
                Json row = Json::parse(line);
                const EpisodeKey key = key_of(row, id, "rank output");
                finished.emplace(key, std::move(row));
            }
        }
        write_text(rows_file, json_lines(finished));
        std::ofstream timings(timings_file, std::ios::app);
        for (const auto& text : all_timings) {
            timings << text;
        }
        timings.close();
        for (const auto& f : rank_files_of(out, "episodes")) {
            fs::remove(f);
        }
        for (const auto& f : rank_files_of(out, "timings")) {
            fs::remove(f);
        }
    }
    const EvalTables tables = write_eval_tables(out, id, finished);
    if (o.json) {
        std::cout << tables.json.dump(2) << "\n";
    } else {
        std::cout << tables.markdown << "\nwrote " << (out / "table.{md,csv,json}").string()
                  << ", episodes.csv and episodes.jsonl";
        if (folder.count > 1) {
            std::cout << " (shard " << folder.text() << "; `wonder merge` combines the shards)";
        }
        if (world.parallel()) {
            std::cout << " (" << world.size() << " MPI ranks)";
        }
        std::cout << " in " << fmt("%.1f", progress.seconds()) << " s\n";
    }
    return 0;
}

}  // namespace

Command add_eval_command(CLI::App& app) {
    auto options = std::make_shared<EvalOptions>();
    EvalOptions& eval = *options;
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
    eval_cmd
        ->add_option("--shard", eval.shard,
                     "run shard i of N (i/N): the i-th of N contiguous blocks of the (scene, "
                     "seed) items; `wonder merge` combines the N folders")
        ->capture_default_str();
    eval_cmd->add_flag("--resume", eval.resume,
                       "keep the episodes already in --out (same sweep and shard) and run the "
                       "rest");
    eval_cmd->add_flag("--json", eval.json, "print the JSON instead of the Markdown table");
    eval_cmd->add_flag("--quiet,-q", eval.quiet, "no progress bar");
    return {eval_cmd, [options] {
                return cmd_eval(*options);
            }};
}

}  // namespace wonder_cli
