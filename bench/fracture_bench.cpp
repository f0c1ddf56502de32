// Fracture rebuild time versus bare CGAL corefinement of the same cut, measured in the same run.
//
// Meshes: a generated UV sphere with 172,800 triangles and Spot (../shared/meshes/spot.obj,
// 5,856 triangles; skipped when absent). Cuts: a flat plane (64x64 cells over the mesh box), a
// 64x64 displaced plane, a capped cylinder through the mesh (64 segments, ~12k triangles), and a
// 6-cutter recipe (4 planes, 2 displaced; the cylinder; a marching-cubes blob).
// Counters: raw_ms = best of 3 bare corefinements (raw_corefine_for_benchmark: CGAL meshes built
// from the same solids, intersection + difference in one call, no flags, no output conversion);
// ms = mean rebuild time, best_ms = best; x_raw = best_ms / raw_ms. Rebuild = fracture() with the input already
// validated (check_input = false, as when the mesh was checked when the recipe was encoded) and
// the cutters checked for closedness (they come from the builders, intersection-free by
// construction: cutters_from_builders = true), fragments rounded to float32, snapped and tested
// for self-intersection (the 4th argument = 0 turns snapping and the test off, to show their cost).
// BM_RecipeRebuild: recipe planes on the sphere with and without grid refinement; BM_DecodeAndRebuild:
// an example recipe end to end through decode_fracture() (payload, record, frame, mesh check, cutters,
// fracture, conversion), the use-case API `meshbits fracture` calls.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>

#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/cutter.hpp"
#include "meshbits/fracture/encode_fracture.hpp"
#include "meshbits/fracture/fracture_recipe.hpp"
#include "meshbits/fracture/fragments.hpp"
#include "raw_corefine.hpp"  // src/fracture/copyleft: the private baseline
#include "testing/generate/lathe.hpp"
#include "testing/simple_obj.hpp"

