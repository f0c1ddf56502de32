// bench_fragment_attributes: the cost of carrying the input surface's attributes onto the
// fragments (fragment_attributes.hpp) against the booleans, measured in the same run.
//
// BM_DecodeWithAttributes/<example>: decode_fracture() of an example recipe (data/recipes) on its
// mesh, the fragments with NORMAL, TANGENT, TEXCOORD_0 and a material per triangle, against the
// same decode without attributes (the baseline, alternated in the same loop). Counters: best
// milliseconds of each, of the attribute step (FractureTimings::attributes) and of the booleans
// (FractureTimings::fracture), attributes_x_fracture = attribute step / booleans, and
// x_plain = decode with attributes / decode without. Example 4 is spot (../shared) cut by a plane
// and a cylinder, skipped without ../shared.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/encode_fracture.hpp"
#include "meshbits/fracture/fragment_attributes.hpp"
#include "testing/simple_obj.hpp"

namespace {

using namespace meshbits;

// NORMAL (smooth: area-weighted over the triangles around each position), TANGENT (NORMAL x a
// world axis, w = 1), TEXCOORD_0 (x, z) per corner and material = triangle % 4: the channels of a
// typical textured asset, seams only where the input has split positions (none here).
SurfaceAttributes synthetic_attributes(const Mesh& m) {
  SurfaceAttributes a;
  AttributeChannel n{"NORMAL", 3, {}}, t{"TANGENT", 4, {}}, uv{"TEXCOORD_0", 2, {}};
  const size_t nt = m.triangles.size() / 3;
  std::map<std::array<float, 3>, std::array<double, 3>> normal_at;
  auto key = [&](uint32_t v) {
    return std::array<float, 3>{m.positions[3 * size_t{v}], m.positions[3 * size_t{v} + 1],
                                m.positions[3 * size_t{v} + 2]};
  };
  for (size_t f = 0; f < nt; ++f) {
    std::array<float, 3> p[3];
    for (int k = 0; k < 3; ++k) p[k] = key(m.triangles[3 * f + k]);
    const double e1[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const double e2[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const double c[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                         e1[0] * e2[1] - e1[1] * e2[0]};
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) normal_at[p[k]][i] += c[i];
  }
  for (size_t f = 0; f < nt; ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::array<float, 3> p = key(m.triangles[3 * f + k]);
      const std::array<double, 3>& s = normal_at[p];
      const double l = std::max(std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]), 1e-30);
      const double q[3] = {s[0] / l, s[1] / l, s[2] / l};
      // tangent = q x (0, 1, 0) or q x (1, 0, 0) near the poles
      double tg[3] = {-q[2], 0, q[0]};
      if (std::fabs(q[1]) > 0.9) tg[0] = 0, tg[1] = q[2], tg[2] = -q[1];
      const double lt = std::max(std::sqrt(tg[0] * tg[0] + tg[1] * tg[1] + tg[2] * tg[2]), 1e-30);
      n.values.insert(n.values.end(), {float(q[0]), float(q[1]), float(q[2])});
      t.values.insert(t.values.end(),
                      {float(tg[0] / lt), float(tg[1] / lt), float(tg[2] / lt), 1.0f});
      uv.values.insert(uv.values.end(), {p[0], p[2]});
    }
    a.materials.push_back(static_cast<int32_t>(f % 4));
  }
  a.channels = {n, t, uv};
  return a;
}

bool load_example(int which, Mesh& mesh, Recipe& recipe) {
  static const char* kExamples[] = {"sphere_cylinder", "vase_three_pieces", "bulb_8_fragments",
                                    "rock_volume"};
  const std::string dir = MESHBITS_DATA_DIR;
  if (which < 4) {
    auto r = read_recipe_json(dir + "/recipes/" + kExamples[which] + ".json");
    if (!r || !testing::read_simple_obj(dir + "/recipes/" + r->mesh, mesh)) return false;
    recipe = std::move(*r);
    return true;
  }
  const std::string spot = std::string(MESHBITS_SHARED_DIR) + "/meshes/spot.obj";
  if (!std::filesystem::exists(spot) || !testing::read_simple_obj(spot, mesh)) return false;
  PlaneCutter p;
  p.corners = {Vec3f{-0.8f, 0.05f, -0.9f}, Vec3f{0.8f, 0.15f, -0.9f}, Vec3f{0.8f, 0.25f, 1.3f},
               Vec3f{-0.8f, 0.1f, 1.3f}};
  p.quality = 16;
  CylinderCutter c;
  c.centers = {Vec3f{-0.8f, -0.25f, 0.2f}, Vec3f{0.8f, -0.2f, 0.3f}};
  c.radii = {0.15f, 0.15f};
  c.quality = 32;
  recipe = Recipe{};
  recipe.planes.push_back(p);
  recipe.cylinders.push_back(c);
  return true;
}

