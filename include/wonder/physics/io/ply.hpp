//! @file ply.hpp
//! @brief PLY meshes: ASCII and binary (little and big endian) bodies, any scalar type for the
//! vertex coordinates, polygon faces split as fans (read_ply), and a PLY file as a scene
//! (load_ply). Every bad header, truncated body, index out of range or non-finite vertex throws
//! wonder::Error naming the file.
#ifndef WONDER_PHYSICS_IO_PLY_HPP
#define WONDER_PHYSICS_IO_PLY_HPP

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <wonder/error.hpp>
#include <wonder/physics/io/load_report.hpp>
#include <wonder/physics/io/mesh_scene.hpp>
#include <wonder/physics/io/text.hpp>
#include <wonder/physics/scene.hpp>

namespace wonder::physics {

namespace detail {

//! A PLY scalar type.
enum class PlyType { i8, u8, i16, u16, i32, u32, f32, f64 };

inline std::optional<PlyType> ply_type(std::string_view name) {
    if (name == "char" || name == "int8") {
        return PlyType::i8;
    }
    if (name == "uchar" || name == "uint8") {
        return PlyType::u8;
    }
    if (name == "short" || name == "int16") {
        return PlyType::i16;
    }
    if (name == "ushort" || name == "uint16") {
        return PlyType::u16;
    }
    if (name == "int" || name == "int32") {
        return PlyType::i32;
    }
    if (name == "uint" || name == "uint32") {
        return PlyType::u32;
    }
    if (name == "float" || name == "float32") {
        return PlyType::f32;
    }
    if (name == "double" || name == "float64") {
        return PlyType::f64;
    }
    return std::nullopt;
}

inline std::size_t ply_size(PlyType t) noexcept {
    switch (t) {
        case PlyType::i8:
        case PlyType::u8:
            return 1;
        case PlyType::i16:
        case PlyType::u16:
            return 2;
        case PlyType::i32:
        case PlyType::u32:
        case PlyType::f32:
            return 4;
        case PlyType::f64:
            return 8;
    }
    return 1;
}

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::f32;
    bool is_list = false;
    PlyType count_type = PlyType::u8;
};

struct PlyElement {
    std::string name;
    std::size_t count = 0;
    std::vector<PlyProperty> properties;
};

//! Reads binary PLY scalars with bounds checks; a read past the end reports truncation.
class PlyBinaryReader {
public:
    PlyBinaryReader(std::string_view data, std::size_t pos, bool big_endian, std::string path)
        : data_(data), pos_(pos), big_endian_(big_endian), path_(std::move(path)) {}

    double read(PlyType t, const char* what, std::size_t item) {
        const std::size_t n = ply_size(t);
        if (data_.size() - pos_ < n) {
            wonder::detail::fail(ErrorCode::parse_error, path_,
                                 ": truncated binary PLY: data ends in ", what, " ", item,
                                 " (byte ", pos_, " of ", data_.size(), ")");
        }
        unsigned char bytes[8];
        std::memcpy(bytes, data_.data() + pos_, n);
        pos_ += n;
        if (big_endian_ != (std::endian::native == std::endian::big)) {
            std::reverse(bytes, bytes + n);
        }
        switch (t) {
            case PlyType::i8: {
                std::int8_t v;
                std::memcpy(&v, bytes, 1);
                return v;
            }
            case PlyType::u8:
                return bytes[0];
            case PlyType::i16: {
                std::int16_t v;
                std::memcpy(&v, bytes, 2);
                return v;
            }
            case PlyType::u16: {
                std::uint16_t v;
                std::memcpy(&v, bytes, 2);
                return v;
            }
            case PlyType::i32: {
                std::int32_t v;
                std::memcpy(&v, bytes, 4);
                return v;
            }
            case PlyType::u32: {
                std::uint32_t v;
                std::memcpy(&v, bytes, 4);
                return v;
            }
            case PlyType::f32: {
                float v;
                std::memcpy(&v, bytes, 4);
                return v;
            }
            case PlyType::f64: {
                double v;
                std::memcpy(&v, bytes, 8);
                return v;
            }
        }
        return 0.0;
    }

