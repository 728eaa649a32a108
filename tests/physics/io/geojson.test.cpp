// GeoJSON loader: projection, height fallbacks, skipped features and holes on small
// files written here, malformed input, and the Brussels export in WONDER_DATA_DIR.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <sstream>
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
    const fs::path path = fs::path(WONDER_DATA_DIR) / "osm-brussels-place-saint-jean.geojson";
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

namespace {

// A FeatureCollection of Polygon features, each given as its coordinates array text.
std::string collection(const std::vector<std::pair<std::string, std::string>>& features) {
    std::string out = R"({"type":"FeatureCollection","features":[)";
    for (std::size_t i = 0; i < features.size(); ++i) {
        out += (i == 0 ? "" : ",");
        out += R"({"type":"Feature","properties":)" + features[i].first +
               R"(,"geometry":{"type":"Polygon","coordinates":)" + features[i].second + "}}";
    }
    return out + "]}";
}

// A lon/lat rectangle as a closed GeoJSON ring (a stream: GCC 12 warns falsely, -Wrestrict,
// on "[" + std::string).
std::string rect(double lon0, double lat0, double lon1, double lat1) {
    std::ostringstream out;
    out << std::setprecision(10) << "[[" << lon0 << "," << lat0 << "],[" << lon1 << "," << lat0
        << "],[" << lon1 << "," << lat1 << "],[" << lon0 << "," << lat1 << "],[" << lon0 << ","
        << lat0 << "]]";
    return out.str();
}

}  // namespace

TEST_CASE("GeoJSON: unusable heights warn and fall through, absurd heights are refused") {
    TempDir dir("geojson-heights");
    const std::string text = std::string(R"({"type":"FeatureCollection","features":[)") +
                             feature(R"({"height":"-5","building:levels":4})") + "," +
                             feature(R"({"height":"NaN"})", 0.002) + "," +
                             feature(R"({"height":"inf","levels":"-2"})", 0.004) + "," +
                             feature(R"({"height":0,"building:levels":"two"})", 0.006) + "," +
                             feature(R"({"height":"35 m"})", 0.008) + "]}";
    write_text(dir / "messy.geojson", text);
    const LoadedScene loaded = load_geojson(dir / "messy.geojson");
    const LoadReport& r = loaded.report;
    CHECK(r.height_unparsed == 4);
    CHECK(r.levels_unparsed == 2);
    CHECK(r.height_from_tag == 1);
    CHECK(r.height_from_levels == 1);
    CHECK(r.height_default == 3);
    const auto& b = loaded.scene.buildings;
    REQUIRE(b.size() == 5);
    CHECK(b[0].height == doctest::Approx(12));  // -5 ignored, 4 levels x 3 m
    CHECK(b[1].height == doctest::Approx(10));  // NaN ignored, the default
    CHECK(b[2].height == doctest::Approx(10));
    CHECK(b[3].height == doctest::Approx(10));
    CHECK(b[4].height == doctest::Approx(35));
    CHECK(warned(r, {"messy.geojson", "4 unusable `height`", "feature 0", "\"-5\"", "\"NaN\""}));
    CHECK(warned(r, {"messy.geojson", "2 unusable level counts", "levels \"-2\""}));
    CHECK(warned(r, {"messy.geojson", "3 of 5 buildings", "default height", "feature 3"}));

    const auto refused = [&](const std::string& name, const std::string& properties,
                             const std::string& expect) {
        write_text(dir / name, std::string(R"({"type":"FeatureCollection","features":[)") +
                                   feature("{}") + "," + feature(properties, 0.002) + "]}");
        const auto f = failure_of([&] { (void)load_geojson(dir / name); });
        CAPTURE(f.message);
        CHECK(f.code == ErrorCode::invalid_input);
        CHECK(contains(f.message, name));
        CHECK(contains(f.message, "feature 1"));
        CHECK(contains(f.message, expect));
    };
    refused("cm.geojson", R"({"height":1500})", "1000 m");
    refused("levels.geojson", R"({"building:levels":"400"})", "building:levels");
    // 1e39 m used to load and then stop Embree with "a mesh vertex is not finite", naming no
    // file: float cannot hold the roof.
    refused("overflow.geojson", R"({"height":"1e39"})", "1000 m");
    write_text(dir / "tallest.geojson", std::string(R"({"type":"FeatureCollection","features":[)") +
                                            feature(R"({"height":999})") + "]}");
    CHECK(load_geojson(dir / "tallest.geojson").report.max_height == doctest::Approx(999));
    LoadOptions silly;
    silly.default_height = 2000;
    CHECK(failure_of([&] { (void)load_geojson(dir / "tallest.geojson", silly); }).code ==
          ErrorCode::invalid_argument);
}

