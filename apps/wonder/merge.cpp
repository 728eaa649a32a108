// `wonder merge`: the shards of one `wonder eval`, `wonder gap` or `wonder recall` sweep
// (--shard i/N), checked against each other and combined into the files the unsharded sweep
// writes (docs/cluster.md).
#include <cstddef>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "common.hpp"
#include "eval_tables.hpp"
#include "item_sweep.hpp"
#include "sweep.hpp"

namespace wonder_cli {
namespace {

namespace fs = std::filesystem;

struct MergeOptions {
    std::vector<std::string> inputs;
    std::string out = "wonder-eval";
    bool partial = false;
};

//! The manifests of the shard folders, checked to be distinct shards of one sweep: returns the
//! sweep's manifest and which shards were given.
struct ShardSet {
    Json manifest;
    std::vector<bool> given;

    [[nodiscard]] std::string missing() const {
        std::string text;
        for (std::size_t k = 0; k < given.size(); ++k) {
            if (!given[k]) {
                text += (text.empty() ? "" : ", ") + std::to_string(k);
            }
        }
        return text;
    }
};

ShardSet read_shards(const std::vector<std::string>& inputs) {
    ShardSet set;
    std::size_t count = 0;
    for (const auto& input : inputs) {
        const Json manifest = read_manifest(input);
        if (set.manifest.is_null()) {
            set.manifest = manifest;
            count = manifest.at("shard").at("count").get<std::size_t>();
            set.given.assign(count, false);
        } else if (manifest.at("command") != set.manifest.at("command")) {
            fail(ErrorCode::invalid_input, input, " holds a '",
                 manifest.at("command").get<std::string>(), "' sweep, ", inputs.front(), " a '",
                 set.manifest.at("command").get<std::string>(), "' one");
        } else if (const std::string diff =
                       first_difference(set.manifest.at("sweep"), manifest.at("sweep"));
                   !diff.empty()) {
            fail(ErrorCode::invalid_input, input, " is a shard of another sweep than ",
                 inputs.front(), " (", diff, " differs)");
        }
        const auto index = manifest.at("shard").at("index").get<std::size_t>();
        if (manifest.at("shard").at("count").get<std::size_t>() != count || index >= count) {
            fail(ErrorCode::invalid_input, input, " is shard ", index, " of ",
                 manifest.at("shard").at("count").get<std::size_t>(), ", the others of ", count);
        }
        if (set.given[index]) {
            fail(ErrorCode::invalid_input, input, ": shard ", index, " given twice");
        }
        set.given[index] = true;
    }
    return set;
}

[[noreturn]] void fail_incomplete(const ShardSet& set,
                                  std::size_t have,
                                  std::size_t expected,
                                  const char* what) {
    const std::string missing = set.missing();
    fail(ErrorCode::invalid_input, "merge: ", have, " of the sweep's ", expected, " ", what,
         " are there",
         missing.empty()
             ? std::string(" (a shard did not finish: resume it)")
             : " (shards not given: " + missing + " of " + std::to_string(set.given.size()) + ")",
         "; --partial writes the outputs of what there is");
}

int merge_eval(const MergeOptions& o, const ShardSet& set) {
    const Json& id = set.manifest.at("sweep");
    EpisodeRows rows;
    for (const auto& input : o.inputs) {
        const fs::path file = fs::path(input) / "episodes.jsonl";
        for (Json& row : read_json_lines(file)) {
            const EpisodeKey key = key_of(row, id, file.string());
            rows.emplace(key, std::move(row));
        }
    }
    const std::size_t expected =
        id.at("scene_seeds").size() * id.at("seeds").size() * id.at("methods").size();
    if (rows.size() != expected && !o.partial) {
        fail_incomplete(set, rows.size(), expected, "episodes");
    }
    const fs::path out = o.out;
    make_dir(out);
    write_text(out / "episodes.jsonl", json_lines(rows));
    const Json manifest{
        {"command", "eval"}, {"sweep", id}, {"shard", {{"index", 0}, {"count", 1}}}};
    write_text(out / "sweep.json", manifest.dump(1) + "\n");
    std::cout << write_eval_tables(out, id, rows).markdown << "\nmerged " << o.inputs.size()
              << " shard(s), " << rows.size() << " episodes, into "
              << (out / "table.{md,csv,json}").string() << "\n";
    return 0;
}

//! gap and recall: the items' results, and the command's own writer.
int merge_items(const MergeOptions& o, const ShardSet& set) {
    const std::string command = set.manifest.at("command").get<std::string>();
    const Json& id = set.manifest.at("sweep");
    const auto items = set.manifest.at("items").get<std::size_t>();
    ItemResults results;
    for (const auto& input : o.inputs) {
        read_item_lines(fs::path(input) / "items.jsonl", items, results);
    }
    if (results.size() != items && !o.partial) {
        fail_incomplete(set, results.size(), items, "items");
    }
    const fs::path out = o.out;
    make_dir(out);
    write_text(out / "items.jsonl", item_lines(results));
    ItemSweepSpec whole{command, id, items, out, Shard{}, false};
    write_text(out / "sweep.json", whole.manifest().dump(1) + "\n");
    SweepOutputs outputs;
    if (command == "gap") {
        outputs = write_gap_outputs(out, id, results);
    }
#ifdef WONDER_HAVE_LEARNED
    else if (command == "recall") {
        outputs = write_recall_outputs(out, id, results);
    }
#endif
    else {
        fail(ErrorCode::invalid_input, o.inputs.front(), " holds a '", command,
             "' sweep, which this build cannot merge");
    }
    std::cout << outputs.markdown << "\nmerged " << o.inputs.size() << " shard(s), "
              << results.size() << " items, into " << out.string() << "\n";
    return 0;
}

int cmd_merge(const MergeOptions& o) {
    if (o.inputs.empty()) {
        fail(ErrorCode::invalid_argument, "merge: no shard folders given");
    }
    const ShardSet set = read_shards(o.inputs);
    return set.manifest.at("command") == "eval" ? merge_eval(o, set) : merge_items(o, set);
}

}  // namespace

Command add_merge_command(CLI::App& app) {
    auto options = std::make_shared<MergeOptions>();
    auto* cmd = app.add_subcommand(
        "merge",
        "combine the --shard folders of one `wonder eval`, `gap` or `recall` sweep into its "
        "outputs");
    cmd->add_option("shards", options->inputs, "the shard folders (the --out of each shard)")
        ->required();
    cmd->add_option("--out,-o", options->out, "output directory")->capture_default_str();
    cmd->add_flag("--partial", options->partial,
                  "write the outputs of what there is when some episodes are missing");
    return {cmd, [options] {
                return cmd_merge(*options);
            }};
}

}  // namespace wonder_cli