    [[nodiscard]] std::size_t remaining() const noexcept { return data_.size() - pos_; }

private:
    std::string_view data_;
    std::size_t pos_;
    bool big_endian_;
    std::string path_;
};

//! Reads the next whitespace-separated ASCII PLY token, tracking line numbers.
class PlyAsciiReader {
public:
    PlyAsciiReader(std::string_view data, std::size_t pos, std::size_t line, std::string path)
        : data_(data), pos_(pos), line_(line), path_(std::move(path)) {}

    double read(PlyType t, const char* what, std::size_t item) {
        while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_])) != 0) {
            if (data_[pos_] == '\n') {
                ++line_;
            }
            ++pos_;
        }
        if (pos_ >= data_.size()) {
            wonder::detail::fail(ErrorCode::parse_error, path_, ":", line_,
                                 ": truncated ASCII PLY: file ends in ", what, " ", item);
        }
        const std::size_t start = pos_;
        while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_])) == 0) {
            ++pos_;
        }
        const auto token = data_.substr(start, pos_ - start);
        const auto value = parse_double(token);
        const bool integral = t != PlyType::f32 && t != PlyType::f64;
        if (!value || (integral && *value != std::floor(*value))) {
            wonder::detail::fail(ErrorCode::parse_error, path_, ":", line_, ": '", token,
                                 "' is not a valid ", integral ? "integer" : "number", " in ", what,
                                 " ", item);
        }
        return *value;
    }

    [[nodiscard]] std::size_t remaining() const noexcept { return data_.size() - pos_; }

private:
    std::string_view data_;
    std::size_t pos_;
    std::size_t line_;
    std::string path_;
};

//! Reads the body into `part` (points in double, so that geo-referenced coordinates survive
//! until place_parts recentres them).
template <class Reader>
void read_ply_body(Reader& reader,
                   const std::vector<PlyElement>& elements,
                   const std::string& path,
                   MeshPart& part,
                   Material material) {
    for (const auto& element : elements) {
        const bool is_vertex = element.name == "vertex";
        const bool is_face = element.name == "face";
        // Indices of x, y, z / vertex_indices among the properties.
        std::array<int, 3> xyz{-1, -1, -1};
        int indices = -1;
        for (std::size_t p = 0; p < element.properties.size(); ++p) {
            const auto& prop = element.properties[p];
            if (is_vertex && !prop.is_list) {
                if (prop.name == "x") {
                    xyz[0] = static_cast<int>(p);
                } else if (prop.name == "y") {
                    xyz[1] = static_cast<int>(p);
                } else if (prop.name == "z") {
                    xyz[2] = static_cast<int>(p);
                }
            }
            if (is_face && prop.is_list &&
                (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
                indices = static_cast<int>(p);
            }
        }
        if (is_vertex && (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)) {
            wonder::detail::fail(ErrorCode::parse_error, path,
                                 ": PLY vertex element lacks an x, y or z property");
        }
        if (is_face && indices < 0) {
            wonder::detail::fail(ErrorCode::parse_error, path,
                                 ": PLY face element lacks a vertex_indices list");
        }
        if (element.properties.empty()) {
            // Its items carry no bytes, so nothing bounds its count by the file's size: a
            // count of 10^15 would otherwise loop that many times over nothing.
            continue;
        }
        if (is_vertex && element.count <= reader.remaining()) {
            part.points.reserve(element.count);
        }
        std::vector<double> face;
        for (std::size_t item = 0; item < element.count; ++item) {
            std::array<double, 3> v{};
            for (std::size_t p = 0; p < element.properties.size(); ++p) {
                const auto& prop = element.properties[p];
                if (prop.is_list) {
                    const double n =
                        reader.read(prop.count_type, "the list length of element", item);
                    if (n < 0 || n > 1e6 || n != std::floor(n)) {
                        wonder::detail::fail(ErrorCode::parse_error, path, ": PLY ", element.name,
                                             " ", item, " has an invalid list length ", n);
                    }
                    face.clear();
                    for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k) {
                        face.push_back(reader.read(prop.type, is_face ? "face" : "element", item));
                    }
                    if (is_face && static_cast<int>(p) == indices) {
                        if (face.size() < 3) {
                            wonder::detail::fail(ErrorCode::parse_error, path, ": PLY face ", item,
                                                 " has ", face.size(),
                                                 " vertices; a face needs at least 3");
                        }
                        for (const double index : face) {
                            if (index < 0 || index >= static_cast<double>(part.points.size()) ||
                                index != std::floor(index)) {
                                wonder::detail::fail(ErrorCode::parse_error, path, ": PLY face ",
                                                     item, " names vertex ", index,
                                                     " but there are ", part.points.size(),
                                                     " vertices");
                            }
                        }
                        // Polygons are split as a fan, fine for the convex faces meshes use.
                        for (std::size_t k = 1; k + 1 < face.size(); ++k) {
                            part.add_triangle(static_cast<std::uint32_t>(face[0]),
                                              static_cast<std::uint32_t>(face[k]),
                                              static_cast<std::uint32_t>(face[k + 1]), material);
                        }
                    }
                } else {
                    const double value =
                        reader.read(prop.type, is_vertex ? "vertex" : "element", item);
                    for (std::size_t k = 0; k < 3; ++k) {
                        if (is_vertex && static_cast<int>(p) == xyz[k]) {
                            v[k] = value;
                        }
                    }
                }
            }
            if (is_vertex) {
                if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
                    wonder::detail::fail(ErrorCode::parse_error, path, ": PLY vertex ", item,
                                         " has a non-finite coordinate");
                }
                part.add_point({v[0], v[1], v[2]});
            }
        }
    }
}

