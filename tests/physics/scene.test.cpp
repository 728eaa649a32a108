// Scene geometry checked against hand computation: materials, polygons, rasterisation,
// extrusion, the vertical-ray index and windowing.
#include <cmath>
#include <cstdint>
#include <string>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/physics/scene.hpp>

using namespace wonder;
using namespace wonder::physics;

namespace {

Building box_building(double x0, double y0, double x1, double y1, double h) {
    Building b;
    b.footprint = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
    b.height = h;
    b.material = material_for_height(h);
    return b;
}

double mesh_area_xy(const TriangleMesh& mesh, double z) {
    double area = 0.0;
    for (std::size_t t = 0; t < mesh.size(); ++t) {
        const auto c = mesh.corners(t);
        if (std::abs(c[0].z - z) < 1e-4 && std::abs(c[1].z - z) < 1e-4 &&
            std::abs(c[2].z - z) < 1e-4) {
            area += 0.5 * cross(c[1] - c[0], c[2] - c[0]).z;
        }
    }
    return area;
}

}  // namespace

TEST_CASE("materials map names, heights and reflection coefficients") {
    CHECK(material_from_name("itu_concrete") == Material::concrete);
    CHECK(material_from_name("concrete") == Material::concrete);
    CHECK(material_from_name("itu_marble") == Material::marble);
    CHECK(material_from_name("metal") == Material::metal);
    CHECK(material_from_name("itu_glass") == Material::glass);
    CHECK(material_from_name("mat-itu_glass") == Material::glass);
    CHECK(material_from_name("Wood") == Material::wood);
    CHECK(material_from_name("itu_brick") == Material::brick);
    CHECK(material_from_name("itu_medium_dry_ground") == Material::ground);
    CHECK(material_from_name("itu_plywood") == Material::plywood);
    CHECK(material_from_name("unobtainium") == Material::unknown);
    CHECK(material_from_name("") == Material::unknown);
    CHECK(std::string(to_string(Material::marble)) == "marble");
    CHECK(std::string(to_string(Material::unknown)) == "unknown");

    // The paper's by-height rule and coefficients (tab:params).
    CHECK(material_for_height(3.0) == Material::concrete);
    CHECK(material_for_height(15.0) == Material::concrete);
    CHECK(material_for_height(15.01) == Material::glass);
    CHECK(material_for_height(40.0) == Material::glass);
    CHECK(material_for_height(40.01) == Material::metal);
    CHECK(reflection_coefficient(Material::concrete) == doctest::Approx(0.6));
    CHECK(reflection_coefficient(Material::glass) == doctest::Approx(0.4));
    CHECK(reflection_coefficient(Material::metal) == doctest::Approx(0.85));
    for (const auto m : {Material::concrete, Material::glass, Material::metal, Material::marble,
                         Material::wood, Material::brick, Material::ground, Material::unknown}) {
        CAPTURE(to_string(m));
        CHECK(reflection_coefficient(m) > 0.0);
        CHECK(reflection_coefficient(m) < 1.0);
    }
}

TEST_CASE("Vec3 arithmetic") {
    const Vec3 a{1, 2, 3};
    const Vec3 b{4, 5, 6};
    CHECK(a + b == Vec3{5, 7, 9});
    CHECK(b - a == Vec3{3, 3, 3});
    CHECK(dot(a, b) == doctest::Approx(32));
    CHECK(cross(Vec3{1, 0, 0}, Vec3{0, 1, 0}) == Vec3{0, 0, 1});
    CHECK(norm(Vec3{3, 4, 0}) == doctest::Approx(5));
    CHECK(horizontal_distance(Vec3{0, 0, 5}, Vec3{3, 4, 100}) == doctest::Approx(5));
}

