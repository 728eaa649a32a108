// A2G gain maps against closed forms computed here: free space (Friis), the ground image, a
// one-wall image-method reflection, slab transmission through walls, the two-ray ground with
// Fresnel's coefficient, a second-order corner reflector, knife-edge diffraction over a screen,
// and energy bounds; the first-order field against the maps of the code before issue 10; the
// cache; and the incremental field update against full recomputation on 100 random moves.
//
// Tolerances: every closed form is matched to 1e-3 dB (the acceptance is 0.1 dB). The maps are
// float, which alone costs up to 5e-7 dB; the surface table interpolates within 1e-4 dB;
// everything else is the same physics evaluated two ways in double precision.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <numeric>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include <wonder/core/rng.hpp>
#include <wonder/physics/a2g_field.hpp>
#include <wonder/physics/io/scene_file.hpp>
#include <wonder/physics/metrics.hpp>

#include "physics/closed_forms.hpp"
#include "physics/fixtures.hpp"

using namespace wonder;
using namespace wonder::physics;
using wonder::physics::testing::box;
using wonder::physics::testing::small_city;
using wonder::physics::testing::square_scene;

namespace {

// Friis in dB written independently of the library: 20 log10(4 pi d f / c).
double friis_db(double d, double f) {
    return 20.0 * std::log(4.0 * 3.14159265358979323846 * d * f / 299792458.0) / std::log(10.0);
}

double db(double linear) {
    return 10.0 * std::log10(linear);
}

struct Rig {
    explicit Rig(Scene s, std::size_t threads = 2)
        : scene(std::move(s)),
          tracer(scene.mesh),
          pool(threads),
          cells(scene.grid, scene.ground_z) {}
    Scene scene;
    EmbreeScene tracer;
    ThreadPool pool;
    ServiceCells cells;
};

}  // namespace

TEST_CASE("free-space cells equal Friis within 1e-3 dB") {
    Rig rig(square_scene({}));
    A2gParams p;  // every mechanism of the default: with no building only the direct path
    p.propagation.ground_reflection = false;
    const GainMapBuilder builder(rig.scene, rig.tracer, rig.cells, rig.pool, p);
    const Vec3 tx{37.0, 61.0, 70.0};
    const GainMap map = builder.build(tx);
    REQUIRE(map.gain.size() == rig.cells.size());
    double worst = 0.0;
    for (std::size_t k = 0; k < rig.cells.size(); ++k) {
        const Vec3 rx = rig.cells.receiver(k);
        const double d = std::sqrt((rx.x - tx.x) * (rx.x - tx.x) + (rx.y - tx.y) * (rx.y - tx.y) +
                                   (rx.z - tx.z) * (rx.z - tx.z));
        const double expected_dbm = 25.0 - friis_db(d, 3.5e9);
        const double got_dbm = 25.0 + db(map.gain[k]);
        worst = std::max(worst, std::abs(got_dbm - expected_dbm));
    }
    CAPTURE(worst);
    CHECK(worst < 1e-3);
}

TEST_CASE("the ground reflection adds |Gamma|^2 times Friis over the image path") {
    Rig rig(square_scene({}));
    A2gParams p;
    p.propagation = Propagation::first_order();
    p.propagation.wall_reflections = false;
    const GainMapBuilder builder(rig.scene, rig.tracer, rig.cells, rig.pool, p);
    const Vec3 tx{50.0, 50.0, 70.0};
    const GainMap map = builder.build(tx);
    const double lambda = 299792458.0 / 3.5e9;
    double worst = 0.0;
    for (std::size_t k = 0; k < rig.cells.size(); ++k) {
        const Vec3 rx = rig.cells.receiver(k);
        const double dx = rx.x - tx.x;
        const double dy = rx.y - tx.y;
        const double d = std::sqrt(dx * dx + dy * dy + (70.0 - 1.5) * (70.0 - 1.5));
        const double d_image = std::sqrt(dx * dx + dy * dy + (70.0 + 1.5) * (70.0 + 1.5));
        const double friis = [&](double r) {
            const double a = lambda / (4.0 * std::numbers::pi * r);
            return a * a;
        }(d);
        const double image = [&](double r) {
            const double a = lambda / (4.0 * std::numbers::pi * r);
            return a * a;
        }(d_image);
        worst = std::max(worst, std::abs(db(map.gain[k]) - db(friis + 0.25 * image)));
    }
    CHECK(worst < 1e-3);
}

