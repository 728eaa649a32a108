// Timings of the radio field on the default scene (procedural city seed 0, 350 x 350 cells),
// each next to its naive baseline in the same run:
// - LoS map of all 122 500 cells: one rtcOccluded1 per cell vs 4 x 4 rtcOccluded16 packets, on
//   1 and 2 threads;
// - reflection legs: Embree's rtcOccluded1M stream vs coherent 16-ray packets;
// - one gain map: direct + ground only, with first-order wall reflections, and the naive image
//   method (every face against every cell);
// - one gain map per propagation preset (first-order, default, sionna), and on meshes: the
//   same city as a loaded mesh (outer sides found by parity, and faces reflecting on both
//   sides as before issue 10), subdivided into 16 times the triangles, and Sionna's etoile;
// - the new mechanisms' inner loops against plain baselines: the crossings of every direct
//   segment (one packet traversal vs the closest-hit loop), the roof edges of every path
//   (radials shared by the cells vs a walk along every cell's own line);
// - ten gain maps to the seven metrics: full recomputation vs the incremental one-UAV update
//   (RadioField::preview_replace_blocks + IncrementalMetrics), each against its scalar
//   baseline (cell-by-cell combination, compute_metrics_reference);
// - the gain-map cache: hit vs miss.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include <wonder/core/rng.hpp>
#include <wonder/physics/a2g_field.hpp>
#include <wonder/physics/city_generator.hpp>
#include <wonder/physics/io/scene_file.hpp>
#include <wonder/physics/metrics.hpp>
#include <wonder/swarm/mobility.hpp>

namespace {

using namespace wonder;
using namespace wonder::physics;
using namespace wonder::swarm;

struct World {
    World()
        : scene(generate_city(0)),
          tracer(scene.mesh),
          one(1),
          two(2),
          cells(scene.grid, scene.ground_z),
          builder(scene, tracer, cells, two),
          lattice(scene) {
        Rng rng(derive_seed(0, 0xBE));
        while (points.size() < 11) {
            const LatticePoint p{static_cast<std::int32_t>(rng.below(lattice.nx())),
                                 static_cast<std::int32_t>(rng.below(lattice.ny()))};
            if (lattice.feasible(p)) {
                points.push_back(p);
            }
        }
        for (std::size_t i = 0; i < 10; ++i) {
            maps.push_back(
                std::make_shared<const GainMap>(builder.build(lattice.position(points[i]))));
        }
        spare = std::make_shared<const GainMap>(builder.build(lattice.position(points[10])));
        metric_params.noise_mw = builder.params().noise_mw();
        field = RadioField(cells.size(), builder.params().eirp_mw());
        field.assign(maps);
    }
    Scene scene;
    EmbreeScene tracer;
    ThreadPool one;
    ThreadPool two;
    ServiceCells cells;
    GainMapBuilder builder;
    Lattice lattice;
    std::vector<LatticePoint> points;
    std::vector<std::shared_ptr<const GainMap>> maps;
    std::shared_ptr<const GainMap> spare;
    MetricParams metric_params;
    RadioField field;
};

World& world() {
    static World w;
    return w;
}

// The swarm's maps with UAV 3 moved to the spare point: the field of the full-recomputation rows.
std::vector<const GainMap*> moved_swarm(const World& w) {
    std::vector<const GainMap*> maps;
    for (const auto& m : w.maps) {
        maps.push_back(m.get());
    }
    maps[3] = w.spare.get();
    return maps;
}

const Vec3 tx{350.0, 350.0, 70.0};

void los_map(benchmark::State& state, LosMode mode) {
    World& w = world();
    ThreadPool& pool = state.range(0) == 1 ? w.one : w.two;
    std::vector<std::uint8_t> visible(w.scene.grid.cell_count());
    for (auto _ : state) {
        w.tracer.los_map(tx, w.scene.grid, 1.5, {}, visible, pool, mode);
        benchmark::DoNotOptimize(visible.data());
    }
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(visible.size()));
}
void BM_LosMap_SingleRays(benchmark::State& s) {
    los_map(s, LosMode::single);
}
void BM_LosMap_Packets16(benchmark::State& s) {
    los_map(s, LosMode::packet16);
}
BENCHMARK(BM_LosMap_SingleRays)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LosMap_Packets16)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Segments from a wall-like row of points to neighbouring receivers, as reflection legs are.
std::vector<Segment> leg_list() {
    std::vector<Segment> legs;
    for (int y = 0; y < 350; ++y) {
        for (int x = 0; x < 350; x += 2) {
            legs.push_back({{300.0, 2.0 * y, 20.0}, {2.0 * x + 1.0, 2.0 * y + 1.0, 1.5}});
        }
    }
    return legs;
}
void BM_Legs_Stream1M(benchmark::State& state) {
    World& w = world();
    const auto legs = leg_list();
    std::vector<std::uint8_t> blocked(legs.size());
    std::vector<RTCRay> scratch;
    for (auto _ : state) {
        w.tracer.occluded_stream(legs, blocked, scratch);
        benchmark::DoNotOptimize(blocked.data());
    }
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(legs.size()));
}
void BM_Legs_Packets16(benchmark::State& state) {
    World& w = world();
    const auto legs = leg_list();
    std::vector<std::uint8_t> blocked(legs.size());
    for (auto _ : state) {
        w.tracer.occluded_many(legs, blocked);
        benchmark::DoNotOptimize(blocked.data());
    }
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(legs.size()));
}
BENCHMARK(BM_Legs_Stream1M)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Legs_Packets16)->Unit(benchmark::kMillisecond)->UseRealTime();

