//! @file embree_scene.hpp
//! @brief Ray queries over a scene's building mesh with Embree 3: line-of-sight in 16-ray
//! packets and streams, closest hits (for reflections), the surfaces a segment crosses (for A2A
//! penetration loss and A2G transmission through walls), on a small persistent thread pool.
//!
//! This is the ray-tracing backend behind the A2G gain maps (`eq:ground_service_metrics`) and the
//! A2A LoS indicator (`eq:a2a_geometry_pathloss`). The ground plane is not in the mesh (scene.hpp
//! convention); callers model it analytically.
//!
//! Why a hand-written pool rather than TBB: the work here is a handful of flat parallel loops over
//! row bands, wonder::physics already links Threads only, and a pool of `std::thread`s with one
//! atomic work counter keeps the dependency list short. The pool is persistent because starting
//! threads per map costs about a fifth of a LoS map (TOOLCHAIN.md).
#ifndef WONDER_PHYSICS_EMBREE_SCENE_HPP
#define WONDER_PHYSICS_EMBREE_SCENE_HPP

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <embree3/rtcore.h>

#include <wonder/config.hpp>
#include <wonder/error.hpp>
#include <wonder/physics/scene.hpp>

namespace wonder::physics {

// ---- Thread pool ----------------------------------------------------------------------------

//! A fixed set of worker threads that run `parallel_for` loops; the calling thread works too.
//! Loops are dynamically scheduled (an atomic counter hands out indices), so the *assignment* of
//! indices to threads varies, and callers must make each index write disjoint output (all users
//! in wonder::physics do: one index = one row band of cells) to stay deterministic.
class ThreadPool {
public:
    //! `threads` is the total number of threads that work on a loop, including the caller;
    //! 0 means std::thread::hardware_concurrency().
    explicit ThreadPool(std::size_t threads = 0) {
        if (threads == 0) {
            threads = std::max(1U, std::thread::hardware_concurrency());
        }
        workers_.reserve(threads - 1);
        for (std::size_t i = 0; i + 1 < threads; ++i) {
            workers_.emplace_back([this] { worker_loop(); });
        }
    }
    ThreadPool(const ThreadPool&) = delete;
    ThreadPool& operator=(const ThreadPool&) = delete;
    ~ThreadPool() {
        {
            const std::lock_guard lock(mutex_);
            stopping_ = true;
        }
        wake_.notify_all();
        for (auto& w : workers_) {
            w.join();
        }
    }

    //! Threads working on a loop (workers + caller).
    [[nodiscard]] std::size_t size() const noexcept { return workers_.size() + 1; }

    //! Calls body(i) for every i in [0, count), spread over the pool; returns when all are done.
    //! A call from inside a loop body runs serially (no nested parallelism, no deadlock).
    //! Exceptions from body are rethrown (the first one) after the loop finishes.
    void parallel_for(std::size_t count, const std::function<void(std::size_t)>& body) {
        if (count == 0) {
            return;
        }
        if (workers_.empty() || count == 1 || inside_pool()) {
            for (std::size_t i = 0; i < count; ++i) {
                body(i);
            }
            return;
        }
        const std::lock_guard serial(submit_mutex_);
        {
            const std::lock_guard lock(mutex_);
            body_ = &body;
            count_ = count;
            next_.store(0);
            busy_ = workers_.size();
            error_ = nullptr;
            ++generation_;
        }
        wake_.notify_all();
        run_items();
        std::unique_lock lock(mutex_);
        done_.wait(lock, [this] { return busy_ == 0; });
        body_ = nullptr;
        if (error_) {
            std::rethrow_exception(std::exchange(error_, nullptr));
        }
    }

private:
    static bool& inside_pool() noexcept {
        thread_local bool inside = false;
        return inside;
    }

