// The Embree wrapper against geometry worked out by hand: segments through and past a box,
// closest hits, wall crossings, packet vs single-ray LoS maps, and the thread pool.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/physics/embree_scene.hpp>

#include "physics/fixtures.hpp"

using namespace wonder;
using namespace wonder::physics;
using wonder::physics::testing::box;
using wonder::physics::testing::small_city;
using wonder::physics::testing::square_scene;

TEST_CASE("thread pool runs every index once, rethrows, and nests serially") {
    ThreadPool pool(2);
    CHECK(pool.size() == 2);
    std::vector<std::atomic<int>> seen(1000);
    pool.parallel_for(seen.size(), [&](std::size_t i) { seen[i].fetch_add(1); });
    CHECK(std::all_of(seen.begin(), seen.end(), [](const auto& s) { return s.load() == 1; }));
    std::atomic<int> inner{0};
    pool.parallel_for(
        4, [&](std::size_t) { pool.parallel_for(3, [&](std::size_t) { inner.fetch_add(1); }); });
    CHECK(inner.load() == 12);
    CHECK_THROWS_AS(pool.parallel_for(10,
                                      [](std::size_t i) {
                                          if (i == 7) {
                                              throw std::runtime_error("seven");
                                          }
                                      }),
                    std::runtime_error);
    pool.parallel_for(0, [](std::size_t) { FAIL("no index for an empty loop"); });
}

TEST_CASE("an empty scene blocks nothing") {
    const TriangleMesh mesh;
    const EmbreeScene tracer(mesh);
    CHECK(tracer.triangle_count() == 0);
    CHECK_FALSE(tracer.occluded({{0, 0, 0}, {100, 100, 100}}));
    CHECK_FALSE(tracer.closest_hit({0, 0, 0}, {1, 0, 0}, 0.0, 1e9).has_value());
}

TEST_CASE("a box blocks segments through it and reports hits and crossings") {
    // Box [40, 60] x [40, 60] x [0, 30], concrete.
    const Scene scene = square_scene({box(40, 40, 60, 60, 30, Material::concrete)});
    const EmbreeScene tracer(scene.mesh);
    CHECK(tracer.triangle_count() == scene.mesh.size());
    CHECK(tracer.occluded({{10, 50, 10}, {90, 50, 10}}));
    CHECK_FALSE(tracer.occluded({{10, 50, 35}, {90, 50, 35}}));    // over the roof
    CHECK_FALSE(tracer.occluded({{10, 30, 10}, {90, 30, 10}}));    // beside it
    CHECK_FALSE(tracer.occluded({{10, 50, 10}, {39.9, 50, 10}}));  // stops short of the wall

    const auto hit = tracer.closest_hit({10, 50, 10}, {1, 0, 0}, 0.0, 1000.0);
    REQUIRE(hit.has_value());
    CHECK(hit->t == doctest::Approx(30.0).epsilon(1e-6));
    CHECK(hit->point.x == doctest::Approx(40.0).epsilon(1e-6));
    CHECK(hit->normal.x == doctest::Approx(-1.0));  // extruded walls face outwards
    CHECK(hit->material == Material::concrete);

    std::vector<Crossing> crossings;
    tracer.crossings({{10, 50, 10}, {90, 50, 10}}, crossings);
    REQUIRE(crossings.size() == 2);
    CHECK(crossings[0].distance == doctest::Approx(30.0).epsilon(1e-5));
    CHECK(crossings[1].distance == doctest::Approx(50.0).epsilon(1e-5));
    // Through the shared edge of a wall's two triangles: still one crossing per wall.
    tracer.crossings({{10, 40.0 + 1e-7, 0.0}, {90, 60 - 1e-7, 30.0}}, crossings);
    CHECK(crossings.size() == 2);
    tracer.crossings({{10, 50, 35}, {90, 50, 35}}, crossings);
    CHECK(crossings.empty());
}

TEST_CASE("packets, streams and single rays agree") {
    const Scene scene = small_city(7);
    const EmbreeScene tracer(scene.mesh);
    Rng rng(derive_seed(7, 1));
    CAPTURE(7);
    std::vector<Segment> segments;
    for (int k = 0; k < 400; ++k) {
        segments.push_back({{rng.uniform() * 240, rng.uniform() * 240, 70.0},
                            {rng.uniform() * 240, rng.uniform() * 240, 1.5}});
    }
    std::vector<std::uint8_t> many(segments.size());
    std::vector<std::uint8_t> stream(segments.size());
    std::vector<RTCRay> scratch;
    tracer.occluded_many(segments, many);
    tracer.occluded_stream(segments, stream, scratch);
    std::size_t blocked = 0;
    for (std::size_t k = 0; k < segments.size(); ++k) {
        const std::uint8_t single = tracer.occluded(segments[k]) ? 1 : 0;
        CHECK(many[k] == single);
        CHECK(stream[k] == single);
        blocked += single;
    }
    CHECK(blocked > 0);  // the city does block something
    CHECK(blocked < segments.size());
}