TEST_CASE("point in polygon, with and without holes") {
    const Ring square{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
    CHECK(point_in_ring(square, 5, 5));
    CHECK_FALSE(point_in_ring(square, 11, 5));
    CHECK_FALSE(point_in_ring(square, -0.1, 5));
    CHECK(signed_area(square) == doctest::Approx(100));
    // A concave L: the notch is outside.
    const Ring l{{0, 0}, {10, 0}, {10, 4}, {4, 4}, {4, 10}, {0, 10}};
    CHECK(point_in_ring(l, 2, 8));
    CHECK(point_in_ring(l, 8, 2));
    CHECK_FALSE(point_in_ring(l, 8, 8));
    CHECK(signed_area(l) == doctest::Approx(64));
    Building b = box_building(0, 0, 10, 10, 5);
    b.holes.push_back({{3, 3}, {3, 7}, {7, 7}, {7, 3}});
    CHECK(point_in_footprint(b, 1, 1));
    CHECK_FALSE(point_in_footprint(b, 5, 5));
}

TEST_CASE("make_grid centres the 700 m / 2 m grid and refuses bad sizes") {
    const ServiceGrid g = make_grid(350, 350);
    CHECK(g.nx == 350);
    CHECK(g.ny == 350);
    CHECK(g.origin_x == doctest::Approx(0));
    CHECK(g.cell_centre(0, 0)[0] == doctest::Approx(1));
    CHECK(g.cell_centre(349, 349)[1] == doctest::Approx(699));
    CHECK(g.index(3, 2) == 2 * 350 + 3);
    CHECK(g.contains(0, 0));
    CHECK_FALSE(g.contains(700, 10));
    CHECK(g.cell_of(3.9, 0.1).value() == std::array<std::size_t, 2>{1, 0});
    CHECK_FALSE(g.cell_of(-1, 0).has_value());
    CHECK(g.service_count() == 350 * 350);
    CHECK_THROWS_AS((void)make_grid(0, 0, -1), Error);
    CHECK_THROWS_AS((void)make_grid(0, 0, 700, 0), Error);
    CHECK_THROWS_AS((void)make_grid(std::nan(""), 0), Error);
}

TEST_CASE("rasterised area of a square footprint matches its area") {
    // 20 m x 20 m on a 2 m grid covers 100 cells whether or not it is aligned with the cells.
    for (const double shift : {0.0, 0.5, 1.0, 1.3}) {
        CAPTURE(shift);
        ServiceGrid g = make_grid(50, 50, 100, 2.0);
        rasterise_footprints(g, {box_building(10 + shift, 20 + shift, 30 + shift, 40 + shift, 12)});
        CHECK(g.cell_count() - g.service_count() == 100);
        const auto c = g.cell_of(20 + shift, 30 + shift).value();
        CHECK(g.roof_height[g.index(c[0], c[1])] == doctest::Approx(12));
    }
    // A diamond (square rotated 45 degrees) of area 800 m^2: its raster is within a ring of
    // boundary cells of the true area.
    ServiceGrid g = make_grid(50, 50, 100, 1.0);
    Building d;
    d.footprint = {{50, 30}, {70, 50}, {50, 70}, {30, 50}};
    d.height = 10;
    rasterise_footprints(g, {d});
    const double covered = static_cast<double>(g.cell_count() - g.service_count());
    CHECK(covered == doctest::Approx(800).epsilon(0.03));
    // The tallest overlapping building wins the roof height.
    ServiceGrid h = make_grid(50, 50, 100, 2.0);
    rasterise_footprints(h, {box_building(0, 0, 20, 20, 8), box_building(10, 10, 30, 30, 25)});
    const auto c = h.cell_of(15, 15).value();
    CHECK(h.roof_height[h.index(c[0], c[1])] == doctest::Approx(25));
}

TEST_CASE("extruded prism: walls face out, roof faces up, areas are exact") {
    const auto mesh = extrude_buildings({box_building(0, 0, 10, 20, 30)});
    CHECK(mesh.size() == 4 * 2 + 2);
    CHECK(mesh.triangle_material.size() == mesh.size());
    CHECK(mesh_area_xy(mesh, 30.0) == doctest::Approx(200));
    const Bounds3 box = mesh.bounds();
    CHECK(box.min.z == doctest::Approx(0));
    CHECK(box.max.z == doctest::Approx(30));
    for (std::size_t t = 0; t < mesh.size(); ++t) {
        const auto c = mesh.corners(t);
        const Vec3 centre = (c[0] + c[1] + c[2]) / 3.0;
        const Vec3 n = mesh.normal(t);
        // Outward: moving along the normal from the face centre leaves the box.
        const Vec3 probe = centre + n * 0.5;
        const bool outside =
            probe.x < 0 || probe.x > 10 || probe.y < 0 || probe.y > 20 || probe.z > 30;
        CAPTURE(t);
        CHECK(outside);
    }
    // Clockwise input is normalised the same way.
    Building cw = box_building(0, 0, 10, 20, 30);
    std::reverse(cw.footprint.begin(), cw.footprint.end());
    const auto again = extrude_buildings({cw});
    CHECK(mesh_area_xy(again, 30.0) == doctest::Approx(200));
}

TEST_CASE("triangulation of concave polygons and polygons with holes") {
    const Ring l{{0, 0}, {10, 0}, {10, 4}, {4, 4}, {4, 10}, {0, 10}};
    const auto [points, tris] = triangulate_polygon(l);
    CHECK(tris.size() == 4);
    double area = 0.0;
    for (const auto& t : tris) {
        area += 0.5 * physics::detail::cross2(points[t[0]], points[t[1]], points[t[2]]);
    }
    CHECK(area == doctest::Approx(64));

    Building courtyard = box_building(0, 0, 30, 30, 10);
    courtyard.holes.push_back({{10, 10}, {10, 20}, {20, 20}, {20, 10}});
    const auto mesh = extrude_buildings({courtyard});
    CHECK(mesh_area_xy(mesh, 10.0) == doctest::Approx(900 - 100));
    // Walls: 4 outer + 4 inner edges, 2 triangles each.
    std::size_t walls = 0;
    for (std::size_t t = 0; t < mesh.size(); ++t) {
        walls += std::abs(mesh.normal(t).z) < 1e-9 ? 1 : 0;
    }
    CHECK(walls == 16);
}

TEST_CASE("ray_triangle hits and misses") {
    const Vec3 a{0, 0, 0};
    const Vec3 b{1, 0, 0};
    const Vec3 c{0, 1, 0};
    const auto hit = ray_triangle({0.2, 0.2, 5}, {0, 0, -1}, a, b, c);
    REQUIRE(hit.has_value());
    CHECK(*hit == doctest::Approx(5));
    CHECK_FALSE(ray_triangle({0.8, 0.8, 5}, {0, 0, -1}, a, b, c).has_value());
    CHECK_FALSE(ray_triangle({0.2, 0.2, 5}, {0, 0, 1}, a, b, c).has_value());
    CHECK_FALSE(ray_triangle({0.2, 0.2, 5}, {1, 0, 0}, a, b, c).has_value());
}

TEST_CASE("downward ray over a box mesh gives the box height") {
    const std::uint64_t seed = 20261213;
    CAPTURE(seed);
    Rng rng(seed);
    for (int trial = 0; trial < 20; ++trial) {
        const double x0 = 100 * rng.uniform();
        const double y0 = 100 * rng.uniform();
        const double w = 5 + 30 * rng.uniform();
        const double d = 5 + 30 * rng.uniform();
        const double h = 3 + 100 * rng.uniform();
        CAPTURE(trial);
        const auto mesh = extrude_buildings({box_building(x0, y0, x0 + w, y0 + d, h)});
        const VerticalRayIndex index(mesh, 4.0);
        const auto top = index.top_z(x0 + 0.5 * w, y0 + 0.5 * d);
        REQUIRE(top.has_value());
        CHECK(*top == doctest::Approx(h).epsilon(1e-5));
        CHECK_FALSE(index.top_z(x0 - 1, y0 - 1).has_value());
        CHECK_FALSE(index.top_z(x0 + w + 0.5, y0 + 0.5 * d).has_value());
        CHECK_FALSE(index.top_z(1e6, 1e6).has_value());
    }
}

TEST_CASE("mesh rasterisation agrees with footprint rasterisation") {
    const std::uint64_t seed = 7;
    CAPTURE(seed);
    Rng rng(seed);
    std::vector<Building> buildings;
    for (int i = 0; i < 30; ++i) {
        const double x0 = 180 * rng.uniform() + 0.37;
        const double y0 = 180 * rng.uniform() + 0.37;
        buildings.push_back(box_building(x0, y0, x0 + 3 + 15 * rng.uniform(),
                                         y0 + 3 + 15 * rng.uniform(), 2 + 60 * rng.uniform()));
    }
    ServiceGrid a = make_grid(100, 100, 200, 2.0);
    ServiceGrid b = a;
    rasterise_footprints(a, buildings);
    rasterise_mesh(b, extrude_buildings(buildings), 0.0);
    std::size_t mismatched = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < a.cell_count(); ++i) {
        mismatched += a.service[i] != b.service[i] ? 1 : 0;
        worst = std::max(worst, std::abs(static_cast<double>(a.roof_height[i] - b.roof_height[i])));
    }
    CHECK(mismatched == 0);
    CHECK(worst < 1e-3);
    CHECK(a.service_count() < a.cell_count());
}