void BM_DecodeWithAttributes(benchmark::State& state) {
  const BooleanEngine& cgal = cgal_boolean_engine();
  Mesh mesh;
  Recipe recipe;
  if (!load_example(static_cast<int>(state.range(0)), mesh, recipe)) {
    state.SkipWithError("example or ../shared/meshes/spot.obj not found");
    return;
  }
  if (!encode_fracture({mesh.positions, mesh.triangles}, recipe, cgal)) {
    state.SkipWithError("cannot encode the example");
    return;
  }
  const SurfaceAttributes attributes = synthetic_attributes(mesh);
  DecodeFractureOptions plain, rich;
  rich.attributes = &attributes;
  double best_plain = 1e300, best_rich = 1e300, best_attr = 1e300, best_fracture = 1e300;
  double best_make = 1e300, best_apply = 1e300;
  size_t vertices_plain = 0, vertices_rich = 0;
  RecipeCutterOptions co;
  co.engine = &cgal;
  const Result<Recipe> decoded = decode_fracture_recipe(mesh.positions);
  const Result<RecipeCutters> cutters = decode_cutters(mesh.positions, mesh.triangles, {}, co);
  if (!decoded || !cutters) {
    state.SkipWithError("cannot decode the cutters");
    return;
  }
  for (auto _ : state) {
    std::vector<FragmentMesh> plain_fragments;
    for (int pass = 0; pass < 2; ++pass) {
      const auto t0 = std::chrono::steady_clock::now();
      Result<DecodedFracture> d =
          decode_fracture(mesh.positions, mesh.triangles, cgal, pass == 0 ? plain : rich);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (!d) {
        state.SkipWithError(d.error().message.c_str());
        return;
      }
      size_t v = 0;
      for (const FragmentMesh& f : d->fragments) v += f.vertex_count();
      if (pass == 0) {
        best_plain = std::min(best_plain, ms);
        vertices_plain = v;
        plain_fragments = d->fragments;
      } else {
        best_rich = std::min(best_rich, ms);
        best_attr = std::min(best_attr, d->ms.attributes);
        best_fracture = std::min(best_fracture, d->ms.fracture);
        vertices_rich = v;
      }
      benchmark::DoNotOptimize(d);
    }
    // The two halves of the attribute step on their own: make() (grids over the input and the
    // cutters) and apply() to the fragments.
    const auto t0 = std::chrono::steady_clock::now();
    Result<FragmentAttributeTransfer> transfer = FragmentAttributeTransfer::make(
        mesh.positions, mesh.triangles, attributes, *decoded, *cutters);
    const auto t1 = std::chrono::steady_clock::now();
    if (!transfer || !transfer->apply(plain_fragments)) {
      state.SkipWithError("the attribute step failed");
      return;
    }
    const auto t2 = std::chrono::steady_clock::now();
    best_make = std::min(best_make, std::chrono::duration<double, std::milli>(t1 - t0).count());
    best_apply = std::min(best_apply, std::chrono::duration<double, std::milli>(t2 - t1).count());
  }
  state.counters["triangles"] = static_cast<double>(mesh.triangles.size() / 3);
  state.counters["plain_ms"] = best_plain;
  state.counters["attributes_decode_ms"] = best_rich;
  state.counters["attributes_ms"] = best_attr;
  state.counters["fracture_ms"] = best_fracture;
  state.counters["make_ms"] = best_make;
  state.counters["apply_ms"] = best_apply;
  state.counters["attributes_x_fracture"] = best_attr / best_fracture;
  state.counters["x_plain"] = best_rich / best_plain;
  state.counters["vertices_x"] =
      static_cast<double>(vertices_rich) / static_cast<double>(std::max<size_t>(vertices_plain, 1));
}
BENCHMARK(BM_DecodeWithAttributes)
    ->DenseRange(0, 4)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
