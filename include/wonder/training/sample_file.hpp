//! @file sample_file.hpp
//! @brief Labelled situations for the world model, and their file format (`.wsd`).
//!
//! A situation is what one UAV scored during a real negotiation round: the swarm's positions,
//! the UAV, the commits it knew (its committed context), and for each of its candidates the
//! exact change of the seven normalised metrics, `eq:target_metric_change`, as the oracle
//! measured it. Features are not stored: they are a function of the scene, the positions and
//! the context (onboard/deployment_input.hpp), computed when a dataset is built, so the input
//! encoding can change without relabelling.
//!
//! File layout (little-endian; `wonder train` writes one file per (split, scene, episode seed)
//! under `<out>/samples/`, so an interrupted run keeps its finished files and skips them):
//! | field | type |
//! |---|---|
//! | magic | 8 bytes `WONDERSD` |
//! | version | u32 = 1 |
//! | split, behaviour, fingerprint | each u32 length + UTF-8 bytes |
//! | scene seed, episode seed | u64, u64 |
//! | uavs, metric count | u32, u32 (metric count = 7) |
//! | situation count | u64 |
//! | per situation: state index | u32 (decision state of the episode, 0-based) |
//! | positions | uavs x (i32 ix, i32 iy) |
//! | agent | u32 |
//! | context count, then per commit | u32; u32 agent, u32 candidate, u8 length, length x u8 actions |
//! | candidate count, then Delta mu | u32; count x 7 x f32 |
//! | checksum | u64 FNV-1a of every byte before it |
//! Every read checks the magic, version, sizes and checksum and throws wonder::Error naming the
//! file and what is wrong.
#ifndef WONDER_TRAINING_SAMPLE_FILE_HPP
#define WONDER_TRAINING_SAMPLE_FILE_HPP

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <wonder/core/file_read.hpp>
#include <wonder/core/ids.hpp>
#include <wonder/error.hpp>
#include <wonder/physics/metrics.hpp>
#include <wonder/swarm/mobility.hpp>

