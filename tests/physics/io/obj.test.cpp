// OBJ loader: groups, usemtl, negative indices, y-up and errors with line numbers.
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

TEST_CASE("OBJ: a usemtl name that names no material warns, and its faces take the height rule") {
    TempDir dir("obj-materials");
    write_text(dir / "two.obj", R"(o tower
usemtl unobtainium
v 0 0 0
v 10 0 0
v 10 10 50
f 1 2 3
o hut
usemtl itu_wood
v 20 0 0
v 30 0 0
v 30 10 5
f 4 5 6
)");
    const LoadedScene loaded = load_obj(dir / "two.obj");
    const auto& w = loaded.report.warnings;
    CHECK(std::count_if(w.begin(), w.end(),
                        [](const std::string& x) { return contains(x, "unobtainium"); }) == 1);
    CHECK(warned(loaded.report, {"two.obj", "unobtainium", "1 group"}));
    CHECK(loaded.scene.mesh.triangle_material[0] == Material::metal);  // 50 m
    CHECK(loaded.scene.mesh.triangle_material[1] == Material::wood);
}
