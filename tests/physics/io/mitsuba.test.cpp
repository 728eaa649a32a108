// Mitsuba XML loader: materials, ground by geometry, transforms, refused files, and
// Sionna's etoile scene in WONDER_DATA_DIR.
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
    const fs::path path = fs::path(WONDER_DATA_DIR) / "sionna-etoile/etoile.xml";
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
    // Sionna scenes are z-up, near their origin, and fill the 700 m window but for the 24 m the
    // 676 m ground leaves in y: cell centres at +-1, ..., +-337 of 350 rows lie on it.
    CHECK(r.up_axis == UpAxis::z);
    CAPTURE(r.up_axis_source);
    CHECK(r.up_axis_source.rfind("detected", 0) == 0);
    CHECK(r.recentre_offset == Vec3{0.0, 0.0, 0.0});
    CHECK(r.padded_share == doctest::Approx(1.0 - 338.0 / 350.0).epsilon(0.01));
    CHECK(r.warnings.empty());
    std::array<std::size_t, material_count> per_material{};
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

TEST_CASE("Mitsuba XML: an unknown material warns and takes the height rule, not concrete") {
    TempDir dir("mitsuba-materials");
    fs::create_directories(dir / "meshes");
    Verts v1;
    Faces f1;
    box(v1, f1, 0, 0, 10, 10, 45);
    write_binary_ply(dir / "meshes/tower.ply", v1, f1);
    Verts v2;
    Faces f2;
    box(v2, f2, 30, 0, 8, 8, 12);
    write_binary_ply(dir / "meshes/hall.ply", v2, f2);
    Verts v3;
    Faces f3;
    plane(v3, f3, 150);
    write_binary_ply(dir / "meshes/ground.ply", v3, f3);
    write_text(dir / "scene.xml", R"(<scene version="2.1.0">
  <bsdf type="itu-radio-material" id="odd"><string name="type" value="unobtainium"/></bsdf>
  <bsdf type="itu-radio-material" id="stone"><string name="type" value="marble"/>
    <float name="thickness" value="0.3"/></bsdf>
  <bsdf type="itu-radio-material" id="soil"><string name="type" value="wet_ground"/></bsdf>
  <shape type="ply" id="tower"><string name="filename" value="meshes/tower.ply"/><ref id="odd"/></shape>
  <shape type="ply" id="hall"><string name="filename" value="meshes/hall.ply"/><ref id="stone"/></shape>
  <shape type="ply" id="ground"><string name="filename" value="meshes/ground.ply"/><ref id="soil"/></shape>
</scene>)");
    const LoadedScene loaded = load_mitsuba(dir / "scene.xml");
    const LoadReport& r = loaded.report;
    CHECK(r.unknown_materials == 1);
    // One warning names the material (others, on padding or the gateway, may follow).
    CHECK(std::count_if(r.warnings.begin(), r.warnings.end(),
                        [](const std::string& w) { return contains(w, "unobtainium"); }) == 1);
    CHECK(warned(r, {"scene.xml", "unobtainium", "height rule"}));
    const Scene& s = loaded.scene;
    CHECK(s.buildings[0].material == Material::metal);  // 45 m: the height rule, not concrete
    CHECK(s.buildings[1].material == Material::marble);
    CHECK(s.thickness[static_cast<std::size_t>(Material::marble)] == doctest::Approx(0.3));
    CHECK(s.thickness[static_cast<std::size_t>(Material::concrete)] == doctest::Approx(0.1));
    CHECK(s.ground_material == Material::wet_ground);
    REQUIRE(s.mesh.triangle_building.size() == s.mesh.size());
    for (std::size_t t = 0; t < s.mesh.size(); ++t) {
        CHECK(s.mesh.triangle_building[t] < s.buildings.size());
    }
    // A thickness that is not a positive number is refused with the line.
    write_text(dir / "bad.xml", R"(<scene version="2.1.0">
  <bsdf type="itu-radio-material" id="stone"><string name="type" value="marble"/>
    <float name="thickness" value="-1"/></bsdf>
</scene>)");
    const auto f = failure_of([&] { (void)load_mitsuba(dir / "bad.xml"); });
    CHECK(contains(f.message, "bad.xml:3"));
    CHECK(contains(f.message, "thickness"));
}

TEST_CASE("Mitsuba XML: etoile keeps its own materials and its concrete ground") {
    const LoadedScene loaded = load_mitsuba(fs::path(WONDER_DATA_DIR) / "sionna-etoile/etoile.xml");
    CHECK(loaded.report.warnings.empty());
    CHECK(loaded.scene.ground_material == Material::concrete);
    CHECK(loaded.scene.thickness[static_cast<std::size_t>(Material::marble)] ==
          doctest::Approx(0.1));
}