void gain_map(benchmark::State& state, bool walls) {
    World& w = world();
    A2gParams p;
    p.propagation = Propagation::first_order();
    p.propagation.wall_reflections = walls;
    const GainMapBuilder b(w.scene, w.tracer, w.cells, state.range(0) == 1 ? w.one : w.two, p);
    for (auto _ : state) {
        benchmark::DoNotOptimize(b.build(tx).gain.data());
    }
}
void BM_GainMap_DirectGround(benchmark::State& s) {
    gain_map(s, false);
}
void BM_GainMap_WithReflections(benchmark::State& s) {
    gain_map(s, true);
}
BENCHMARK(BM_GainMap_DirectGround)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GainMap_WithReflections)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The naive image method: every reflecting face against every service cell, single rays.
void BM_GainMap_NaiveImageMethod(benchmark::State& state) {
    World& w = world();
    const double rx_z = w.cells.receiver_z();
    for (auto _ : state) {
        std::vector<double> gain(w.cells.size(), 0.0);
        physics::detail::ImageFace face;
        physics::detail::Reflector r;
        for (std::size_t t = 0; t < w.scene.mesh.size(); ++t) {
            const Material m = w.scene.mesh.triangle_material[t];
            const double g = reflection_coefficient(m);
            if (!physics::detail::make_reflector(w.scene.mesh, t, m, 0, r) ||
                !physics::detail::prepare_face(r, tx, rx_z, g * g, face)) {
                continue;
            }
            for (std::size_t k = 0; k < w.cells.size(); ++k) {
                const Vec3 rx = w.cells.receiver(k);
                const Vec3 d = rx - face.image;
                const double denom = dot(face.normal, d);
                const double s = (face.offset - dot(face.normal, face.image)) / denom;
                if (!(s > 0.0 && s < 1.0)) {
                    continue;
                }
                const Vec3 p = face.image + d * s;
                if (!physics::detail::in_triangle(face.corners, face.normal, p) ||
                    w.tracer.occluded({tx, p}) || w.tracer.occluded({p, rx})) {
                    continue;
                }
                gain[k] += face.gamma2 * free_space_gain(norm(d), 3.5e9);
            }
        }
        benchmark::DoNotOptimize(gain.data());
    }
}
BENCHMARK(BM_GainMap_NaiveImageMethod)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

// One gain map per propagation preset on the default city, 2 threads (what an episode runs).
void BM_GainMap_Preset(benchmark::State& state) {
    World& w = world();
    static const char* const names[] = {"first-order", "default", "sionna"};
    A2gParams p;
    p.propagation = Propagation::from_name(names[state.range(0)]);
    const GainMapBuilder b(w.scene, w.tracer, w.cells, state.range(1) == 1 ? w.one : w.two, p);
    for (auto _ : state) {
        benchmark::DoNotOptimize(b.build(tx).gain.data());
    }
    state.SetLabel(names[state.range(0)]);
}
BENCHMARK(BM_GainMap_Preset)
    ->Args({0, 2})
    ->Args({1, 2})
    ->Args({2, 2})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The default city as loaded meshes would give it, and Sionna's etoile: a mesh scene's map