TEST_CASE("a one-wall scene's reflection equals the image method computed here") {
    // A concrete slab x in [60, 64], y in [-20, 120], 50 m tall; the UAV west of it. Its west face
    // x = 60 mirrors the UAV to x' = 120 - x_tx. Footprint cells x >= 60 are not service cells.
    const double wall_x = 60.0;
    const double wall_h = 50.0;
    Rig rig(square_scene({box(wall_x, -20, 64, 120, wall_h, Material::concrete)}));
    A2gParams p;
    p.propagation = Propagation::first_order();
    p.propagation.ground_reflection = false;
    const GainMapBuilder with_walls(rig.scene, rig.tracer, rig.cells, rig.pool, p);
    p.propagation.wall_reflections = false;
    const GainMapBuilder direct_only(rig.scene, rig.tracer, rig.cells, rig.pool, p);
    const Vec3 tx{30.0, 44.0, 70.0};
    const GainMap both = with_walls.build(tx);
    const GainMap direct = direct_only.build(tx);
    const Vec3 image{2.0 * wall_x - tx.x, tx.y, tx.z};
    const double gamma = 0.6;
    std::size_t lit = 0;
    std::size_t checked = 0;
    double worst = 0.0;
    for (std::size_t k = 0; k < rig.cells.size(); ++k) {
        const Vec3 rx = rig.cells.receiver(k);
        if (rx.x > wall_x) {
            continue;  // behind the wall (cells east of the slab): checked below
        }
        // Where the image -> receiver line crosses the wall plane.
        const double s = (image.x - wall_x) / (image.x - rx.x);
        const double pz = image.z + s * (rx.z - image.z);
        if (std::abs(pz - wall_h) < 0.2) {
            continue;  // receivers whose reflection point sits on the roof edge
        }
        const double path =
            std::sqrt((image.x - rx.x) * (image.x - rx.x) + (image.y - rx.y) * (image.y - rx.y) +
                      (image.z - rx.z) * (image.z - rx.z));
        const double lambda = 299792458.0 / 3.5e9;
        const double a = lambda / (4.0 * std::numbers::pi * path);
        const double reflected = pz < wall_h ? gamma * gamma * a * a : 0.0;
        lit += pz < wall_h ? 1U : 0U;
        const double got = static_cast<double>(both.gain[k]) - static_cast<double>(direct.gain[k]);
        if (reflected > 0.0) {
            REQUIRE(got > 0.0);
            worst = std::max(worst, std::abs(db(got) - db(reflected)));
        } else {
            CHECK(got == doctest::Approx(0.0).epsilon(1e-12));
        }
        ++checked;
    }
    CAPTURE(lit);
    CAPTURE(checked);
    CHECK(lit > 500);
    CHECK(worst < 1e-3);
    // East of the slab, receivers whose straight line to the UAV passes under the roof get
    // nothing: no LoS and no face they can see the UAV in.
    std::size_t shadowed = 0;
    for (std::size_t k = 0; k < rig.cells.size(); ++k) {
        const Vec3 rx = rig.cells.receiver(k);
        if (rx.x < 64.5) {
            continue;
        }
        const double z_at_wall = tx.z + (wall_x - tx.x) / (rx.x - tx.x) * (rx.z - tx.z);
        if (z_at_wall < wall_h - 0.5) {
            CHECK(both.gain[k] == 0.0F);
            ++shadowed;
        }
    }
    CHECK(shadowed > 100);
}

TEST_CASE("gain maps do not depend on the thread count") {
    const Scene scene = small_city(11);
    const EmbreeScene tracer(scene.mesh);
    const ServiceCells cells(scene.grid, scene.ground_z);
    ThreadPool one(1);
    ThreadPool two(2);
    const GainMapBuilder a(scene, tracer, cells, one);
    const GainMapBuilder b(scene, tracer, cells, two);
    const Vec3 tx{105.0, 95.0, 70.0};
    CHECK(a.build(tx).gain == b.build(tx).gain);
}

TEST_CASE("back-face culling on extruded scenes changes nothing without transmission") {
    const Scene scene = small_city(13);
    REQUIRE(scene.has_footprints());
    const EmbreeScene tracer(scene.mesh);
    const ServiceCells cells(scene.grid, scene.ground_z);
    ThreadPool pool(2);
    A2gParams p;
    p.propagation = Propagation::first_order();
    p.propagation.outer_side_only = true;
    const GainMapBuilder culled(scene, tracer, cells, pool, p);
    p.propagation.outer_side_only = false;
    const GainMapBuilder full(scene, tracer, cells, pool, p);
    for (const Vec3 tx : {Vec3{105.0, 95.0, 70.0}, Vec3{15.0, 200.0, 70.0}}) {
        const auto a = culled.build(tx).gain;
        const auto b = full.build(tx).gain;
        REQUIRE(a.size() == b.size());
        double worst = 0.0;
        for (std::size_t k = 0; k < a.size(); ++k) {
            worst = std::max(worst,
                             std::abs(double(a[k]) - double(b[k])) / std::max(double(b[k]), 1e-30));
        }
        CHECK(worst < 1e-6);
    }
}

