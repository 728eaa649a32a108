// Shared pieces of the wonder CLI: scene and episode options, argument parsing with messages
// that name the bad value, JSON of episode records, statistics and a progress bar.
#ifndef WONDER_APPS_WONDER_COMMON_HPP
#define WONDER_APPS_WONDER_COMMON_HPP

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <wonder/diagnostics/sequential.hpp>
#include <wonder/error.hpp>
#include <wonder/physics/city_generator.hpp>
#include <wonder/physics/io/scene_file.hpp>
#include <wonder/swarm/episode.hpp>
#include <wonder/swarm/methods.hpp>
#include <wonder/swarm/radio_environment.hpp>
#ifdef WONDER_HAVE_LEARNED
#include <wonder/harness/fingerprint.hpp>
#include <wonder/harness/learned_methods.hpp>
#include <wonder/harness/onboard_oracle.hpp>
#endif

namespace wonder_cli {

using namespace wonder::physics;
using namespace wonder::swarm;
using wonder::ErrorCode;
using wonder::detail::fail;
using Json = nlohmann::json;

//! Rejects a leading minus sign, which CLI11 2.1 would otherwise wrap around for unsigned
//! options (-1 becoming 2^64 - 1).
inline CLI::Validator non_negative() {
    return CLI::Validator(
        [](std::string& value) {
            const auto first = value.find_first_not_of(" \t");
            if (first != std::string::npos && value[first] == '-') {
                return "must be a non-negative integer (got " + value + ")";
            }
            return std::string{};
        },
        "UINT>=0");
}

// ---- Scenes -------------------------------------------------------------------------------------

//! Where a scene comes from: a file, or the procedural city of a seed.
struct SceneOptions {
    std::string file;              // .geojson/.json, .xml (Mitsuba), .ply, .obj
    std::uint64_t city_seed = 0;   // generated city when no file
    double cell = 2.0;             // service-grid cell, metres
    double size = 700.0;           // window edge, metres
    std::string window;            // "cx,cy" re-centres the scene on a size x size window
    std::string up_axis = "auto";  // mesh files: z, y, or auto (detect y-up files)

    void add_to(CLI::App& app) {
        app.add_option("--scene", file,
                       "scene file: GeoJSON footprints (.geojson/.json), Mitsuba XML (.xml), PLY "
                       "or OBJ mesh; default: the generated city of --city-seed");
        app.add_option("--city-seed", city_seed, "seed of the generated city (embedded default)")
            ->check(non_negative())
            ->capture_default_str();
        app.add_option("--cell", cell, "service-grid cell edge in metres (tab:params: 2)")
            ->capture_default_str();
        app.add_option("--size", size, "service window edge in metres (tab:params: 700)")
            ->capture_default_str();
        app.add_option("--window", window,
                       "re-centre on the window centred at \"x,y\" metres (a mesh file's own "
                       "coordinates, turned z-up)");
        app.add_option("--up-axis", up_axis,
                       "mesh files: the axis that points up, z or y; auto reads z-up unless the "
                       "file looks y-up (Blender's OBJ export)")
            ->check(CLI::IsMember({"auto", "z", "y"}))
            ->capture_default_str();
    }

