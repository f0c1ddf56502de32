// AO bake throughput (Mrays/s) beside a bare Embree occlusion loop that traces the same rays
// (same normals, origins, directions, packets of 16, incoherent flag, medium BVH, same threads),
// measured in the same process. The bare loop reads precomputed rays and does nothing else, so
// ratio = bake / bare says what the baker's own work (grouping, normals, BVH build, direction
// generation, scheduling) costs. Skips when the shared meshes are absent.
//
// BM_EncodeAoCommand times the whole `meshbits encode-ao` command (load + bake + embed + save) on
// the same meshes beside the bake alone. BM_BakeAndEncodeAo times the library call the command
// makes (bake_and_encode_ao: fit check, bake, quantize, embed, read-back) beside bake_ao alone;
// BM_DecodeAo times the runtime path (decode_ao from the encoded positions) beside a memcpy of
// those positions. BM_DecodeAoFile times decode_ao on a file already carrying AO (named by
// MESHBITS_BENCH_AO_OBJ), for web/bench/wasm_vs_native.mjs.
//
//   build/<dir>/bench_ao [--benchmark_filter=Bunny] [--benchmark_repetitions=3]
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "meshbits/ao/bake_ao.hpp"
#include "meshbits/ao/encode_ao.hpp"
#include "testing/simple_obj.hpp"

namespace {

using namespace meshbits;

// The rays bake_ao traces for a mesh drawn once with the identity (ao.hpp's definition):
// one origin per position group with a non-zero normal, `rays` directions each.
struct Rays {
  uint32_t per_unit = 0;
  std::vector<float> origin;      // 3 per unit
  std::vector<float> dx, dy, dz;  // per_unit per unit
  size_t units() const { return origin.size() / 3; }
};

Rays make_rays(const Mesh& m, uint32_t rays, uint64_t seed) {
  const std::vector<float> normals = *ao_vertex_normals(m);
  std::vector<uint8_t> used(m.vertex_count(), 0);
  for (uint32_t v : m.triangles) used[v] = 1;
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t v = 0; v < m.vertex_count(); ++v)
    for (size_t a = 0; a < 3; ++a)
      if (used[v]) {
        lo[a] = std::min(lo[a], double{m.positions[3 * v + a]});
        hi[a] = std::max(hi[a], double{m.positions[3 * v + a]});
      }
  double d2 = 0;
  for (size_t a = 0; a < 3; ++a) d2 += (hi[a] - lo[a]) * (hi[a] - lo[a]);
  const double offset = double{1e-4f} * std::sqrt(d2);
  const AoHemisphereSampler sampler(rays);
  Rays r;
  r.per_unit = rays;
  std::map<std::array<float, 3>, bool> seen;  // one unit per position group
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    const float* n = &normals[3 * v];
    if (!used[v] || (n[0] == 0 && n[1] == 0 && n[2] == 0)) continue;
    const float* p = &m.positions[3 * v];
    if (!seen.emplace(std::array<float, 3>{p[0], p[1], p[2]}, true).second) continue;
    for (size_t a = 0; a < 3; ++a)
      r.origin.push_back(static_cast<float>(double{p[a]} + offset * double{n[a]}));
    const auto f = sampler.frame(ao_group_key(seed, p, 0), n);
    const size_t at = r.dx.size();
    r.dx.resize(at + rays), r.dy.resize(at + rays), r.dz.resize(at + rays);
    sampler.directions(f, 0, rays, &r.dx[at], &r.dy[at], &r.dz[at]);
  }
  return r;
}

struct EmbreeScene {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  explicit EmbreeScene(const Mesh& m) {
    device = rtcNewDevice("verbose=0");
    scene = rtcNewScene(device);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_MEDIUM);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, m.vertex_count()));
    std::copy(m.positions.begin(), m.positions.end(), vb);
    auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, m.triangle_count()));
    std::copy(m.triangles.begin(), m.triangles.end(), ib);
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(scene);
  }
  ~EmbreeScene() {
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
  }
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;
};