TEST_CASE("bad transmitter positions throw") {
    Rig rig(square_scene({}));
    const GainMapBuilder builder(rig.scene, rig.tracer, rig.cells, rig.pool);
    CHECK_THROWS_AS((void)builder.build({std::nan(""), 0, 70}), wonder::Error);
    CHECK_THROWS_AS((void)builder.build({10, 10, 1.0}), wonder::Error);
    A2gParams bad;
    bad.bandwidth_hz = -1;
    CHECK_THROWS_AS(GainMapBuilder(rig.scene, rig.tracer, rig.cells, rig.pool, bad), wonder::Error);
}

TEST_CASE("the cache returns the same map per lattice key and evicts least recently used") {
    Rig rig(square_scene({}, 60.0, 4.0));
    const GainMapBuilder builder(rig.scene, rig.tracer, rig.cells, rig.pool);
    const std::size_t one_map = GainMap{{}, std::vector<float>(rig.cells.size())}.bytes();
    GainMapCache cache(builder, 2 * one_map + one_map / 2, 5.0, 5.0, 1.0);
    const auto a = cache.get({5.0, 5.0, 70.0});
    const auto a2 = cache.get({5.2, 4.9, 70.1});  // same key: quantised to 1 m
    CHECK(a.get() == a2.get());
    CHECK(cache.hits() == 1);
    CHECK(cache.misses() == 1);
    const auto b = cache.get({15.0, 5.0, 70.0});
    (void)cache.get({5.0, 5.0, 70.0});            // a becomes most recent
    const auto c = cache.get({25.0, 5.0, 70.0});  // evicts b
    CHECK(cache.size() == 2);
    CHECK(cache.contains({5.0, 5.0, 70.0}));
    CHECK_FALSE(cache.contains({15.0, 5.0, 70.0}));
    CHECK(cache.contains({25.0, 5.0, 70.0}));
    CHECK(b->gain.size() == rig.cells.size());  // evicted maps stay valid for their holders
    CHECK(cache.bytes() <= 2 * one_map + one_map / 2);
    CHECK(c->transmitter.x == doctest::Approx(25.0));
}

TEST_CASE("incremental field updates agree with full recomputation on 100 random moves") {
    const std::uint64_t seed = 5;
    CAPTURE(seed);
    const Scene scene = small_city(seed, 200.0, 4.0);
    const EmbreeScene tracer(scene.mesh);
    const ServiceCells cells(scene.grid, scene.ground_z);
    ThreadPool pool(2);
    A2gParams params;
    const GainMapBuilder builder(scene, tracer, cells, pool, params);
    GainMapCache cache(builder, std::size_t{256} << 20U, scene.grid.origin_x, scene.grid.origin_y);
    Rng rng(derive_seed(seed, 99));
    const std::vector<Vec3> positions = testing::uav_positions(scene, rng, 40);
    const std::size_t n = 6;
    std::vector<std::shared_ptr<const GainMap>> maps;
    for (std::size_t i = 0; i < n; ++i) {
        maps.push_back(cache.get(positions[rng.below(positions.size())]));
    }
    RadioField incremental(cells.size(), params.eirp_mw());
    incremental.assign(maps);
    MetricParams mp;
    mp.noise_mw = params.noise_mw();
    double worst = 0.0;
    double worst_metric = 0.0;
    for (int move = 0; move < 100; ++move) {
        const std::size_t who = rng.below(n);
        const auto map = cache.get(positions[rng.below(positions.size())]);
        maps[who] = map;
        // The evaluator's non-mutating preview must equal the mutating update.
        std::vector<double> preview_serving;
        std::vector<double> preview_total;
        incremental.preview_replace(who, *map, preview_serving, preview_total);
        incremental.replace(who, map);
        RadioField full(cells.size(), params.eirp_mw());
        full.assign(maps);
        for (std::size_t c = 0; c < cells.size(); ++c) {
            REQUIRE(incremental.serving()[c] == full.serving()[c]);
            REQUIRE(preview_serving[c] == full.serving()[c]);
            const double scale = std::max(full.total()[c], 1e-30);
            worst = std::max(worst, std::abs(incremental.total()[c] - full.total()[c]) / scale);
            worst = std::max(worst, std::abs(preview_total[c] - full.total()[c]) / scale);
        }
        const Metrics mi = compute_metrics(incremental.serving(), incremental.total(), 1.0, mp);
        const Metrics mf = compute_metrics(full.serving(), full.total(), 1.0, mp);
        for (std::size_t k = 0; k < metric_count; ++k) {
            const double scale = std::max(std::abs(mf.raw[k]), 1e-300);
            worst_metric = std::max(worst_metric, std::abs(mi.raw[k] - mf.raw[k]) / scale);
        }
        CHECK(mi.score == doctest::Approx(mf.score).epsilon(1e-9));
    }
    CAPTURE(worst);
    CAPTURE(worst_metric);
    CHECK(worst < 1e-6);
    CHECK(worst_metric < 1e-6);
}

