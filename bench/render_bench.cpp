// Primary rays per second of render() (include/meshbits/render/render.hpp) against a bare Embree
// loop over the same rays, measured in the same run (issue 12: ratio >= 0.8).
//
// Both sides do the same work but the shading: build an Embree scene of the mesh (same flags:
// robust, medium quality), generate every pixel's ray with camera_ray(), trace 4x4-pixel packets
// with rtcIntersect16 in 32x32 tiles over TBB, same thread count (a task_arena). The bare loop
// keeps only the hit's geomID (so the trace is not optimised away); render() also computes smooth
// normals, shades and writes RGBA. render() runs with samples = 1 (one primary ray per pixel, as
// the bare loop); BM_RenderAntialiased reports the default antialiasing's extra rays and time.
// Mesh: a bumpy geodesic sphere of 327,680 triangles at 1024 x 1024, iso view at zoom 1.6
// (hit_fraction: the rays that hit).
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "baseline.hpp"
#include "meshbits/render/render.hpp"
#include "testing/generate/primitives.hpp"

namespace {

using namespace meshbits;

const Mesh& bench_mesh() {
  static const Mesh m = [] {
    Mesh s = generate::ico_sphere(7);  // 163,842 vertices, 327,680 triangles
    for (size_t v = 0; v < s.vertex_count(); ++v) {
      float* p = &s.positions[3 * v];
      const double bump = 1 + 0.08 * std::sin(7 * p[0]) * std::sin(5 * p[1]) * std::sin(6 * p[2]);
      for (int j = 0; j < 3; ++j) p[j] = static_cast<float>(p[j] * bump);
    }
    return s;
  }();
  return m;
}

constexpr uint32_t kSide = 1024;

// The bare loop: scene build + rays + rtcIntersect16, nothing else. Returns the hit count and
// the trace's seconds (without the build).
size_t bare_trace(const Mesh& m, const Camera& cam, unsigned threads, double& trace_seconds) {
  tbb::task_arena arena(static_cast<int>(threads));
  size_t hits_total = 0;
  arena.execute([&] {
    RTCDevice device = rtcNewDevice("verbose=0");
    RTCScene scene = rtcNewScene(device);
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), m.vertex_count()));
    std::memcpy(vb, m.positions.data(), m.positions.size() * sizeof(float));
    auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), m.triangle_count()));
    std::memcpy(ib, m.triangles.data(), m.triangles.size() * sizeof(uint32_t));
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene);
    const auto t0 = std::chrono::steady_clock::now();
    constexpr uint32_t tile = 32, tiles_x = kSide / tile;
    std::vector<uint32_t> hits(size_t{tiles_x} * tiles_x, 0);
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, hits.size(), 1),
        [&](const tbb::blocked_range<size_t>& r) {
          for (size_t t = r.begin(); t < r.end(); ++t) {
            const uint32_t x0 = static_cast<uint32_t>(t % tiles_x) * tile;
            const uint32_t y0 = static_cast<uint32_t>(t / tiles_x) * tile;
            RTCIntersectContext ctx;
            rtcInitIntersectContext(&ctx);
            ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
            alignas(64) RTCRayHit16 rh;
            alignas(64) int valid[16];
            for (uint32_t by = y0; by < y0 + tile; by += 4)
              for (uint32_t bx = x0; bx < x0 + tile; bx += 4) {
                for (int lane = 0; lane < 16; ++lane) {
                  float org[3], dir[3];
                  camera_ray(cam, kSide, kSide, bx + static_cast<uint32_t>(lane & 3),
                             by + static_cast<uint32_t>(lane >> 2), org, dir);
                  valid[lane] = -1;
                  rh.ray.org_x[lane] = org[0];
                  rh.ray.org_y[lane] = org[1];
                  rh.ray.org_z[lane] = org[2];
                  rh.ray.dir_x[lane] = dir[0];
                  rh.ray.dir_y[lane] = dir[1];
                  rh.ray.dir_z[lane] = dir[2];
                  rh.ray.tnear[lane] = 0;
                  rh.ray.tfar[lane] = std::numeric_limits<float>::infinity();
                  rh.ray.time[lane] = 0;
                  rh.ray.mask[lane] = 0xFFFFFFFFu;
                  rh.ray.id[lane] = 0;
                  rh.ray.flags[lane] = 0;
                  rh.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
                  rh.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
                }
                rtcIntersect16(valid, scene, &ctx, &rh);
                for (int lane = 0; lane < 16; ++lane)
                  hits[t] += rh.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID;
              }
          }
        },
        tbb::simple_partitioner());
    trace_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (uint32_t h : hits) hits_total += h;
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  });
  return hits_total;
}