//! Reads one PLY file as a part in file coordinates (double); see read_ply.
[[nodiscard]] inline MeshPart read_ply_part(const std::filesystem::path& path, Material material) {
    const std::string data = detail::read_file(path);
    const std::string name = path.string();
    // Header: lines up to "end_header".
    std::size_t pos = 0;
    std::size_t line_no = 0;
    bool ascii = false;
    bool big_endian = false;
    bool have_format = false;
    std::vector<detail::PlyElement> elements;
    bool ended = false;
    while (!ended) {
        if (pos >= data.size()) {
            wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                 ": PLY header has no end_header line");
        }
        std::size_t end = data.find('\n', pos);
        if (end == std::string::npos) {
            end = data.size();
        }
        ++line_no;
        const std::string_view line(data.data() + pos, end - pos);
        pos = std::min(end + 1, data.size());
        const auto words = detail::split_words(line);
        if (line_no == 1) {
            if (words.size() != 1 || words[0] != "ply") {
                wonder::detail::fail(ErrorCode::parse_error, name,
                                     ":1: not a PLY file (first line is not 'ply')");
            }
            continue;
        }
        if (words.empty() || words[0] == "comment" || words[0] == "obj_info") {
            continue;
        }
        if (words[0] == "format") {
            if (words.size() < 2) {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": PLY format line names no format");
            }
            if (words[1] == "ascii") {
                ascii = true;
            } else if (words[1] == "binary_little_endian") {
                big_endian = false;
            } else if (words[1] == "binary_big_endian") {
                big_endian = true;
            } else {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": unknown PLY format '", words[1], "'");
            }
            have_format = true;
        } else if (words[0] == "element") {
            const auto count = words.size() == 3 ? detail::parse_int(words[2]) : std::nullopt;
            if (!count || *count < 0) {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": PLY element line must be 'element <name> <count>'");
            }
            elements.push_back({std::string(words[1]), static_cast<std::size_t>(*count), {}});
        } else if (words[0] == "property") {
            if (elements.empty()) {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": PLY property before any element");
            }
            detail::PlyProperty prop;
            if (words.size() == 5 && words[1] == "list") {
                const auto count_type = detail::ply_type(words[2]);
                const auto item_type = detail::ply_type(words[3]);
                if (!count_type || !item_type) {
                    wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                         ": unknown PLY list types '", words[2], " ", words[3],
                                         "'");
                }
                prop = {std::string(words[4]), *item_type, true, *count_type};
            } else if (words.size() == 3) {
                const auto type = detail::ply_type(words[1]);
                if (!type) {
                    wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                         ": unknown PLY property type '", words[1], "'");
                }
                prop = {std::string(words[2]), *type, false, detail::PlyType::u8};
            } else {
                wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                     ": malformed PLY property line");
            }
            elements.back().properties.push_back(std::move(prop));
        } else if (words[0] == "end_header") {
            ended = true;
        } else {
            wonder::detail::fail(ErrorCode::parse_error, name, ":", line_no,
                                 ": unexpected PLY header keyword '", words[0], "'");
        }
    }
    if (!have_format) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": PLY header has no format line");
    }
    const bool has_vertex = std::any_of(elements.begin(), elements.end(),
                                        [](const auto& e) { return e.name == "vertex"; });
    if (!has_vertex) {
        wonder::detail::fail(ErrorCode::parse_error, name, ": PLY file has no vertex element");
    }
    // Faces must come after the vertices they index (what every writer does).
    for (std::size_t i = 0; i < elements.size(); ++i) {
        if (elements[i].name == "face") {
            const bool after =
                std::any_of(elements.begin(), elements.begin() + static_cast<std::ptrdiff_t>(i),
                            [](const auto& e) { return e.name == "vertex"; });
            if (!after) {
                wonder::detail::fail(ErrorCode::parse_error, name,
                                     ": PLY face element precedes the vertex element");
            }
        }
    }
    MeshPart part;
    part.name = path.stem().string();
    if (ascii) {
        PlyAsciiReader reader(data, pos, line_no + 1, name);
        read_ply_body(reader, elements, name, part, material);
    } else {
        // Refuse counts that cannot fit the file before reserving memory for them.
        std::size_t minimum = 0;
        for (const auto& e : elements) {
            std::size_t per = 0;
            for (const auto& p : e.properties) {
                per += detail::ply_size(p.is_list ? p.count_type : p.type);
            }
            if (per > 0 && e.count > (data.size() - pos) / per + 1) {
                wonder::detail::fail(
                    ErrorCode::parse_error, name, ": truncated binary PLY: ", e.count, " ", e.name,
                    " elements cannot fit in the ", data.size() - pos, " bytes after the header");
            }
            minimum += per * e.count;
        }
        if (minimum > data.size() - pos) {
            wonder::detail::fail(ErrorCode::parse_error, name,
                                 ": truncated binary PLY: needs at least ", minimum,
                                 " bytes after the header, has ", data.size() - pos);
        }
        PlyBinaryReader reader(data, pos, big_endian, name);
        read_ply_body(reader, elements, name, part, material);
    }
    return part;
}

}  // namespace detail