TEST_CASE("combining gain maps equals the scalar loop bit for bit, with and without the server") {
    // Independent reference: per cell the largest eirp * g over the maps (first of equals wins)
    // and the fixed-point sum, one cell at a time in double precision.
    const std::uint64_t seed = derive_seed(5, 7);
    CAPTURE(seed);
    Rng rng(seed);
    const double eirp = A2gParams{}.eirp_mw();
    for (const std::size_t cells : {1, 7, 8, 9, 100, 1001}) {
        for (const std::size_t uavs : {1, 2, 10}) {
            CAPTURE(cells);
            CAPTURE(uavs);
            std::vector<std::shared_ptr<const GainMap>> owned;
            std::vector<const GainMap*> maps;
            for (std::size_t i = 0; i < uavs; ++i) {
                GainMap m{{0.0, 0.0, 0.0}, std::vector<float>(cells, 0.0F)};
                for (float& g : m.gain) {
                    const double u = rng.uniform();
                    if (u < 0.3) {
                        g = 0.0F;  // unreached
                    } else if (u < 0.35) {
                        g = 1e-9F;  // ties between UAVs
                    } else if (u < 0.4) {
                        g = std::numeric_limits<float>::denorm_min() * 3.0F;  // subnormal
                    } else {
                        g = static_cast<float>(std::pow(10.0, -16.0 + 12.0 * rng.uniform()));
                    }
                }
                owned.push_back(std::make_shared<const GainMap>(std::move(m)));
                maps.push_back(owned.back().get());
            }
            std::vector<double> serving;
            std::vector<double> total;
            RadioField::compose(maps, eirp, serving, total);
            RadioField field(cells, eirp);
            field.assign(owned);
            // The clone for CPUs without AVX-512DQ, whichever this one is.
            std::vector<const float*> gains;
            for (const GainMap* m : maps) {
                gains.push_back(m->gain.data());
            }
            std::vector<double> serving_baseline(cells);
            std::vector<double> total_baseline(cells);
            physics::detail::compose_pass_baseline(gains.data(), uavs, cells, eirp,
                                                   serving_baseline.data(), total_baseline.data(),
                                                   nullptr, nullptr);
            CHECK(serving_baseline == serving);
            CHECK(total_baseline == total);
            __builtin_cpu_init();
            if (__builtin_cpu_supports("avx2")) {
                // The AVX2 clone, with the serving UAV and fixed-point totals too.
                std::vector<double> serving_avx2(cells);
                std::vector<double> total_avx2(cells);
                std::vector<std::int64_t> total_q(cells);
                std::vector<std::uint16_t> server(cells);
                physics::detail::compose_pass_avx2(gains.data(), uavs, cells, eirp,
                                                   serving_avx2.data(), total_avx2.data(),
                                                   total_q.data(), server.data());
                CHECK(serving_avx2 == serving);
                CHECK(total_avx2 == total);
                CHECK(std::equal(server.begin(), server.end(), field.server().begin()));
                physics::detail::compose_pass_avx2(gains.data(), uavs, cells, eirp,
                                                   serving_avx2.data(), total_avx2.data(), nullptr,
                                                   nullptr);
                CHECK(serving_avx2 == serving);
                CHECK(total_avx2 == total);
            }
            for (std::size_t c = 0; c < cells; ++c) {
                double best = 0.0;
                std::size_t who = 0;
                std::int64_t sum = 0;
                for (std::size_t i = 0; i < uavs; ++i) {
                    const double p = eirp * static_cast<double>(maps[i]->gain[c]);
                    if (p > best) {
                        best = p;
                        who = i;
                    }
                    sum +=
                        static_cast<std::int64_t>(static_cast<double>(maps[i]->gain[c]) * 0x1p72);
                }
                const double want_total = eirp * static_cast<double>(sum) / 0x1p72;
                CAPTURE(c);
                REQUIRE(serving[c] == best);
                REQUIRE(total[c] == want_total);
                REQUIRE(field.serving()[c] == best);
                REQUIRE(field.total()[c] == want_total);
                REQUIRE(field.server()[c] == who);
            }
        }
    }
}

// ---- The propagation mechanisms of issue 10 ---------------------------------------------------

namespace {

using wonder::physics::testing::film_transmittance;
using wonder::physics::testing::friis;
using wonder::physics::testing::p2040_permittivity;
using wonder::physics::testing::to_db;

std::uint64_t fnv1a(const std::vector<float>& gain) {
    std::uint64_t h = 1469598103934665603ULL;
    for (const float f : gain) {
        const auto b = std::bit_cast<std::uint32_t>(f);
        for (int k = 0; k < 4; ++k) {
            h ^= (b >> (8 * k)) & 0xFFU;
            h *= 1099511628211ULL;
        }
    }
    return h;
}

// The direct path only, with or without crossings (no reflection, no diffraction).
A2gParams direct_only(bool transmission) {
    A2gParams p;
    p.propagation.wall_reflections = false;
    p.propagation.ground_reflection = false;
    p.propagation.diffraction = false;
    p.propagation.transmission = transmission;
    return p;
}

}  // namespace