    void validate() const {
        if (!(cell > 0.0) || !std::isfinite(cell) || cell > size) {
            fail(ErrorCode::invalid_argument, "--cell must be > 0 and at most --size (got ", cell,
                 ")");
        }
        if (!(size > 0.0) || !std::isfinite(size)) {
            fail(ErrorCode::invalid_argument, "--size must be > 0 (got ", size, ")");
        }
        if (!file.empty() && !std::filesystem::exists(file)) {
            fail(ErrorCode::io_error, "scene file '", file, "' does not exist");
        }
    }
};

inline std::vector<double> parse_numbers(const std::string& text, const std::string& what) {
    std::vector<double> out;
    std::stringstream in(text);
    std::string part;
    while (std::getline(in, part, ',')) {
        std::size_t used = 0;
        double v = 0.0;
        try {
            v = std::stod(part, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != part.size() || !std::isfinite(v)) {
            fail(ErrorCode::invalid_argument, what, ": '", part, "' is not a number");
        }
        out.push_back(v);
    }
    return out;
}

//! Loads or generates the scene. A file is loaded on the --window already, so that the
//! loader's checks (service cells, gateway) apply to the window asked for; the window is then
//! cut in scene coordinates, which differ from the file's by the recentring offset.
inline Scene make_scene(const SceneOptions& o, LoadReport* report = nullptr) {
    o.validate();
    std::optional<Point2> centre;
    if (!o.window.empty()) {
        const auto c = parse_numbers(o.window, "--window");
        if (c.size() != 2) {
            fail(ErrorCode::invalid_argument, "--window needs \"x,y\" (got '", o.window, "')");
        }
        centre = Point2{c[0], c[1]};
    }
    Scene scene;
    Vec3 offset{0.0, 0.0, 0.0};
    if (o.file.empty()) {
        CityParams p;
        p.cell = o.cell;
        p.size = o.size;
        scene = generate_city(o.city_seed, p);
    } else {
        LoadOptions lo;
        lo.cell = o.cell;
        lo.grid_size = o.size;
        lo.grid_centre = centre;
        if (o.up_axis != "auto") {
            lo.up_axis = o.up_axis == "y" ? UpAxis::y : UpAxis::z;
        }
        LoadedScene loaded = load_scene(o.file, lo);
        offset = loaded.report.recentre_offset;
        if (report != nullptr) {
            *report = loaded.report;
        }
        scene = std::move(loaded.scene);
    }
    if (centre) {
        scene = window(scene, (*centre)[0] - offset.x, (*centre)[1] - offset.y, o.size);
    }
    return scene;
}

//! A split's generated scenes (seeds from split_seeds), the first `count` (0: all).
inline std::vector<std::uint64_t> split_scene_seeds(const std::string& split, std::size_t count) {
    Split s = Split::test;
    if (split == "train") {
        s = Split::train;
    } else if (split == "validation") {
        s = Split::validation;
    } else if (split != "test") {
        fail(ErrorCode::invalid_argument, "--split must be train, validation or test (got '", split,
             "')");
    }
    auto seeds = split_seeds(s);
    if (count > 0 && count < seeds.size()) {
        seeds.resize(count);
    }
    return seeds;
}

//! "0-5", "0,2,4" or "3" -> seeds.
inline std::vector<std::uint64_t> parse_seed_list(const std::string& text) {
    std::vector<std::uint64_t> out;
    std::stringstream in(text);
    std::string part;
    const auto number = [&](const std::string& s) {
        std::size_t used = 0;
        unsigned long long v = 0;
        try {
            v = std::stoull(s, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != s.size() || s.find('-') != std::string::npos) {
            fail(ErrorCode::invalid_argument, "--seeds: '", s,
                 "' is not a non-negative integer (expected e.g. 0-5 or 0,1,2)");
        }
        return static_cast<std::uint64_t>(v);
    };
    while (std::getline(in, part, ',')) {
        const auto dash = part.find('-', 1);
        if (dash != std::string::npos) {
            const auto a = number(part.substr(0, dash));
            const auto b = number(part.substr(dash + 1));
            if (b < a) {
                fail(ErrorCode::invalid_argument, "--seeds: range '", part, "' is empty");
            }
            for (auto s = a; s <= b; ++s) {
                out.push_back(s);
            }
        } else {
            out.push_back(number(part));
        }
    }
    if (out.empty()) {
        fail(ErrorCode::invalid_argument, "--seeds is empty");
    }
    return out;
}

// ---- Episode options ----------------------------------------------------------------------------

//! Episode and method parameters shared by run, eval and gap. Counts are read as signed so that
//! a negative value gets a message naming it rather than a wrapped-around huge number.
struct EpisodeOptions {
    long long uavs = 10;
    long long warmup = 15;
    long long steps = 30;
    long long horizon = 5;
    long long k_c = 3;
    long long k_dep = 2;
    long long rounds = 3;
    long long threads = 0;
    std::string propagation = "default";  //!< a Propagation preset (physics/propagation.hpp)
    std::string materials;                //!< paper, scene or itu; empty: the preset's
    long long reflection_order = 0;       //!< 1..3 overrides the preset's; 0 keeps it
    double link_loss = 0.0;  //!< loss probability of every A2A delivery in negotiations
    std::string commit_rule = "silent_consent";  //!< or every_ballot (safe over lossy links)
    //! Folder of the learned methods' model files (wonder.wnn, wonder-stage2.wnn,
    //! wonder-dr.wnn); default: the weights shipped with wonder.
    std::string models = default_models_dir();
    std::string model;         //!< overrides models/wonder.wnn
    std::string stage2_model;  //!< overrides models/wonder-stage2.wnn
    std::string dr_model;      //!< overrides models/wonder-dr.wnn
    std::string mappo_model;   //!< overrides models/mappo.wnn
    std::string magi_model;    //!< overrides models/magi.wnn

#ifdef WONDER_HAVE_LEARNED
    //! The --*-model option of a role's file (empty: model_path is <models>/ and its file name).
    [[nodiscard]] const std::string& model_option(wonder::harness::ModelRole role) const {
        using wonder::harness::ModelRole;
        switch (role) {
            case ModelRole::wonder:
                return model;
            case ModelRole::stage2:
                return stage2_model;
            case ModelRole::direct_ranking:
                return dr_model;
            case ModelRole::mappo:
                return mappo_model;
            case ModelRole::magi:
                return magi_model;
        }
        return model;
    }
    //! Where a role's file is read from: its --*-model option, else the models folder's file.
    [[nodiscard]] std::filesystem::path model_path(wonder::harness::ModelRole role) const {
        const std::string& option = model_option(role);
        return option.empty()
                   ? std::filesystem::path(models) /
                         std::filesystem::path(wonder::harness::model_file_name(role).file)
                   : std::filesystem::path(option);
    }
#endif

    static std::string default_models_dir() {
#ifdef WONDER_MODELS_DIR
        return WONDER_MODELS_DIR;
#else
        return "models";
#endif
    }

    void add_to(CLI::App& app) {
        app.add_option("--models", models,
                       "folder of the learned methods' model files (wonder.wnn, "
                       "wonder-stage2.wnn, wonder-dr.wnn)")
            ->capture_default_str();
        app.add_option("--model", model, "model file of `wonder` (instead of <models>/wonder.wnn)");
        app.add_option(
            "--stage2-model", stage2_model,
            "model file of wonder-no-alternating (instead of <models>/wonder-stage2.wnn)");
        app.add_option("--dr-model", dr_model,
                       "model file of wonder-dr (instead of <models>/wonder-dr.wnn)");
        app.add_option("--mappo-model", mappo_model,
                       "model file of mappo (instead of <models>/mappo.wnn, as `wonder "
                       "train-mappo` writes it)");
        app.add_option("--magi-model", magi_model,
                       "model file of magi (instead of <models>/magi.wnn, as `wonder "
                       "train-magi` writes it)");
        app.add_option("--uavs", uavs, "number of UAVs N")->capture_default_str();
        app.add_option("--warmup", warmup, "flocking warm-up steps T_w")->capture_default_str();
        app.add_option("--steps", steps, "steps of the evaluated method T_l")
            ->capture_default_str();
        app.add_option("--horizon", horizon, "synchronisation period H (steps per plan)")
            ->capture_default_str();
        app.add_option("--k-c", k_c, "K_c, proposals kept per reduction")->capture_default_str();
        app.add_option("--k-dep", k_dep, "K_dep, relay depth in subgraph hops")
            ->capture_default_str();
        app.add_option("--rounds", rounds, "R, negotiation rounds")->capture_default_str();
        app.add_option("--link-loss", link_loss,
                       "probability that a negotiation message to one neighbour is lost "
                       "(seeded per decision; docs/robustness.md)")
            ->capture_default_str();
        app.add_option("--commit-rule", commit_rule,
                       "silent_consent (the paper's) or every_ballot (safe over lossy links)")
            ->check(CLI::IsMember({"silent_consent", "every_ballot"}))
            ->capture_default_str();
        app.add_option("--threads", threads, "ray-tracing threads (0: all cores)")
            ->capture_default_str();
        app.add_option("--propagation", propagation,
                       "A2G mechanisms: default (LoS, one reflection, transmission, rooftop "
                       "diffraction), sionna (Sionna RT's radio-map defaults: up to 3 "
                       "reflections, no diffraction; slow), first-order (the field before "
                       "issue 10)")
            ->capture_default_str();
        app.add_option("--materials", materials,
                       "material model: paper (height rule, constant coefficients), scene (the "
                       "file's materials, constant coefficients; the default), itu (P.2040)");
        app.add_option("--reflection-order", reflection_order,
                       "most reflections per path, 1-3 (default: the preset's)");
    }

    static std::size_t count(long long v, const char* name, long long lo, long long hi) {
        if (v < lo || v > hi) {
            fail(ErrorCode::invalid_argument, name, " must be between ", lo, " and ", hi, " (got ",
                 v, ")");
        }
        return static_cast<std::size_t>(v);
    }

    [[nodiscard]] EpisodeConfig config(std::uint64_t seed) const {
        EpisodeConfig c;
        c.uavs = count(uavs, "--uavs", 1, 1000);
        c.warmup_steps = count(warmup, "--warmup", 0, 100000);
        c.method_steps = count(steps, "--steps", 0, 100000);
        c.seed = seed;
        return c;
    }
    [[nodiscard]] MethodOptions method_options() const {
        MethodOptions o;
        o.negotiation.k_c = count(k_c, "--k-c", 1, 65535);
        o.negotiation.k_dep = count(k_dep, "--k-dep", 0, 1024);
        o.negotiation.rounds = count(rounds, "--rounds", 0, 65535);
        o.negotiation.commit_rule = commit_rule == "every_ballot"
                                        ? wonder::CommitRule::every_ballot
                                        : wonder::CommitRule::silent_consent;
        if (!(link_loss >= 0.0 && link_loss <= 1.0)) {  // also NaN
            fail(ErrorCode::invalid_argument, "--link-loss must be a probability in [0, 1] (got ",
                 link_loss, ")");
        }
        if (link_loss > 0.0) {
            wonder::LinkFaults faults;
            faults.loss = link_loss;
            o.link_faults = faults;
        }
        return o;
    }
    [[nodiscard]] RadioEnvironmentParams env_params() const {
        RadioEnvironmentParams p;
        p.mobility.horizon = count(horizon, "--horizon", 1, 16);
        p.threads = count(threads, "--threads", 0, 256);
        p.a2g.propagation = Propagation::from_name(propagation);
        if (!materials.empty()) {
            p.a2g.propagation.materials = material_model_from_name(materials);
        }
        if (reflection_order != 0) {
            p.a2g.propagation.reflection_order =
                static_cast<int>(count(reflection_order, "--reflection-order", 1, 3));
            p.a2g.propagation.max_depth =
                std::max(p.a2g.propagation.max_depth, p.a2g.propagation.reflection_order);
        }
        p.a2g.propagation.validate();
        return p;
    }
    void validate() const {
        (void)config(0);
        (void)method_options();
        (void)env_params();
    }
};

#ifdef WONDER_HAVE_LEARNED
//! A role's model file read by `load` (harness::load_bundle, harness::load_mappo_bundle) from
//! its explicit --*-model file (which must exist and load) or the models folder's file (which
//! may be missing, and which only warns when it does not load: a stale file in the folder must
//! not stop the methods that do not need it); warns on stderr when it was trained under another
//! configuration.
template <class Load>
auto load_model_bundle(const EpisodeOptions& o,
                       wonder::harness::ModelRole role,
                       const std::string& fingerprint,
                       Load load) -> std::optional<decltype(load(std::filesystem::path{}))> {
    const std::filesystem::path path = o.model_path(role);
    decltype(load(path)) b;
    if (o.model_option(role).empty()) {
        if (!std::filesystem::exists(path)) {
            return std::nullopt;
        }
        try {
            b = load(path);
        } catch (const wonder::Error& e) {
            std::cerr << "wonder: warning: " << e.what()
                      << "\n  the methods that need it are unavailable\n";
            return std::nullopt;
        }
    } else {
        b = load(path);
    }
    const auto it = b.metadata.find("fingerprint");
    if (it == b.metadata.end()) {
        std::cerr << "wonder: warning: " << path.string()
                  << " records no simulator configuration\n";
    } else {
        const auto diff = wonder::harness::fingerprint_differences(it->second, fingerprint);
        if (!diff.empty()) {
            std::cerr << "wonder: warning: " << path.string()
                      << " was trained under another simulator configuration:";
            for (const auto& d : diff) {
                std::cerr << "\n  " << d;
            }
            std::cerr << "\n";
        }
    }
    return b;
}

//! A WONDER bundle (load_model_bundle of harness::load_bundle).
inline std::optional<wonder::harness::LearnedBundle> load_learned(const EpisodeOptions& o,
                                                                  wonder::harness::ModelRole role,
                                                                  const std::string& fingerprint) {
    return load_model_bundle(o, role, fingerprint, [](const std::filesystem::path& p) {
        return wonder::harness::load_bundle(p);
    });
}
#endif

//! The built-in methods, and the learned ones whose model files are found (EpisodeOptions).
inline MethodRegistry method_registry(const EpisodeOptions& o, double cell = 2.0) {
    MethodRegistry registry = builtin_methods();
#ifdef WONDER_HAVE_LEARNED
    const std::string fingerprint = wonder::harness::simulator_fingerprint(o.env_params(), cell);
    using wonder::harness::ModelRole;
    wonder::harness::LearnedModelFiles files;
    files.wonder = load_learned(o, ModelRole::wonder, fingerprint);
    files.stage2 = load_learned(o, ModelRole::stage2, fingerprint);
    files.direct_ranking = load_learned(o, ModelRole::direct_ranking, fingerprint);
    files.mappo = load_model_bundle(
        o, ModelRole::mappo, fingerprint,
        [](const std::filesystem::path& p) { return wonder::harness::load_mappo_bundle(p); });
    files.magi = load_model_bundle(
        o, ModelRole::magi, fingerprint,
        [](const std::filesystem::path& p) { return wonder::harness::load_magi_bundle(p); });
    wonder::harness::add_learned_methods(registry, files);
    wonder::harness::add_onboard_oracle_methods(registry);
#else
    if (!o.model.empty() || !o.stage2_model.empty() || !o.dr_model.empty() ||
        !o.mappo_model.empty() || !o.magi_model.empty()) {
        fail(ErrorCode::invalid_argument,
             "--model, --stage2-model, --dr-model, --mappo-model, --magi-model: this build has "
             "no learned "
             "methods "
             "(configure with WONDER_WITH_NN=ON)");
    }
#endif
    return registry;
}

//! The method `wonder run` runs without --method: the learned WONDER when its weights are
//! there, else WONDER (oracle).
inline std::string default_method(const MethodRegistry& registry) {
    return registry.contains("wonder") ? "wonder" : "wonder-oracle";
}

//! Throws naming the method when the registry lacks it.
inline void check_method(const MethodRegistry& registry, const std::string& name) {
    if (!registry.contains(name)) {
        std::string hint;
#ifdef WONDER_HAVE_LEARNED
        if (const auto role = wonder::harness::model_role_of(name)) {
            hint = "; " + name + " needs its model file " +
                   std::string(wonder::harness::model_file_name(*role).file) +
                   " in --models DIR, or the file given by its --*-model option (`wonder "
                   "train`, `train-mappo` or `train-magi` writes it; scripts/train-models.sh "
                   "writes all five)";
        }
#endif
        fail(ErrorCode::invalid_argument, "unknown method '", name,
             "' (known: ", registry.joined_names(), ")", hint);
    }
}

// ---- JSON ---------------------------------------------------------------------------------------

inline Json metrics_json(const Metrics& m) {
    Json raw = Json::object();
    Json norm = Json::object();
    for (std::size_t k = 0; k < metric_count; ++k) {
        raw[metric_names[k]] = m.raw[k];
        norm[metric_names[k]] = m.normalised[k];
    }
    return Json{{"raw", raw},
                {"normalised", norm},
                {"score", m.score},
                {"mean_sinr_db", m.mean_sinr_db},
                {"rate_p5_bps", m.rate_p5},
                {"cells", m.cells}};
}

inline Json stats_json(const DecisionStats& s) {
    Json j{{"negotiated", s.negotiated},
           {"commits", s.commits},
           {"rounds", s.rounds},
           {"proposals", s.proposals},
           {"bits", s.bits},
           {"moved", s.moved},
           {"evaluations", s.evaluations},
           {"repaired", s.repaired},
           {"dropped", s.dropped},
           {"planned_connectivity", s.planned_connectivity}};
    j["planned_score"] = std::isnan(s.planned_score) ? Json(nullptr) : Json(s.planned_score);
    return j;
}

inline Json step_json(const StepRecord& r) {
    Json pos = Json::array();
    Json xy = Json::array();
    for (std::size_t i = 0; i < r.positions.size(); ++i) {
        pos.push_back({r.positions[i].ix, r.positions[i].iy});
        xy.push_back({r.xy[i][0], r.xy[i][1]});
    }
    Json links = Json::array();
    for (const auto& [a, b] : r.links) {
        links.push_back({a, b});
    }
    Json j{{"t", r.step},
           {"phase", to_string(r.phase)},
           {"sync", r.sync},
           {"lattice", pos},
           {"xy", xy},
           {"links", links},
           {"roots", r.roots},
           {"connected", r.connected},
           {"metrics", metrics_json(r.metrics)},
           {"score", r.metrics.score},
           {"connectivity", r.connectivity}};
    if (r.decision) {
        j["decision"] = stats_json(r.stats);
    }
    return j;
}

inline Json episode_json(const EpisodeResult& e) {
    Json steps = Json::array();
    for (const auto& s : e.steps) {
        steps.push_back(step_json(s));
    }
    return Json{{"scene", e.scene},
                {"method", e.method},
                {"seed", e.config.seed},
                {"uavs", e.config.uavs},
                {"warmup_steps", e.config.warmup_steps},
                {"method_steps", e.config.method_steps},
                {"connected_at_every_sync", e.connected_at_every_sync()},
                {"min_sync_connectivity", e.min_sync_connectivity()},
                {"final", metrics_json(e.final_state().metrics)},
                {"steps", steps}};
}

inline void write_text(const std::filesystem::path& path, const std::string& text) {
    std::ofstream out(path);
    if (!out) {
        fail(ErrorCode::io_error, "cannot write '", path.string(), "'");
    }
    out << text;
    if (!out) {
        fail(ErrorCode::io_error, "writing '", path.string(), "' failed");
    }
}

inline void make_dir(const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
        fail(ErrorCode::io_error, "cannot create output directory '", dir.string(),
             "': ", ec.message());
    }
}

// ---- Progress and statistics
// ---------------------------------------------------------------------

//! A one-line progress bar on stderr.
class Progress {
public:
    explicit Progress(bool enabled) : enabled_(enabled), start_(Clock::now()) {}

    void show(std::size_t done, std::size_t total, const std::string& tail) {
        if (!enabled_) {
            return;
        }
        const std::size_t width = 30;
        const std::size_t fill = total == 0 ? width : std::min(width, done * width / total);
        std::fprintf(stderr, "\r[%s%s] %zu/%zu %6.1f s  %s   ", std::string(fill, '#').c_str(),
                     std::string(width - fill, '.').c_str(), done, total, seconds(), tail.c_str());
        std::fflush(stderr);
    }
    void finish() {
        if (enabled_) {
            std::fprintf(stderr, "\n");
        }
    }
    [[nodiscard]] double seconds() const {
        return std::chrono::duration<double>(Clock::now() - start_).count();
    }

private:
    using Clock = std::chrono::steady_clock;
    bool enabled_;
    Clock::time_point start_;
};

//! Mean and 95 % CI half-width (NaN half-width for a single value).
struct Stat {
    double mean = 0.0;
    double half = 0.0;
    std::size_t n = 0;
};

inline Stat stat_of(const std::vector<double>& v) {
    Stat s;
    s.n = v.size();
    if (v.empty()) {
        s.mean = s.half = std::nan("");
        return s;
    }
    const auto ci = wonder::diagnostics::mean_ci95(v);
    s.mean = ci.mean;
    s.half = v.size() > 1 ? ci.half_width : std::nan("");
    return s;
}

inline std::string fmt_stat(const Stat& s, const char* f) {
    char a[64];
    char b[64];
    std::snprintf(a, sizeof a, f, s.mean);
    if (std::isnan(s.half)) {
        return a;
    }
    std::snprintf(b, sizeof b, f, s.half);
    return std::string(a) + " ± " + b;
}

}  // namespace wonder_cli

#endif  // WONDER_APPS_WONDER_COMMON_HPP
