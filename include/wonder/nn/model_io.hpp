//! @file model_io.hpp
//! @brief A versioned file format for trained networks: named Mlps saved and loaded bit for bit.
//!
//! Layout (all integers little-endian, doubles as their IEEE-754 bits, little-endian):
//!   "WONDERNN"                       8 bytes, magic
//!   u32 version                      model_format_version (2; version 1 files still read)
//!   u32 metadata count               version 2 only; then per entry (keys sorted, unique):
//!     u32 key length, key bytes      at most 256 bytes
//!     u32 value length, value bytes  at most 65536 bytes
//!   u32 network count
//!   per network:
//!     u32 name length, name bytes    at most 256 bytes
//!     u32 width count, u32 widths    MlpShape::sizes
//!     u8 hidden, u8 output           Activation
//!     per layer: weight (column-major), bias, as f64
//!   u64 FNV-1a hash of every byte before it
//! Metadata is what the trainer records about a model (the simulator configuration it was
//! trained on, the command, the seed): `wonder` warns when it loads a model under another
//! configuration. A reader refuses versions it does not know with a message that names both;
//! any other
//! damage (truncation, a flipped byte, an impossible shape, a non-finite weight, bytes after the
//! hash) is a parse_error naming the file, the byte offset and what was being read.
#ifndef WONDER_NN_MODEL_IO_HPP
#define WONDER_NN_MODEL_IO_HPP

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <wonder/core/file_read.hpp>
#include <wonder/error.hpp>
#include <wonder/nn/mlp.hpp>

namespace wonder::nn {

//! The format version this build writes; it reads this one and version 1 (no metadata).
inline constexpr std::uint32_t model_format_version = 2;

//! Key-value strings stored with the networks (file comment).
using ModelMetadata = std::map<std::string, std::string>;

//! A network with the name it is stored under ("encoder", "actor", ...).
struct NamedMlp {
    std::string name;
    Mlp network;
};

namespace detail {

inline constexpr std::string_view model_magic = "WONDERNN";
inline constexpr std::size_t max_name_bytes = 256;
inline constexpr std::size_t max_value_bytes = 65536;
inline constexpr std::size_t max_networks = 1024;

//! FNV-1a, 64 bits.
[[nodiscard]] inline std::uint64_t fnv1a(std::string_view bytes) noexcept {
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (const char c : bytes) {
        h ^= static_cast<unsigned char>(c);
        h *= 0x100000001b3ULL;
    }
    return h;
}

inline void put_u64(std::string& out, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) {
        out.push_back(static_cast<char>((v >> (8 * i)) & 0xFFU));
    }
}
inline void put_u32(std::string& out, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) {
        out.push_back(static_cast<char>((v >> (8 * i)) & 0xFFU));
    }
}

//! Reads the fields of a model file, failing with the origin, offset and field on damage.
class ModelReader {
public:
    ModelReader(std::string_view bytes, std::string origin)
        : bytes_(bytes), origin_(std::move(origin)) {}

    std::uint64_t u64(const char* what) {
        need(8, what);
        std::uint64_t v = 0;
        for (int i = 0; i < 8; ++i) {
            v |=
                std::uint64_t{static_cast<unsigned char>(bytes_[at_ + static_cast<std::size_t>(i)])}
                << (8 * i);
        }
        at_ += 8;
        return v;
    }
    std::uint32_t u32(const char* what) {
        need(4, what);
        std::uint32_t v = 0;
        for (int i = 0; i < 4; ++i) {
            v |=
                std::uint32_t{static_cast<unsigned char>(bytes_[at_ + static_cast<std::size_t>(i)])}
                << (8 * i);
        }
        at_ += 4;
        return v;
    }
    std::uint8_t u8(const char* what) {
        need(1, what);
        return static_cast<std::uint8_t>(bytes_[at_++]);
    }
    std::string_view take(std::size_t n, const char* what) {
        need(n, what);
        const std::string_view s = bytes_.substr(at_, n);
        at_ += n;
        return s;
    }
    double f64(const char* what) {
        const double v = std::bit_cast<double>(u64(what));
        if (!std::isfinite(v)) {
            fail_at(at_ - 8, "non-finite value in ", what);
        }
        return v;
    }

