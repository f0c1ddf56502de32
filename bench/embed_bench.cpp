// End-to-end embed (load a GLB, embed a small text record, save atomically) on a generated
// 1M-vertex GLB (37 MB: 12 MB of positions, 24 MB of u32 indices), beside copies of the same file
// measured in the same run. Target (foundation issue): embed <= 3 x a plain copy.
//
// Baselines (none uses meshbits code, so library changes cannot move them):
//   copy_ms        fread the whole file into a std::vector, fwrite it to a new file (what a
//                  program that "loads and writes back" a file does at least);
//   copy_fsync_ms  the same plus fsync of the output (what an atomic save must also do to be
//                  durable: meshbits fsyncs every output before the rename);
//   copy_file_ms   std::filesystem::copy_file (in-kernel copy, no user-space buffer at all).
// Counters of BM_EmbedEndToEnd: x_copy = embed / copy_ms, x_copy_fsync = embed / copy_fsync_ms,
// x_copy_file = embed / copy_file_ms, and the mean time per phase (load_ms, embed_ms, save_ms).
// BM_Load/triangles:0 and BM_EmbedEndToEnd/triangles:0: LoadOptions{.triangles = false} (what
// embed/extract need). BM_Save*: save alone, of unchanged and of changed positions.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>

#include "baseline.hpp"
#include "meshbits/core/records.hpp"
#include "meshbits/io/mesh_file.hpp"

namespace {

namespace fs = std::filesystem;
using namespace meshbits;
using Clock = std::chrono::steady_clock;

// A 1024 x 1024 vertex height-field grid (1M vertices, 2M triangles) as a GLB in the temp dir.
const fs::path& big_glb() {
  static const fs::path path = [] {
    const fs::path p = fs::temp_directory_path() / "meshbits-bench-1M.glb";
    const int n = 1024;
    FragmentMesh m;
    m.name = "grid";
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const float x = -1.0f + 2.0f * static_cast<float>(i) / (n - 1);
        const float z = -1.0f + 2.0f * static_cast<float>(j) / (n - 1);
        m.positions.insert(m.positions.end(), {x, 0.25f * x * z, z});
      }
    }
    for (uint32_t i = 0; i + 1 < n; ++i) {
      for (uint32_t j = 0; j + 1 < n; ++j) {
        const uint32_t a = i * n + j, b = a + 1, c = a + n, d = c + 1;
        m.triangles.insert(m.triangles.end(), {a, c, b, b, c, d});
      }
    }
    m.interior.assign(m.triangles.size() / 3, 0);
    if (!write_fragments_glb(p, {m}).ok()) std::fprintf(stderr, "cannot write %s\n", p.c_str());
    return p;
  }();
  return path;
}

fs::path tmp(const char* name) { return fs::temp_directory_path() / name; }

// The plain copy: whole file into a std::vector, then out (optionally fsync'd).
void plain_copy(const fs::path& in, const fs::path& out, bool sync) {
  std::FILE* f = std::fopen(in.c_str(), "rb");
  std::vector<uint8_t> bytes(fs::file_size(in));
  const size_t got = std::fread(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  std::FILE* o = std::fopen(out.c_str(), "wb");
  std::fwrite(bytes.data(), 1, got, o);
  std::fflush(o);
  if (sync) ::fsync(::fileno(o));
  std::fclose(o);
}

struct Baselines {
  double copy, copy_fsync, copy_file;
};
const Baselines& baselines() {
  static const Baselines b = [] {
    const fs::path in = big_glb(), out = tmp("meshbits-bench-copy.glb");
    Baselines r;
    r.copy = bench::best_seconds([&] { plain_copy(in, out, false); }, 5);
    r.copy_fsync = bench::best_seconds([&] { plain_copy(in, out, true); }, 5);
    r.copy_file = bench::best_seconds(
        [&] { fs::copy_file(in, out, fs::copy_options::overwrite_existing); }, 5);
    return r;
  }();
  return b;
}

void add_baselines(benchmark::State& state) {
  const Baselines& b = baselines();
  state.counters["copy_ms"] = b.copy * 1e3;
  state.counters["copy_fsync_ms"] = b.copy_fsync * 1e3;
  state.counters["copy_file_ms"] = b.copy_file * 1e3;
}

// Mean seconds per iteration divided by each baseline.
void add_ratios(benchmark::State& state, double seconds_per_iteration) {
  const Baselines& b = baselines();
  state.counters["x_copy"] = seconds_per_iteration / b.copy;
  state.counters["x_copy_fsync"] = seconds_per_iteration / b.copy_fsync;
  state.counters["x_copy_file"] = seconds_per_iteration / b.copy_file;
}

void BM_PlainCopy(benchmark::State& state) {
  big_glb();  // generated once, outside the timing
  for (auto _ : state) plain_copy(big_glb(), tmp("meshbits-bench-copy.glb"), false);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * fs::file_size(big_glb())));
}

void BM_PlainCopyFsync(benchmark::State& state) {
  for (auto _ : state) plain_copy(big_glb(), tmp("meshbits-bench-copy.glb"), true);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * fs::file_size(big_glb())));
}