//! Reads one PLY mesh (ASCII, binary little or big endian; vertex x/y/z of any scalar type;
//! faces as a `vertex_indices` or `vertex_index` list, polygons split as fans; other elements
//! and properties skipped), every triangle getting `material`, in the file's coordinates
//! converted to float (load_ply recentres geo-referenced ones first). Throws wonder::Error
//! naming the file on a bad header, a truncated body, a face index out of range or a
//! non-finite vertex.
[[nodiscard]] inline TriangleMesh read_ply(const std::filesystem::path& path,
                                           Material material = Material::unknown) {
    detail::MeshPart part = detail::read_ply_part(path, material);
    TriangleMesh mesh;
    for (const auto& p : part.points) {
        mesh.add_vertex(p);
    }
    mesh.triangles = std::move(part.mesh.triangles);
    mesh.triangle_material = std::move(part.mesh.triangle_material);
    return mesh;
}

//! Loads one PLY file as a scene (the whole file is one part; materials by height; up axis
//! given or detected and large coordinates recentred, mesh_frame.hpp).
[[nodiscard]] inline LoadedScene load_ply(const std::filesystem::path& path,
                                          const LoadOptions& options = {}) {
    LoadedScene out;
    out.report.path = path.string();
    out.report.format = "ply";
    std::vector<detail::MeshPart> parts;
    parts.push_back(detail::read_ply_part(path, Material::unknown));
    detail::place_parts(parts, options, out.report);
    out.report.shapes = 1;
    out.report.unknown_materials = detail::fill_unknown_materials(parts);
    out.scene =
        detail::finish_mesh_scene(path.stem().string(), std::move(parts), options, out.report);
    return out;
}

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_IO_PLY_HPP
