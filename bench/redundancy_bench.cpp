// The cost of the redundant layout's fallback in locating (docs/format.md section 12). A mesh of
// 1M vertices WITHOUT payload is the worst case: every plain candidate fails, then every redundant
// one. BM_LocateNoPayload times, in CPU seconds per call, read_payload(Reservoir(p)) as it is now
// (with_s), the same with the fallback off (plain_s: what locating cost before) and the fallback
// alone (fallback_s); x_plain = with_s / plain_s, measured in the same run (target < 2). Also the
// cost of reading and writing a redundant payload of 1 KiB on the same meshes.
// Meshes: 0 = a 1024 x 1024 height-field grid (large blocks of equal x), 1 = uniform random.
#include <benchmark/benchmark.h>

#include <ctime>
#include <vector>

#include "meshbits/core/records.hpp"

namespace {

using namespace meshbits;

std::vector<float> mesh(int kind) {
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
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Each iteration runs both, alternately, so that a loaded machine slows both alike; the counters
// are CPU seconds per call (plain_s: fallback off, with_s: as read_payload() runs, fallback_s:
// read_redundant() alone on the same reservoir) and x_plain = with_s / plain_s.
void BM_LocateNoPayload(benchmark::State& state) {
  const std::vector<float> p = mesh(static_cast<int>(state.range(0)));
  double plain = 0, with = 0, fallback = 0;
  for (auto _ : state) {
    double t0 = cpu_seconds();
    Result<LocatedPayload> a = read_payload(Reservoir(p), false);
    double t1 = cpu_seconds();
    Result<LocatedPayload> b = read_payload(Reservoir(p));
    double t2 = cpu_seconds();
    const Reservoir res(p);
    double t3 = cpu_seconds();
    Result<RedundantPayload> c = read_redundant(res);
    double t4 = cpu_seconds();
    if (a.status() != Status::kNoPayload || b.status() != Status::kNoPayload ||
        c.status() != Status::kNoPayload) {
      state.SkipWithError("found a payload");
    }
    plain += t1 - t0;
    with += t2 - t1;
    fallback += t4 - t3;
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["plain_s"] = plain / n;
  state.counters["with_s"] = with / n;
  state.counters["fallback_s"] = fallback / n;
  state.counters["x_plain"] = with / plain;
}

// Reading a redundant payload of 1 KiB (one full layout, the votes and the decoding).
void BM_LocateRedundant(benchmark::State& state) {
  std::vector<float> p = mesh(static_cast<int>(state.range(0)));
  EmbedOptions o;
  o.redundancy = kDefaultRedundancy;
  if (!embed(p, {make_blob_record("k", std::vector<uint8_t>(1024, 5))}, o).ok()) {
    state.SkipWithError("embed failed");
    return;
  }
  for (auto _ : state) {
    Result<LocatedPayload> r = locate(p);
    if (!r.ok()) state.SkipWithError("not found");
    benchmark::DoNotOptimize(r);
  }
}

void BM_EmbedRedundant(benchmark::State& state) {
  const std::vector<float> p0 = mesh(static_cast<int>(state.range(0)));
  EmbedOptions o;
  o.redundancy = kDefaultRedundancy;
  for (auto _ : state) {
    std::vector<float> p = p0;
    if (!embed(p, {make_blob_record("k", std::vector<uint8_t>(1024, 5))}, o).ok()) {
      state.SkipWithError("embed failed");
    }
    benchmark::DoNotOptimize(p);
  }
}

}  // namespace

BENCHMARK(BM_LocateNoPayload)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(8);
BENCHMARK(BM_LocateRedundant)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EmbedRedundant)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