namespace wonder::training {

//! One commit of a situation's context.
struct ContextEntry {
    AgentId agent;
    CandidateIndex candidate;
    swarm::Trajectory trajectory;
    friend bool operator==(const ContextEntry&, const ContextEntry&) = default;
};

//! One labelled situation (file comment).
struct Situation {
    std::uint32_t state = 0;
    std::vector<swarm::LatticePoint> positions;
    AgentId agent;
    std::vector<ContextEntry> context;
    std::vector<std::array<float, physics::metric_count>> delta_mu;  //!< per candidate
    friend bool operator==(const Situation&, const Situation&) = default;
};

//! A file's worth of situations and where they come from.
struct SampleSet {
    std::string split;        //!< train, validation or test
    std::string behaviour;    //!< the method whose negotiations gave the contexts
    std::string fingerprint;  //!< the simulator configuration (training/fingerprint.hpp)
    std::uint64_t scene_seed = 0;
    std::uint64_t episode_seed = 0;
    std::uint32_t uavs = 0;
    std::vector<Situation> situations;
    friend bool operator==(const SampleSet&, const SampleSet&) = default;
};

namespace detail {

inline constexpr std::array<char, 8> sample_magic{'W', 'O', 'N', 'D', 'E', 'R', 'S', 'D'};
inline constexpr std::uint32_t sample_version = 1;

[[nodiscard]] inline std::uint64_t fnv1a(const std::string& bytes, std::size_t count) noexcept {
    std::uint64_t h = 0xCBF29CE484222325ULL;
    for (std::size_t i = 0; i < count; ++i) {
        h = (h ^ static_cast<unsigned char>(bytes[i])) * 0x100000001B3ULL;
    }
    return h;
}

class SampleWriter {
public:
    template <class T>
    void put(T value) {
        char raw[sizeof(T)];
        std::memcpy(raw, &value, sizeof(T));
        bytes_.append(raw, sizeof(T));
    }
    void put_string(const std::string& s) {
        put(static_cast<std::uint32_t>(s.size()));
        bytes_ += s;
    }
    [[nodiscard]] std::string& bytes() noexcept { return bytes_; }

private:
    std::string bytes_;
};

class SampleReader {
public:
    SampleReader(const std::string& bytes, std::string name)
        : bytes_(&bytes), name_(std::move(name)) {}
    template <class T>
    [[nodiscard]] T get(const char* what) {
        if (at_ + sizeof(T) > limit_) {
            wonder::detail::fail(ErrorCode::parse_error, name_, ": truncated at byte ", at_,
                                 " reading ", what);
        }
        T value;
        std::memcpy(&value, bytes_->data() + at_, sizeof(T));
        at_ += sizeof(T);
        return value;
    }
    [[nodiscard]] std::string get_string(const char* what) {
        const auto n = get<std::uint32_t>(what);
        if (n > limit_ - at_) {
            wonder::detail::fail(ErrorCode::parse_error, name_, ": ", what, " of ", n,
                                 " bytes runs past the end");
        }
        std::string s = bytes_->substr(at_, n);
        at_ += n;
        return s;
    }
    void limit(std::size_t end) noexcept { limit_ = end; }
    [[nodiscard]] std::size_t at() const noexcept { return at_; }
    [[nodiscard]] const std::string& name() const noexcept { return name_; }

private:
    const std::string* bytes_;
    std::string name_;
    std::size_t at_ = 0;
    std::size_t limit_ = 0;
};

}  // namespace detail

//! The bytes of a sample set (file comment).
[[nodiscard]] inline std::string encode_samples(const SampleSet& set) {
    detail::SampleWriter w;
    w.bytes().append(detail::sample_magic.data(), detail::sample_magic.size());
    w.put(detail::sample_version);
    w.put_string(set.split);
    w.put_string(set.behaviour);
    w.put_string(set.fingerprint);
    w.put(set.scene_seed);
    w.put(set.episode_seed);
    w.put(set.uavs);
    w.put(static_cast<std::uint32_t>(physics::metric_count));
    w.put(static_cast<std::uint64_t>(set.situations.size()));
    for (const Situation& s : set.situations) {
        if (s.positions.size() != set.uavs) {
            wonder::detail::fail(ErrorCode::invalid_argument, "a situation of ", s.positions.size(),
                                 " UAVs in a sample set of ", set.uavs);
        }
        w.put(s.state);
        for (const auto& p : s.positions) {
            w.put(p.ix);
            w.put(p.iy);
        }
        w.put(static_cast<std::uint32_t>(s.agent.value()));
        w.put(static_cast<std::uint32_t>(s.context.size()));
        for (const ContextEntry& c : s.context) {
            w.put(static_cast<std::uint32_t>(c.agent.value()));
            w.put(static_cast<std::uint32_t>(c.candidate.value()));
            w.put(c.trajectory.length);
            for (std::size_t k = 0; k < c.trajectory.length; ++k) {
                w.put(static_cast<std::uint8_t>(c.trajectory.actions[k]));
            }
        }
        w.put(static_cast<std::uint32_t>(s.delta_mu.size()));
        for (const auto& d : s.delta_mu) {
            for (const float v : d) {
                w.put(v);
            }
        }
    }
    const std::uint64_t sum = detail::fnv1a(w.bytes(), w.bytes().size());
    w.put(sum);
    return std::move(w.bytes());
}

//! A sample set from bytes; `name` names them in errors.
[[nodiscard]] inline SampleSet decode_samples(const std::string& bytes, const std::string& name) {
    if (bytes.size() < detail::sample_magic.size() + sizeof(std::uint64_t)) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": ", bytes.size(),
                             " bytes is too short for a sample file");
    }
    if (std::memcmp(bytes.data(), detail::sample_magic.data(), detail::sample_magic.size()) != 0) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": not a wonder sample file (magic)");
    }
    const std::size_t body = bytes.size() - sizeof(std::uint64_t);
    std::uint64_t stored = 0;
    std::memcpy(&stored, bytes.data() + body, sizeof(stored));
    if (stored != detail::fnv1a(bytes, body)) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": checksum mismatch (damaged file)");
    }
    detail::SampleReader r(bytes, name);
    r.limit(body);
    (void)r.get<std::array<char, 8>>("magic");
    const auto version = r.get<std::uint32_t>("version");
    if (version != detail::sample_version) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": sample file version ", version,
                             "; this build reads version ", detail::sample_version);
    }
    SampleSet set;
    set.split = r.get_string("split");
    set.behaviour = r.get_string("behaviour");
    set.fingerprint = r.get_string("fingerprint");
    set.scene_seed = r.get<std::uint64_t>("scene seed");
    set.episode_seed = r.get<std::uint64_t>("episode seed");
    set.uavs = r.get<std::uint32_t>("uav count");
    const auto metrics = r.get<std::uint32_t>("metric count");
    if (metrics != physics::metric_count) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": ", metrics,
                             " metrics per label (need ", physics::metric_count, ")");
    }
    const auto count = r.get<std::uint64_t>("situation count");
    // Every situation takes at least its fixed fields: a bound that stops absurd counts early.
    const std::size_t min_size = 4 + 8 * static_cast<std::size_t>(set.uavs) + 12;
    if (count > (body - r.at()) / min_size) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": ", count,
                             " situations cannot fit in the file");
    }
    set.situations.resize(count);
    for (Situation& s : set.situations) {
        s.state = r.get<std::uint32_t>("state index");
        s.positions.resize(set.uavs);
        for (auto& p : s.positions) {
            p.ix = r.get<std::int32_t>("position");
            p.iy = r.get<std::int32_t>("position");
        }
        s.agent = AgentId{r.get<std::uint32_t>("agent")};
        if (s.agent.index() >= set.uavs) {
            wonder::detail::fail(ErrorCode::parse_error, name, ": agent ", s.agent, " of ",
                                 set.uavs);
        }
        const auto contexts = r.get<std::uint32_t>("context count");
        if (contexts > set.uavs) {
            wonder::detail::fail(ErrorCode::parse_error, name, ": ", contexts, " commits for ",
                                 set.uavs, " UAVs");
        }
        s.context.resize(contexts);
        for (ContextEntry& c : s.context) {
            c.agent = AgentId{r.get<std::uint32_t>("commit agent")};
            c.candidate = CandidateIndex{r.get<std::uint32_t>("commit candidate")};
            c.trajectory.length = r.get<std::uint8_t>("trajectory length");
            if (c.trajectory.length > swarm::max_horizon || c.agent.index() >= set.uavs) {
                wonder::detail::fail(ErrorCode::parse_error, name, ": a commit of agent ", c.agent,
                                     " with a trajectory of ",
                                     static_cast<unsigned>(c.trajectory.length), " steps");
            }
            for (std::size_t k = 0; k < c.trajectory.length; ++k) {
                const auto a = r.get<std::uint8_t>("action");
                if (a >= swarm::action_count) {
                    wonder::detail::fail(ErrorCode::parse_error, name, ": action ",
                                         static_cast<unsigned>(a), " is not one of the ",
                                         swarm::action_count);
                }
                c.trajectory.actions[k] = static_cast<swarm::Action>(a);
            }
        }
        const auto candidates = r.get<std::uint32_t>("candidate count");
        if (static_cast<std::size_t>(candidates) * physics::metric_count * 4 > body - r.at()) {
            wonder::detail::fail(ErrorCode::parse_error, name, ": ", candidates,
                                 " candidates cannot fit in the file");
        }
        s.delta_mu.resize(candidates);
        for (auto& d : s.delta_mu) {
            for (float& v : d) {
                v = r.get<float>("metric change");
                if (!std::isfinite(v)) {
                    wonder::detail::fail(ErrorCode::parse_error, name,
                                         ": a metric change is not finite");
                }
            }
        }
    }
    if (r.at() != body) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": ", body - r.at(),
                             " bytes after the last situation");
    }
    return set;
}

//! Writes a sample set, atomically (a temporary file renamed into place, so an interrupted
//! run never leaves a half-written file that a resumed run would take as finished).
inline void save_samples(const SampleSet& set, const std::filesystem::path& path) {
    const std::string bytes = encode_samples(set);
    const std::filesystem::path tmp = path.string() + ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        if (!out) {
            wonder::detail::fail(ErrorCode::io_error, "cannot write sample file ", tmp.string());
        }
    }
    std::filesystem::rename(tmp, path);
}

//! Reads a sample set (file comment); throws wonder::Error naming the file.
[[nodiscard]] inline SampleSet load_samples(const std::filesystem::path& path) {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) {
        wonder::detail::fail(ErrorCode::io_error, "cannot open sample file ", path.string());
    }
    probe.close();
    return decode_samples(read_whole_file(path), path.string());
}

}  // namespace wonder::training

#endif  // WONDER_TRAINING_SAMPLE_FILE_HPP