TEST_CASE("the first-order configuration reproduces the maps measured before issue 10") {
    // FNV-1a hashes of the float bits of maps built by the code of commit 7c4fbfa (before
    // issue 10) for these scenes and positions: the first-order field must be bit-identical.
    const Scene city = small_city(13);
    Rng rng(derive_seed(13, 5));
    std::vector<Vec3> positions = testing::uav_positions(city, rng, 3);
    positions.push_back({15.0, 200.0, 70.0});
    const std::uint64_t expected[] = {0x3ad13d508404ed2aULL, 0x91ee53d41805e86aULL,
                                      0x16d3e699669956f9ULL, 0x4043f577120591dbULL};
    A2gParams p;
    p.propagation = Propagation::first_order();
    // The same mesh as a loaded scene would have it: no footprints, every other triangle's
    // winding reversed at random. Outer sides found by parity give the same faces, so the same
    // bits.
    Scene mesh_only = scene_from_mesh("mesh", city.mesh, city.grid, city.gateway, city.ground_z);
    Rng flip(derive_seed(13, 77));
    for (auto& t : mesh_only.mesh.triangles) {
        if (flip.below(2) == 1) {
            std::swap(t[1], t[2]);
        }
    }
    mesh_only = scene_from_mesh("mesh", mesh_only.mesh, city.grid, city.gateway, city.ground_z);
    for (const Scene* s : {&city, static_cast<const Scene*>(&mesh_only)}) {
        const EmbreeScene tracer(s->mesh);
        const ServiceCells cells(s->grid, s->ground_z);
        ThreadPool pool(2);
        const GainMapBuilder builder(*s, tracer, cells, pool, p);
        for (std::size_t i = 0; i < positions.size(); ++i) {
            CAPTURE(s->name);
            CAPTURE(i);
            CHECK(fnv1a(builder.build(positions[i]).gain) == expected[i]);
        }
    }
}

TEST_CASE("first-order meshes reflect on both sides as before issue 10, not on parity sides") {
    // Sionna's etoile is not a set of closed solids: parity leaves some faces undecided and
    // decides others that the old code let reflect on both sides. first_order() must give the
    // both-sides map there (what every earlier etoile number was measured with).
    const Scene s = load_scene(std::string(WONDER_DATA_DIR) + "/sionna-etoile/etoile.xml").scene;
    REQUIRE_FALSE(s.has_footprints());
    const EmbreeScene tracer(s.mesh);
    const ServiceCells cells(s.grid, s.ground_z);
    ThreadPool pool(2);
    A2gParams old;
    old.propagation = Propagation::first_order();
    A2gParams both = old;
    both.propagation.outer_side_only = false;
    A2gParams parity = old;
    parity.propagation.parity_sides = true;
    const GainMapBuilder b_old(s, tracer, cells, pool, old);
    const GainMapBuilder b_both(s, tracer, cells, pool, both);
    const GainMapBuilder b_parity(s, tracer, cells, pool, parity);
    const auto c = s.grid.centre();
    const Vec3 tx{c[0] - 150.0, c[1] - 60.0, s.ground_z + 70.0};
    const auto m_old = b_old.build(tx).gain;
    CHECK(m_old == b_both.build(tx).gain);
    const auto m_parity = b_parity.build(tx).gain;
    const auto differ = std::inner_product(m_old.begin(), m_old.end(), m_parity.begin(),
                                           std::size_t{0}, std::plus<>(), std::not_equal_to<>());
    CAPTURE(differ);
    CHECK(differ > 0);  // the test sees the difference it guards against
}

TEST_CASE("outer sides found by parity match the extruded orientation") {
    const Scene city = small_city(13);
    TriangleMesh mesh = city.mesh;
    Rng flip(derive_seed(13, 78));
    std::vector<int> flipped(mesh.size(), 0);
    for (std::size_t t = 0; t < mesh.size(); ++t) {
        if (flip.below(2) == 1) {
            std::swap(mesh.triangles[t][1], mesh.triangles[t][2]);
            flipped[t] = 1;
        }
    }
    const EmbreeScene tracer(mesh);
    const auto sides = physics::detail::outer_sides(mesh, tracer);
    std::size_t wrong = 0;
    for (std::size_t t = 0; t < mesh.size(); ++t) {
        wrong += sides[t] != (flipped[t] != 0 ? -1 : 1) ? 1U : 0U;
    }
    CAPTURE(mesh.size());
    CHECK(wrong == 0);
}