// against the footprint scene's at the same cell count (issue 10 item 4).
struct Meshes {
    Meshes()
        : city(generate_city(0)),
          as_mesh(scene_from_mesh("city-0 mesh", city.mesh, city.grid, city.gateway, 0.0)),
          fine(subdivided()),
          etoile(load_scene(std::string(WONDER_DATA_DIR) + "/sionna-etoile/etoile.xml").scene),
          pool(2) {}
    Scene subdivided() const {
        // Every triangle split in 4 at its edge midpoints, twice: 16 times the triangles, the
        // same surfaces (an OSM-derived mesh of 30 000 triangles).
        TriangleMesh m = city.mesh;
        for (int pass = 0; pass < 2; ++pass) {
            TriangleMesh out;
            for (std::size_t t = 0; t < m.size(); ++t) {
                const auto c = m.corners(t);
                const std::uint32_t a = out.add_vertex(c[0]);
                const std::uint32_t b = out.add_vertex(c[1]);
                const std::uint32_t d = out.add_vertex(c[2]);
                const std::uint32_t ab = out.add_vertex((c[0] + c[1]) * 0.5);
                const std::uint32_t bd = out.add_vertex((c[1] + c[2]) * 0.5);
                const std::uint32_t da = out.add_vertex((c[2] + c[0]) * 0.5);
                const Material mat = m.triangle_material[t];
                out.add_triangle(a, ab, da, mat);
                out.add_triangle(ab, b, bd, mat);
                out.add_triangle(da, bd, d, mat);
                out.add_triangle(ab, bd, da, mat);
            }
            m = std::move(out);
        }
        return scene_from_mesh("city-0 x16", std::move(m), city.grid, city.gateway, 0.0);
    }
    Scene city;
    Scene as_mesh;
    Scene fine;
    Scene etoile;
    ThreadPool pool;
};
Meshes& meshes() {
    static Meshes m;
    return m;
}
void mesh_map(benchmark::State& state, const Scene& scene, bool first_order, bool outer_only) {
    Meshes& m = meshes();
    const EmbreeScene tracer(scene.mesh);
    const ServiceCells cells(scene.grid, scene.ground_z);
    A2gParams p;
    if (first_order) {
        p.propagation = Propagation::first_order();
    }
    // Outer sides by parity on meshes (first_order() alone would let mesh faces reflect on both
    // sides, as before issue 10; the BothSides rows measure that).
    p.propagation.outer_side_only = outer_only;
    p.propagation.parity_sides = outer_only;
    const GainMapBuilder b(scene, tracer, cells, m.pool, p);
    const auto centre = scene.grid.centre();
    const Vec3 at{centre[0] + 5.0, centre[1] + 5.0, scene.ground_z + 70.0};
    for (auto _ : state) {
        benchmark::DoNotOptimize(b.build(at).gain.data());
    }
    state.counters["cells"] = static_cast<double>(cells.size());
    state.counters["triangles"] = static_cast<double>(scene.mesh.size());
}
void BM_MeshMap_CityFootprints(benchmark::State& s) {
    mesh_map(s, meshes().city, s.range(0) == 0, true);
}
void BM_MeshMap_CityMesh(benchmark::State& s) {
    mesh_map(s, meshes().as_mesh, s.range(0) == 0, true);
}
void BM_MeshMap_CityMeshBothSides(benchmark::State& s) {
    mesh_map(s, meshes().as_mesh, s.range(0) == 0, false);
}
void BM_MeshMap_CityMeshX16(benchmark::State& s) {
    mesh_map(s, meshes().fine, s.range(0) == 0, true);
}
void BM_MeshMap_Etoile(benchmark::State& s) {
    mesh_map(s, meshes().etoile, s.range(0) == 0, true);
}
void BM_MeshMap_EtoileBothSides(benchmark::State& s) {
    mesh_map(s, meshes().etoile, s.range(0) == 0, false);
}
// Arg 0: first-order field, 1: the default propagation.
BENCHMARK(BM_MeshMap_CityFootprints)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MeshMap_CityMesh)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MeshMap_CityMeshBothSides)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MeshMap_CityMeshX16)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MeshMap_Etoile)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_MeshMap_EtoileBothSides)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