void BM_RenderVsBareEmbree(benchmark::State& state) {
  const unsigned threads = static_cast<unsigned>(state.range(0));
  const Mesh& m = bench_mesh();
  RenderOptions o;
  o.width = o.height = kSide;
  o.threads = threads;
  o.samples = 1;
  const Camera cam =
      frame_camera(scene_box(m), o.view, kSide, kSide, Projection::kPerspective, 1.6);
  o.camera = cam;
  size_t hits = 0;
  // Best of 5 for the bare loop, in this run: whole (build + trace) and trace only.
  double bare_trace_s = 1e30;
  const double bare = bench::best_seconds(
      [&] {
        double t = 0;
        hits = bare_trace(m, cam, threads, t);
        bare_trace_s = std::min(bare_trace_s, t);
      },
      5);
  double best_render = 1e30, best_trace = 1e30;
  Image img;  // reused across frames, as a frame loop would (render_into)
  for (auto _ : state) {
    RenderTimings tm;
    const auto t0 = std::chrono::steady_clock::now();
    Result<void> r = render_into(img, m, o, {}, &tm);
    const auto t1 = std::chrono::steady_clock::now();
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(img.rgba.data());
    best_render = std::min(best_render, std::chrono::duration<double>(t1 - t0).count());
    best_trace = std::min(best_trace, tm.trace_ms / 1e3);
  }
  const double rays = double{kSide} * kSide;
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(rays));
  state.counters["triangles"] = static_cast<double>(m.triangle_count());
  state.counters["hit_fraction"] = static_cast<double>(hits) / rays;
  // Trace only (rays + intersect [+ shading and pixels for render]): the primary-ray rate.
  state.counters["render_Mrays_s"] = rays / best_trace / 1e6;
  state.counters["bare_Mrays_s"] = rays / bare_trace_s / 1e6;
  state.counters["ratio_to_bare"] = bare_trace_s / best_trace;
  // Whole call, BVH build included on both sides.
  state.counters["ratio_with_build"] = bare / best_render;
}
BENCHMARK(BM_RenderVsBareEmbree)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(7);

// The default antialiasing (32 x 32 samples on edge pixels) on the same mesh and view: how many
// pixels are refined, all rays traced, and the time against samples = 1 in the same run.
void BM_RenderAntialiased(benchmark::State& state) {
  const Mesh& m = bench_mesh();
  RenderOptions o;
  o.width = o.height = kSide;
  o.threads = static_cast<unsigned>(state.range(0));
  o.camera = frame_camera(scene_box(m), o.view, kSide, kSide, Projection::kPerspective, 1.6);
  RenderOptions one = o;
  one.samples = 1;
  const double base = bench::best_seconds(
      [&] {
        Result<Image> r = render(m, one);
        benchmark::DoNotOptimize(r);
      },
      3);
  RenderTimings best;
  double best_s = 1e30;
  for (auto _ : state) {
    RenderTimings tm;
    const auto t0 = std::chrono::steady_clock::now();
    Result<Image> img = render(m, o, {}, &tm);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!img) {
      state.SkipWithError(img.error().message.c_str());
      return;
    }
    if (s < best_s) best_s = s, best = tm;
  }
  state.counters["edge_pixels"] = static_cast<double>(best.supersampled_pixels);
  state.counters["rays_per_pixel"] = static_cast<double>(best.rays) / (double{kSide} * kSide);
  state.counters["aa_ms"] = best.antialias_ms;
  state.counters["x_samples_1"] = best_s / base;
}
BENCHMARK(BM_RenderAntialiased)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
