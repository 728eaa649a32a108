// Loaders: small files written here (valid, malformed, truncated) and the real data in
// WONDER_SHARED_DIR (Brussels GeoJSON, Sionna's etoile scene).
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
#include <wonder/radio/scene_io.hpp>

using namespace wonder;
using namespace wonder::radio;
namespace fs = std::filesystem;

namespace {

struct TempDir {
    fs::path path;
    explicit TempDir(const std::string& name)
        : path(fs::temp_directory_path() /
               ("wonder-scene-io-" + name + "-" + std::to_string(::getpid()))) {
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    [[nodiscard]] fs::path operator/(const std::string& file) const { return path / file; }
};

void write_text(const fs::path& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

using Verts = std::vector<std::array<float, 3>>;
using Faces = std::vector<std::vector<std::int32_t>>;

// A binary PLY with float x y z and a uchar/int face list; `cut` drops trailing bytes.
void write_binary_ply(const fs::path& path,
                      const Verts& v,
                      const Faces& f,
                      bool big_endian = false,
                      std::size_t cut = 0) {
    std::string data =
        std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
        " 1.0\ncomment written by a test\nelement vertex " + std::to_string(v.size()) +
        "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
        std::to_string(f.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
    const auto put = [&](const void* p, std::size_t n) {
        std::array<char, 4> bytes{};
        std::memcpy(bytes.data(), p, n);
        if (big_endian) {
            std::reverse(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
        }
        data.append(bytes.data(), n);
    };
    for (const auto& p : v) {
        for (const float c : p) {
            put(&c, 4);
        }
    }
    for (const auto& face : f) {
        const auto n = static_cast<std::uint8_t>(face.size());
        put(&n, 1);
        for (const auto i : face) {
            put(&i, 4);
        }
    }
    data.resize(data.size() - cut);
    write_text(path, data);
}

// A w x d x h box standing on z = 0 at (x0, y0): 8 vertices, 6 quads (with a bottom face).
void box(Verts& v, Faces& f, float x0, float y0, float w, float d, float h) {
    const auto base = static_cast<std::int32_t>(v.size());
    for (const float z : {0.0F, h}) {
        v.push_back({x0, y0, z});
        v.push_back({x0 + w, y0, z});
        v.push_back({x0 + w, y0 + d, z});
        v.push_back({x0, y0 + d, z});
    }
    const std::vector<std::vector<std::int32_t>> quads{{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                       {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
    for (auto q : quads) {
        for (auto& i : q) {
            i += base;
        }
        f.push_back(q);
    }
}

// A flat square on z = 0.
void plane(Verts& v, Faces& f, float half) {
    const auto base = static_cast<std::int32_t>(v.size());
    v.push_back({-half, -half, 0});
    v.push_back({half, -half, 0});
    v.push_back({half, half, 0});
    v.push_back({-half, half, 0});
    f.push_back({base, base + 1, base + 2, base + 3});
}

struct Failure {
    ErrorCode code = ErrorCode::invalid_argument;
    std::string message;
};

template <class F>
Failure failure_of(F&& f) {
    try {
        f();
    } catch (const Error& e) {
        return {e.code(), e.what()};
    }
    FAIL("no wonder::Error thrown");
    return {};
}

bool contains(const std::string& s, const std::string& part) {
    return s.find(part) != std::string::npos;
}

const std::string polygon_feature =
    R"({"type":"Feature","properties":%P,"geometry":{"type":"Polygon","coordinates":[[[4.0,50.0],[4.001,50.0],[4.001,50.001],[4.0,50.001],[4.0,50.0]]]}})";

std::string feature(const std::string& properties, double shift = 0.0) {
    std::string f = polygon_feature;
    f.replace(f.find("%P"), 2, properties);
    if (shift != 0.0) {
        // Shift the square east by `shift` degrees.
        const std::string a = std::to_string(4.0 + shift);
        const std::string b = std::to_string(4.001 + shift);
        std::string out;
        for (std::size_t i = 0; i < f.size();) {
            if (f.compare(i, 5, "4.001") == 0) {
                out += b;
                i += 5;
            } else if (f.compare(i, 4, "4.0,") == 0) {
                out += a + ",";
                i += 4;
            } else {
                out += f[i++];
            }
        }
        f = out;
    }
    return f;
}

}  // namespace

TEST_CASE("GeoJSON: projection, height fallbacks, skipped features, holes") {
    const std::string text =
        std::string(R"({"type":"FeatureCollection","features":[)") +
        feature(R"({"height":"12 m","building":"yes"})") + "," +
        feature(R"({"building:levels":"4"})", 0.002) + "," +
        feature(R"({"height":null,"levels":2})", 0.004) + "," +
        feature(R"({"height":"tall","building:levels":5})", 0.006) + "," +
        feature(R"({"name":"nothing"})", 0.008) + "," +
        feature(R"({"height":50,"building:material":"glass"})", 0.010) + "," +
        R"({"type":"Feature","properties":{},"geometry":{"type":"Point","coordinates":[4.0,50.0]}},)"
        R"({"type":"Feature","properties":{},"geometry":null},)"
        R"({"type":"Feature","properties":{"height":30},"geometry":{"type":"MultiPolygon","coordinates":[)"
        R"([[[4.0,49.998],[4.0005,49.998],[4.0005,49.9985],[4.0,49.9985],[4.0,49.998]]],)"
        R"([[[4.002,49.998],[4.003,49.998],[4.003,49.999],[4.002,49.999],[4.002,49.998]],)"
        R"([[4.0024,49.9984],[4.0024,49.9986],[4.0026,49.9986],[4.0026,49.9984],[4.0024,49.9984]]]]}}]})";
    const LoadedScene loaded = load_geojson_text(text, "inline.geojson");
    const LoadReport& r = loaded.report;
    CHECK(r.format == "geojson");
    CHECK(r.features == 9);
    CHECK(r.polygon_features == 6);
    CHECK(r.multipolygon_features == 1);
    CHECK(r.skipped_features == 2);
    CHECK(r.buildings == 8);
    CHECK(r.holes == 1);
    CHECK(r.height_from_tag == 4);
    CHECK(r.height_from_levels == 3);
    CHECK(r.height_default == 1);
    CHECK(r.height_unparsed == 1);
    CHECK(r.material_from_tag == 1);
    CHECK(r.material_by_height == 7);
    const auto& b = loaded.scene.buildings;
    CHECK(b[0].height == doctest::Approx(12));
    CHECK(b[1].height == doctest::Approx(12));  // 4 levels x 3 m
    CHECK(b[2].height == doctest::Approx(6));
    CHECK(b[3].height == doctest::Approx(15));  // unparsable height, 5 levels
    CHECK(b[4].height == doctest::Approx(10));  // default
    CHECK(b[5].material == Material::glass);
    CHECK(b[7].holes.size() == 1);
    // 0.001 degree squares at 50 N: about 71.7 m east-west and 111.2 m north-south (WGS84).
    const auto box = ring_bounds(b[0].footprint);
    CHECK(box[2] - box[0] == doctest::Approx(71.70).epsilon(0.002));
    CHECK(box[3] - box[1] == doctest::Approx(111.23).epsilon(0.002));
    CHECK(signed_area(b[0].footprint) > 0.0);
    CHECK(loaded.scene.grid.nx == 350);
    CHECK(loaded.scene.grid.service_count() < loaded.scene.grid.cell_count());
    CHECK(loaded.scene.height_at(box[0] + 1, box[1] + 1) == doctest::Approx(12));

    // Only the first polygon carries a building tag.
    CHECK(r.untagged_polygons == 6);
    LoadOptions only;
    only.buildings_only = true;
    const LoadedScene tagged = load_geojson_text(text, "inline.geojson", only);
    CHECK(tagged.report.buildings == 1);
    CHECK(tagged.report.skipped_features == 2 + 6);
}

TEST_CASE("GeoJSON: malformed input is refused with the file and the problem") {
    TempDir dir("geojson-bad");
    const auto load = [&](const std::string& name, const std::string& text) {
        write_text(dir / name, text);
        return failure_of([&] { (void)load_geojson(dir / name); });
    };
    auto f = load("not-json.geojson", "this is not JSON {");
    CHECK(f.code == ErrorCode::parse_error);
    CHECK(contains(f.message, "not-json.geojson"));
    CHECK(contains(f.message, "not valid JSON"));
    f = load("truncated.geojson", R"({"type":"FeatureCollection","features":[{"type":"Feat)");
    CHECK(f.code == ErrorCode::parse_error);
    CHECK(contains(f.message, "truncated.geojson"));
    f = load(
        "two-points.geojson",
        R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{},"geometry":{"type":"Polygon","coordinates":[[[4.0,50.0],[4.1,50.0]]]}}]})");
    CHECK(f.code == ErrorCode::parse_error);
    CHECK(contains(f.message, "two-points.geojson"));
    CHECK(contains(f.message, "feature 0"));
    CHECK(contains(f.message, "at least 3"));
    f = load("array.geojson", "[1, 2, 3]");
    CHECK(f.code == ErrorCode::parse_error);
    f = load("nofeatures.geojson", R"({"type":"FeatureCollection"})");
    CHECK(contains(f.message, "features"));
    f = load(
        "metres.geojson",
        R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{},"geometry":{"type":"Polygon","coordinates":[[[400000,5600000],[400010,5600000],[400010,5600010],[400000,5600000]]]}}]})");
    CHECK(contains(f.message, "longitude/latitude"));
    f = load(
        "crs.geojson",
        R"({"type":"FeatureCollection","crs":{"type":"name","properties":{"name":"urn:ogc:def:crs:EPSG::3857"}},"features":[]})");
    CHECK(contains(f.message, "CRS"));
    f = load(
        "coords.geojson",
        R"({"type":"FeatureCollection","features":[{"type":"Feature","geometry":{"type":"Polygon","coordinates":[[["a","b"],[1,2],[2,3]]]}}]})");
    CHECK(f.code == ErrorCode::parse_error);
    f = failure_of([&] { (void)load_geojson(dir / "missing.geojson"); });
    CHECK(f.code == ErrorCode::io_error);
    CHECK(contains(f.message, "missing.geojson"));
    // An empty collection is legitimate: an empty city.
    write_text(dir / "empty.geojson", R"({"type":"FeatureCollection","features":[]})");
    const auto empty = load_geojson(dir / "empty.geojson");
    CHECK(empty.scene.buildings.empty());
    CHECK(empty.scene.grid.service_count() == empty.scene.grid.cell_count());
}

TEST_CASE("GeoJSON: the Brussels export (58 polygons, 11 points)") {
    const fs::path path =
        fs::path(WONDER_SHARED_DIR) / "data/osm-brussels-place-saint-jean.geojson";
    const LoadedScene loaded = load_geojson(path);
    const LoadReport& r = loaded.report;
    CHECK(r.features == 69);
    CHECK(r.polygon_features == 58);
    CHECK(r.skipped_features == 11);
    CHECK(r.buildings == 58);
    CHECK(r.height_from_tag == 58);
    CHECK(r.height_default == 0);
    CHECK(r.holes == 1);
    CHECK(r.max_height == doctest::Approx(48));
    const Bounds3 box = loaded.scene.mesh.bounds();
    // About 276 m x 251 m (PROVENANCE.md).
    CHECK(box.max.x - box.min.x == doctest::Approx(276).epsilon(0.02));
    CHECK(box.max.y - box.min.y == doctest::Approx(251).epsilon(0.02));
    CHECK(r.origin_lon_lat[0] == doctest::Approx(4.35).epsilon(0.001));
    CHECK(r.origin_lon_lat[1] == doctest::Approx(50.84).epsilon(0.001));
    CHECK(r.service_cells < loaded.scene.grid.cell_count());
    // Every roof triangulation (concave OSM rings, one courtyard) covers exactly its footprint.
    for (const auto& b : loaded.scene.buildings) {
        CAPTURE(b.name);
        const TriangleMesh m = extrude_buildings({b});
        double roof = 0.0;
        for (std::size_t t = 0; t < m.size(); ++t) {
            const auto c = m.corners(t);
            if (m.normal(t).z > 0.5) {
                roof += 0.5 * cross(c[1] - c[0], c[2] - c[0]).z;
            }
        }
        double area = signed_area(b.footprint);
        for (const auto& h : b.holes) {
            area += signed_area(h);  // holes are clockwise: negative area
        }
        CHECK(roof == doctest::Approx(area).epsilon(1e-5));
    }
}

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

TEST_CASE("Mitsuba XML: materials by type or id, ground by geometry, transforms") {
    TempDir dir("mitsuba");
    fs::create_directories(dir / "meshes");
    Verts v1;
    Faces f1;
    box(v1, f1, 0, 0, 10, 10, 40);
    // Deliberately misleading names: the ground is not called "Plane", a building is.
    write_binary_ply(dir / "meshes/Plane.ply", v1, f1);
    Verts v2;
    Faces f2;
    plane(v2, f2, 150);
    write_binary_ply(dir / "meshes/lawn.ply", v2, f2);
    Verts v3;
    Faces f3;
    box(v3, f3, 0, 0, 5, 5, 12);
    write_binary_ply(dir / "meshes/kiosk.ply", v3, f3);
    write_text(dir / "scene.xml", R"(<scene version="2.1.0">
  <bsdf type="itu-radio-material" id="shiny"><string name="type" value="metal"/></bsdf>
  <bsdf type="diffuse" id="mat-itu_glass"><rgb name="reflectance" value="0.5 0.5 0.5"/></bsdf>
  <bsdf type="twosided" id="wrapped"><bsdf type="itu-radio-material"><string name="type" value="brick"/></bsdf></bsdf>
  <shape type="ply" id="tower"><string name="filename" value="meshes/Plane.ply"/><ref id="shiny" name="bsdf"/></shape>
  <shape type="ply" id="ground"><string name="filename" value="meshes/lawn.ply"/><ref id="mat-itu_glass"/></shape>
  <shape type="ply" id="kiosk"><string name="filename" value="meshes/kiosk.ply"/><ref id="wrapped"/>
    <transform name="to_world"><translate x="50" y="-20" z="0"/></transform></shape>
  <shape type="sphere" id="ball"><float name="radius" value="1"/></shape>
</scene>)");
    const LoadedScene loaded = load_mitsuba(dir / "scene.xml");
    const LoadReport& r = loaded.report;
    CHECK(r.format == "mitsuba");
    CHECK(r.shapes == 3);
    CHECK(r.skipped_shapes == 1);
    CHECK(r.ground_found);
    CHECK(r.ground_shapes == 1);
    CHECK(r.buildings == 2);
    CHECK(r.max_height == doctest::Approx(40));
    const Scene& s = loaded.scene;
    CHECK(s.buildings[0].name == "tower");
    CHECK(s.buildings[0].material == Material::metal);
    CHECK(s.buildings[1].material == Material::brick);
    CHECK(s.height_at(5, 5) == doctest::Approx(40));
    CHECK(s.height_at(52, -18) == doctest::Approx(12));
    CHECK(s.height_at(30, 30) == doctest::Approx(0));
    // The box bottoms lie in the ground plane and are dropped with it.
    CHECK(s.mesh.size() == 10 + 10);
    std::size_t metal = 0;
    for (const auto m : s.mesh.triangle_material) {
        metal += m == Material::metal ? 1 : 0;
    }
    CHECK(metal == 10);
    // The grid is centred on the ground plane.
    CHECK(s.grid.centre()[0] == doctest::Approx(0));

    // Material from the bsdf id when it names no type.
    write_text(dir / "id.xml", R"(<scene version="2.1.0">
  <bsdf type="diffuse" id="mat-itu_glass"/>
  <shape type="ply" id="tower"><string name="filename" value="meshes/Plane.ply"/><ref id="mat-itu_glass"/></shape>
</scene>)");
    CHECK(load_mitsuba(dir / "id.xml").scene.mesh.triangle_material.front() == Material::glass);
}

TEST_CASE("Mitsuba XML: missing meshes, bad XML and dangling references are refused") {
    TempDir dir("mitsuba-bad");
    const auto load = [&](const std::string& name, const std::string& text) {
        write_text(dir / name, text);
        return failure_of([&] { (void)load_mitsuba(dir / name); });
    };
    auto f = load("missing.xml", R"(<scene>
  <bsdf type="itu-radio-material" id="c"><string name="type" value="concrete"/></bsdf>
  <shape type="ply" id="gone"><string name="filename" value="meshes/gone.ply"/><ref id="c"/></shape>
</scene>)");
    CHECK(f.code == ErrorCode::io_error);
    CHECK(contains(f.message, "missing.xml:3"));
    CHECK(contains(f.message, "gone.ply"));
    f = load("broken.xml",
             "<scene>\n<shape type=\"ply\" id=\"a\">\n<string name=\"filename\"\n</scene>");
    CHECK(f.code == ErrorCode::parse_error);
    CHECK(contains(f.message, "broken.xml:"));
    CHECK(contains(f.message, "malformed XML"));
    f = load("ref.xml", R"(<scene>
  <shape type="ply" id="a"><string name="filename" value="a.ply"/><ref id="nope"/></shape>
</scene>)");
    CHECK(contains(f.message, "undefined bsdf 'nope'"));
    f = load("nofile.xml", R"(<scene><shape type="ply" id="a"><ref id="x"/></shape></scene>)");
    CHECK(contains(f.message, "filename"));
    f = load("root.xml", "<world/>");
    CHECK(contains(f.message, "<scene>"));
    f = load("empty.xml", "<scene/>");
    CHECK(contains(f.message, "no ply or obj shapes"));
    // A mesh that exists but is corrupt names the mesh file.
    write_text(dir / "bad.ply", "ply\nformat ascii 1.0\n");
    f = load(
        "corrupt.xml",
        R"(<scene><shape type="ply" id="a"><string name="filename" value="bad.ply"/></shape></scene>)");
    CHECK(f.code == ErrorCode::parse_error);
    CHECK(contains(f.message, "bad.ply"));
}

TEST_CASE("Mitsuba XML: Sionna's etoile scene") {
    const fs::path path = fs::path(WONDER_SHARED_DIR) / "data/sionna-etoile/etoile.xml";
    const LoadedScene loaded = load_mitsuba(path);
    const LoadReport& r = loaded.report;
    CHECK(r.shapes == 565);
    CHECK(r.triangles_read == 13098);
    CHECK(r.ground_found);
    CHECK(r.ground_shapes == 1);
    CHECK(r.unknown_materials == 0);
    CHECK(r.triangles + r.ground_triangles == 13098);
    CHECK(r.max_height == doctest::Approx(50).epsilon(0.05));
    CHECK(loaded.scene.ground_z == doctest::Approx(0));
    std::array<std::size_t, 8> per_material{};
    for (const auto m : loaded.scene.mesh.triangle_material) {
        ++per_material[static_cast<std::size_t>(m)];
    }
    CHECK(per_material[static_cast<std::size_t>(Material::marble)] > 0);
    CHECK(per_material[static_cast<std::size_t>(Material::metal)] > 0);
    CHECK(per_material[static_cast<std::size_t>(Material::concrete)] > 0);
    CHECK(per_material[static_cast<std::size_t>(Material::wood)] > 0);
    const double share =
        static_cast<double>(r.service_cells) / static_cast<double>(loaded.scene.grid.cell_count());
    CAPTURE(share);
    CHECK(share > 0.5);
    CHECK(share < 0.95);
    // The tallest roof cell equals the tallest mesh point (downward rays hit the roofs).
    const float top = *std::max_element(loaded.scene.grid.roof_height.begin(),
                                        loaded.scene.grid.roof_height.end());
    CHECK(top <= r.max_height + 1e-3);
    CHECK(top > 0.9 * r.max_height);
}

TEST_CASE("OBJ: groups, usemtl, negative indices, y-up, errors with lines") {
    TempDir dir("obj");
    write_text(dir / "city.obj", R"(# two boxes and a ground
mtllib city.mtl
o ground
v -100 -100 0
v 100 -100 0
v 100 100 0
v -100 100 0
f 1 2 3 4
o tower
usemtl itu_brick
v 0 0 0
v 10 0 0
v 10 10 0
v 0 10 0
v 0 0 30
v 10 0 30
v 10 10 30
v 0 10 30
f 9/1/1 10/2/2 11/3/3 12/4/4
f 5 6 10 9
f 6 7 11 10
f 7 8 12 11
f 8 5 9 12
g shed
usemtl unknown_stuff
v 50 50 0
v 60 50 0
v 60 60 6
f -3 -2 -1
)");
    const LoadedScene loaded = load_obj(dir / "city.obj");
    const LoadReport& r = loaded.report;
    CHECK(r.format == "obj");
    CHECK(r.shapes == 3);
    CHECK(r.ground_found);
    CHECK(r.unknown_materials == 2);  // ground (no usemtl) and the shed
    const Scene& s = loaded.scene;
    REQUIRE(s.buildings.size() == 2);
    CHECK(s.buildings[0].name == "tower");
    CHECK(s.buildings[0].material == Material::brick);
    CHECK(s.buildings[1].material == Material::concrete);  // by height: 6 m
    CHECK(s.height_at(5, 5) == doctest::Approx(30));
    CHECK(s.grid.cell_count() - s.grid.service_count() >= 25);

    // y-up input is rotated to z-up.
    write_text(dir / "yup.obj",
               "v -50 0 -50\nv 50 0 -50\nv 50 0 50\nv -50 0 50\nf 1 2 3 4\n"
               "v 0 20 0\nv 10 20 0\nv 10 20 -10\nv 0 20 -10\nf 5 6 7 8\n");
    LoadOptions yup;
    yup.up_axis = UpAxis::y;
    const LoadedScene y = load_obj(dir / "yup.obj", yup);
    CHECK(y.scene.height_at(5, 5) == doctest::Approx(20));

    const auto check = [&](const std::string& name, const std::string& text,
                           const std::string& expect) {
        write_text(dir / name, text);
        const auto failure = failure_of([&] { (void)load_obj(dir / name); });
        CAPTURE(failure.message);
        CHECK(failure.code == ErrorCode::parse_error);
        CHECK(contains(failure.message, name + ":" + expect));
    };
    check("number.obj", "v 0 0 0\nv 1 x 0\n", "2:");
    check("short.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "3:");
    check("range.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 7\n", "4:");
    check("zero.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n", "4:");
    check("before.obj", "v 0 0 0\nf -1 -2 -3\n", "2:");
    write_text(dir / "nofaces.obj", "v 0 0 0\n");
    CHECK(failure_of([&] { (void)load_obj(dir / "nofaces.obj"); }).code == ErrorCode::parse_error);
}

TEST_CASE("load_scene dispatches on the extension") {
    TempDir dir("dispatch");
    write_text(dir / "a.geojson", R"({"type":"FeatureCollection","features":[]})");
    CHECK(load_scene(dir / "a.geojson").report.format == "geojson");
    const auto f = failure_of([&] { (void)load_scene(dir / "a.dxf"); });
    CHECK(f.code == ErrorCode::invalid_argument);
    CHECK(contains(f.message, "a.dxf"));
}

TEST_CASE("every truncation and random corruption loads or throws wonder::Error") {
    const std::uint64_t seed = 4242;
    CAPTURE(seed);
    TempDir dir("fuzz");
    Verts v;
    Faces f;
    box(v, f, 0, 0, 10, 10, 20);
    plane(v, f, 60);
    write_binary_ply(dir / "good.ply", v, f);
    std::string ply;
    {
        std::ifstream in(dir / "good.ply", std::ios::binary);
        ply.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    const std::string ascii_ply =
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n10 0 0\n10 10 5\n0 10 5\n3 0 1 2\n3 0 2 3\n";
    const std::string obj =
        "o a\nusemtl itu_metal\nv 0 0 0\nv 10 0 0\nv 10 10 8\nv 0 10 8\nf 1 2 3\nf 1 3 4\n"
        "g b\nv 20 20 0\nv 30 20 0\nv 30 30 9\nf -3 -2 -1\n";
    const std::string geojson = std::string(R"({"type":"FeatureCollection","features":[)") +
                                feature(R"({"height":"12 m","building":"yes"})") + "," +
                                feature(R"({"building:levels":"4"})", 0.002) + "]}";
    const std::string xml = R"(<scene version="2.1.0">
  <bsdf type="itu-radio-material" id="c"><string name="type" value="concrete"/></bsdf>
  <shape type="ply" id="s"><string name="filename" value="good.ply"/><ref id="c"/>
    <transform name="to_world"><scale value="2"/><rotate z="1" angle="30"/></transform></shape>
</scene>)";
    struct Sample {
        std::string file;
        std::string text;
    };
    const std::vector<Sample> samples{{"fuzz.ply", ply},
                                      {"fuzz-ascii.ply", ascii_ply},
                                      {"fuzz.obj", obj},
                                      {"fuzz.geojson", geojson},
                                      {"fuzz.xml", xml}};
    const auto sane = [](const LoadedScene& loaded) {
        const Scene& s = loaded.scene;
        CHECK(s.mesh.triangle_material.size() == s.mesh.size());
        for (const auto& t : s.mesh.triangles) {
            for (const auto i : t) {
                CHECK(i < s.mesh.vertices.size());
            }
        }
        CHECK(s.grid.service.size() == s.grid.cell_count());
        CHECK(s.grid.roof_height.size() == s.grid.cell_count());
        CHECK(std::isfinite(s.max_height()));
    };
    const auto attempt = [&](const Sample& sample, const std::string& text) {
        write_text(dir / sample.file, text);
        try {
            sane(load_scene(dir / sample.file));
        } catch (const Error& e) {
            CHECK(contains(e.what(), sample.file));
        } catch (const std::exception& e) {
            CAPTURE(sample.file);
            CAPTURE(e.what());
            FAIL("an exception other than wonder::Error escaped");
        }
    };
    Rng rng(seed);
    for (const auto& sample : samples) {
        CAPTURE(sample.file);
        // The untouched sample loads.
        write_text(dir / sample.file, sample.text);
        CHECK_NOTHROW(sane(load_scene(dir / sample.file)));
        if (sample.file == "fuzz.xml") {
            // Corrupting the XML's mesh instead exercises the PLY reader through Mitsuba.
            continue;
        }
        for (std::size_t cut = 0; cut < sample.text.size(); ++cut) {
            attempt(sample, sample.text.substr(0, cut));
        }
        for (int trial = 0; trial < 300; ++trial) {
            std::string text = sample.text;
            const auto flips = 1 + rng.below(3);
            for (std::uint64_t k = 0; k < flips; ++k) {
                text[rng.below(text.size())] = static_cast<char>(rng.below(256));
            }
            attempt(sample, text);
        }
    }
    for (std::size_t cut = 0; cut < xml.size(); cut += 3) {
        attempt(samples[4], xml.substr(0, cut));
    }
    // The XML's mesh, truncated: the error names the mesh.
    write_text(dir / "fuzz.xml", xml);
    write_text(dir / "good.ply", ply.substr(0, ply.size() - 10));
    const auto failure = failure_of([&] { (void)load_mitsuba(dir / "fuzz.xml"); });
    CHECK(contains(failure.message, "good.ply"));
}