TEST_CASE("GeoJSON: self-intersecting footprints are refused, or skipped on request") {
    TempDir dir("geojson-crossing");
    const std::string square = "[" + rect(4.0, 50.0, 4.001, 50.001) + "]";
    // A bow-tie: corners 0 and 2 swapped, so edges 0-1 and 2-3 cross in the middle.
    const std::string bow_tie =
        "[[[4.002,50.0],[4.003,50.001],[4.003,50.0],[4.002,50.001],[4.002,50.0]]]";
    write_text(dir / "bowtie.geojson",
               collection({{R"({"building":"yes"})", square}, {R"({"name":"knot"})", bow_tie}}));
    auto f = failure_of([&] { (void)load_geojson(dir / "bowtie.geojson"); });
    CAPTURE(f.message);
    CHECK(f.code == ErrorCode::invalid_input);
    CHECK(contains(f.message, "bowtie.geojson"));
    CHECK(contains(f.message, "feature 1 ('knot')"));
    CHECK(contains(f.message, "self-intersecting"));
    CHECK(contains(f.message, "edge 0-1 of the outer ring crosses edge 2-3"));

    LoadOptions skip;
    skip.skip_invalid_footprints = true;
    const LoadedScene kept = load_geojson(dir / "bowtie.geojson", skip);
    CHECK(kept.report.invalid_footprints == 1);
    CHECK(kept.report.buildings == 1);
    CHECK(warned(kept.report, {"bowtie.geojson", "self-intersecting", "feature 1 ('knot')"}));

    // A courtyard poking through the outer wall.
    const std::string poking =
        "[" + rect(4.0, 50.0, 4.001, 50.001) + "," + rect(4.0005, 50.0002, 4.0015, 50.0008) + "]";
    write_text(dir / "hole.geojson", collection({{"{}", poking}}));
    f = failure_of([&] { (void)load_geojson(dir / "hole.geojson"); });
    CAPTURE(f.message);
    CHECK(contains(f.message, "hole.geojson"));
    CHECK(contains(f.message, "of the outer ring crosses"));
    CHECK(contains(f.message, "of hole 1"));

    // Two squares touching at one corner, drawn as one ring: it touches itself, never crosses.
    const std::string touching =
        "[[[4.0,50.0],[4.001,50.0],[4.001,50.001],[4.002,50.001],[4.002,50.002],[4.001,50.002],"
        "[4.001,50.001],[4.0,50.001],[4.0,50.0]]]";
    write_text(dir / "touching.geojson", collection({{"{}", touching}}));
    const LoadedScene touch = load_geojson(dir / "touching.geojson");
    CHECK(touch.report.invalid_footprints == 0);
    CHECK(touch.report.buildings == 1);
}