TEST_CASE("transmission through a building equals Friis times two P.2040 slab crossings") {
    // A concrete block x in [40, 60], 30 m tall; the UAV west of it at 28 m, so every receiver
    // east of it is reached through the west and the east wall, below the roof.
    Rig rig(square_scene({box(40, -50, 60, 150, 30, Material::concrete)}));
    const Vec3 tx{20.0, 50.0, 28.0};
    const auto concrete = p2040_permittivity(5.24, 0.0, 0.0462, 0.7822);
    for (const double interior : {0.0, 0.5}) {
        A2gParams p = direct_only(true);
        p.propagation.interior_loss_db_per_m = interior;
        const GainMapBuilder builder(rig.scene, rig.tracer, rig.cells, rig.pool, p);
        const GainMap map = builder.build(tx);
        double worst = 0.0;
        std::size_t through = 0;
        for (std::size_t k = 0; k < rig.cells.size(); ++k) {
            const Vec3 rx = rig.cells.receiver(k);
            const Vec3 d = rx - tx;
            const double dist = norm(d);
            double want = friis(dist);
            if (rx.x > 60.0) {
                const double cos_theta = std::abs(d.x) / dist;
                const double t = film_transmittance(cos_theta, concrete, 0.1);
                const double inside = 20.0 / cos_theta;  // metres between the two walls
                want *= t * t * std::pow(10.0, -interior * inside / 10.0);
                ++through;
            }
            worst = std::max(worst, std::abs(to_db(map.gain[k]) - to_db(want)));
        }
        CAPTURE(interior);
        CAPTURE(worst);
        CHECK(through > 700);
        CHECK(worst < 1e-3);
    }
    // With a depth of 1 no path may cross two walls: the cells behind the block go dark.
    A2gParams shallow = direct_only(true);
    shallow.propagation.max_depth = 1;
    shallow.propagation.reflection_order = 1;
    const GainMapBuilder builder(rig.scene, rig.tracer, rig.cells, rig.pool, shallow);
    const GainMap map = builder.build(tx);
    for (std::size_t k = 0; k < rig.cells.size(); ++k) {
        if (rig.cells.receiver(k).x > 60.0) {
            REQUIRE(map.gain[k] == 0.0F);
        }
    }
}

TEST_CASE("a path through two buildings needs a depth of four") {
    Rig rig(square_scene(
        {box(30, -50, 40, 150, 30, Material::glass), box(60, -50, 70, 150, 30, Material::glass)}));
    const Vec3 tx{10.0, 50.0, 28.0};
    const auto glass = p2040_permittivity(6.31, 0.0, 0.0036, 1.3394);
    A2gParams p = direct_only(true);
    const GainMap three = GainMapBuilder(rig.scene, rig.tracer, rig.cells, rig.pool, p).build(tx);
    p.propagation.max_depth = 4;
    const GainMap four = GainMapBuilder(rig.scene, rig.tracer, rig.cells, rig.pool, p).build(tx);
    double worst = 0.0;
    std::size_t behind = 0;
    for (std::size_t k = 0; k < rig.cells.size(); ++k) {
        const Vec3 rx = rig.cells.receiver(k);
        if (rx.x < 70.0) {
            continue;
        }
        ++behind;
        REQUIRE(three.gain[k] == 0.0F);
        const Vec3 d = rx - tx;
        const double t = film_transmittance(std::abs(d.x) / norm(d), glass, 0.1);
        worst =
            std::max(worst, std::abs(to_db(four.gain[k]) - to_db(friis(norm(d)) * t * t * t * t)));
    }
    CHECK(behind > 500);
    CHECK(worst < 1e-3);
}

TEST_CASE(
    "the ground reflection of the itu model is the two-ray model with Fresnel's coefficient") {
    Rig rig(square_scene({}));
    A2gParams p;
    p.propagation.materials = MaterialModel::itu;
    const GainMapBuilder builder(rig.scene, rig.tracer, rig.cells, rig.pool, p);
    const Vec3 tx{50.0, 50.0, 70.0};
    const GainMap map = builder.build(tx);
    // P.2040 medium dry ground, the default ground.
    const auto ground = p2040_permittivity(15.0, -0.1, 0.035, 1.63);
    double worst = 0.0;
    for (std::size_t k = 0; k < rig.cells.size(); ++k) {
        const Vec3 rx = rig.cells.receiver(k);
        const double dxy = std::hypot(rx.x - tx.x, rx.y - tx.y);
        const double d = std::hypot(dxy, 70.0 - 1.5);
        const double d_image = std::hypot(dxy, 70.0 + 1.5);
        const double r2 = testing::snell_reflectance((70.0 + 1.5) / d_image, ground);
        worst =
            std::max(worst, std::abs(to_db(map.gain[k]) - to_db(friis(d) + r2 * friis(d_image))));
    }
    CAPTURE(worst);
    CHECK(worst < 1e-3);
}