TEST_CASE("scene point queries: height_at and inside_building") {
    Scene s = scene_from_buildings("t", {box_building(10, 10, 20, 20, 30)}, make_grid(50, 50, 100),
                                   {0, 0}, 2.0);
    CHECK(s.has_footprints());
    CHECK(s.height_at(15, 15) == doctest::Approx(30));
    CHECK(s.height_at(25, 15) == doctest::Approx(0));
    CHECK(s.inside_building(15, 15, 2.0 + 29.0));
    CHECK_FALSE(s.inside_building(15, 15, 2.0 + 31.0));
    CHECK_FALSE(s.inside_building(25, 15, 3.0));
    CHECK(s.max_height() == doctest::Approx(30));
    CHECK(s.mesh.bounds().min.z == doctest::Approx(2.0));
    const Bounds3 box = s.bounds();
    CHECK(box.min.x == doctest::Approx(0));
    CHECK(box.max.x == doctest::Approx(100));
    CHECK(box.max.z == doctest::Approx(32));

    // A mesh-only scene answers from the raster.
    Scene m = scene_from_mesh("m", extrude_buildings({box_building(10, 10, 20, 20, 30)}),
                              make_grid(50, 50, 100), {0, 0});
    CHECK_FALSE(m.has_footprints());
    CHECK(m.height_at(15, 15) == doctest::Approx(30));
    CHECK(m.height_at(25, 15) == doctest::Approx(0));
    CHECK(m.inside_building(15, 15, 10));
}