TEST_CASE("GeoJSON: no service cell, or a gateway inside a building, is refused") {
    TempDir dir("geojson-service");
    // 0.02 x 0.02 degrees at 50 N: about 1.4 km x 2.2 km around the projection origin, over the
    // whole 700 m window.
    const std::string slab = rect(3.99, 49.99, 4.01, 50.01);
    write_text(dir / "slab.geojson", collection({{"{}", "[" + slab + "]"}}));
    auto f = failure_of([&] { (void)load_geojson(dir / "slab.geojson"); });
    CAPTURE(f.message);
    CHECK(f.code == ErrorCode::invalid_input);
    CHECK(contains(f.message, "slab.geojson"));
    CHECK(contains(f.message, "no service cell"));

    // A courtyard off the centre: receivers exist, but no boundary cell is free and the
    // fallback gateway at the window's centre stands in the building.
    const std::string off = "[" + slab + "," + rect(4.002, 50.0005, 4.003, 50.0015) + "]";
    write_text(dir / "courtyard.geojson", collection({{"{}", off}}));
    f = failure_of([&] { (void)load_geojson(dir / "courtyard.geojson"); });
    CAPTURE(f.message);
    CHECK(f.code == ErrorCode::invalid_input);
    CHECK(contains(f.message, "courtyard.geojson"));
    CHECK(contains(f.message, "gateway"));
    CHECK(contains(f.message, "inside a building"));

    // A courtyard on the centre holds the fallback gateway: loaded, with a warning.
    const std::string centred = "[" + slab + "," + rect(3.999, 49.999, 4.001, 50.001) + "]";
    write_text(dir / "plaza.geojson", collection({{"{}", centred}}));
    const LoadedScene plaza = load_geojson(dir / "plaza.geojson");
    CHECK(plaza.scene.gateway[0] == doctest::Approx(0.0));
    CHECK(warned(plaza.report, {"plaza.geojson", "gateway", "centre"}));
}

TEST_CASE("GeoJSON: the Brussels window is mostly padding, and says so") {
    const fs::path path = fs::path(WONDER_DATA_DIR) / "osm-brussels-place-saint-jean.geojson";
    const LoadedScene loaded = load_geojson(path);
    const Scene& s = loaded.scene;
    // Independent count: cells whose centre lies outside the footprints' bounding box.
    double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
    for (const auto& b : s.buildings) {
        const auto box = ring_bounds(b.footprint);
        lo_x = std::min(lo_x, box[0]);
        lo_y = std::min(lo_y, box[1]);
        hi_x = std::max(hi_x, box[2]);
        hi_y = std::max(hi_y, box[3]);
    }
    std::size_t outside = 0;
    for (std::size_t iy = 0; iy < s.grid.ny; ++iy) {
        for (std::size_t ix = 0; ix < s.grid.nx; ++ix) {
            const auto c = s.grid.cell_centre(ix, iy);
            outside += c[0] < lo_x || c[0] > hi_x || c[1] < lo_y || c[1] > hi_y ? 1 : 0;
        }
    }
    const double share = static_cast<double>(outside) / static_cast<double>(s.grid.cell_count());
    CHECK(loaded.report.padded_share == doctest::Approx(share).epsilon(1e-12));
    CHECK(share > 0.8);  // 276 m x 251 m of data in a 700 m window
    CHECK(warned(loaded.report, {"osm-brussels-place-saint-jean.geojson", "padded"}));
    CHECK(loaded.report.invalid_footprints == 0);
    CHECK(loaded.report.height_unparsed == 0);
}

TEST_CASE("GeoJSON: a building:material that names no material warns, once per value") {
    const std::string text =
        R"({"type":"FeatureCollection","features":[)" +
        feature(R"({"building":"yes","height":"12","building:material":"adobe"})") + "," +
        feature(R"({"building":"yes","height":"30","building:material":"adobe"})", 0.002) + "," +
        feature(R"({"building":"yes","height":"20","building:material":"brick"})", 0.004) + "]}";
    const LoadedScene loaded = load_geojson_text(text, "town.geojson");
    // One warning for the unknown value (others, on padding or the gateway, may follow).
    const auto adobe = std::count_if(loaded.report.warnings.begin(), loaded.report.warnings.end(),
                                     [](const std::string& w) { return contains(w, "'adobe'"); });
    CHECK(adobe == 1);
    CHECK(warned(loaded.report, {"town.geojson", "'adobe'", "2 buildings"}));
    CHECK(loaded.scene.buildings[0].material == Material::concrete);  // 12 m, height rule
    CHECK(loaded.scene.buildings[1].material == Material::glass);     // 30 m
    CHECK(loaded.scene.buildings[2].material == Material::brick);
}