// The crossings of every direct segment of a map (what transmission needs), one thread: 16-ray
// packet traversals with a limit of 3 against the closest-hit loop of crossings().
std::vector<Segment> direct_segments(const World& w) {
    std::vector<Segment> out;
    for (std::size_t k = 0; k < w.cells.size(); ++k) {
        out.push_back({w.cells.receiver(k), tx});
    }
    return out;
}
void BM_Transmission_Crossings16(benchmark::State& state) {
    World& w = world();
    const auto segs = direct_segments(w);
    std::array<std::uint8_t, 16> active{};
    active.fill(1);
    std::array<std::uint8_t, 16> limit{};
    limit.fill(3);
    std::array<CrossingHits, 16> hits{};
    for (auto _ : state) {
        std::size_t total = 0;
        for (std::size_t k = 0; k < segs.size(); k += 16) {
            const std::size_t n = std::min<std::size_t>(16, segs.size() - k);
            w.tracer.crossings16(std::span(segs).subspan(k, n), active, limit, hits);
            for (std::size_t j = 0; j < n; ++j) {
                total += hits[j].count;
            }
        }
        benchmark::DoNotOptimize(total);
    }
}
void BM_Transmission_ClosestHitLoop(benchmark::State& state) {
    World& w = world();
    const auto segs = direct_segments(w);
    std::vector<Crossing> scratch;
    for (auto _ : state) {
        std::size_t total = 0;
        for (const auto& s : segs) {
            w.tracer.crossings(s, scratch);
            total += scratch.size();
        }
        benchmark::DoNotOptimize(total);
    }
}
BENCHMARK(BM_Transmission_Crossings16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Transmission_ClosestHitLoop)->Unit(benchmark::kMillisecond);

// The roof edges of every cell's path to the UAV (what diffraction needs), one thread: the
// radial profile (one walk per radial, shared by the cells near it) against a walk along every
// cell's own line.
void BM_Diffraction_Radial(benchmark::State& state) {
    World& w = world();
    std::vector<PlanePoint> edges;
    for (auto _ : state) {
        RadialProfile radial;
        radial.build(w.scene.grid, 0.0, tx.x, tx.y, [](std::size_t n, auto&& body) {
            for (std::size_t i = 0; i < n; ++i) {
                body(i);
            }
        });
        std::size_t total = 0;
        for (std::size_t k = 0; k < w.cells.size(); ++k) {
            const Vec3 rx = w.cells.receiver(k);
            radial.edges(rx.x, rx.y, rx.z, tx.z, 1.5, edges);
            total += edges.size();
        }
        benchmark::DoNotOptimize(total);
    }
}
void BM_Diffraction_CellWalk(benchmark::State& state) {
    World& w = world();
    const ServiceGrid& g = w.scene.grid;
    std::vector<PlanePoint> edges;
    for (auto _ : state) {
        std::size_t total = 0;
        for (std::size_t k = 0; k < w.cells.size(); ++k) {
            const Vec3 rx = w.cells.receiver(k);
            // Amanatides-Woo through every cell from rx to tx, a step at every roof change.
            edges.clear();
            const double len = std::hypot(tx.x - rx.x, tx.y - rx.y);
            const double ux = (tx.x - rx.x) / len;
            const double uy = (tx.y - rx.y) / len;
            const double fx = (rx.x - g.origin_x) / g.cell;
            const double fy = (rx.y - g.origin_y) / g.cell;
            auto ix = static_cast<long>(fx);
            auto iy = static_cast<long>(fy);
            const double inf = std::numeric_limits<double>::infinity();
            double nx = ux > 0   ? (static_cast<double>(ix) + 1 - fx) * g.cell / ux
                        : ux < 0 ? (static_cast<double>(ix) - fx) * g.cell / ux
                                 : inf;
            double ny = uy > 0   ? (static_cast<double>(iy) + 1 - fy) * g.cell / uy
                        : uy < 0 ? (static_cast<double>(iy) - fy) * g.cell / uy
                                 : inf;
            const double dx = ux != 0 ? g.cell / std::abs(ux) : inf;
            const double dy = uy != 0 ? g.cell / std::abs(uy) : inf;
            double cur =
                g.roof_height[static_cast<std::size_t>(iy) * g.nx + static_cast<std::size_t>(ix)];
            for (;;) {
                const double s = std::min(nx, ny);
                if (!(s < len)) {
                    break;
                }
                if (nx < ny) {
                    ix += ux > 0 ? 1 : -1;
                    nx += dx;
                } else {
                    iy += uy > 0 ? 1 : -1;
                    ny += dy;
                }
                const double r = g.roof_height[static_cast<std::size_t>(iy) * g.nx +
                                               static_cast<std::size_t>(ix)];
                if (r != cur) {
                    const double z = std::max(r, cur);
                    if (z > rx.z + (tx.z - rx.z) * s / len - 1.5) {
                        edges.push_back({s, z});
                    }
                    cur = r;
                }
            }
            total += edges.size();
        }
        benchmark::DoNotOptimize(total);
    }
}
BENCHMARK(BM_Diffraction_Radial)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Diffraction_CellWalk)->Unit(benchmark::kMillisecond);