    [[nodiscard]] std::size_t offset() const noexcept { return at_; }
    [[nodiscard]] std::size_t size() const noexcept { return bytes_.size(); }

    template <class... Parts>
    [[noreturn]] void fail_at(std::size_t offset, Parts&&... parts) const {
        wonder::detail::fail(ErrorCode::parse_error, origin_, ": byte ", offset, ": ",
                             std::forward<Parts>(parts)...);
    }

private:
    void need(std::size_t n, const char* what) const {
        if (bytes_.size() - at_ < n) {
            fail_at(at_, "truncated while reading ", what, " (", n, " bytes needed, ",
                    bytes_.size() - at_, " left)");
        }
    }

    std::string_view bytes_;
    std::string origin_;
    std::size_t at_ = 0;
};

}  // namespace detail

//! The bytes of a model file holding `networks` and `metadata`. Throws wonder::Error on a name
//! that is empty, longer than 256 bytes or repeated, or on an oversized metadata entry.
[[nodiscard]] inline std::string encode_models(std::span<const NamedMlp> networks,
                                               const ModelMetadata& metadata = {}) {
    if (networks.size() > detail::max_networks) {
        wonder::detail::fail(ErrorCode::invalid_argument, "a model file holds at most ",
                             detail::max_networks, " networks, got ", networks.size());
    }
    std::string out(detail::model_magic);
    detail::put_u32(out, model_format_version);
    detail::put_u32(out, static_cast<std::uint32_t>(metadata.size()));
    for (const auto& [key, value] : metadata) {
        if (key.empty() || key.size() > detail::max_name_bytes ||
            value.size() > detail::max_value_bytes) {
            wonder::detail::fail(ErrorCode::invalid_argument, "metadata entry \"", key,
                                 "\" (key of ", key.size(), " bytes, value of ", value.size(),
                                 "; need a key of 1 to ", detail::max_name_bytes,
                                 " bytes and a value of at most ", detail::max_value_bytes, ")");
        }
        detail::put_u32(out, static_cast<std::uint32_t>(key.size()));
        out += key;
        detail::put_u32(out, static_cast<std::uint32_t>(value.size()));
        out += value;
    }
    detail::put_u32(out, static_cast<std::uint32_t>(networks.size()));
    for (std::size_t i = 0; i < networks.size(); ++i) {
        const NamedMlp& n = networks[i];
        if (n.name.empty() || n.name.size() > detail::max_name_bytes) {
            wonder::detail::fail(ErrorCode::invalid_argument, "network ", i, " name \"", n.name,
                                 "\" (need 1 to ", detail::max_name_bytes, " bytes)");
        }
        for (std::size_t j = 0; j < i; ++j) {
            if (networks[j].name == n.name) {
                wonder::detail::fail(ErrorCode::invalid_argument, "two networks named \"", n.name,
                                     "\"");
            }
        }
        const MlpShape& shape = n.network.shape();
        if (n.network.layers().empty()) {
            wonder::detail::fail(ErrorCode::invalid_argument, "network \"", n.name,
                                 "\" has no layers");
        }
        detail::put_u32(out, static_cast<std::uint32_t>(n.name.size()));
        out += n.name;
        detail::put_u32(out, static_cast<std::uint32_t>(shape.sizes.size()));
        for (const std::size_t w : shape.sizes) {
            detail::put_u32(out, static_cast<std::uint32_t>(w));
        }
        out.push_back(static_cast<char>(shape.hidden));
        out.push_back(static_cast<char>(shape.output));
        for (const DenseLayer& layer : n.network.layers()) {
            for (const double w : layer.weight.reshaped()) {
                detail::put_u64(out, std::bit_cast<std::uint64_t>(w));
            }
            for (const double b : layer.bias) {
                detail::put_u64(out, std::bit_cast<std::uint64_t>(b));
            }
        }
    }
    detail::put_u64(out, detail::fnv1a(out));
    return out;
}

