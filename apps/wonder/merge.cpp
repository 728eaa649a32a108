// `wonder merge`: the shards of one `wonder eval` sweep (--shard i/N), checked against each
// other and combined into the files the unsharded sweep writes (docs/cluster.md).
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
#include "sweep.hpp"

namespace wonder_cli {
namespace {

namespace fs = std::filesystem;

struct MergeOptions {
    std::vector<std::string> inputs;
    std::string out = "wonder-eval";
    bool partial = false;
};

int cmd_merge(const MergeOptions& o) {
    if (o.inputs.empty()) {
        fail(ErrorCode::invalid_argument, "merge: no shard folders given");
    }
    Json id;
    EpisodeRows rows;
    std::size_t count = 0;
    std::vector<bool> seen_shard;
    for (const auto& input : o.inputs) {
        const Json manifest = read_manifest(input);
        if (manifest.at("command") != "eval") {
            fail(ErrorCode::invalid_input, input, " holds a '",
                 manifest.at("command").get<std::string>(), "' sweep; merge combines eval shards");
        }
        if (id.is_null()) {
            id = manifest.at("sweep");
            count = manifest.at("shard").at("count").get<std::size_t>();
            seen_shard.assign(count, false);
        } else if (const std::string diff = first_difference(id, manifest.at("sweep"));
                   !diff.empty()) {
            fail(ErrorCode::invalid_input, input, " is a shard of another sweep than ",
                 o.inputs.front(), " (", diff, " differs)");
        }
        const auto index = manifest.at("shard").at("index").get<std::size_t>();
        if (manifest.at("shard").at("count").get<std::size_t>() != count || index >= count) {
            fail(ErrorCode::invalid_input, input, " is shard ", index, " of ",
                 manifest.at("shard").at("count").get<std::size_t>(), ", the others of ", count);
        }
        if (seen_shard[index]) {
            fail(ErrorCode::invalid_input, input, ": shard ", index, " given twice");
        }
        seen_shard[index] = true;
        const fs::path file = fs::path(input) / "episodes.jsonl";
        for (Json& row : read_json_lines(file)) {
            const EpisodeKey key = key_of(row, id, file.string());
            rows.emplace(key, std::move(row));
        }
    }
    const std::size_t expected =
        id.at("scene_seeds").size() * id.at("seeds").size() * id.at("methods").size();
    if (rows.size() != expected && !o.partial) {
        std::string missing_shards;
        for (std::size_t k = 0; k < count; ++k) {
            if (!seen_shard[k]) {
                missing_shards += (missing_shards.empty() ? "" : ", ") + std::to_string(k);
            }
        }
        fail(ErrorCode::invalid_input, "merge: ", rows.size(), " of the sweep's ", expected,
             " episodes are there",
             missing_shards.empty()
                 ? std::string(" (a shard did not finish: resume it)")
                 : " (shards not given: " + missing_shards + " of " + std::to_string(count) + ")",
             "; --partial writes the tables of what there is");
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

}  // namespace

Command add_merge_command(CLI::App& app) {
    auto options = std::make_shared<MergeOptions>();
    auto* cmd = app.add_subcommand(
        "merge", "combine the --shard folders of one `wonder eval` sweep into its tables");
    cmd->add_option("shards", options->inputs, "the shard folders (the --out of each shard)")
        ->required();
    cmd->add_option("--out,-o", options->out, "output directory")->capture_default_str();
    cmd->add_flag("--partial", options->partial,
                  "write the tables of the episodes there are when some are missing");
    return {cmd, [options] {
                return cmd_merge(*options);
            }};
}

}  // namespace wonder_cli