void BM_Field_FullRecompute(benchmark::State& state) {
    World& w = world();
    const std::vector<const GainMap*> maps = moved_swarm(w);
    std::vector<double> serving;
    std::vector<double> total;
    std::vector<double> scratch;
    for (auto _ : state) {
        RadioField::compose(maps, w.builder.params().eirp_mw(), serving, total);
        benchmark::DoNotOptimize(compute_metrics(serving, total, 1.0, w.metric_params, scratch));
    }
}
// The scalar baseline of the same work: cell by cell over the maps (the loop RadioField used
// before it was vectorised), then the reference metrics.
void BM_Field_FullRecomputeReference(benchmark::State& state) {
    World& w = world();
    const std::vector<const GainMap*> maps = moved_swarm(w);
    const double eirp = w.builder.params().eirp_mw();
    const std::size_t cells = w.cells.size();
    std::vector<double> serving(cells);
    std::vector<double> total(cells);
    std::vector<double> scratch;
    for (auto _ : state) {
        for (std::size_t c = 0; c < cells; ++c) {
            double best = 0.0;
            std::int64_t sum = 0;
            for (const GainMap* m : maps) {
                const float g = m->gain[c];
                best = std::max(best, eirp * static_cast<double>(g));
                sum += physics::detail::fixed_gain(g);
            }
            serving[c] = best;
            total[c] = eirp * static_cast<double>(sum) / physics::detail::fixed_gain_scale;
        }
        benchmark::DoNotOptimize(
            compute_metrics_reference(serving, total, 1.0, w.metric_params, scratch));
    }
}
// The first half of BM_Field_FullRecompute on its own.
void BM_Field_ComposeOnly(benchmark::State& state) {
    World& w = world();
    const std::vector<const GainMap*> maps = moved_swarm(w);
    std::vector<double> serving;
    std::vector<double> total;
    for (auto _ : state) {
        RadioField::compose(maps, w.builder.params().eirp_mw(), serving, total);
        benchmark::DoNotOptimize(total.data());
    }
}
void BM_Field_IncrementalOneMoved(benchmark::State& state) {
    World& w = world();
    std::vector<double> serving;
    std::vector<double> total;
    std::vector<double> scratch;
    for (auto _ : state) {
        w.field.preview_replace(3, *w.spare, serving, total);
        benchmark::DoNotOptimize(compute_metrics(serving, total, 1.0, w.metric_params, scratch));
    }
}
// The one-UAV-moved path RadioEnvironment::evaluate takes: only the blocks of cells the moved
// UAV reaches, before or after, are recomputed against the kept base.
void BM_Field_IncrementalBlocks(benchmark::State& state) {
    World& w = world();
    IncrementalMetrics base;
    (void)base.assign(w.field.serving(), w.field.total(), 1.0, w.metric_params);
    std::vector<double> serving;
    std::vector<double> total;
    std::vector<std::uint32_t> blocks;
    for (auto _ : state) {
        w.field.preview_replace_blocks(3, *w.spare, serving, total, blocks);
        benchmark::DoNotOptimize(base.update(serving, total, blocks, 1.0));
    }
    state.counters["blocks_recomputed"] = static_cast<double>(blocks.size());
}
// The two halves of BM_Field_IncrementalBlocks on their own.
void BM_Field_PreviewBlocksOnly(benchmark::State& state) {
    World& w = world();
    std::vector<double> serving;
    std::vector<double> total;
    std::vector<std::uint32_t> blocks;
    for (auto _ : state) {
        w.field.preview_replace_blocks(3, *w.spare, serving, total, blocks);
        benchmark::DoNotOptimize(blocks.data());
    }
}
void BM_Field_UpdateBlocksOnly(benchmark::State& state) {
    World& w = world();
    IncrementalMetrics base;
    (void)base.assign(w.field.serving(), w.field.total(), 1.0, w.metric_params);
    std::vector<double> serving;
    std::vector<double> total;
    std::vector<std::uint32_t> blocks;
    w.field.preview_replace_blocks(3, *w.spare, serving, total, blocks);
    for (auto _ : state) {
        benchmark::DoNotOptimize(base.update(serving, total, blocks, 1.0));
    }
}
// The scalar baseline of the same work: preview of every cell, then the reference metrics.
void BM_Field_IncrementalReference(benchmark::State& state) {
    World& w = world();
    std::vector<double> serving;
    std::vector<double> total;
    std::vector<double> scratch;
    for (auto _ : state) {
        w.field.preview_replace(3, *w.spare, serving, total);
        benchmark::DoNotOptimize(
            compute_metrics_reference(serving, total, 1.0, w.metric_params, scratch));
    }
}
void BM_Field_MetricsReference(benchmark::State& state) {
    World& w = world();
    std::vector<double> scratch;
    for (auto _ : state) {
        benchmark::DoNotOptimize(compute_metrics_reference(w.field.serving(), w.field.total(), 1.0,
                                                           w.metric_params, scratch));
    }
}
void BM_Field_MetricsOnly(benchmark::State& state) {
    World& w = world();
    std::vector<double> scratch;
    for (auto _ : state) {
        benchmark::DoNotOptimize(
            compute_metrics(w.field.serving(), w.field.total(), 1.0, w.metric_params, scratch));
    }
}
BENCHMARK(BM_Field_FullRecompute)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_FullRecomputeReference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_IncrementalOneMoved)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_MetricsOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_IncrementalBlocks)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_ComposeOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_PreviewBlocksOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_UpdateBlocksOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_IncrementalReference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_MetricsReference)->Unit(benchmark::kMillisecond);