TEST_CASE("LoS map: packet mode equals single rays, on one thread and two") {
    const Scene scene = small_city(3);
    const EmbreeScene tracer(scene.mesh);
    ThreadPool one(1);
    ThreadPool two(2);
    const Vec3 tx{120, 130, 70};
    const std::size_t n = scene.grid.cell_count();
    std::vector<std::uint8_t> a(n);
    std::vector<std::uint8_t> b(n);
    std::vector<std::uint8_t> c(n);
    tracer.los_map(tx, scene.grid, 1.5, scene.grid.service, a, one, LosMode::single);
    tracer.los_map(tx, scene.grid, 1.5, scene.grid.service, b, one, LosMode::packet16);
    tracer.los_map(tx, scene.grid, 1.5, scene.grid.service, c, two, LosMode::packet16);
    CHECK(a == b);
    CHECK(b == c);
    for (std::size_t i = 0; i < n; ++i) {
        if (scene.grid.service[i] == 0) {
            CHECK(a[i] == 0);
        }
    }
}

TEST_CASE("bad meshes are rejected with wonder::Error") {
    const std::vector<std::array<float, 3>> vertices{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    const std::vector<std::array<std::uint32_t, 3>> bad_index{{0, 1, 3}};
    CHECK_THROWS_AS(EmbreeScene(vertices, bad_index, {}), wonder::Error);
    const std::vector<std::array<std::uint32_t, 3>> ok{{0, 1, 2}};
    const std::vector<Material> two{Material::glass, Material::glass};
    CHECK_THROWS_AS(EmbreeScene(vertices, ok, two), wonder::Error);
    const std::vector<std::array<float, 3>> nan_vertex{
        {0, 0, 0}, {1, std::numeric_limits<float>::quiet_NaN(), 0}, {0, 1, 0}};
    CHECK_THROWS_AS(EmbreeScene(nan_vertex, ok, {}), wonder::Error);
    const EmbreeScene fine(vertices, ok, {});
    CHECK(fine.material(0) == Material::unknown);
}

TEST_CASE("crossings16 finds the surfaces crossings() finds, and stops past its limit") {
    const Scene scene = testing::small_city(9, 240.0, 4.0);
    const EmbreeScene tracer(scene.mesh);
    Rng rng(derive_seed(9, 2));
    std::vector<Crossing> reference;
    std::size_t compared = 0;
    for (int packet = 0; packet < 40; ++packet) {
        std::array<Segment, 16> segs{};
        std::array<std::uint8_t, 16> active{};
        std::array<std::uint8_t, 16> limit{};
        for (std::size_t k = 0; k < 16; ++k) {
            segs[k] = {{240.0 * rng.uniform(), 240.0 * rng.uniform(), 1.5},
                       {240.0 * rng.uniform(), 240.0 * rng.uniform(), 10.0 + 60.0 * rng.uniform()}};
            active[k] = k % 7 == 3 ? 0 : 1;
            limit[k] = static_cast<std::uint8_t>(k % 2 == 0 ? 7 : 2);
        }
        std::array<CrossingHits, 16> hits{};
        tracer.crossings16(segs, active, limit, hits);
        for (std::size_t k = 0; k < 16; ++k) {
            CAPTURE(packet);
            CAPTURE(k);
            if (active[k] == 0) {
                CHECK(hits[k].count == 0);
                continue;
            }
            tracer.crossings(segs[k], reference);
            const std::size_t want = std::min<std::size_t>(reference.size(), limit[k] + 1U);
            CHECK(hits[k].count == want);
            if (reference.size() <= limit[k]) {
                // Every crossing found, at the same places (in units of the segment).
                const double length = norm(segs[k].to - segs[k].from);
                std::vector<double> got(hits[k].t.begin(), hits[k].t.begin() + hits[k].count);
                std::sort(got.begin(), got.end());
                for (std::size_t i = 0; i < reference.size(); ++i) {
                    CHECK(got[i] * length == doctest::Approx(reference[i].distance).epsilon(1e-4));
                }
                ++compared;
            }
        }
    }
    CHECK(compared > 200);
}