TEST_CASE("a second-order corner reflector equals the double image computed here") {
    // Two perpendicular concrete walls: the west face of A (x = 60, y in [42, 100]) and the
    // north face of B (y = 40, x in [0, 58]), both 40 m tall; the UAV in the corner. Both
    // bounce orders share the image (120 - x, 80 - y, z): the corner line's point reflection.
    Rig rig(square_scene({box(60, 42, 64, 100, 40, Material::concrete),
                          box(0, 36, 58, 40, 40, Material::concrete)}));
    const Vec3 tx{30.0, 70.0, 20.0};
    A2gParams p;
    p.propagation = Propagation::first_order();
    p.propagation.ground_reflection = false;
    const GainMap first = GainMapBuilder(rig.scene, rig.tracer, rig.cells, rig.pool, p).build(tx);
    p.propagation.reflection_order = 2;
    p.propagation.max_depth = 2;
    const GainMap second = GainMapBuilder(rig.scene, rig.tracer, rig.cells, rig.pool, p).build(tx);
    p.propagation.reflection_order = 3;
    p.propagation.max_depth = 3;
    const GainMap third = GainMapBuilder(rig.scene, rig.tracer, rig.cells, rig.pool, p).build(tx);
    const Vec3 image{90.0, 10.0, 20.0};
    const double g2 = 0.6 * 0.6 * 0.6 * 0.6;
    std::size_t lit = 0;
    double worst = 0.0;
    for (std::size_t k = 0; k < rig.cells.size(); ++k) {
        const Vec3 rx = rig.cells.receiver(k);
        if (!(rx.x < 60.0 && rx.y > 42.0)) {
            continue;  // outside the corner
        }
        const double extra = double(second.gain[k]) - double(first.gain[k]);
        // Where the unfolded line image -> rx meets each wall plane; the one nearer rx is the
        // last bounce.
        const double ta = (60.0 - image.x) / (rx.x - image.x);
        const double tb = (40.0 - image.y) / (rx.y - image.y);
        bool valid = false;
        bool edge = false;
        const auto on_a = [&](Vec3 q) {
            edge = edge || std::abs(q.y - 42.0) < 0.3 || std::abs(q.z - 40.0) < 0.3;
            return q.y > 42.0 && q.y < 100.0 && q.z > 0.0 && q.z < 40.0;
        };
        const auto on_b = [&](Vec3 q) {
            edge = edge || std::abs(q.x - 58.0) < 0.3 || std::abs(q.z - 40.0) < 0.3;
            return q.x > 0.0 && q.x < 58.0 && q.z > 0.0 && q.z < 40.0;
        };
        if (ta > tb) {  // tx -> B -> A -> rx
            const Vec3 qa = image + (rx - image) * ta;
            const Vec3 ib{30.0, 10.0, 20.0};  // tx mirrored in B
            const Vec3 qb = ib + (qa - ib) * ((40.0 - ib.y) / (qa.y - ib.y));
            valid = on_a(qa) && on_b(qb);
        } else {  // tx -> A -> B -> rx
            const Vec3 qb = image + (rx - image) * tb;
            const Vec3 ia{90.0, 70.0, 20.0};  // tx mirrored in A
            const Vec3 qa = ia + (qb - ia) * ((60.0 - ia.x) / (qb.x - ia.x));
            valid = on_a(qa) && on_b(qb);
        }
        if (edge) {
            continue;  // a bounce point on a wall's edge: rounding decides
        }
        if (valid) {
            ++lit;
            REQUIRE(extra > 0.0);
            worst = std::max(worst, std::abs(to_db(extra) - to_db(g2 * friis(norm(image - rx)))));
        } else {
            CHECK(std::abs(extra) <= 1e-6 * double(first.gain[k]) + 1e-30);
        }
        // No third bounce exists in a right-angled corner.
        CHECK(double(third.gain[k]) == doctest::Approx(double(second.gain[k])).epsilon(1e-6));
    }
    CAPTURE(lit);
    CAPTURE(worst);
    CHECK(lit > 300);
    CHECK(worst < 1e-3);
}

