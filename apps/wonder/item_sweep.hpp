// A sweep of independent work items whose results are JSON values, run alone, as one shard of
// N (--shard i/N, combined later by `wonder merge`) or under `mpirun -n P` (issue 12). `wonder
// gap` and `wonder recall` are such sweeps: an item is one episode, its result the records the
// experiment drew from it, and the experiment's outputs are written from the results in item
// order by a function of them alone. So one process, P ranks, N merged shards and a resumed run
// write the same bytes: nothing depends on which process ran an item or when it finished.
//
// The folder of a sweep holds sweep.json (the manifest: command, identity, shard, item count)
// and items.jsonl, one line {"item": k, "result": ...} appended and flushed as each item
// finishes, so an interrupted sweep keeps what it finished and `--resume` runs the rest. Under
// mpirun every rank appends to items.rank-r.jsonl (one writer a file); rank 0 gathers the
// ranks' results in rank order at the end and rewrites items.jsonl in item order.
#ifndef WONDER_APPS_WONDER_ITEM_SWEEP_HPP
#define WONDER_APPS_WONDER_ITEM_SWEEP_HPP

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "common.hpp"
#include "mpi_world.hpp"
#include "sweep.hpp"

namespace wonder_cli {

//! The results of a sweep's finished items, by item index.
using ItemResults = std::map<std::size_t, Json>;

//! Which sweep a folder holds and which part of it this process runs.
struct ItemSweepSpec {
    std::string command;  //!< the subcommand ("gap", "recall"), recorded in the manifest
    Json identity;        //!< everything the items' results depend on
    std::size_t items = 0;
    std::filesystem::path out;
    Shard folder;  //!< --shard: the part of the sweep the folder holds
    bool resume = false;