// The bare loop: precomputed rays, packets of 16, parallel over units like the baker.
uint64_t bare_loop(RTCScene scene, const Rays& r) {
  std::atomic<uint64_t> escaped_total{0};
  const size_t grain = std::max<size_t>(1, (size_t{1} << 14) / r.per_unit);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, r.units(), grain),
      [&](const tbb::blocked_range<size_t>& range) {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
        RTCRay16 ray;
        alignas(64) int valid[16];
        uint64_t escaped = 0;
        for (size_t u = range.begin(); u != range.end(); ++u) {
          const size_t base = u * r.per_unit;
          for (uint32_t first = 0; first < r.per_unit; first += 16) {
            const uint32_t count = std::min(16u, r.per_unit - first);
            for (uint32_t j = 0; j < 16; ++j) {
              const size_t k = base + first + std::min(j, count - 1);
              ray.org_x[j] = r.origin[3 * u];
              ray.org_y[j] = r.origin[3 * u + 1];
              ray.org_z[j] = r.origin[3 * u + 2];
              ray.dir_x[j] = r.dx[k];
              ray.dir_y[j] = r.dy[k];
              ray.dir_z[j] = r.dz[k];
              ray.tnear[j] = 0;
              ray.tfar[j] = INFINITY;
              ray.time[j] = 0;
              ray.mask[j] = ~0u;
              ray.id[j] = 0;
              ray.flags[j] = 0;
              valid[j] = j < count ? -1 : 0;
            }
            rtcOccluded16(valid, scene, &ctx, &ray);
            for (uint32_t j = 0; j < count; ++j) escaped += ray.tfar[j] >= 0 ? 1 : 0;
          }
        }
        escaped_total.fetch_add(escaped, std::memory_order_relaxed);
      },
      tbb::simple_partitioner());
  return escaped_total.load();
}

// The same rays one at a time (rtcOccluded1), to show what packets buy.
uint64_t bare_loop_single(RTCScene scene, const Rays& r) {
  std::atomic<uint64_t> escaped_total{0};
  const size_t grain = std::max<size_t>(1, (size_t{1} << 14) / r.per_unit);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, r.units(), grain),
      [&](const tbb::blocked_range<size_t>& range) {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
        uint64_t escaped = 0;
        for (size_t u = range.begin(); u != range.end(); ++u) {
          for (uint32_t i = 0; i < r.per_unit; ++i) {
            const size_t k = u * r.per_unit + i;
            RTCRay ray{};
            ray.org_x = r.origin[3 * u];
            ray.org_y = r.origin[3 * u + 1];
            ray.org_z = r.origin[3 * u + 2];
            ray.dir_x = r.dx[k];
            ray.dir_y = r.dy[k];
            ray.dir_z = r.dz[k];
            ray.tfar = INFINITY;
            ray.mask = ~0u;
            rtcOccluded1(scene, &ctx, &ray);
            escaped += ray.tfar >= 0 ? 1 : 0;
          }
        }
        escaped_total.fetch_add(escaped, std::memory_order_relaxed);
      },
      tbb::simple_partitioner());
  return escaped_total.load();
}

struct Fixture {
  Mesh mesh;
  std::map<uint32_t, Rays> rays;  // by rays per unit
  std::unique_ptr<EmbreeScene> scene;
};