TEST_CASE("diffraction over a wall equals Friis less the Deygout loss worked out here") {
    // A 20 m screen x in [50, 52] (on cell boundaries, so the raster's edges are exact); the UAV
    // at 30 m west of it; every receiver east of it is in its shadow.
    Rig rig(square_scene({box(50, -100, 52, 200, 20, Material::metal)}));
    const Vec3 tx{20.0, 50.0, 30.0};
    A2gParams p = direct_only(true);  // metal transmits nothing
    p.propagation.diffraction = true;
    const GainMap map = GainMapBuilder(rig.scene, rig.tracer, rig.cells, rig.pool, p).build(tx);
    std::size_t shadowed = 0;
    double worst = 0.0;
    for (std::size_t k = 0; k < rig.cells.size(); ++k) {
        const Vec3 rx = rig.cells.receiver(k);
        if (rx.x < 53.0) {
            continue;
        }
        ++shadowed;
        // The vertical plane from rx (s = 0) to tx: the screen's faces at x = 52 and x = 50.
        const double horizontal = std::hypot(tx.x - rx.x, tx.y - rx.y);
        const double s52 = horizontal * (rx.x - 52.0) / (rx.x - tx.x);
        const double s50 = horizontal * (rx.x - 50.0) / (rx.x - tx.x);
        const double nu52 = testing::edge_nu(0.0, 1.5, horizontal, 30.0, s52, 20.0);
        const double nu50 = testing::edge_nu(0.0, 1.5, horizontal, 30.0, s50, 20.0);
        double lp = 0.0;
        double ls = 0.0;
        if (nu52 >= nu50) {  // principal at x = 52; the other edge on the sub-path towards tx
            lp = testing::knife_edge(nu52);
            ls = testing::knife_edge(testing::edge_nu(s52, 20.0, horizontal, 30.0, s50, 20.0));
        } else {  // principal at x = 50; the other edge on the sub-path towards rx
            lp = testing::knife_edge(nu50);
            ls = testing::knife_edge(testing::edge_nu(0.0, 1.5, s50, 20.0, s52, 20.0));
        }
        const double d = norm(tx - rx);
        const double loss = lp + (1.0 - std::exp(-lp / 6.0)) * (ls + 10.0 + 0.04 * d / 1000.0);
        worst = std::max(worst, std::abs(to_db(map.gain[k]) - (to_db(friis(d)) - loss)));
    }
    CAPTURE(worst);
    CHECK(shadowed > 1000);
    CHECK(worst < 1e-3);
}

TEST_CASE("no cell gets more than its paths could deliver, and no cell is dark by default") {
    const std::uint64_t seed = 17;
    CAPTURE(seed);
    const Scene scene = small_city(seed, 240.0, 4.0);
    const EmbreeScene tracer(scene.mesh);
    const ServiceCells cells(scene.grid, scene.ground_z);
    ThreadPool pool(2);
    Rng rng(derive_seed(seed, 3));
    const auto positions = testing::uav_positions(scene, rng, 3);
    for (const char* preset : {"default", "sionna", "first-order"}) {
        for (const MaterialModel model : {MaterialModel::scene, MaterialModel::itu}) {
            A2gParams p;
            p.propagation = Propagation::from_name(preset);
            p.propagation.materials = model;
            const GainMapBuilder builder(scene, tracer, cells, pool, p);
            for (const Vec3 tx : positions) {
                CAPTURE(std::string(preset));
                CAPTURE(std::string(to_string(model)));
                GainMapStats stats;
                const GainMap map = builder.build(tx, stats);
                REQUIRE(stats.paths.size() == map.gain.size());
                std::size_t over = 0;
                std::size_t mismatch = 0;
                for (std::size_t k = 0; k < map.gain.size(); ++k) {
                    // Every path is at most free space over its length, which is at least the
                    // direct distance, times coefficients of at most 1.
                    const double bound =
                        stats.paths[k] * free_space_gain(norm(tx - cells.receiver(k)), 3.5e9);
                    over += double(map.gain[k]) > bound * (1.0 + 1e-6) ? 1U : 0U;
                    mismatch += (map.gain[k] > 0.0F) != (stats.paths[k] > 0) ? 1U : 0U;
                }
                CHECK(over == 0);
                CHECK(mismatch == 0);
                if (std::string(preset) == "default") {
                    CHECK(stats.dark_share() == 0.0);
                    CHECK(stats.diffracted > 0);
                }
                if (std::string(preset) == "sionna") {
                    CHECK(stats.reflected[2] > 0);
                    CHECK(stats.reflected[3] > 0);
                }
            }
        }
    }
}

TEST_CASE("the paper model gives every face its building's height rule, scene keeps the file's") {
    std::vector<Building> buildings{box(10, 10, 20, 20, 12, Material::wood),
                                    box(40, 10, 50, 20, 30, Material::wood),
                                    box(70, 10, 80, 20, 60, Material::wood)};
    Rig rig(square_scene(buildings));
    A2gParams p;
    p.propagation.materials = MaterialModel::paper;
    const GainMapBuilder paper(rig.scene, rig.tracer, rig.cells, rig.pool, p);
    p.propagation.materials = MaterialModel::scene;
    const GainMapBuilder scene(rig.scene, rig.tracer, rig.cells, rig.pool, p);
    const auto& mesh = rig.scene.mesh;
    REQUIRE(mesh.triangle_building.size() == mesh.size());
    for (std::size_t t = 0; t < mesh.size(); ++t) {
        const double h = rig.scene.buildings[mesh.triangle_building[t]].height;
        CHECK(paper.surfaces()[t] == material_for_height(h));
        CHECK(scene.surfaces()[t] == Material::wood);
    }
}