    void run_items() {
        inside_pool() = true;
        for (;;) {
            const std::size_t i = next_.fetch_add(1);
            if (i >= count_) {
                break;
            }
            try {
                (*body_)(i);
            } catch (...) {
                const std::lock_guard lock(mutex_);
                if (!error_) {
                    error_ = std::current_exception();
                }
            }
        }
        inside_pool() = false;
    }

    void worker_loop() {
        std::uint64_t seen = 0;
        for (;;) {
            {
                std::unique_lock lock(mutex_);
                wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
                if (stopping_) {
                    return;
                }
                seen = generation_;
            }
            run_items();
            {
                const std::lock_guard lock(mutex_);
                --busy_;
            }
            done_.notify_one();
        }
    }

    std::vector<std::thread> workers_;
    std::mutex submit_mutex_;
    std::mutex mutex_;
    std::condition_variable wake_;
    std::condition_variable done_;
    const std::function<void(std::size_t)>* body_ = nullptr;
    std::size_t count_ = 0;
    std::atomic<std::size_t> next_{0};
    std::size_t busy_ = 0;
    std::uint64_t generation_ = 0;
    bool stopping_ = false;
    std::exception_ptr error_;
};

// ---- Queries --------------------------------------------------------------------------------

//! A straight segment from `from` to `to` (both ends excluded from the test by a tiny margin).
struct Segment {
    Vec3 from;
    Vec3 to;
};

//! The nearest surface a ray meets: where, the geometric normal (unit, as the mesh winds it;
//! not flipped towards the ray), the triangle and its material.
struct SurfaceHit {
    double t = 0.0;  //!< distance in units of the ray direction
    Vec3 point;      //!< origin + t * direction
    Vec3 normal;     //!< unit geometric normal of the triangle
    std::uint32_t triangle = 0;
    Material material = Material::unknown;
};

//! One surface crossed by a segment: where (metres from the segment's start) and what.
struct Crossing {
    double distance = 0.0;
    Material material = Material::unknown;
};

//! The distinct surfaces one segment of a crossings16 query passes through: how many, and the
//! first `capacity` of them (triangle and position in units of the segment, unordered).
struct CrossingHits {
    static constexpr std::size_t capacity = 8;  //!< crossings recorded per segment
    std::uint8_t count = 0;  //!< distinct crossings found; limit + 1 means "more than limit"
    std::array<std::uint32_t, capacity> triangle{};
    std::array<float, capacity> t{};
};

//! How a LoS map traces its rays (the packet mode is the production path; single is the
//! baseline the benchmark compares against).
enum class LosMode : std::uint8_t {
    packet16,  ///< rtcOccluded16 over 4 x 4 tiles of neighbouring cells, coherent flag
    single,    ///< one rtcOccluded1 per cell
};

//! Relative margin kept off both ends of a segment so its own end surfaces (a reflection point
//! on a wall) do not count as blockers.
inline constexpr double segment_margin = 1e-4;

//! RAII owner of an Embree device and a committed scene holding one triangle mesh. Move-only.
//! All queries are const and thread-safe (Embree allows concurrent queries on a committed scene).
class EmbreeScene {
public:
    //! Builds from a scene's mesh. `build_threads` caps Embree's own BVH-build threads.
    explicit EmbreeScene(const TriangleMesh& mesh, unsigned build_threads = 2)
        : EmbreeScene(std::span<const std::array<float, 3>>(mesh.vertices),
                      std::span<const std::array<std::uint32_t, 3>>(mesh.triangles),
                      std::span<const Material>(mesh.triangle_material),
                      build_threads) {}