TEST_CASE("bad buildings are refused with their name") {
    Building two;
    two.footprint = {{0, 0}, {1, 1}};
    two.height = 10;
    two.name = "shed";
    try {
        (void)scene_from_buildings("t", {two}, make_grid(0, 0, 100), {0, 0});
        FAIL("no error");
    } catch (const Error& e) {
        CHECK(e.code() == ErrorCode::invalid_input);
        CHECK(std::string(e.what()).find("shed") != std::string::npos);
    }
    Building nan_height = box_building(0, 0, 1, 1, std::nan(""));
    CHECK_THROWS_AS((void)scene_from_buildings("t", {nan_height}, make_grid(0, 0, 100), {0, 0}),
                    Error);
    TriangleMesh bad;
    bad.add_vertex({0, 0, 0});
    bad.triangles.push_back({0, 0, 5});
    bad.triangle_material.push_back(Material::concrete);
    CHECK_THROWS_AS((void)scene_from_mesh("b", bad, make_grid(0, 0, 100), {0, 0}), Error);
}

TEST_CASE("window re-centres the grid and keeps what touches it") {
    const std::uint64_t seed = 99;
    CAPTURE(seed);
    Rng rng(seed);
    std::vector<Building> buildings;
    for (int i = 0; i < 200; ++i) {
        const double x0 = 1400 * rng.uniform();
        const double y0 = 1400 * rng.uniform();
        buildings.push_back(box_building(x0, y0, x0 + 10 + 20 * rng.uniform(),
                                         y0 + 10 + 20 * rng.uniform(), 5 + 80 * rng.uniform()));
    }
    const Scene big = scene_from_buildings("big", buildings, make_grid(700, 700, 1400), {0.0, 0.0});
    const Scene w = window(big, 500, 600, 300);
    CHECK(w.grid.nx == 150);
    CHECK(w.grid.origin_x == doctest::Approx(350));
    CHECK(w.grid.origin_y == doctest::Approx(450));
    CHECK(w.buildings.size() < big.buildings.size());
    CHECK(w.mesh.size() < big.mesh.size());
    // Cells are aligned with the big grid here, so the rasters agree cell by cell.
    std::size_t mismatched = 0;
    for (std::size_t iy = 0; iy < w.grid.ny; ++iy) {
        for (std::size_t ix = 0; ix < w.grid.nx; ++ix) {
            const auto c = w.grid.cell_centre(ix, iy);
            const auto bc = big.grid.cell_of(c[0], c[1]).value();
            mismatched += w.grid.is_service(ix, iy) != big.grid.is_service(bc[0], bc[1]) ? 1 : 0;
        }
    }
    CHECK(mismatched == 0);
    // The gateway moved onto the new boundary, on a service cell.
    const auto g = w.grid.cell_of(w.gateway[0], w.gateway[1]).value();
    CHECK((g[0] == 0 || g[1] == 0 || g[0] == w.grid.nx - 1 || g[1] == w.grid.ny - 1));
    CHECK(w.grid.is_service(g[0], g[1]));

    // Windowing a mesh-only scene re-casts the rays over the kept triangles.
    const Scene mesh_only = scene_from_mesh("m", big.mesh, big.grid, {0, 0});
    const Scene mw = window(mesh_only, 500, 600, 300);
    CHECK(mw.grid.service_count() == w.grid.service_count());
    CHECK_THROWS_AS((void)window(big, 0, 0, 300, -1), Error);
}