    [[nodiscard]] Json manifest() const {
        return {{"command", command},
                {"sweep", identity},
                {"items", items},
                {"shard", {{"index", folder.index}, {"count", folder.count}}}};
    }
};

//! The lines of an items file as results, checked against the sweep's item count.
inline void read_item_lines(const std::filesystem::path& file,
                            std::size_t items,
                            ItemResults& into) {
    for (Json& row : read_json_lines(file)) {
        if (!row.contains("item") || !row.at("item").is_number_unsigned() ||
            !row.contains("result")) {
            fail(ErrorCode::invalid_input, file.string(), ": a line without item and result");
        }
        const auto k = row.at("item").get<std::size_t>();
        if (k >= items) {
            fail(ErrorCode::invalid_input, file.string(), ": item ", k, " of a sweep of ", items);
        }
        into.insert_or_assign(k, std::move(row.at("result")));
    }
}

inline std::string item_lines(const ItemResults& results) {
    std::string text;
    for (const auto& [k, result] : results) {
        text += Json{{"item", k}, {"result", result}}.dump() + "\n";
    }
    return text;
}

//! The per-rank files of `out` whose names start with `stem`.rank-, sorted.
inline std::vector<std::filesystem::path> rank_files_of(const std::filesystem::path& out,
                                                        const std::string& stem) {
    std::vector<std::filesystem::path> files;
    if (std::filesystem::is_directory(out)) {
        for (const auto& entry : std::filesystem::directory_iterator(out)) {
            if (entry.path().filename().string().rfind(stem + ".rank-", 0) == 0) {
                files.push_back(entry.path());
            }
        }
    }
    std::sort(files.begin(), files.end());
    return files;
}

//! Runs the items of `spec` this process owns that are not finished yet: run(k) returns item
//! k's result, label(k) names it (progress, and the last line mpirun shows for a rank that
//! dies). Returns every finished result of the folder at rank 0 (alone: this process); the
//! other ranks get an empty map and should return without writing.
template <class Run, class Label>
ItemResults run_item_sweep(const ItemSweepSpec& spec, Run&& run, Label&& label, bool quiet) {
    namespace fs = std::filesystem;
    const MpiWorld& world = MpiWorld::get();
    if (world.parallel() && spec.folder.count != 1) {
        fail(ErrorCode::invalid_argument,
             "--shard under mpirun: the ranks already split the sweep; use one or the other");
    }
    const Shard work = world.parallel() ? Shard{static_cast<std::size_t>(world.rank()),
                                                static_cast<std::size_t>(world.size())}
                                        : spec.folder;
    const bool root = world.rank() == 0;
    const Json manifest = spec.manifest();
    const fs::path items_file = spec.out / "items.jsonl";
    const fs::path my_file =
        world.parallel() ? spec.out / ("items.rank-" + std::to_string(world.rank()) + ".jsonl")
                         : items_file;
    ItemResults finished;
    if (spec.resume && fs::exists(spec.out / "sweep.json")) {
        const Json old = read_manifest(spec.out);
        const std::string diff = first_difference(old.at("sweep"), spec.identity);
        if (old.at("command") != spec.command || !diff.empty() ||
            old.at("shard") != manifest.at("shard")) {
            fail(ErrorCode::invalid_argument, "--resume: ", spec.out.string(),
                 " holds another sweep (",
                 old.at("command") != spec.command ? "command"
                 : diff.empty()                    ? "shard"
                                                   : diff,
                 " differs); use another --out, or drop --resume to start it again");
        }
        read_item_lines(items_file, spec.items, finished);
        for (const auto& f : rank_files_of(spec.out, "items")) {
            read_item_lines(f, spec.items, finished);
        }
    }
    world.barrier();  // every rank has read the folder before rank 0 rewrites it
    if (root) {
        make_dir(spec.out);
        write_text(spec.out / "sweep.json", manifest.dump(1) + "\n");
        write_text(items_file, item_lines(finished));  // drops a last line cut short
        for (const auto& f : rank_files_of(spec.out, "items")) {
            fs::remove(f);
        }
    }
    world.barrier();
    const std::size_t first = work.begin(spec.items);
    const std::size_t last = work.end(spec.items);
    Progress progress(!quiet && root);
    std::size_t done = 0;
    for (std::size_t k = first; k < last; ++k) {
        done += finished.contains(k) ? 1 : 0;
    }
    for (std::size_t k = first; k < last; ++k) {
        if (finished.contains(k)) {
            continue;
        }
        const std::string name = label(k);
        if (world.parallel()) {
            // One write, so that the ranks' lines do not interleave.
            const std::string line = "wonder " + spec.command + ": rank " +
                                     std::to_string(world.rank()) + " of " +
                                     std::to_string(world.size()) + ": " + name + "\n";
            std::cerr.write(line.data(), static_cast<std::streamsize>(line.size()));
        }
        progress.show(done, last - first, name);
        Json result = run(k);
        append_json_line(my_file, Json{{"item", k}, {"result", result}});
        finished.insert_or_assign(k, std::move(result));
        ++done;
    }
    progress.show(done, last - first, "done");
    progress.finish();
    if (!world.parallel()) {
        return finished;
    }
    ItemResults mine;
    for (auto& [k, result] : finished) {
        if (k >= first && k < last) {
            mine.emplace(k, std::move(result));
        }
    }
    const auto gathered = world.gather(item_lines(mine));
    if (!root) {
        return {};
    }
    ItemResults all;
    for (const auto& [k, result] : finished) {  // resumed items of other ranks' blocks
        all.emplace(k, result);
    }
    for (const auto& text : gathered) {
        std::istringstream lines(text);
        for (std::string line; std::getline(lines, line);) {
            Json row = Json::parse(line);
            all.insert_or_assign(row.at("item").get<std::size_t>(), std::move(row.at("result")));
        }
    }
    write_text(items_file, item_lines(all));
    for (const auto& f : rank_files_of(spec.out, "items")) {
        fs::remove(f);
    }
    return all;
}

}  // namespace wonder_cli

#endif  // WONDER_APPS_WONDER_ITEM_SWEEP_HPP