namespace {

using namespace meshbits;

const BooleanEngine& cgal = cgal_boolean_engine();

const SolidMesh* mesh_named(int which) {
  static const SolidMesh sphere = solid_from_mesh(generate::sphere(480, 181));
  static const SolidMesh spot = [] {
    Mesh m;
    const std::string path = std::string(MESHBITS_SHARED_DIR) + "/meshes/spot.obj";
    if (!std::filesystem::exists(path) || !testing::read_simple_obj(path, m)) return SolidMesh{};
    return solid_from_mesh(m);
  }();
  const SolidMesh* m = which == 0 ? &sphere : &spot;
  return m->triangle_count() ? m : nullptr;
}

// A plane quad covering the box with 10% margin, through `point`, normal ~ `normal`.
SolidMesh plane(const Box3& box, Vec3d point, Vec3d n, uint32_t quality, double amplitude,
                CutterCrop* crop = nullptr) {
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (double& c : n) c /= len;
  const Vec3d helper = std::fabs(n[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
  Vec3d u{n[1] * helper[2] - n[2] * helper[1], n[2] * helper[0] - n[0] * helper[2], n[0] * helper[1] - n[1] * helper[0]};
  const double ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (double& c : u) c /= ul;
  const Vec3d v{n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]};
  const double h = 0.55 * box.diagonal();
  PlaneCutterParams p;
  const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
  for (int k = 0; k < 4; ++k)
    for (int a = 0; a < 3; ++a) p.corners[k][a] = point[a] + h * (su[k] * u[a] + sv[k] * v[a]);
  p.quality = quality;
  if (amplitude != 0)
    p.displacement = [amplitude](double s, double t) { return amplitude * std::sin(7 * s + 1) * std::cos(5 * t); };
  return *make_plane_cutter(p, box, crop);
}

SolidMesh cylinder(const Box3& box, double radius_fraction, CutterCrop* crop = nullptr) {
  const Vec3d c = box.center();
  const double d = box.diagonal();
  CylinderCutterParams p;
  p.center0 = {c[0] + 0.03 * d, box.min[1] - 0.05 * d, c[2] + 0.02 * d};
  p.center1 = {c[0] + 0.02 * d, box.max[1] + 0.05 * d, c[2] + 0.03 * d};
  p.radius0 = p.radius1 = radius_fraction * d;
  p.segments = 64;
  return *make_cylinder_cutter(p, crop);
}

// `crops` (optional) receives one CutterCrop per cutter.
std::vector<SolidMesh> cutters_for(const SolidMesh& mesh, int cut, std::vector<CutterCrop>* crops = nullptr) {
  const Box3 box = bounds(mesh);
  const Vec3d c = box.center();
  const double d = box.diagonal();
  switch (cut) {
    case 0: return {plane(box, {c[0], c[1] + 0.02 * d, c[2]}, {0.1, 1, 0.05}, 64, 0)};
    case 1: return {plane(box, {c[0], c[1] + 0.02 * d, c[2]}, {0.1, 1, 0.05}, 64, 0.02 * d)};
    case 2: return {cylinder(box, 0.087)};
    default: {
      std::vector<CutterCrop> k(6);
      std::vector<SolidMesh> r = {plane(box, {c[0], c[1] + 0.03 * d, c[2]}, {0.1, 1, 0.05}, 64, 0.01 * d, &k[0]),
                                  plane(box, {c[0] + 0.04 * d, c[1], c[2]}, {1, -0.1, 0.2}, 64, 0, &k[1]),
                                  plane(box, {c[0], c[1], c[2] - 0.09 * d}, {0.1, 0.2, 1}, 64, 0, &k[2]),
                                  plane(box, {c[0] - 0.12 * d, c[1], c[2]}, {1, 0.3, -0.1}, 64, 0.008 * d, &k[3]),
                                  cylinder(box, 0.06, &k[4])};
      VolumeCutterParams v;
      v.field = [](double x, double y, double z) {
        return 0.7 - std::sqrt(x * x + y * y + z * z) + 0.08 * std::sin(5 * x) * std::cos(4 * y + z);
      };
      v.quality = 24;
      v.position = {c[0] - 0.2 * d, c[1] - 0.15 * d, c[2] + 0.15 * d};
      v.scale = 0.15 * d;
      r.push_back(*make_volume_cutter(v, &k[5]));
      if (crops) *crops = std::move(k);
      return r;
    }
  }
}

const char* kCutNames[] = {"flat_plane", "displaced_plane_64", "cylinder", "recipe_6_cutters"};

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Bare CGAL for the same cuts; for the recipe: the sum over the sequence of cuts fracture() makes
// is not a single corefinement, so the recipe's baseline is the first cut only (reported as such).
double raw_ms(const SolidMesh& mesh, const std::vector<SolidMesh>& cutters) {
  double best = 1e300;
  for (int rep = 0; rep < 3; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(raw_corefine_for_benchmark(mesh, cutters[0]));
    best = std::min(best, ms_since(t0));
  }
  return best;
}

void BM_Rebuild(benchmark::State& state) {
  const SolidMesh* mesh = mesh_named(static_cast<int>(state.range(0)));
  if (!mesh) {
    state.SkipWithError("spot.obj not found under MESHBITS_SHARED_DIR");
    return;
  }
  const int cut = static_cast<int>(state.range(1));
  std::vector<CutterCrop> crops;
  const auto cutters = cutters_for(*mesh, cut, &crops);
  const bool cropped = state.range(4) != 0;  // the 6-cutter recipe's cutters cropped per piece
  FractureOptions options;
  if (cropped) options.crops = crops;
  options.check_input = false;
  options.cutters_from_builders = true;
  options.threads = static_cast<uint32_t>(state.range(2));
  const bool safe = state.range(3) != 0;  // 0: no snapping, no self-intersection test and repair
  if (!safe) {
    options.snap_length = -1;
    options.repair_self_intersections = false;
  }
  const double raw = raw_ms(*mesh, cutters);
  double total = 0, best = 1e300;
  size_t fragments = 0, cutter_triangles = 0;
  for (const SolidMesh& c : cutters) cutter_triangles += c.triangle_count();
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = fracture(*mesh, cutters, cgal, options);
    const double ms_one = ms_since(t0);
    total += ms_one;
    best = std::min(best, ms_one);
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    fragments = r->size();
    benchmark::DoNotOptimize(r);
  }
  const double ms = total / static_cast<double>(state.iterations());
  state.counters["raw_ms"] = raw;
  state.counters["ms"] = ms;
  state.counters["best_ms"] = best;
  state.counters["x_raw"] = best / raw;  // best against best: both see the same machine load
  state.counters["fragments"] = static_cast<double>(fragments);
  state.counters["cutter_tris"] = static_cast<double>(cutter_triangles);
  state.SetLabel(std::string(state.range(0) == 0 ? "sphere172k/" : "spot/") + kCutNames[cut] +
                 (state.range(2) == 1 ? "/1thread" : "/all_threads") + (safe ? "" : "/no_snap_no_repair") +
                 (cut == 3 ? std::string(cropped ? "/cropped" : "/uncropped") + " (raw = first cut only)" : ""));
}

// The parts of a rebuild, for the sphere and the flat plane: cgal.split() alone and the checks.
void BM_SplitOnly(benchmark::State& state) {
  const SolidMesh* mesh = mesh_named(static_cast<int>(state.range(0)));
  if (!mesh) {
    state.SkipWithError("spot.obj not found");
    return;
  }
  const auto cutters = cutters_for(*mesh, static_cast<int>(state.range(1)));
  for (auto _ : state) benchmark::DoNotOptimize(cgal.split(*mesh, cutters[0]));
  state.SetLabel(std::string(state.range(0) == 0 ? "sphere172k/" : "spot/") + kCutNames[state.range(1)]);
}

void BM_CheckSolid(benchmark::State& state) {
  const SolidMesh* mesh = mesh_named(static_cast<int>(state.range(0)));
  if (!mesh) {
    state.SkipWithError("spot.obj not found");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(check_solid(*mesh, cgal));
  state.SetLabel(state.range(0) == 0 ? "sphere172k (input check)" : "spot (input check)");
}

// Recipe cutters on the sphere (make_recipe_cutters: the plane grid refined to cells of 8 mean mesh
// edges, or not): a flat and a displaced plane of quality 4 (cells ~60 mesh edges) and 64 (~4)
// over the mesh box, what `meshbits fracture` builds. raw_ms = bare CGAL on the same (refined or not) cutter.
void BM_RecipeRebuild(benchmark::State& state) {
  const SolidMesh* mesh = mesh_named(0);
  const bool displaced = state.range(0) != 0, refine = state.range(1) != 0;
  const auto quality = static_cast<uint32_t>(state.range(2));
  const Box3 box = bounds(*mesh);
  Recipe r;
  if (displaced) {
    NoiseGraph g;
    NoiseNode perlin, scale, fbm;
    perlin.op = NoiseOp::kPerlin;
    perlin.seed = 7;
    scale.op = NoiseOp::kScale;
    scale.a = 0;
    scale.p = {3, 3, 3, 0};
    fbm.op = NoiseOp::kFbm;
    fbm.a = 1;
    fbm.octaves = 4;
    fbm.p = {2, 0.5f, 0, 0};
    g.nodes = {perlin, scale, fbm};
    r.noises.push_back(g);
  }
  PlaneCutter p;
  const float h = static_cast<float>(0.55 * box.diagonal()), y = static_cast<float>(box.center()[1] + 0.02 * box.diagonal());
  p.corners = {Vec3f{-h, y - 0.1f * h, -h}, Vec3f{h, y, -h}, Vec3f{h, y + 0.1f * h, h}, Vec3f{-h, y, h}};
  p.quality = quality;
  if (displaced) {
    p.noise = 0;
    p.strength = static_cast<float>(0.02 * box.diagonal());
  }
  r.planes.push_back(p);
  RecipeCutterOptions co;
  co.engine = &cgal;
  if (!refine) co.tessellation.plane_cell = 1e30;
  auto cutters = make_recipe_cutters(r, *mesh, co);
  if (!cutters) {
    state.SkipWithError(cutters.error().message.c_str());
    return;
  }
  const double raw = raw_ms(*mesh, cutters->solids);
  FractureOptions o;
  o.check_input = false;
  double best = 1e300;
  size_t fragments = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto f = fracture_with_recipe_cutters(*mesh, *cutters, cgal, o);
    best = std::min(best, ms_since(t0));
    if (!f) {
      state.SkipWithError(f.error().message.c_str());
      return;
    }
    fragments = f->size();
  }
  state.counters["raw_ms"] = raw;
  state.counters["best_ms"] = best;
  state.counters["x_raw"] = best / raw;
  state.counters["cells"] = cutters->cells[0];
  state.counters["cutter_tris"] = static_cast<double>(cutters->triangle_count());
  state.counters["fragments"] = static_cast<double>(fragments);
  state.SetLabel(std::string("sphere172k/recipe_") + (displaced ? "displaced" : "flat") + "_plane_" +
                 std::to_string(quality) + "/" +
                 (refine ? "refined" : "unrefined"));
}

// End to end, as `meshbits fracture` does it minus file I/O: an example recipe encoded into its
// data/ mesh (encode_fracture); each iteration is one decode_fracture(): locate the payload, decode
// the record in the mesh's frame, check the mesh (check_solid), build the cutters, fracture and
// convert the fragments. raw_ms: bare CGAL corefinement of the mesh with the first of the cutters
// decode_cutters() rebuilds from the same mesh. The *_ms counters: the phases of the best run.
void BM_DecodeAndRebuild(benchmark::State& state) {
  static const char* kExamples[] = {"sphere_cylinder", "vase_three_pieces", "bulb_8_fragments", "rock_volume",
                                    "bulb_2_fragments", "bulb_4_fragments", "cube_crack_cellular", "cube_crack_flat",
                                    "cube_crack_noise", "log_split", "sphere_plane", "sphere_plane_noise"};
  const std::string name = kExamples[state.range(0)];
  const auto threads = static_cast<uint32_t>(state.range(1));
  const bool cropped = state.range(2) != 0;
  const std::string dir = MESHBITS_DATA_DIR;
  auto recipe = read_recipe_json(dir + "/recipes/" + name + ".json");
  Mesh mesh;
  if (!recipe || !testing::read_simple_obj(dir + "/recipes/" + recipe->mesh, mesh)) {
    state.SkipWithError("cannot read the example");
    return;
  }
  if (!encode_fracture({mesh.positions, mesh.triangles}, *recipe, cgal)) {
    state.SkipWithError("cannot encode the example");
    return;
  }
  RecipeCutterOptions co;
  co.engine = &cgal;
  auto cutters = decode_cutters(mesh.positions, mesh.triangles, {}, co);
  if (!cutters) {
    state.SkipWithError(cutters.error().message.c_str());
    return;
  }
  const double raw = raw_ms(solid_from_mesh(mesh), cutters->solids);
  const std::vector<CutterCrop> none(cutters->solids.size());  // empty: each cutter used whole
  DecodeFractureOptions options;
  options.fracture.threads = threads;
  if (!cropped) options.fracture.crops = none;
  double best = 1e300;
  FractureTimings phases;
  size_t fragments = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto d = decode_fracture(mesh.positions, mesh.triangles, cgal, options);
    const double ms_one = ms_since(t0);
    if (!d) {
      state.SkipWithError(d.error().message.c_str());
      return;
    }
    if (ms_one < best) {
      best = ms_one;
      phases = d->ms;
    }
    fragments = d->fragments.size();
    benchmark::DoNotOptimize(d);
  }
  state.counters["raw_ms"] = raw;
  state.counters["best_ms"] = best;
  state.counters["x_raw"] = best / raw;
  state.counters["fragments"] = static_cast<double>(fragments);
  state.counters["decode_ms"] = phases.decode;
  state.counters["check_ms"] = phases.check_mesh;
  state.counters["cutters_ms"] = phases.cutters;
  state.counters["fracture_ms"] = phases.fracture;
  state.counters["convert_ms"] = phases.convert;
  state.SetLabel(name + "/" + std::to_string(threads) + "thread" + (cropped ? "" : "/uncropped") +
                 " (decode_fracture: decode + check + cutters + fracture + convert; raw = first cut only)");
}

BENCHMARK(BM_RecipeRebuild)->ArgsProduct({{0, 1}, {0, 1}, {4, 64}})->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
// Every example recipe on 1 and 2 threads with cropped cutters (the default), and the four
// recipes of the table with FractureOptions::crops off (the volume is still built over
// the mesh box only, the closedness re-check still skipped), all in the same run.
BENCHMARK(BM_DecodeAndRebuild)
    ->ArgsProduct({benchmark::CreateDenseRange(0, 11, 1), {1, 2}, {1}})
    ->ArgsProduct({{0, 1, 2, 3}, {2}, {0}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);
BENCHMARK(BM_Rebuild)
    ->ArgsProduct({{0, 1}, {0, 1, 2}, {1, 0}, {1, 0}, {0}})
    ->ArgsProduct({{0, 1}, {3}, {1, 2}, {1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);
BENCHMARK(BM_SplitOnly)->ArgsProduct({{0, 1}, {0, 1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CheckSolid)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