    //! Builds from raw arrays: xyz float vertices, index triples, one material per triangle
    //! (an empty material span means unknown everywhere). Throws wonder::Error on an index out
    //! of range, a non-finite vertex, a material list of the wrong length or an Embree failure.
    EmbreeScene(std::span<const std::array<float, 3>> vertices,
                std::span<const std::array<std::uint32_t, 3>> triangles,
                std::span<const Material> materials,
                unsigned build_threads = 2) {
        if (!materials.empty() && materials.size() != triangles.size()) {
            wonder::detail::fail(ErrorCode::invalid_input, "EmbreeScene: ", triangles.size(),
                                 " triangles but ", materials.size(), " materials");
        }
        for (const auto& v : vertices) {
            if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
                wonder::detail::fail(ErrorCode::invalid_input,
                                     "EmbreeScene: a mesh vertex is not finite");
            }
        }
        for (const auto& t : triangles) {
            for (const auto i : t) {
                if (i >= vertices.size()) {
                    wonder::detail::fail(ErrorCode::invalid_input,
                                         "EmbreeScene: triangle names vertex ", i, " of ",
                                         vertices.size());
                }
            }
        }
        materials_.assign(materials.begin(), materials.end());
        if (materials_.empty()) {
            materials_.assign(triangles.size(), Material::unknown);
        }
        normals_.reserve(triangles.size());
        for (const auto& t : triangles) {
            const auto& a = vertices[t[0]];
            const auto& b = vertices[t[1]];
            const auto& c = vertices[t[2]];
            const Vec3 pa{a[0], a[1], a[2]};
            normals_.push_back(
                normalized(cross(Vec3{b[0], b[1], b[2]} - pa, Vec3{c[0], c[1], c[2]} - pa)));
        }
        const std::string config = "threads=" + std::to_string(std::max(1U, build_threads));
        device_ = rtcNewDevice(config.c_str());
        if (device_ == nullptr) {
            wonder::detail::fail(ErrorCode::invalid_argument, "Embree: cannot create a device (",
                                 error_name(rtcGetDeviceError(nullptr)), ")");
        }
        scene_ = rtcNewScene(device_);
        check("rtcNewScene");
        // Robust traversal: rays through shared edges are never lost, which the wall-crossing
        // counts of A2A links rely on. The context filter lets crossings16 see every surface a
        // segment passes through in one traversal; queries without a filter in their context
        // are not slowed by it (bench/radio_field.bench.cpp, LoS rows).
        rtcSetSceneFlags(scene_,
                         static_cast<RTCSceneFlags>(RTC_SCENE_FLAG_ROBUST |
                                                    RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION));
        rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
        triangle_count_ = triangles.size();
        if (!triangles.empty()) {
            RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
            check("rtcNewGeometry");
            auto* vb = static_cast<float*>(
                rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                        3 * sizeof(float), vertices.size()));
            auto* ib = static_cast<std::uint32_t*>(
                rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                        3 * sizeof(std::uint32_t), triangles.size()));
            if (vb == nullptr || ib == nullptr) {
                rtcReleaseGeometry(geometry);
                check("rtcSetNewGeometryBuffer");
                release();
                wonder::detail::fail(ErrorCode::invalid_input, "Embree: cannot allocate buffers");
            }
            for (std::size_t i = 0; i < vertices.size(); ++i) {
                std::copy(vertices[i].begin(), vertices[i].end(), vb + 3 * i);
            }
            for (std::size_t i = 0; i < triangles.size(); ++i) {
                std::copy(triangles[i].begin(), triangles[i].end(), ib + 3 * i);
            }
            rtcCommitGeometry(geometry);
            rtcAttachGeometry(scene_, geometry);
            rtcReleaseGeometry(geometry);
            check("rtcCommitGeometry");
        }
        rtcCommitScene(scene_);
        check("rtcCommitScene");
    }

    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;
    EmbreeScene(EmbreeScene&& other) noexcept { swap(other); }
    EmbreeScene& operator=(EmbreeScene&& other) noexcept {
        if (this != &other) {
            release();
            swap(other);
        }
        return *this;
    }
    ~EmbreeScene() { release(); }

    //! Number of triangles in the scene.
    [[nodiscard]] std::size_t triangle_count() const noexcept { return triangle_count_; }
    //! Material of triangle t.
    [[nodiscard]] Material material(std::uint32_t t) const noexcept { return materials_[t]; }
    //! Unit geometric normal of triangle t (mesh winding).
    [[nodiscard]] Vec3 normal(std::uint32_t t) const noexcept { return normals_[t]; }

    //! True when a surface lies strictly between the segment's ends (one ray; the baseline).
    [[nodiscard]] bool occluded(const Segment& s) const noexcept {
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        RTCRay ray = make_ray(s);
        rtcOccluded1(scene_, &context, &ray);
        return ray.tfar < 0.0F;
    }

    //! Occlusion of up to 16 segments in one packet (rtcOccluded16, coherent flag): blocked[k]
    //! = 1 when segment k is occluded; lanes with active[k] == 0 are skipped and left at 0.
    void occluded16(std::span<const Segment> segments,
                    std::span<const std::uint8_t> active,
                    std::span<std::uint8_t> blocked) const noexcept {
        WONDER_ASSERT(segments.size() <= 16 && active.size() >= segments.size() &&
                          blocked.size() >= segments.size(),
                      "a packet holds at most 16 segments");
        alignas(64) int valid[16];
        alignas(64) RTCRay16 rays;
        for (std::size_t k = 0; k < 16; ++k) {
            const bool on = k < segments.size() && active[k] != 0;
            valid[k] = on ? -1 : 0;
            set_lane(rays, k, on ? segments[k] : Segment{});
        }
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        rtcOccluded16(valid, scene_, &context, &rays);
        for (std::size_t k = 0; k < segments.size(); ++k) {
            blocked[k] = (valid[k] != 0 && rays.tfar[k] < 0.0F) ? 1 : 0;
        }
    }

    //! The surfaces each of up to 16 segments passes through, in one packet traversal
    //! (rtcOccluded16 with a filter that records and rejects every hit): for lane k,
    //! out[k].count distinct crossings strictly between the ends (hits closer than 1 mm along
    //! the segment count once: a ray through a shared edge or a doubled wall), recorded in
    //! out[k].triangle and out[k].t. A lane stops as soon as it has found more than limit[k]
    //! crossings (count = limit[k] + 1), which bounds the work on paths that will be dropped.
    //! Lanes with active[k] == 0 are skipped and get count 0; limit[k] must be below
    //! CrossingHits::capacity.
    void crossings16(std::span<const Segment> segments,
                     std::span<const std::uint8_t> active,
                     std::span<const std::uint8_t> limit,
                     std::span<CrossingHits> out) const noexcept {
        WONDER_ASSERT(segments.size() <= 16 && active.size() >= segments.size() &&
                          limit.size() >= segments.size() && out.size() >= segments.size(),
                      "a packet holds at most 16 segments");
        alignas(64) int valid[16];
        alignas(64) RTCRay16 rays;
        CrossingContext context;
        rtcInitIntersectContext(&context.base);
        context.base.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        context.base.filter = &crossing_filter;
        context.hits = out.data();
        for (std::size_t k = 0; k < 16; ++k) {
            const bool on = k < segments.size() && active[k] != 0;
            valid[k] = on ? -1 : 0;
            const Segment s = on ? segments[k] : Segment{};
            const double length = norm(s.to - s.from);
            set_lane(rays, k, s);
            context.limit[k] = on ? limit[k] : 0;
            context.merge[k] = length > 0.0 ? static_cast<float>(1e-3 / length) : 0.0F;
            if (k < out.size()) {
                out[k].count = 0;
            }
        }
        rtcOccluded16(valid, scene_, &context.base, &rays);
    }

    //! Occlusion of any number of segments: blocked[k] = 1 when segment k is occluded. The
    //! segments are traced 16 at a time as coherent packets (rtcOccluded16), which suits
    //! callers that list neighbouring receivers consecutively (the reflection legs of one
    //! face along a grid row). Measured on this machine, Embree's rtcOccluded1M stream was
    //! twice as slow as single rays for such lists, and packets beat single rays.
    void occluded_many(std::span<const Segment> segments, std::span<std::uint8_t> blocked) const {
        WONDER_ASSERT(blocked.size() >= segments.size(), "one flag per segment");
        static constexpr std::array<std::uint8_t, 16> all_on{1, 1, 1, 1, 1, 1, 1, 1,
                                                             1, 1, 1, 1, 1, 1, 1, 1};
        for (std::size_t k = 0; k < segments.size(); k += 16) {
            const std::size_t n = std::min<std::size_t>(16, segments.size() - k);
            occluded16(segments.subspan(k, n), all_on, blocked.subspan(k, n));
        }
    }

    //! Occlusion of any number of segments through Embree's ray-stream API (rtcOccluded1M);
    //! kept as the baseline the benchmark compares occluded_many against.
    void occluded_stream(std::span<const Segment> segments,
                         std::span<std::uint8_t> blocked,
                         std::vector<RTCRay>& scratch) const {
        WONDER_ASSERT(blocked.size() >= segments.size(), "one flag per segment");
        scratch.resize(segments.size());
        for (std::size_t k = 0; k < segments.size(); ++k) {
            scratch[k] = make_ray(segments[k]);
        }
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        if (!scratch.empty()) {
            rtcOccluded1M(scene_, &context, scratch.data(), static_cast<unsigned>(scratch.size()),
                          sizeof(RTCRay));
        }
        for (std::size_t k = 0; k < segments.size(); ++k) {
            blocked[k] = scratch[k].tfar < 0.0F ? 1 : 0;
        }
    }

    //! The first surface along origin + t * direction for t in (t_min, t_max), or nothing.
    [[nodiscard]] std::optional<SurfaceHit> closest_hit(Vec3 origin,
                                                        Vec3 direction,
                                                        double t_min,
                                                        double t_max) const noexcept {
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        RTCRayHit rh{};
        rh.ray.org_x = static_cast<float>(origin.x);
        rh.ray.org_y = static_cast<float>(origin.y);
        rh.ray.org_z = static_cast<float>(origin.z);
        rh.ray.dir_x = static_cast<float>(direction.x);
        rh.ray.dir_y = static_cast<float>(direction.y);
        rh.ray.dir_z = static_cast<float>(direction.z);
        rh.ray.tnear = static_cast<float>(t_min);
        rh.ray.tfar = static_cast<float>(t_max);
        rh.ray.mask = 0xFFFFFFFFU;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene_, &context, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
            return std::nullopt;
        }
        SurfaceHit hit;
        hit.t = rh.ray.tfar;
        hit.point = origin + direction * hit.t;
        hit.triangle = rh.hit.primID;
        hit.normal = normals_[hit.triangle];
        hit.material = materials_[hit.triangle];
        return hit;
    }

    //! Every surface the segment crosses, in order: distance from `from` in metres and the
    //! material of the triangle hit. Hits closer together than 1 mm count once (a ray through a
    //! shared edge or a doubled wall is one crossing). A closed building passed through gives
    //! two crossings, entry and exit.
    void crossings(const Segment& s, std::vector<Crossing>& out) const {
        out.clear();
        const Vec3 d = s.to - s.from;
        const double length = norm(d);
        if (!(length > 0.0)) {
            return;
        }
        const double merge = 1e-3 / length;  // 1 mm in units of d
        double t = segment_margin;
        const double t_end = 1.0 - segment_margin;
        // A segment crosses at most this many surfaces in any real scene; the cap keeps a
        // degenerate mesh from looping forever.
        for (int guard = 0; guard < 4096 && t < t_end; ++guard) {
            const auto hit = closest_hit(s.from, d, t, t_end);
            if (!hit) {
                break;
            }
            out.push_back({hit->t * length, hit->material});
            t = std::max(hit->t, t) + merge;
        }
    }

    //! Line-of-sight map from `tx` to every cell centre of `grid` at height rx_z; visible[i] = 1
    //! when the segment from cell i to tx is clear. Cells with mask[i] == 0 are skipped (left
    //! 0); an empty mask means all cells. Parallel over bands of 4 rows.
    void los_map(Vec3 tx,
                 const ServiceGrid& grid,
                 double rx_z,
                 std::span<const std::uint8_t> mask,
                 std::span<std::uint8_t> visible,
                 ThreadPool& pool,
                 LosMode mode = LosMode::packet16) const {
        WONDER_ASSERT(visible.size() == grid.cell_count(), "one flag per grid cell");
        WONDER_ASSERT(mask.empty() || mask.size() == grid.cell_count(), "one mask flag per cell");
        const std::size_t bands = (grid.ny + 3) / 4;
        pool.parallel_for(bands, [&](std::size_t band) {
            const std::size_t y0 = band * 4;
            const std::size_t y1 = std::min(grid.ny, y0 + 4);
            if (mode == LosMode::single) {
                for (std::size_t iy = y0; iy < y1; ++iy) {
                    for (std::size_t ix = 0; ix < grid.nx; ++ix) {
                        const std::size_t i = grid.index(ix, iy);
                        if (!mask.empty() && mask[i] == 0) {
                            visible[i] = 0;
                            continue;
                        }
                        const auto c = grid.cell_centre(ix, iy);
                        visible[i] = occluded({{c[0], c[1], rx_z}, tx}) ? 0 : 1;
                    }
                }
                return;
            }
            std::array<Segment, 16> segs{};
            std::array<std::uint8_t, 16> active{};
            std::array<std::uint8_t, 16> blocked{};
            std::array<std::size_t, 16> cell{};
            for (std::size_t x0 = 0; x0 < grid.nx; x0 += 4) {
                std::size_t k = 0;
                bool any = false;
                for (std::size_t iy = y0; iy < y0 + 4; ++iy) {
                    for (std::size_t ix = x0; ix < x0 + 4; ++ix, ++k) {
                        active[k] = 0;
                        if (iy >= y1 || ix >= grid.nx) {
                            continue;
                        }
                        const std::size_t i = grid.index(ix, iy);
                        cell[k] = i;
                        visible[i] = 0;
                        if (!mask.empty() && mask[i] == 0) {
                            continue;
                        }
                        const auto c = grid.cell_centre(ix, iy);
                        segs[k] = {{c[0], c[1], rx_z}, tx};
                        active[k] = 1;
                        any = true;
                    }
                }
                if (!any) {
                    continue;
                }
                occluded16(segs, active, blocked);
                for (std::size_t j = 0; j < 16; ++j) {
                    if (active[j] != 0) {
                        visible[cell[j]] = blocked[j] != 0 ? 0 : 1;
                    }
                }
            }
        });
    }

