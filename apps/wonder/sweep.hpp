// Sweeps cut into work items (issue 12): which items a shard (--shard i/N) runs, the episode
// file that lets an interrupted sweep resume, and the manifest that says which sweep a folder
// holds, so that `wonder merge` only combines shards of one sweep. The outputs of a sweep are
// a function of its episodes in a fixed order (scene of the split, then seed, then method),
// never of the order they finished in, so one process, N shards merged, or a resumed run
// write the same bytes.
#ifndef WONDER_APPS_WONDER_SWEEP_HPP
#define WONDER_APPS_WONDER_SWEEP_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <wonder/version.hpp>

#include "common.hpp"

namespace wonder_cli {

//! One of `count` shards of a sweep of `items` work items in their fixed order: the shard owns
//! the contiguous block [index * items / count, (index + 1) * items / count). Contiguous, so
//! that a shard's items share scenes (eval's items are (scene, seed) in scene-major order: a
//! shard keeps a scene's gain-map cache warm across its seeds and methods), and blocks differ
//! in size by at most one item.
struct Shard {
    std::size_t index = 0;
    std::size_t count = 1;

    [[nodiscard]] std::size_t begin(std::size_t items) const noexcept {
        return index * items / count;
    }
    [[nodiscard]] std::size_t end(std::size_t items) const noexcept {
        return (index + 1) * items / count;
    }
    [[nodiscard]] bool owns(std::size_t item, std::size_t items) const noexcept {
        return item >= begin(items) && item < end(items);
    }
    [[nodiscard]] std::string text() const {
        return std::to_string(index) + "/" + std::to_string(count);
    }
};

//! Parses "i/N" with 0 <= i < N <= 100000; throws naming --shard otherwise.
inline Shard parse_shard(const std::string& text) {
    // One pass: digits, a slash, digits; anything else is the one error below.
    const auto slash = text.find('/');
    const auto digits = [](const std::string& part) {
        return !part.empty() && part.size() <= 6 &&
               part.find_first_not_of("0123456789") == std::string::npos;
    };
    if (slash == std::string::npos || !digits(text.substr(0, slash)) ||
        !digits(text.substr(slash + 1))) {
        fail(ErrorCode::invalid_argument, "--shard: expected i/N with 0 <= i < N (got '", text,
             "')");
    }
    const long long i = std::stoll(text.substr(0, slash));
    const long long n = std::stoll(text.substr(slash + 1));
    if (n < 1 || n > 100000 || i >= n) {
        fail(ErrorCode::invalid_argument, "--shard: expected i/N with 0 <= i < N (got '", text,
             "')");
    }
    return {static_cast<std::size_t>(i), static_cast<std::size_t>(n)};
}

//! FNV-1a of a file's bytes, as 16 hex digits (identifies model files in a manifest).
inline std::string file_digest(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        fail(ErrorCode::invalid_input, "cannot read ", path.string());
    }
    std::uint64_t h = 0xCBF29CE484222325ULL;
    char c = 0;
    while (in.get(c)) {
        h = (h ^ static_cast<unsigned char>(c)) * 0x100000001B3ULL;
    }
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
    return hex;
}

//! A double as JSON: NaN and infinities, which JSON lacks, as the strings "nan", "inf", "-inf".
inline Json number_json(double v) {
    if (std::isnan(v)) {
        return "nan";
    }
    if (std::isinf(v)) {
        return v > 0 ? "inf" : "-inf";
    }
    return v;
}

//! The inverse of number_json; throws naming `what` on anything else.
inline double json_number(const Json& j, const std::string& what) {
    if (j.is_number()) {
        return j.get<double>();
    }
    if (j.is_string()) {
        const auto s = j.get<std::string>();
        if (s == "nan") {
            return std::numeric_limits<double>::quiet_NaN();
        }
        if (s == "inf" || s == "-inf") {
            return s == "inf" ? std::numeric_limits<double>::infinity()
                              : -std::numeric_limits<double>::infinity();
        }
    }
    fail(ErrorCode::invalid_input, what, ": expected a number, got ", j.dump());
}

//! Appends one JSON object as a line and flushes it: a sweep killed at any moment leaves every
//! finished episode on disk, and at worst a last line cut short.
inline void append_json_line(const std::filesystem::path& path, const Json& row) {
    std::ofstream out(path, std::ios::app | std::ios::binary);
    out << row.dump() << '\n';
    out.flush();
    if (!out) {
        fail(ErrorCode::invalid_input, "cannot write ", path.string());
    }
}