//! What a model file holds.
struct ModelFile {
    std::vector<NamedMlp> networks;
    ModelMetadata metadata;
};

//! The networks and metadata of a model file's bytes; `origin` (a path) goes into errors.
[[nodiscard]] inline ModelFile decode_model_file(std::string_view bytes,
                                                 const std::string& origin) {
    detail::ModelReader r(bytes, origin);
    if (bytes.size() < detail::model_magic.size() ||
        bytes.substr(0, detail::model_magic.size()) != detail::model_magic) {
        r.fail_at(0, "not a wonder model file (no \"WONDERNN\" magic)");
    }
    (void)r.take(detail::model_magic.size(), "magic");
    const std::uint32_t version = r.u32("format version");
    if (version != model_format_version && version != 1) {
        r.fail_at(8, "model format version ", version, "; this build reads versions 1 and ",
                  model_format_version);
    }
    // The hash first: a flipped byte anywhere is reported as such, not as whatever it broke.
    if (bytes.size() < 8 + 4 + 4 + 8) {
        r.fail_at(bytes.size(), "truncated (", bytes.size(), " bytes)");
    }
    const std::string_view body = bytes.substr(0, bytes.size() - 8);
    detail::ModelReader hash_reader(bytes.substr(bytes.size() - 8), origin);
    if (hash_reader.u64("hash") != detail::fnv1a(body)) {
        r.fail_at(bytes.size() - 8, "checksum mismatch: the file is damaged or truncated");
    }
    ModelFile file;
    if (version >= 2) {
        const std::uint32_t entries = r.u32("metadata count");
        if (entries > detail::max_networks) {
            r.fail_at(r.offset() - 4, entries, " metadata entries (at most ", detail::max_networks,
                      ")");
        }
        for (std::uint32_t e = 0; e < entries; ++e) {
            const std::uint32_t key_length = r.u32("metadata key length");
            if (key_length == 0 || key_length > detail::max_name_bytes) {
                r.fail_at(r.offset() - 4, "metadata key of ", key_length, " bytes");
            }
            std::string key(r.take(key_length, "metadata key"));
            const std::uint32_t value_length = r.u32("metadata value length");
            if (value_length > detail::max_value_bytes) {
                r.fail_at(r.offset() - 4, "metadata value of ", value_length, " bytes");
            }
            std::string value(r.take(value_length, "metadata value"));
            if (!file.metadata.emplace(std::move(key), std::move(value)).second) {
                r.fail_at(r.offset(), "a repeated metadata key");
            }
        }
    }
    const std::uint32_t count = r.u32("network count");
    if (count > detail::max_networks) {
        r.fail_at(r.offset() - 4, count, " networks (at most ", detail::max_networks, ")");
    }
    std::vector<NamedMlp>& out = file.networks;
    out.reserve(count);
    for (std::uint32_t i = 0; i < count; ++i) {
        const std::uint32_t name_length = r.u32("name length");
        if (name_length == 0 || name_length > detail::max_name_bytes) {
            r.fail_at(r.offset() - 4, "network ", i, " name of ", name_length, " bytes");
        }
        NamedMlp n;
        n.name = std::string(r.take(name_length, "network name"));
        MlpShape shape;
        const std::uint32_t widths = r.u32("width count");
        if (widths < 2 || widths > 64) {
            r.fail_at(r.offset() - 4, "network \"", n.name, "\" has ", widths, " widths");
        }
        for (std::uint32_t w = 0; w < widths; ++w) {
            const std::uint32_t width = r.u32("layer width");
            if (width == 0 || width > MlpShape::max_width) {
                r.fail_at(r.offset() - 4, "network \"", n.name, "\" width ", width);
            }
            shape.sizes.push_back(width);
        }
        const std::uint8_t hidden = r.u8("hidden activation");
        const std::uint8_t output = r.u8("output activation");
        if (hidden > 2 || output > 2) {
            r.fail_at(r.offset() - 2, "network \"", n.name, "\" activation codes ", int{hidden},
                      ", ", int{output});
        }
        shape.hidden = static_cast<Activation>(hidden);
        shape.output = static_cast<Activation>(output);
        std::vector<DenseLayer> layers(widths - 1);
        for (std::size_t l = 0; l + 1 < widths; ++l) {
            const auto in = static_cast<Eigen::Index>(shape.sizes[l]);
            const auto outw = static_cast<Eigen::Index>(shape.sizes[l + 1]);
            // Refuse sizes the remaining bytes cannot hold before allocating them.
            const std::size_t values = static_cast<std::size_t>(in * outw + outw);
            if ((r.size() - r.offset()) / 8 < values) {
                r.fail_at(r.offset(), "truncated: network \"", n.name, "\" layer ", l, " needs ",
                          values * 8, " bytes");
            }
            layers[l].weight.resize(outw, in);
            for (double& w : layers[l].weight.reshaped()) {
                w = r.f64("weight");
            }
            layers[l].bias.resize(outw);
            for (double& b : layers[l].bias) {
                b = r.f64("bias");
            }
        }
        for (const NamedMlp& seen : out) {
            if (seen.name == n.name) {
                r.fail_at(r.offset(), "two networks named \"", n.name, "\"");
            }
        }
        n.network = Mlp(std::move(shape), std::move(layers));
        out.push_back(std::move(n));
    }
    if (r.offset() != bytes.size() - 8) {
        r.fail_at(r.offset(), bytes.size() - 8 - r.offset(), " unexpected bytes before the hash");
    }
    return file;
}

