// PLY reader: ASCII and binary boxes with the ground recognised geometrically, and
// truncated, out-of-range and malformed files.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <doctest/doctest.h>
#include <unistd.h>

#include <wonder/core/rng.hpp>
#include <wonder/physics/io/scene_file.hpp>

#include "physics/io/fixtures.hpp"

using namespace wonder;
using namespace wonder::physics;
using namespace wonder::physics::testing;
namespace fs = std::filesystem;

TEST_CASE("PLY: ASCII and binary boxes, ground recognised geometrically") {
    TempDir dir("ply");
    Verts v;
    Faces f;
    box(v, f, 10, 10, 20, 30, 25);
    plane(v, f, 100);
    // ASCII, with CRLF line ends and an extra vertex property and element.
    std::string ascii = "ply\r\nformat ascii 1.0\r\nelement vertex " + std::to_string(v.size()) +
                        "\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n"
                        "property uchar red\r\nelement face " +
                        std::to_string(f.size()) +
                        "\r\nproperty list uchar int vertex_indices\r\nelement edge 1\r\n"
                        "property int vertex1\r\nproperty int vertex2\r\nend_header\r\n";
    for (const auto& p : v) {
        for (const float c : p) {
            ascii += std::to_string(c);
            ascii += ' ';
        }
        ascii += "7\r\n";
    }
    for (const auto& face : f) {
        ascii += std::to_string(face.size());
        for (const auto i : face) {
            ascii += ' ';
            ascii += std::to_string(i);
        }
        ascii += "\r\n";
    }
    ascii += "0 1\r\n";
    write_text(dir / "ascii.ply", ascii);
    write_binary_ply(dir / "le.ply", v, f);
    write_binary_ply(dir / "be.ply", v, f, true);
    for (const char* name : {"ascii.ply", "le.ply", "be.ply"}) {
        CAPTURE(name);
        const TriangleMesh raw = read_ply(dir / name, Material::metal);
        CHECK(raw.vertices.size() == 12);
        CHECK(raw.size() == 6 * 2 + 2);
        const LoadedScene loaded = load_ply(dir / name);
        const LoadReport& r = loaded.report;
        // One part: the ground plane and the box's bottom lie flat on z = 0 and are dropped.
        CHECK(r.ground_triangles == 4);
        CHECK(r.triangles == 10);
        CHECK(loaded.scene.ground_z == doctest::Approx(0));
        CHECK(loaded.scene.height_at(20, 25) == doctest::Approx(25));
        CHECK(loaded.scene.height_at(50, 50) == doctest::Approx(0));
        // 20 m x 30 m on 2 m cells = 150 cells; the grid is centred on the 200 m plane.
        CHECK(loaded.scene.grid.cell_count() - loaded.scene.grid.service_count() == 150);
        CHECK(loaded.scene.buildings.size() == 1);
        CHECK(loaded.scene.buildings[0].material == Material::glass);  // by height: 25 m
    }
}

TEST_CASE("PLY: truncated, out-of-range and malformed files are refused") {
    TempDir dir("ply-bad");
    Verts v;
    Faces f;
    box(v, f, 0, 0, 10, 10, 10);
    const auto check = [&](const std::string& name, const std::string& expect) {
        const auto failure = failure_of([&] { (void)read_ply(dir / name); });
        CAPTURE(failure.message);
        CHECK(failure.code == ErrorCode::parse_error);
        CHECK(contains(failure.message, name));
        CHECK(contains(failure.message, expect));
    };
    write_binary_ply(dir / "cut.ply", v, f, false, 7);
    check("cut.ply", "truncated");
    write_binary_ply(dir / "cut-vertices.ply", v, {}, false, 20);
    check("cut-vertices.ply", "truncated");
    Faces bad = f;
    bad[2][1] = 99;
    write_binary_ply(dir / "index.ply", v, bad);
    check("index.ply", "face 2");
    Faces neg = f;
    neg[0][0] = -1;
    write_binary_ply(dir / "negative.ply", v, neg);
    check("negative.ply", "vertex -1");
    write_text(dir / "header.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 3\n");
    check("header.ply", "end_header");
    write_text(dir / "magic.ply", "plx\nformat ascii 1.0\nend_header\n");
    check("magic.ply", "not a PLY");
    write_text(dir / "type.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n");
    check("type.ply", ":4:");
    write_text(dir / "ascii-cut.ply",
               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
               "property float z\nend_header\n0 0 0\n1 0 0\n1 1\n");
    check("ascii-cut.ply", "truncated");
    write_text(dir / "ascii-word.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
               "property float z\nend_header\n0 zero 0\n");
    check("ascii-word.ply", ":8:");
    write_text(dir / "huge.ply",
               "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float "
               "x\nproperty float y\nproperty float z\nend_header\nabc");
    check("huge.ply", "truncated");
    write_text(dir / "noxyz.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n");
    check("noxyz.ply", "x, y or z");
    write_text(dir / "nan.ply",
               "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
               "property float z\nend_header\n0 nan 0\n");
    check("nan.ply", "nan.ply");
    const auto missing = failure_of([&] { (void)read_ply(dir / "absent.ply"); });
    CHECK(missing.code == ErrorCode::io_error);
    CHECK(contains(missing.message, "absent.ply"));
}

// Found while writing fuzz/ply.fuzz.cpp (by reading ply.hpp; the target, given this input,
// timed out): an element with no properties carries no bytes, so nothing bounds its count,
// and reading it item by item looped 10^15 times. It is skipped now.
TEST_CASE("PLY: an element without properties is skipped whatever its count") {
    TempDir dir("ply-empty-element");
    const std::string header =
        "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element junk 999999999999999\nelement face 1\nproperty list uchar int vertex_indices\n"
        "end_header\n";
    write_text(dir / "ascii.ply",
               "ply\nformat ascii 1.0\n" + header + "0 0 0\n1 0 0\n0 1 1\n3 0 1 2\n");
    std::string binary = "ply\nformat binary_little_endian 1.0\n" + header;
    for (const float c : {0.0F, 0.0F, 0.0F, 1.0F, 0.0F, 0.0F, 0.0F, 1.0F, 1.0F}) {
        binary.append(reinterpret_cast<const char*>(&c), sizeof c);
    }
    binary.push_back(3);
    for (const std::int32_t i : {0, 1, 2}) {
        binary.append(reinterpret_cast<const char*>(&i), sizeof i);
    }
    write_text(dir / "binary.ply", binary);
    for (const char* name : {"ascii.ply", "binary.ply"}) {
        CAPTURE(name);
        const TriangleMesh mesh = read_ply(dir / name);
        CHECK(mesh.vertices.size() == 3);
        CHECK(mesh.size() == 1);
    }
    // Without faces the scene loader refuses it with its own message, promptly.
    write_text(dir / "no-faces.ply",
               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
               "property float z\nelement junk 999999999999999\nend_header\n0 0 0\n1 0 0\n0 1 1\n");
    const auto failure = failure_of([&] { (void)load_ply(dir / "no-faces.ply"); });
    CHECK(failure.code == ErrorCode::parse_error);
    CHECK(contains(failure.message, "no triangles"));
}