TEST_CASE("boundary gateway is a boundary service cell nearest the hint") {
    Scene s =
        scene_from_buildings("t", {box_building(0, 0, 20, 20, 10)}, make_grid(50, 50, 100), {0, 0});
    const auto gw = boundary_gateway(s.grid, {0, 0});
    const auto c = s.grid.cell_of(gw[0], gw[1]).value();
    CHECK(s.grid.is_service(c[0], c[1]));
    CHECK((c[0] == 0 || c[1] == 0));
    // The corner is built over, so the nearest free boundary cell lies just past the building.
    CHECK(std::max(gw[0], gw[1]) == doctest::Approx(21));
}

TEST_CASE("require_serviceable refuses a window without receivers or with a built-in gateway") {
    // One building over a whole 100 m grid: no service cell.
    const Scene covered = scene_from_buildings("covered", {box_building(-10, -10, 110, 110, 20)},
                                               make_grid(50, 50, 100), {1, 1});
    try {
        require_serviceable(covered, "covered.geojson");
        FAIL("no wonder::Error");
    } catch (const Error& e) {
        CHECK(e.code() == ErrorCode::invalid_input);
        CHECK(std::string(e.what()).find("covered.geojson: no service cell") == 0);
    }
    // A courtyard in the middle, the gateway left in the building.
    Building ring = box_building(-10, -10, 110, 110, 20);
    ring.holes.push_back({{40, 40}, {40, 60}, {60, 60}, {60, 40}});
    Scene yard = scene_from_buildings("yard", {ring}, make_grid(50, 50, 100), {1, 1});
    try {
        require_serviceable(yard, "yard");
        FAIL("no wonder::Error");
    } catch (const Error& e) {
        CHECK(std::string(e.what()).find("yard: the gateway (1, 1) lies inside a building") == 0);
    }
    yard.gateway = {51, 51};
    CHECK_NOTHROW(require_serviceable(yard, "yard"));
    // window() checks the window it cuts, naming the scene and the window.
    const Scene city = scene_from_buildings(
        "city", {box_building(0, 0, 100, 100, 20), box_building(300, 0, 400, 100, 20)},
        make_grid(200, 50, 400), {150, 1});
    try {
        (void)window(city, 50, 50, 60);
        FAIL("no wonder::Error");
    } catch (const Error& e) {
        CHECK(std::string(e.what()).find("scene 'city', window at (50, 50): no service cell") == 0);
    }
    CHECK_NOTHROW((void)window(city, 200, 50, 60));
}
