// The tables of a `wonder eval` sweep (tab:ablation_results): its columns, its episodes in the
// sweep's fixed order, and the files written from them. Shared by `wonder eval`, which runs the
// episodes, and `wonder merge`, which combines the shards of a sweep (sweep.hpp), so that both
// write the same bytes for the same episodes.
#ifndef WONDER_APPS_WONDER_EVAL_TABLES_HPP
#define WONDER_APPS_WONDER_EVAL_TABLES_HPP

#include <cmath>
#include <compare>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "common.hpp"
#include "render.hpp"
#include "sweep.hpp"

namespace wonder_cli {

//! The columns of tab:ablation_results, from a final state.
struct Column {
    const char* name;
    const char* format;
    double (*value)(const EpisodeResult&);
};

inline const std::vector<Column>& columns() {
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

//! The position of an episode in a sweep's fixed order (scene of the split, seed, method).
struct EpisodeKey {
    std::size_t scene = 0;
    std::size_t seed = 0;
    std::size_t method = 0;
    auto operator<=>(const EpisodeKey&) const = default;
};

//! The finished episodes of an eval sweep in its fixed order: per key, the row written to
//! episodes.jsonl (scene, scene_seed, seed, method, one entry per column).
using EpisodeRows = std::map<EpisodeKey, Json>;

//! The rows as JSON lines, in key order (the content of episodes.jsonl).
inline std::string json_lines(const EpisodeRows& rows) {
    std::string text;
    for (const auto& [key, row] : rows) {
        text += row.dump() + "\n";
    }
    return text;
}

//! The key of a stored row within the sweep `id`; throws naming the file on a row that does
//! not belong to it.
inline EpisodeKey key_of(const Json& row, const Json& id, const std::string& where) {
    const auto index = [&](const char* field, const char* list) -> std::size_t {
        if (!row.contains(field)) {
            fail(ErrorCode::invalid_input, where, ": an episode row lacks '", field, "'");
        }
        const auto& values = id.at(list);
        for (std::size_t k = 0; k < values.size(); ++k) {
            if (values[k] == row.at(field)) {
                return k;
            }
        }
        fail(ErrorCode::invalid_input, where, ": episode ", row.dump(),
             " is not an item of this sweep (", field, " not in its ", list, ")");
    };
    return {index("scene_seed", "scene_seeds"), index("seed", "seeds"), index("method", "methods")};
}

//! What write_eval_tables wrote: the caption and Markdown table, and table.json's content.
struct EvalTables {
    std::string markdown;
    Json json;
};

//! table.md, table.csv, table.json and episodes.csv of the sweep `id` from its rows: the same
//! bytes whoever ran the episodes and in whatever order they finished.
inline EvalTables write_eval_tables(const std::filesystem::path& out,
                                    const Json& id,
                                    const EpisodeRows& rows) {
    const auto methods = id.at("methods").get<std::vector<std::string>>();
    std::map<std::string, std::vector<std::vector<double>>> values;  // method -> column -> values
    for (const auto& m : methods) {
        values[m].assign(columns().size(), {});
    }
    std::string episodes_csv = "scene,seed,method";
    for (const auto& c : columns()) {
        episodes_csv += std::string(",\"") + c.name + "\"";
    }
    episodes_csv += "\n";
    Json episodes = Json::array();
    for (const auto& [key, row] : rows) {
        const auto& m = row.at("method").get_ref<const std::string&>();
        episodes_csv += row.at("scene").get<std::string>() + "," +
                        std::to_string(row.at("seed").get<std::uint64_t>()) + "," + m;
        for (std::size_t c = 0; c < columns().size(); ++c) {
            const double v = json_number(row.at(columns()[c].name), columns()[c].name);
            values[m][c].push_back(v);
            episodes_csv += ',';
            episodes_csv += fmt("%.6g", v);
        }
        episodes_csv += "\n";
        episodes.push_back(row);
    }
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
    const std::size_t scenes = id.at("scene_seeds").size();
    const std::size_t final_step = id.at("episode").at("warmup").get<std::size_t>() +
                                   id.at("episode").at("steps").get<std::size_t>();
    const std::string caption = "Closed-loop evaluation: " + std::to_string(scenes) +
                                " scene(s) of the " + id.at("split").get<std::string>() +
                                " split x " + std::to_string(id.at("seeds").size()) +
                                " seed(s); mean ± 95 % CI half-width over episodes; final state "
                                "t=" +
                                std::to_string(final_step) + ".\n\n";
    write_text(out / "table.md", caption + md);
    write_text(out / "table.csv", csv);
    write_text(out / "episodes.csv", episodes_csv);
    const Json all{{"split", id.at("split")}, {"scenes", id.at("scene_seeds")},
                   {"seeds", id.at("seeds")}, {"methods", id.at("methods")},
                   {"table", table},          {"episodes", episodes}};
    write_text(out / "table.json", all.dump(1) + "\n");
    return {caption + md, all};
}

}  // namespace wonder_cli

#endif  // WONDER_APPS_WONDER_EVAL_TABLES_HPP