private:
    // The intersect context of crossings16: Embree passes it to the filter, which finds the
    // per-lane state behind it (the context must come first).
    struct CrossingContext {
        RTCIntersectContext base;
        CrossingHits* hits = nullptr;
        std::array<std::uint8_t, 16> limit{};
        std::array<float, 16> merge{};
    };

    // Records each candidate hit of a crossings16 lane and rejects it, so the traversal goes
    // on, until the lane has more than its limit; that hit is accepted and ends the lane.
    // During the filter the ray's tfar holds the candidate hit's distance (Embree 3).
    static void crossing_filter(const RTCFilterFunctionNArguments* args) noexcept {
        auto* context = reinterpret_cast<CrossingContext*>(args->context);
        for (unsigned i = 0; i < args->N; ++i) {
            if (args->valid[i] != -1) {
                continue;
            }
            const unsigned lane = RTCRayN_id(args->ray, args->N, i);
            const float t = RTCRayN_tfar(args->ray, args->N, i);
            CrossingHits& h = context->hits[lane];
            const std::size_t stored = std::min<std::size_t>(h.count, CrossingHits::capacity);
            bool seen = false;
            for (std::size_t k = 0; k < stored; ++k) {
                seen = seen || std::abs(h.t[k] - t) <= context->merge[lane];
            }
            if (seen) {
                args->valid[i] = 0;
                continue;
            }
            if (h.count < CrossingHits::capacity) {
                h.t[h.count] = t;
                h.triangle[h.count] = RTCHitN_primID(args->hit, args->N, i);
            }
            ++h.count;
            if (h.count <= context->limit[lane]) {
                args->valid[i] = 0;  // reject: keep looking for the next surface
            }
        }
    }

    //! Lane k of a packet as segment s: origin s.from, direction s.to - s.from, the segment's
    //! interior (segment_margin from each end), every mask bit.
    static void set_lane(RTCRay16& rays, std::size_t k, const Segment& s) noexcept {
        const Vec3 d = s.to - s.from;
        rays.org_x[k] = static_cast<float>(s.from.x);
        rays.org_y[k] = static_cast<float>(s.from.y);
        rays.org_z[k] = static_cast<float>(s.from.z);
        rays.dir_x[k] = static_cast<float>(d.x);
        rays.dir_y[k] = static_cast<float>(d.y);
        rays.dir_z[k] = static_cast<float>(d.z);
        rays.tnear[k] = static_cast<float>(segment_margin);
        rays.tfar[k] = static_cast<float>(1.0 - segment_margin);
        rays.time[k] = 0.0F;
        rays.mask[k] = 0xFFFFFFFFU;
        rays.id[k] = static_cast<unsigned>(k);
        rays.flags[k] = 0;
    }

    static RTCRay make_ray(const Segment& s) noexcept {
        const Vec3 d = s.to - s.from;
        RTCRay ray{};
        ray.org_x = static_cast<float>(s.from.x);
        ray.org_y = static_cast<float>(s.from.y);
        ray.org_z = static_cast<float>(s.from.z);
        ray.dir_x = static_cast<float>(d.x);
        ray.dir_y = static_cast<float>(d.y);
        ray.dir_z = static_cast<float>(d.z);
        ray.tnear = static_cast<float>(segment_margin);
        ray.tfar = static_cast<float>(1.0 - segment_margin);
        ray.mask = 0xFFFFFFFFU;
        return ray;
    }

    static const char* error_name(RTCError e) noexcept {
        switch (e) {
            case RTC_ERROR_NONE:
                return "no error";
            case RTC_ERROR_INVALID_ARGUMENT:
                return "invalid argument";
            case RTC_ERROR_INVALID_OPERATION:
                return "invalid operation";
            case RTC_ERROR_OUT_OF_MEMORY:
                return "out of memory";
            case RTC_ERROR_UNSUPPORTED_CPU:
                return "unsupported CPU";
            case RTC_ERROR_CANCELLED:
                return "cancelled";
            default:
                return "unknown error";
        }
    }

    // Throws on a pending device error; releases what was built first, because a throwing
    // constructor never runs the destructor.
    void check(const char* what) {
        const RTCError e = rtcGetDeviceError(device_);
        if (e != RTC_ERROR_NONE) {
            release();
            wonder::detail::fail(ErrorCode::invalid_input, "Embree: ", what, " failed (",
                                 error_name(e), ")");
        }
    }

    void release() noexcept {
        if (scene_ != nullptr) {
            rtcReleaseScene(scene_);
            scene_ = nullptr;
        }
        if (device_ != nullptr) {
            rtcReleaseDevice(device_);
            device_ = nullptr;
        }
    }

    void swap(EmbreeScene& other) noexcept {
        std::swap(device_, other.device_);
        std::swap(scene_, other.scene_);
        std::swap(triangle_count_, other.triangle_count_);
        materials_.swap(other.materials_);
        normals_.swap(other.normals_);
    }

    RTCDevice device_ = nullptr;
    RTCScene scene_ = nullptr;
    std::size_t triangle_count_ = 0;
    std::vector<Material> materials_;
    std::vector<Vec3> normals_;
};

}  // namespace wonder::physics

#endif  // WONDER_PHYSICS_EMBREE_SCENE_HPP