void BM_EmbedEndToEnd(benchmark::State& state) {
  const fs::path out = tmp("meshbits-bench-embed.glb");
  add_baselines(state);
  double load = 0, embedding = 0, save = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    Result<MeshFile> f =
        MeshFile::load(big_glb(), MeshFile::LoadOptions{.triangles = state.range(0) != 0});
    const auto t1 = Clock::now();
    Result<WriteReport> r = embed(f->positions(), {make_text_record("note", "hello")});
    const auto t2 = Clock::now();
    Result<void> s = f->save(out);
    const auto t3 = Clock::now();
    if (!r.ok() || !s.ok()) state.SkipWithError("embed failed");
    load += std::chrono::duration<double>(t1 - t0).count();
    embedding += std::chrono::duration<double>(t2 - t1).count();
    save += std::chrono::duration<double>(t3 - t2).count();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["load_ms"] = load / n * 1e3;
  state.counters["embed_ms"] = embedding / n * 1e3;
  state.counters["save_ms"] = save / n * 1e3;
  add_ratios(state, (load + embedding + save) / n);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * fs::file_size(big_glb())));
}

void BM_Load(benchmark::State& state) {
  for (auto _ : state) {
    Result<MeshFile> f =
        MeshFile::load(big_glb(), MeshFile::LoadOptions{.triangles = state.range(0) != 0});
    if (!f.ok()) state.SkipWithError("load failed");
  }
}

// Save alone (0: positions unchanged, 1: every position changed in its lowest bit).
void BM_Save(benchmark::State& state) {
  Result<MeshFile> f = MeshFile::load(big_glb(), MeshFile::LoadOptions{.triangles = false});
  if (state.range(0) != 0)
    for (float& x : f->positions()) x = std::nextafter(x, 1e30f);
  for (auto _ : state)
    if (!f->save(tmp("meshbits-bench-save.glb")).ok()) state.SkipWithError("save failed");
}

void BM_ExtractEndToEnd(benchmark::State& state) {
  const fs::path enc = tmp("meshbits-bench-embed.glb");
  for (auto _ : state) {
    Result<MeshFile> f = MeshFile::load(enc, MeshFile::LoadOptions{.triangles = false});
    Result<Record> r = extract_record(f->positions(), "note");
    if (!r.ok()) state.SkipWithError("extract failed (run BM_EmbedEndToEnd first)");
  }
}

// locate() on 1M vertices in memory. No payload is the worst case: every candidate of every axis
// permutation fails (docs/format.md section 6). Meshes: 0 = the 1024 x 1024 grid of big_glb()
// (1024 distinct values per axis: large blocks of equal x), 1 = uniform random in [-1, 1]^3.
// Counter x_identity: the time of locate() / the time of the identity-only search
// (read_payload(Reservoir(p)), what locate() cost before it tried axis permutations), measured in
// the same run.
std::vector<float> locate_mesh(int kind) {
  std::vector<float> p;
  p.reserve(3u << 20);
  if (kind == 0) {
    for (int i = 0; i < 1024; ++i) {
      for (int j = 0; j < 1024; ++j) {
        const float x = -1.0f + 2.0f * static_cast<float>(i) / 1023;
        const float z = -1.0f + 2.0f * static_cast<float>(j) / 1023;
        p.insert(p.end(), {x, 0.25f * x * z, z});
      }
    }
  } else {
    uint64_t s = 12345;
    for (size_t i = 0; i < (3u << 20); ++i) {
      s = s * 6364136223846793005u + 1442695040888963407u;
      p.push_back(static_cast<float>(static_cast<double>(s >> 40) / double(1 << 23) - 1.0));
    }
  }
  return p;
}

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// CPU time (this benchmark is single-threaded; CPU time is what a loaded machine distorts least).
void BM_LocateNoPayload(benchmark::State& state) {
  const std::vector<float> p = locate_mesh(static_cast<int>(state.range(0)));
  double identity = 1e30;
  for (int rep = 0; rep < 4; ++rep) {
    const double t0 = cpu_seconds();
    benchmark::DoNotOptimize(read_payload(Reservoir(p)).ok());
    if (rep > 0) identity = std::min(identity, cpu_seconds() - t0);
  }
  double ours = 0;
  for (auto _ : state) {
    const double t0 = cpu_seconds();
    Result<LocatedPayload> r = locate(p);
    ours += cpu_seconds() - t0;
    if (r.status() != Status::kNoPayload) state.SkipWithError("found a payload");
  }
  state.counters["identity_ms"] = identity * 1e3;
  state.counters["x_identity"] = ours / static_cast<double>(state.iterations()) / identity;
}

BENCHMARK(BM_PlainCopy)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlainCopyFsync)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Load)
    ->ArgName("triangles")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Save)
    ->ArgName("changed")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_EmbedEndToEnd)
    ->ArgName("triangles")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ExtractEndToEnd)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LocateNoPayload)->ArgName("random")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