// The clones other CPUs run, measured on this one (same numbers, tested): the metric pass on
// AVX2 (4 lanes) and on baseline SSE2 (2 lanes), the combination of the maps on AVX2 and the
// scalar one of older CPUs. Compare with the scalar baselines above.
void metric_pass_clone(benchmark::State& state, int level) {
    World& w = world();
    const physics::detail::MetricConstants k = physics::detail::metric_constants(w.metric_params);
    std::vector<double> rates(w.field.size());
    const double* s = w.field.serving().data();
    const double* t = w.field.total().data();
    for (auto _ : state) {
        benchmark::DoNotOptimize(
            level == 1
                ? physics::detail::metric_pass_avx2(s, t, rates.size(), k, rates.data())
                : physics::detail::metric_pass_baseline(s, t, rates.size(), k, rates.data()));
    }
}
void BM_Field_MetricsOnly_Avx2Clone(benchmark::State& state) {
    metric_pass_clone(state, 1);
}
void BM_Field_MetricsOnly_Sse2Clone(benchmark::State& state) {
    metric_pass_clone(state, 0);
}
void compose_clone(benchmark::State& state, int level) {
    World& w = world();
    std::vector<const float*> gains;
    for (const GainMap* m : moved_swarm(w)) {
        gains.push_back(m->gain.data());
    }
    std::vector<double> serving(w.cells.size());
    std::vector<double> total(w.cells.size());
    for (auto _ : state) {
        const double eirp = w.builder.params().eirp_mw();
        if (level == 1) {
            physics::detail::compose_pass_avx2(gains.data(), gains.size(), serving.size(), eirp,
                                               serving.data(), total.data(), nullptr, nullptr);
        } else {
            physics::detail::compose_pass_baseline(gains.data(), gains.size(), serving.size(), eirp,
                                                   serving.data(), total.data(), nullptr, nullptr);
        }
        benchmark::DoNotOptimize(total.data());
    }
}
void BM_Field_ComposeOnly_Avx2Clone(benchmark::State& state) {
    compose_clone(state, 1);
}
void BM_Field_ComposeOnly_ScalarClone(benchmark::State& state) {
    compose_clone(state, 0);
}
BENCHMARK(BM_Field_MetricsOnly_Avx2Clone)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_MetricsOnly_Sse2Clone)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_ComposeOnly_Avx2Clone)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Field_ComposeOnly_ScalarClone)->Unit(benchmark::kMillisecond);

void BM_Cache_Hit(benchmark::State& state) {
    World& w = world();
    GainMapCache cache(w.builder, std::size_t{64} << 20U, w.lattice.origin_x(),
                       w.lattice.origin_y());
    const Vec3 p = w.lattice.position(w.points[0]);
    (void)cache.get(p);
    for (auto _ : state) {
        benchmark::DoNotOptimize(cache.get(p).get());
    }
}
void BM_Cache_Miss(benchmark::State& state) {
    World& w = world();
    GainMapCache cache(w.builder, 1, w.lattice.origin_x(), w.lattice.origin_y());
    std::size_t k = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(cache.get(w.lattice.position(w.points[k++ % 2])).get());
    }
}
BENCHMARK(BM_Cache_Hit);
BENCHMARK(BM_Cache_Miss)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