//! The objects of a JSON-lines file. A last line that does not parse (a write cut short) is
//! dropped with a warning; a bad line before it is an error naming the file and line.
inline std::vector<Json> read_json_lines(const std::filesystem::path& path) {
    std::vector<Json> rows;
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return rows;
    }
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::size_t line_no = 0;
    std::size_t at = 0;
    while (at < text.size()) {
        const auto end = text.find('\n', at);
        const bool last = end == std::string::npos;
        const std::string line = text.substr(at, last ? std::string::npos : end - at);
        at = last ? text.size() : end + 1;
        ++line_no;
        if (line.empty()) {
            continue;
        }
        Json row = Json::parse(line, nullptr, false);
        if (row.is_discarded() || !row.is_object()) {
            if (last) {
                std::cerr << "wonder: warning: " << path.string() << " line " << line_no
                          << " is incomplete (an interrupted write): dropped\n";
                break;
            }
            fail(ErrorCode::invalid_input, path.string(), " line ", line_no,
                 " is not a JSON object");
        }
        rows.push_back(std::move(row));
    }
    return rows;
}

//! The digests of the model files that `methods` load, as found, each under its role's key
//! (harness/model_files.hpp). Only those: shipping or retraining another method's file must not
//! make a finished sweep of `wonder` unresumable.
inline Json model_digests(const EpisodeOptions& e, const std::vector<std::string>& methods) {
    Json models = Json::object();
#ifdef WONDER_HAVE_LEARNED
    using wonder::harness::model_role_of;
    // A method neither built in nor in the table records every file (the safe side).
    const MethodRegistry builtin = builtin_methods();
    const bool all = std::any_of(methods.begin(), methods.end(), [&](const std::string& m) {
        return !model_role_of(m) && !builtin.contains(m);
    });
    for (const auto& f : wonder::harness::model_file_names) {
        const bool wanted =
            all || std::any_of(methods.begin(), methods.end(),
                               [&](const std::string& m) { return model_role_of(m) == f.role; });
        const std::filesystem::path path = e.model_path(f.role);
        if (wanted && std::filesystem::exists(path)) {
            models[std::string(f.key)] = file_digest(path);
        }
    }
#else
    (void)e;
    (void)methods;  // a build without learned methods loads no model file
#endif
    return models;
}

//! Whether two manifests' model digests describe the same files: equal on every file both
//! name, and one names all the other does. Manifests written before model_digests kept to the
//! sweep's own methods name every file of the folder; they still match a sweep whose files are
//! unchanged.
inline bool same_models(const Json& a, const Json& b) {
    const Json& small = a.size() <= b.size() ? a : b;
    const Json& large = a.size() <= b.size() ? b : a;
    for (const auto& [key, value] : small.items()) {
        if (!large.contains(key) || large.at(key) != value) {
            return false;
        }
    }
    return true;
}

//! What every sweep's episodes depend on besides its work items: the version, the episode and
//! scene options, and the digests of the model files of the learned methods among `methods`.
//! Shards of one sweep, and a run resumed in its folder, must agree on all of it.
inline Json episode_identity(const SceneOptions& scene,
                             const EpisodeOptions& e,
                             const std::vector<std::string>& methods) {
    Json id{{"version", WONDER_VERSION},
            {"episode",
             {{"uavs", e.uavs},
              {"warmup", e.warmup},
              {"steps", e.steps},
              {"horizon", e.horizon},
              {"k_c", e.k_c},
              {"k_dep", e.k_dep},
              {"rounds", e.rounds},
              {"link_loss", e.link_loss},
              {"commit_rule", e.commit_rule},
              {"propagation", e.propagation},
              {"materials", e.materials},
              {"reflection_order", e.reflection_order}}},
            {"scene",
             {{"cell", scene.cell},
              {"size", scene.size},
              {"window", scene.window},
              {"up_axis", scene.up_axis}}}};
    const MethodRegistry builtin = builtin_methods();
    bool learned = false;
    for (const auto& m : methods) {
        learned = learned || !builtin.contains(m);
    }
    if (learned) {
        id["models"] = model_digests(e, methods);
    }
    return id;
}

//! The first key in which two manifests' "sweep" objects differ ("" when equal).
inline std::string first_difference(const Json& a, const Json& b) {
    for (const auto& [key, value] : a.items()) {
        if (key == "models" && b.contains(key) && value.is_object() && b.at(key).is_object()) {
            if (!same_models(value, b.at(key))) {
                return key;
            }
            continue;
        }
        if (!b.contains(key) || b.at(key) != value) {
            return key;
        }
    }
    for (const auto& [key, value] : b.items()) {
        if (!a.contains(key)) {
            return key;
        }
    }
    return "";
}

//! Reads a folder's manifest (sweep.json); throws naming the folder when it has none.
inline Json read_manifest(const std::filesystem::path& dir) {
    const auto path = dir / "sweep.json";
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        fail(ErrorCode::invalid_input, dir.string(), " holds no sweep.json (not the --out of ",
             "a sweep, or from an older build)");
    }
    Json j = Json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("sweep") || !j.contains("command") ||
        !j.contains("shard")) {
        fail(ErrorCode::invalid_input, path.string(), " is not a sweep manifest");
    }
    return j;
}

}  // namespace wonder_cli

#endif  // WONDER_APPS_WONDER_SWEEP_HPP