Fixture* fixture(const char* name) {
  static std::map<std::string, std::unique_ptr<Fixture>> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second.get();
  const std::filesystem::path path = std::filesystem::path(MESHBITS_SHARED_DIR) / "meshes" / name;
  if (!std::filesystem::exists(path)) return cache.emplace(name, nullptr).first->second.get();
  // The tests' OBJ reader (testing/simple_obj.hpp): the mesh ao_test bakes.
  auto f = std::make_unique<Fixture>();
  std::string why;
  if (!meshbits::testing::read_simple_obj(path.string(), f->mesh, &why)) {
    std::fprintf(stderr, "%s\n", why.c_str());
    return cache.emplace(name, nullptr).first->second.get();
  }
  f->scene = std::make_unique<EmbreeScene>(f->mesh);
  for (uint32_t n : {kAoRaysFast, kAoRaysDefault}) f->rays.emplace(n, make_rays(f->mesh, n, 0));
  return cache.emplace(name, std::move(f)).first->second.get();
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// CPU seconds of all threads of the process: throughput per CPU-second is much less sensitive
// than wall time to other processes competing for the cores.
double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The whole bake_ao call (grouping, normals, BVH build, tracing), with the bare loop on the
// same rays timed in the same run (best of 3) for the ratio.
void BM_Bake(benchmark::State& state, const char* name) {
  Fixture* f = fixture(name);
  if (!f) {
    state.SkipWithError("shared mesh not found (MESHBITS_SHARED_DIR/meshes)");
    return;
  }
  const auto n = static_cast<uint32_t>(state.range(0));
  const Rays& r = f->rays.at(n);
  const double total_rays = static_cast<double>(r.units()) * n;
  double bare = INFINITY, bare_cpu = INFINITY;
  uint64_t bare_escaped = 0;
  for (int k = 0; k < 3; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = process_cpu_seconds();
    bare_escaped = bare_loop(f->scene->scene, r);
    bare_cpu = std::min(bare_cpu, process_cpu_seconds() - c0);
    bare = std::min(bare, seconds_since(t0));
  }
  double bake_cpu = 0;
  int64_t iterations = 0;
  AoOptions o;
  o.rays = n;
  std::vector<float> last;
  for (auto _ : state) {
    const double c0 = process_cpu_seconds();
    Result<std::vector<float>> ao = bake_ao(f->mesh, o);
    bake_cpu += process_cpu_seconds() - c0;
    ++iterations;
    if (!ao.ok()) {
      state.SkipWithError(ao.error().message.c_str());
      return;
    }
    last = std::move(ao).value();
    benchmark::DoNotOptimize(last.data());
  }
  // Same rays: the escape counts summed over position groups must agree with the bare loop.
  uint64_t bake_escaped = 0;
  std::map<std::array<float, 3>, bool> seen;
  std::vector<uint8_t> used(f->mesh.vertex_count(), 0);
  for (uint32_t v : f->mesh.triangles) used[v] = 1;
  for (size_t v = 0; v < last.size(); ++v) {
    const float* p = &f->mesh.positions[3 * v];
    if (used[v] && seen.emplace(std::array<float, 3>{p[0], p[1], p[2]}, true).second)
      bake_escaped += static_cast<uint64_t>(std::lround(double{last[v]} * n));
  }
  if (bake_escaped != bare_escaped) state.SkipWithError("bake and bare loop traced different rays");
  state.counters["Mrays/s"] =
      benchmark::Counter(total_rays * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["bare_Mrays/s"] = total_rays * 1e-6 / bare;
  state.counters["rays"] = total_rays;
  state.SetLabel(std::string(name) + ", " + std::to_string(n) + " rays/vertex");
  // ratio = bake throughput / bare throughput, from the iteration mean.
  state.counters["ratio"] = benchmark::Counter(bare, benchmark::Counter::kIsIterationInvariantRate);
  // The same in CPU time of all threads (robust to a loaded machine).
  bake_cpu /= static_cast<double>(std::max<int64_t>(iterations, 1));
  state.counters["Mrays/cpu_s"] = total_rays * 1e-6 / bake_cpu;
  state.counters["bare_Mrays/cpu_s"] = total_rays * 1e-6 / bare_cpu;
  state.counters["cpu_ratio"] = bare_cpu / bake_cpu;
}

// The bare loop alone (precomputed rays; no BVH build), for Google Benchmark's statistics.
void BM_BareLoop(benchmark::State& state, const char* name) {
  Fixture* f = fixture(name);
  if (!f) {
    state.SkipWithError("shared mesh not found (MESHBITS_SHARED_DIR/meshes)");
    return;
  }
  const Rays& r = f->rays.at(static_cast<uint32_t>(state.range(0)));
  double cpu = 0;
  for (auto _ : state) {
    const double c0 = process_cpu_seconds();
    benchmark::DoNotOptimize(bare_loop(f->scene->scene, r));
    cpu += process_cpu_seconds() - c0;
  }
  state.counters["Mrays/cpu_s"] =
      static_cast<double>(r.dx.size()) * 1e-6 * static_cast<double>(state.iterations()) / cpu;
  state.counters["Mrays/s"] = benchmark::Counter(static_cast<double>(r.dx.size()) * 1e-6,
                                                 benchmark::Counter::kIsIterationInvariantRate);
}

void BM_BareLoopSingleRays(benchmark::State& state, const char* name) {
  Fixture* f = fixture(name);
  if (!f) {
    state.SkipWithError("shared mesh not found (MESHBITS_SHARED_DIR/meshes)");
    return;
  }
  const Rays& r = f->rays.at(static_cast<uint32_t>(state.range(0)));
  double cpu = 0;
  for (auto _ : state) {
    const double c0 = process_cpu_seconds();
    benchmark::DoNotOptimize(bare_loop_single(f->scene->scene, r));
    cpu += process_cpu_seconds() - c0;
  }
  state.counters["Mrays/cpu_s"] =
      static_cast<double>(r.dx.size()) * 1e-6 * static_cast<double>(state.iterations()) / cpu;
  state.counters["Mrays/s"] = benchmark::Counter(static_cast<double>(r.dx.size()) * 1e-6,
                                                 benchmark::Counter::kIsIterationInvariantRate);
}

// Embree BVH build alone (medium quality), part of every bake.
void BM_Build(benchmark::State& state, const char* name) {
  Fixture* f = fixture(name);
  if (!f) {
    state.SkipWithError("shared mesh not found (MESHBITS_SHARED_DIR/meshes)");
    return;
  }
  for (auto _ : state) {
    EmbreeScene s(f->mesh);
    benchmark::DoNotOptimize(s.scene);
  }
}

// The whole `meshbits encode-ao` command (process start, load, bake, group + quantize, embed,
// read-back check, atomic save) on a shared OBJ, run as a child process and timed by wall clock.
// Baseline in the same run: bake_ao alone in process on the same mesh and rays (best of 2), so
// `ratio` = command / bake says what everything around the bake costs. The command's own
// --json breakdown is reported as counters (load_ms, bake_ms, embed_ms, save_ms).
void BM_EncodeAoCommand(benchmark::State& state, const char* name) {
  Fixture* f = fixture(name);
  if (!f) {
    state.SkipWithError("shared mesh not found (MESHBITS_SHARED_DIR/meshes)");
    return;
  }
  const auto n = static_cast<uint32_t>(state.range(0));
  const std::filesystem::path in = std::filesystem::path(MESHBITS_SHARED_DIR) / "meshes" / name;
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("meshbits-bench-ao-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path out = dir / "out.obj", report = dir / "report.json";
  const std::string cmd = std::string("'") + MESHBITS_CLI + "' encode-ao '" + in.string() +
                          "' -o '" + out.string() + "' --rays " + std::to_string(n) +
                          " --json > '" + report.string() + "'";
  double bake = INFINITY;
  AoOptions o;
  o.rays = n;
  for (int k = 0; k < 2; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(bake_ao(f->mesh, o).ok());
    bake = std::min(bake, seconds_since(t0));
  }
  double wall = 0;
  nlohmann::json j;
  for (auto _ : state) {
    std::filesystem::remove(out);
    const auto t0 = std::chrono::steady_clock::now();
    const int rc = std::system(cmd.c_str());
    wall += seconds_since(t0);
    if (rc != 0) {
      state.SkipWithError("meshbits encode-ao failed");
      break;
    }
    std::ifstream r(report);
    j = nlohmann::json::parse(r, nullptr, false);
  }
  if (!j.is_discarded() && j.contains("time_ms")) {
    for (const char* k : {"load", "bake", "embed", "save"})
      state.counters[std::string(k) + "_ms"] = j["time_ms"][k];
    state.counters["record_bytes"] = j["record_bytes"];
    state.counters["groups"] = j["groups"];
  }
  wall /= static_cast<double>(std::max<int64_t>(state.iterations(), 1));
  state.counters["bake_only_ms"] = 1e3 * bake;
  state.counters["ratio"] = wall / bake;
  state.SetLabel(std::string(name) + ", " + std::to_string(n) + " rays/vertex, process wall time");
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}

// bake_and_encode_ao on a fresh copy of the mesh per iteration, beside bake_ao alone on the same
// mesh and rays (best of 2) timed in the same run: ratio = API / bake, i.e. what the fit check,
// quantization, embed and read-back add to the bake. encode_ms: the part after the bake.
void BM_BakeAndEncodeAo(benchmark::State& state, const char* name) {
  Fixture* f = fixture(name);
  if (!f) {
    state.SkipWithError("shared mesh not found (MESHBITS_SHARED_DIR/meshes)");
    return;
  }
  EncodeAoOptions o;
  o.bake.rays = static_cast<uint32_t>(state.range(0));
  double bake = INFINITY;
  for (int k = 0; k < 2; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(bake_ao(f->mesh, o.bake).ok());
    bake = std::min(bake, seconds_since(t0));
  }
  double wall = 0, encode_ms = 0;
  for (auto _ : state) {
    state.PauseTiming();
    Mesh copy = f->mesh;
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    Result<EncodeAoReport> rep =
        bake_and_encode_ao({copy.positions, copy.triangles, copy.instances}, o);
    wall += seconds_since(t0);
    if (!rep) {
      state.SkipWithError(rep.error().message.c_str());
      return;
    }
    encode_ms += rep->embed_ms;
  }
  const double n = static_cast<double>(std::max<int64_t>(state.iterations(), 1));
  state.counters["bake_only_ms"] = 1e3 * bake;
  state.counters["encode_ms"] = encode_ms / n;
  state.counters["ratio"] = wall / n / bake;
  state.SetLabel(std::string(name) + ", " + std::to_string(o.bake.rays) + " rays/vertex");
}

// decode_ao (locate the container, group the vertices, expand the per-group values) on the
// encoded positions, beside a memcpy of the same positions measured in the same run (best of 5):
// ratio = decode / memcpy. Mvertices/s is the runtime throughput a game sees.
void BM_DecodeAo(benchmark::State& state, const char* name) {
  Fixture* f = fixture(name);
  if (!f) {
    state.SkipWithError("shared mesh not found (MESHBITS_SHARED_DIR/meshes)");
    return;
  }
  Mesh encoded = f->mesh;
  EncodeAoOptions o;
  o.bake.rays = kAoRaysFast;
  if (Result<EncodeAoReport> rep =
          bake_and_encode_ao({encoded.positions, encoded.triangles, encoded.instances}, o);
      !rep) {
    state.SkipWithError(rep.error().message.c_str());
    return;
  }
  std::vector<float> dst(encoded.positions.size());
  double copy = INFINITY;
  for (int k = 0; k < 5; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    std::memcpy(dst.data(), encoded.positions.data(), dst.size() * sizeof(float));
    benchmark::DoNotOptimize(dst.data());
    copy = std::min(copy, seconds_since(t0));
  }
  double wall = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    Result<std::vector<float>> ao = decode_ao(encoded.positions);
    wall += seconds_since(t0);
    if (!ao) {
      state.SkipWithError(ao.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(ao->data());
  }
  const double n = static_cast<double>(std::max<int64_t>(state.iterations(), 1));
  state.counters["Mvertices/s"] =
      benchmark::Counter(static_cast<double>(encoded.vertex_count()) * 1e-6,
                         benchmark::Counter::kIsIterationInvariantRate);
  state.counters["memcpy_ms"] = 1e3 * copy;
  state.counters["ratio"] = wall / n / copy;
  state.SetLabel(std::string(name) + ", " + std::to_string(encoded.vertex_count()) + " vertices");
}

// decode_ao() of a mesh that already carries an AO record, read from the OBJ file named by the
// environment variable MESHBITS_BENCH_AO_OBJ (skips when unset): web/bench/wasm_vs_native.mjs
// writes a 1M-vertex one and times the WebAssembly module (locate + AO) on the same file, to print
// the WASM / native ratio. Single-threaded like the WebAssembly build; min_ms is the fastest run.
void BM_DecodeAoFile(benchmark::State& state) {
  const char* path = std::getenv("MESHBITS_BENCH_AO_OBJ");
  static Mesh mesh;
  static std::string loaded;
  if (!path || !*path) {
    state.SkipWithError("MESHBITS_BENCH_AO_OBJ is not set (web/bench/wasm_vs_native.mjs sets it)");
    return;
  }
  std::string why;
  if (loaded != path) {
    if (!meshbits::testing::read_simple_obj(path, mesh, &why)) {
      state.SkipWithError(why.c_str());
      return;
    }
    loaded = path;
  }
  double best = INFINITY;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    Result<std::vector<float>> ao = decode_ao(mesh.positions);
    best = std::min(best, seconds_since(t0));
    if (!ao) {
      state.SkipWithError(ao.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(ao->data());
  }
  state.counters["min_ms"] = 1e3 * best;
  state.counters["vertices"] = static_cast<double>(mesh.vertex_count());
}

BENCHMARK_CAPTURE(BM_BakeAndEncodeAo, Bunny, "stanford-bunny.obj")
    ->Arg(64)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_BakeAndEncodeAo, Armadillo, "armadillo.obj")
    ->Arg(64)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_DecodeAo, Bunny, "stanford-bunny.obj")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_DecodeAo, Armadillo, "armadillo.obj")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_DecodeAoFile)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_EncodeAoCommand, Bunny, "stanford-bunny.obj")
    ->Arg(64)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_EncodeAoCommand, Armadillo, "armadillo.obj")
    ->Arg(64)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Bake, Bunny, "stanford-bunny.obj")
    ->Arg(64)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Bake, Armadillo, "armadillo.obj")
    ->Arg(64)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_BareLoop, Bunny, "stanford-bunny.obj")
    ->Arg(64)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_BareLoop, Armadillo, "armadillo.obj")
    ->Arg(64)
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_BareLoopSingleRays, Bunny, "stanford-bunny.obj")
    ->Arg(256)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Build, Bunny, "stanford-bunny.obj")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Build, Armadillo, "armadillo.obj")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