//! The networks of a model file's bytes; `origin` (a path) goes into error messages.
[[nodiscard]] inline std::vector<NamedMlp> decode_models(std::string_view bytes,
                                                         const std::string& origin) {
    return decode_model_file(bytes, origin).networks;
}

//! The network named `name` among those of a model file; throws wonder::Error (parse_error)
//! naming it when the file has none.
[[nodiscard]] inline const Mlp& find_network(const std::vector<NamedMlp>& networks,
                                             std::string_view name) {
    for (const NamedMlp& n : networks) {
        if (n.name == name) {
            return n.network;
        }
    }
    wonder::detail::fail(ErrorCode::parse_error, "model file has no network \"", name, "\"");
}

//! Writes `networks` (and `metadata`) to `path`; throws wonder::Error (io_error) when it cannot.
inline void save_models(const std::filesystem::path& path,
                        std::span<const NamedMlp> networks,
                        const ModelMetadata& metadata = {}) {
    const std::string bytes = encode_models(networks, metadata);
    // Written beside the target and renamed over it, so that an interrupted write never leaves
    // a truncated file that a resumed run would take for a finished one.
    const std::filesystem::path tmp = path.string() + ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) {
            wonder::detail::fail(ErrorCode::io_error, "cannot write model file ", path.string());
        }
        out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        if (!out) {
            wonder::detail::fail(ErrorCode::io_error, "writing model file ", path.string(),
                                 " failed");
        }
    }
    std::filesystem::rename(tmp, path);
}

//! Reads the model file at `path`; throws wonder::Error (io_error when it cannot be read,
//! parse_error when it is not a valid file of a version this build reads).
[[nodiscard]] inline ModelFile load_model_file(const std::filesystem::path& path) {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) {
        wonder::detail::fail(ErrorCode::io_error, "cannot open model file ", path.string());
    }
    probe.close();
    // The shipped bundles are ~1 MB; 256 MiB leaves room for much larger networks and stops a
    // path to a device or an endless pipe.
    return decode_model_file(read_whole_file(path, std::size_t{256} << 20U), path.string());
}

//! The networks of the model file at `path` (load_model_file without the metadata).
[[nodiscard]] inline std::vector<NamedMlp> load_models(const std::filesystem::path& path) {
    return load_model_file(path).networks;
}

}  // namespace wonder::nn

#endif  // WONDER_NN_MODEL_IO_HPP
