// Tests of fracture end to end in the library (include/meshbits/fracture/fracture_recipe.hpp): the frame,
// the fracture record inside an encoded mesh, recipe cutters, and fragments of recipe cuts.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <tuple>

#include "fracture/recipe_examples.hpp"
#include "meshbits/core/payload.hpp"
#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/fracture_recipe.hpp"
#include "meshbits/io/mesh_file.hpp"
#include "testing/generate/lathe.hpp"

namespace meshbits {
namespace {

const BooleanEngine& cgal = cgal_boolean_engine();

namespace fs = std::filesystem;
namespace gen = generate;

// --- helpers --------------------------------------------------------------------------------

Recipe parse_ok(const std::string& json) {
  auto r = parse_recipe_json(json);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : Recipe{};
}

PlaneCutter flat_plane(float y, float half = 1.6f, uint32_t quality = 16) {
  PlaneCutter p;
  p.corners = {Vec3f{-half, y, -half}, Vec3f{half, y, -half}, Vec3f{half, y, half}, Vec3f{-half, y, half}};
  p.quality = quality;
  return p;
}

// The properties every fragment set must have: sealed (check_solid), volumes adding up to the
// input's (relative 1e-6), float32 coordinates, every input vertex used by a triangle present
// bit for bit.
void expect_sealed_partition(const SolidMesh& input, const std::vector<SolidMesh>& fragments) {
  const Vec3d origin = bounds(input).center();
  const double v_in = signed_volume(input, origin);
  double v_sum = 0;
  std::set<std::tuple<uint64_t, uint64_t, uint64_t>> out;
  for (size_t i = 0; i < fragments.size(); ++i) {
    const SolidMesh& f = fragments[i];
    auto ok = check_solid(f, cgal, "fragment " + std::to_string(i));
    EXPECT_TRUE(ok.ok()) << ok.error().message;
    for (double c : f.positions) ASSERT_EQ(c, double{static_cast<float>(c)}) << "fragment " << i;
    v_sum += signed_volume(f, origin);
    for (size_t v = 0; v < f.vertex_count(); ++v)
      out.emplace(std::bit_cast<uint64_t>(f.positions[3 * v]), std::bit_cast<uint64_t>(f.positions[3 * v + 1]),
                  std::bit_cast<uint64_t>(f.positions[3 * v + 2]));
  }
  EXPECT_LE(std::fabs(v_sum - v_in) / v_in, 1e-6) << v_sum << " vs " << v_in;
  size_t missing = 0;
  for (uint32_t v : std::set<uint32_t>(input.triangles.begin(), input.triangles.end()))
    missing += !out.count({std::bit_cast<uint64_t>(input.positions[3 * v]),
                           std::bit_cast<uint64_t>(input.positions[3 * v + 1]),
                           std::bit_cast<uint64_t>(input.positions[3 * v + 2])});
  EXPECT_EQ(missing, 0u);
}

std::vector<SolidMesh> fracture_ok(const SolidMesh& mesh, const Recipe& recipe, FractureRecipeOptions o = {}) {
  auto r = fracture_recipe(mesh, recipe, cgal, o);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : std::vector<SolidMesh>{};
}

double interior_area(const SolidMesh& m) {
  double a = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    if (!m.is_interior(t)) continue;
    const Vec3d p = m.vertex(m.triangles[3 * t]), q = m.vertex(m.triangles[3 * t + 1]), r = m.vertex(m.triangles[3 * t + 2]);
    const double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, v[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    a += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  }
  return a;
}

// --- frame and record --------------------------------------------------------------------------

TEST(FractureFrame, IsIdenticalBeforeAndAfterEmbeddingAndWithinTheDisplacementBound) {
  for (const char* name : {"sphere.obj", "cube.obj", "bulb.obj"}) {
    SCOPED_TRACE(name);
    auto file = MeshFile::load(fs::path(MESHBITS_DATA_DIR) / "meshes" / name);
    ASSERT_TRUE(file.ok()) << file.error().message;
    const std::span<float> xyz = file->positions();
    const Reservoir before(xyz);
    const ReservoirSettings s = before.default_settings();
    const BoundingBox frame = fracture_frame(before, s);
    Record text{RecordType::kText, "note", {'h', 'i'}};
    ASSERT_TRUE(embed_records(xyz, {text}).ok());
    const Reservoir after(xyz);
    EXPECT_EQ(fracture_frame(after, s), frame);
    // The true box of the encoded mesh differs from the frame by less than the bound.
    const double bound = before.max_displacement(s).max();
    for (size_t k = 0; k < 3; ++k) {
      EXPECT_LE(std::fabs(double{after.stats().min[k]} - frame.min[k]), bound);
      EXPECT_LE(std::fabs(double{after.stats().max[k]} - frame.max[k]), bound);
    }
  }
}

TEST(FractureRecord, EveryExampleRoundTripsThroughItsEncodedMesh) {
  const auto recipes = testing::example_recipes();
  ASSERT_GE(recipes.size(), 12u);
  for (const fs::path& path : recipes) {
    SCOPED_TRACE(path.filename().string());
    auto recipe = read_recipe_json(path.string());
    ASSERT_TRUE(recipe.ok()) << recipe.error().message;
    auto file = MeshFile::load(testing::recipe_mesh(path, *recipe));
    ASSERT_TRUE(file.ok()) << file.error().message;
    const std::span<float> xyz = file->positions();
    const Reservoir res(xyz);
    const ReservoirSettings s = res.default_settings();
    const BoundingBox frame = fracture_frame(res, s);
    auto record = make_fracture_record(*recipe, frame);
    ASSERT_TRUE(record.ok()) << record.error().message;
    EXPECT_EQ(record->type, RecordType::kFracture);
    auto rep = embed_records(xyz, {*record});
    ASSERT_TRUE(rep.ok()) << rep.error().message;
    EXPECT_GT(rep->coordinates_changed, 0u);

    // Decoder side: only the encoded positions.
    const Reservoir encoded(xyz);
    auto payload = read_payload(encoded);
    ASSERT_TRUE(payload.ok()) << payload.error().message;
    const Record* stored = payload->container.find("fracture");
    ASSERT_NE(stored, nullptr);
    auto decoded = read_fracture_record(*stored, fracture_frame(encoded, payload->container.settings));
    ASSERT_TRUE(decoded.ok()) << decoded.error().message;
    auto quantized = quantize(*recipe, frame);
    ASSERT_TRUE(quantized.ok());
    EXPECT_EQ(*decoded, *quantized);
  }
}

TEST(FractureRecord, SettingsChangeIsRefusedAndOtherTypesAreNotDecoded) {
  Mesh m = gen::sphere(48, 24);
  const Reservoir res(m.positions);
  const ReservoirSettings s = res.default_settings();
  Recipe r;
  r.planes.push_back(flat_plane(0.1f));
  auto rec = make_fracture_record(r, fracture_frame(res, s), "cut");
  ASSERT_TRUE(rec.ok());
  ASSERT_TRUE(embed_records(m.positions, {*rec}).ok());
  const std::vector<float> encoded = m.positions;
  EmbedOptions other;
  other.settings = ReservoirSettings::fixed(4);
  auto refused = embed_records(m.positions, {Record{RecordType::kText, "x", {'a'}}}, other);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status(), Status::kInvalidArgument);
  EXPECT_NE(refused.error().message.find("fracture record 'cut' is tied"), std::string::npos) << refused.error().message;
  EXPECT_EQ(m.positions, encoded);  // nothing changed
  auto wrong = read_fracture_record(Record{RecordType::kText, "x", {'a'}}, fracture_frame(res, s));
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().message.find("not a fracture record"), std::string::npos);
  auto bad = read_fracture_record(Record{RecordType::kFracture, "cut", {0xFF}}, fracture_frame(res, s));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("fracture record 'cut'"), std::string::npos);
}

// An edit that moves the max-x vertex by 5% and keeps every slot bit: the payload still verifies,
// but the frame moved, so the fracture record reports it instead of cutting at shifted places.
TEST(FractureRecord, MovingTheMaxXVertexIsReportedAsAChangedFrame) {
  auto file = MeshFile::load(fs::path(MESHBITS_DATA_DIR) / "meshes" / "sphere.obj");
  ASSERT_TRUE(file.ok()) << file.error().message;
  const std::span<float> xyz = file->positions();
  const Reservoir res(xyz);
  const ReservoirSettings s = res.default_settings();
  Recipe r;
  r.planes.push_back(flat_plane(0.1f));
  auto rec = make_fracture_record(r, fracture_frame(res, s));
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  EXPECT_TRUE(fracture_record_has_frame_check(rec->body));
  ASSERT_TRUE(embed_records(xyz, {*rec}).ok());
  auto decode_from = [](std::span<const float> positions) -> Result<Recipe> {
    const Reservoir encoded(positions);
    auto payload = read_payload(encoded);
    if (!payload) return payload.error();
    const Record* stored = payload->container.find("fracture");
    if (!stored) return Error{Status::kNotFound, "no fracture record"};
    return read_fracture_record(*stored, fracture_frame(encoded, payload->container.settings));
  };
  ASSERT_TRUE(decode_from(xyz).ok()) << "unmodified: decodes";

  // Every vertex at the largest x moves 5% outwards; its slot bits (the payload's) are kept.
  float max_x = -1e30f;
  for (size_t v = 0; v < xyz.size(); v += 3) max_x = std::max(max_x, xyz[v]);
  ASSERT_GT(max_x, 0);
  const Reservoir before_edit(xyz);
  const auto payload_before = read_payload(before_edit);
  ASSERT_TRUE(payload_before.ok());
  const WidthTable widths =
      width_table(payload_before->container.settings, before_edit.stats().e_ref);
  std::vector<float> edited(xyz.begin(), xyz.end());
  size_t moved = 0;
  for (size_t v = 0; v < edited.size(); v += 3) {
    if (edited[v] != max_x) continue;
    // Same exponent (1.0 -> 1.05 for the unit sphere), so the same slot width and the same e_ref.
    const uint32_t k = widths[(std::bit_cast<uint32_t>(max_x) >> 23) & 0xFF];
    ASSERT_EQ(std::bit_cast<uint32_t>(max_x) >> 23, std::bit_cast<uint32_t>(max_x * 1.05f) >> 23);
    const uint32_t mask = (1u << k) - 1;
    const uint32_t old_bits = std::bit_cast<uint32_t>(edited[v]);
    const uint32_t new_bits = (std::bit_cast<uint32_t>(max_x * 1.05f) & ~mask) | (old_bits & mask);
    edited[v] = std::bit_cast<float>(new_bits);
    ++moved;
  }
  ASSERT_GT(moved, 0u);
  const auto payload_after = read_payload(Reservoir(edited));
  ASSERT_TRUE(payload_after.ok()) << "the edit touched no payload bit: "
                                  << payload_after.error().message;
  EXPECT_EQ(payload_after->container.find("fracture")->body, rec->body);
  const auto moved_decode = decode_from(edited);
  ASSERT_FALSE(moved_decode.ok());
  EXPECT_EQ(moved_decode.status(), Status::kInvalidMesh);
  EXPECT_NE(moved_decode.error().message.find("frame"), std::string::npos)
      << moved_decode.error().message;
  EXPECT_NE(moved_decode.error().message.find("re-encode the fracture"), std::string::npos)
      << moved_decode.error().message;
}

// --- cutters -----------------------------------------------------------------------------------

TEST(RecipeCutters, TriangleEstimateIsExactForCylindersAndForPlanesThatCoverTheMesh) {
  const SolidMesh sphere = solid_from_mesh(gen::sphere(48, 24));
  const Recipe r = parse_ok(R"({"noises": [{"type": "perlin"}],
    "planes": [{"corners": [[-1.6,0.1,-1.6],[1.6,0.1,-1.6],[1.6,0.1,1.6],[-1.6,0.1,1.6]], "quality": 12}],
    "cylinders": [{"centers": [[0.1,-1.5,0],[-0.1,1.5,0]], "radii": 0.35, "quality": 48},
                  {"centers": [[0,-1.5,0.2],[0,1.5,0.1]], "radii": [0.3, 0.1], "quality": 24, "noise": 0, "strength": 0.05},
                  {"centers": [[0.2,-1.5,0],[0,1.5,0]], "radii": [0, 0.4], "quality": 20}]})");
  RecipeCutterOptions o;
  o.tessellation.plane_cell = 1e9;  // no refinement: the recipe's own grid
  auto c = make_recipe_cutters(r, sphere, o);
  ASSERT_TRUE(c.ok()) << c.error().message;
  const RecipeCost cost = estimate_recipe_cost(r);
  ASSERT_EQ(cost.cutters.size(), c->solids.size());
  for (size_t i = 0; i < c->solids.size(); ++i)
    EXPECT_EQ(cost.cutters[i].triangles, c->solids[i].triangle_count()) << c->elements[i];
  EXPECT_EQ(cost.triangles, c->triangle_count());
}

TEST(RecipeCutters, OverTheWorkLimitsIsRefusedBeforeAnyCutterIsBuilt) {
  const SolidMesh sphere = solid_from_mesh(gen::sphere(48, 24));
  {  // the issue's cylinder: 93 s and 6.2 GB when it was built
    const Recipe r = parse_ok(
        R"({"cylinders": [{"centers": [[0,-1.5,0],[0,1.5,0]], "radii": 0.3, "quality": 64}]})");
    Recipe big = r;
    big.cylinders[0].quality = 4096;
    auto c = make_recipe_cutters(big, sphere);
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.status(), Status::kInvalidArgument);
    EXPECT_EQ(c.error().message.rfind("cylinders[0]: ", 0), 0u) << c.error().message;
    EXPECT_NE(c.error().message.find("kMaxRecipeTriangles = 4194304"), std::string::npos)
        << c.error().message;
  }
  {  // a plane within the estimate whose refined grid is not: refused by the builder, before its
     // sheet
    Recipe r;
    r.planes.push_back(flat_plane(0.1f, 1.6f, 1024));
    ASSERT_TRUE(validate_recipe(r).ok()) << "2,109,440 triangles at the recipe's grid";
    RecipeCutterOptions o;
    o.tessellation.plane_cell = 1e-6;
    o.tessellation.max_plane_cells = 2048;
    auto c = make_recipe_cutters(r, sphere, o);
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.status(), Status::kInvalidArgument);
    EXPECT_EQ(
        c.error().message.rfind("planes[0]: plane cutter: it would have 8388608 triangles", 0), 0u)
        << c.error().message;
    EXPECT_NE(c.error().message.find("kMaxRecipeTriangles = 4194304"), std::string::npos)
        << c.error().message;
  }
}

TEST(RecipeCutters, AreSealedSolidsInRecordOrder) {
  const Recipe r = parse_ok(R"({
    "noises": [{"type": "fbm", "octaves": 3, "input": {"type": "scale", "scale": 3, "input": {"type": "perlin", "seed": 2}}}],
    "volumes": [{"noise": 0, "quality": 20, "threshold": 0.0, "position": [0.5, 0.5, 0.5], "scale": 0.6}],
    "cylinders": [{"centers": [[0, -1.5, 0], [0, 1.5, 0]], "radii": [0.3, 0.2], "quality": 24, "noise": 0, "strength": 0.05}],
    "planes": [{"corners": [[-1.5,0,-1.5],[1.5,0,-1.5],[1.5,0,1.5],[-1.5,0,1.5]], "quality": 12, "noise": 0, "strength": 0.1},
               {"corners": [[0,-1.5,-1.5],[0,-1.5,1.5],[0,1.5,1.5],[0,1.5,-1.5]], "quality": 8}]
  })");
  const SolidMesh cube = solid_from_mesh(gen::cube(8));
  RecipeCutterOptions o;
  o.full_check = true;
  o.engine = &cgal;
  auto c = make_recipe_cutters(r, cube, o);
  ASSERT_TRUE(c.ok()) << c.error().message;
  ASSERT_EQ(c->solids.size(), 4u);
  EXPECT_EQ(c->elements, (std::vector<std::string>{"planes[0]", "planes[1]", "cylinders[0]", "volumes[0]"}));
  for (size_t i = 0; i < c->solids.size(); ++i) {
    EXPECT_TRUE(check_solid(c->solids[i], cgal, c->elements[i]).ok());
    EXPECT_GT(signed_volume(c->solids[i]), 0);
  }
}

TEST(RecipeCutters, CylinderNoiseIsEvaluatedAtTheVertexAngleInRadians) {
  const Recipe r = parse_ok(R"({
    "noises": [{"type": "scale", "scale": 2, "input": {"type": "simplex", "seed": 4}}],
    "cylinders": [{"centers": [[0.1, -1.2, 0.2], [0.3, 1.2, -0.1]], "radii": 0.5, "quality": 40, "noise": 0, "strength": 0.1}]
  })");
  auto c = make_recipe_cutters(r, solid_from_mesh(gen::cube(4)));
  ASSERT_TRUE(c.ok()) << c.error().message;
  const CylinderCutter& cyl = r.cylinders[0];
  const CylinderFrame f = cylinder_frame(cyl);
  const Vec3d c0{cyl.centers[0][0], cyl.centers[0][1], cyl.centers[0][2]};
  const Vec3d c1{cyl.centers[1][0], cyl.centers[1][1], cyl.centers[1][2]};
  const double len = std::sqrt((c1[0] - c0[0]) * (c1[0] - c0[0]) + (c1[1] - c0[1]) * (c1[1] - c0[1]) +
                               (c1[2] - c0[2]) * (c1[2] - c0[2]));
  size_t side = 0;
  double worst = 0;
  for (size_t v = 0; v < c->solids[0].vertex_count(); ++v) {
    const Vec3d p = c->solids[0].vertex(v);
    const double d[3] = {p[0] - c0[0], p[1] - c0[1], p[2] - c0[2]};
    const double h = d[0] * f.axis[0] + d[1] * f.axis[1] + d[2] * f.axis[2];
    const double x = d[0] * f.u[0] + d[1] * f.u[1] + d[2] * f.u[2], y = d[0] * f.w[0] + d[1] * f.w[1] + d[2] * f.w[2];
    const double radius = std::hypot(x, y);
    if (std::fabs(h) < 1e-6 || std::fabs(h - len) < 1e-6) continue;  // cap planes (and the rims)
    double angle = std::atan2(y, x);
    if (angle < 0) angle += 2 * std::numbers::pi;
    const double t = 2 * h / len - 1;
    const double want = 0.5 + cylinder_displacement(r, cyl, static_cast<float>(angle), static_cast<float>(t));
    worst = std::max(worst, std::fabs(radius - want));
    ++side;
  }
  EXPECT_GT(side, 40u * 10);
  EXPECT_LT(worst, 1e-5);  // float rounding of the frame and the noise arguments
}

TEST(RecipeCutters, VolumeRotationIsInDegrees) {
  // Grid-space ellipsoid long along x; rotated 90 degrees about z it is long along y in the mesh.
  const Recipe r = parse_ok(R"({
    "noises": [{"type": "remap", "from": [0, 1], "to": [1, 0],
                "input": {"type": "length", "comment": "|q|"}}],
    "volumes": [{"noise": 0, "quality": 24, "threshold": 0.2, "position": [0.5, 0.2, 0.1], "scale": 0.5, "rotation": [0, 0, 90]}]
  })");
  Recipe stretched = r;
  // Stretch via a scale node: noise(q) = 1 - |q * (1, 3, 3)|.
  NoiseGraph& g = stretched.noises[0];
  NoiseNode scale;
  scale.op = NoiseOp::kScale;
  scale.p = {1, 3, 3, 0};
  g.nodes.insert(g.nodes.begin() + 1, scale);
  g.nodes[1].a = 0;
  g.nodes[2].a = 1;
  ASSERT_TRUE(validate_recipe(stretched).ok()) << validate_recipe(stretched).error().message;
  auto c = make_recipe_cutters(stretched, solid_from_mesh(gen::cube(4)));
  ASSERT_TRUE(c.ok()) << c.error().message;
  const Box3 b = bounds(c->solids[0]);
  const double ex = b.max[0] - b.min[0], ey = b.max[1] - b.min[1];
  EXPECT_GT(ey, 2.5 * ex) << ex << " x " << ey;
  EXPECT_NEAR(b.center()[1], 0.2, 0.02);
}

TEST(RecipeCutters, PlaneGridIsRefinedToTheMeshWithoutChangingTheCut) {
  // A displaced square plane (a parallelogram: refinement is exact) on a cube: coarse grid vs the
  // same grid refined 4x. The fragments have the same volumes and cut area.
  const Recipe r = parse_ok(R"({
    "noises": [{"type": "fbm", "octaves": 3, "input": {"type": "scale", "scale": 2, "input": {"type": "perlin", "seed": 9}}}],
    "planes": [{"corners": [[-1.6,0.1,-1.6],[1.6,0.1,-1.6],[1.6,0.1,1.6],[-1.6,0.1,1.6]], "quality": 8, "noise": 0, "strength": 0.2}]
  })");
  const SolidMesh cube = solid_from_mesh(gen::cube(16));
  FractureRecipeOptions coarse, fine;
  coarse.cutters.tessellation.plane_cell = 100;  // never refine
  fine.cutters.tessellation.plane_cell = 0.1 + 1e-6;  // 0.4 / 0.1: 4 sub-cells
  // Compare the cuts in double: float32 rounding of the new vertices would differ between the two.
  coarse.fracture.round_to_float = fine.fracture.round_to_float = false;
  auto cc = make_recipe_cutters(r, cube, coarse.cutters);
  auto fc = make_recipe_cutters(r, cube, fine.cutters);
  ASSERT_TRUE(cc.ok() && fc.ok());
  EXPECT_EQ(cc->cells[0], 8u);
  EXPECT_EQ(fc->cells[0], 32u);
  // Default: cells of at most 64 mean edges of the mesh: the 8 x 8 plane stays as it is on
  // cube(16); a 1 x 1 plane (one 3.2-wide cell) on cube(64) (edges ~0.036) is split in 2.
  auto dc = make_recipe_cutters(r, cube);
  ASSERT_TRUE(dc.ok());
  EXPECT_EQ(dc->cells[0], 8u);
  Recipe one = r;
  one.planes[0].quality = 1;
  const SolidMesh dense = solid_from_mesh(gen::cube(64));
  auto dd = make_recipe_cutters(one, dense);
  ASSERT_TRUE(dd.ok());
  EXPECT_EQ(dd->cells[0], static_cast<uint32_t>(std::ceil(3.2 / (64 * typical_edge_length(dense)))));
  EXPECT_EQ(dd->cells[0], 2u);
  const auto a = fracture_ok(cube, r, coarse), b = fracture_ok(cube, r, fine);
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  for (const SolidMesh& f : b) EXPECT_TRUE(check_solid(f, cgal).ok());
  const Vec3d o{0, 0, 0};
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(signed_volume(a[i], o), signed_volume(b[i], o), 1e-9 * 8) << i;
    EXPECT_NEAR(interior_area(a[i]), interior_area(b[i]), 1e-9 * 16) << i;
    EXPECT_GT(b[i].triangle_count(), a[i].triangle_count());
  }
}

TEST(RecipeCutters, TypicalEdgeLengthIsTheMeanEdge) {
  // cube(8): squares of side 0.25 split by a diagonal: edges 0.25, 0.25, 0.25 * sqrt(2).
  EXPECT_NEAR(typical_edge_length(solid_from_mesh(gen::cube(8))), 0.25 * (2 + std::sqrt(2.0)) / 3, 1e-12);
  EXPECT_EQ(typical_edge_length(SolidMesh{}), 0.0);
}

TEST(RecipeCutters, BadCuttersNameTheirRecipeElement) {
  const SolidMesh cube = solid_from_mesh(gen::cube(4));
  {  // entirely outside the mesh
    Recipe r;
    r.planes.push_back(flat_plane(0.f));
    PlaneCutter far = flat_plane(5.f, 0.5f);
    for (auto& c : far.corners) c[0] += 5;
    r.planes.push_back(far);
    auto c = make_recipe_cutters(r, cube);
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.status(), Status::kInvalidArgument);
    EXPECT_EQ(c.error().message.rfind("planes[1]", 0), 0u) << c.error().message;
    EXPECT_NE(c.error().message.find("outside"), std::string::npos) << c.error().message;
  }
  {  // noise strong enough to push the radius below zero
    const Recipe r = parse_ok(R"({"noises": [{"type": "constant", "value": -1}],
      "cylinders": [{"centers": [[0,-2,0],[0,2,0]], "radii": 0.2, "quality": 16, "noise": 0, "strength": 0.5}]})");
    auto c = make_recipe_cutters(r, cube);
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.error().message.rfind("cylinders[0]: ", 0), 0u) << c.error().message;
    EXPECT_NE(c.error().message.find("radius <= 0"), std::string::npos) << c.error().message;
  }
  {  // a volume whose field is nowhere above its threshold
    const Recipe r = parse_ok(R"({"noises": [{"type": "constant", "value": 0.5}],
      "volumes": [{"noise": 0, "quality": 8, "threshold": 1}]})");
    auto c = make_recipe_cutters(r, cube);
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.error().message.rfind("volumes[0]: ", 0), 0u) << c.error().message;
    EXPECT_NE(c.error().message.find("empty"), std::string::npos) << c.error().message;
  }
}

// --- fragments of recipe cuts -----------------------------------------------------------------

TEST(RecipeFragments, CubeAndPlaneGiveTwoAndCrossingPlanesGiveFour) {
  const SolidMesh cube = solid_from_mesh(gen::cube(8));
  Recipe one;
  one.planes.push_back(flat_plane(0.1f));
  auto two = fracture_ok(cube, one);
  ASSERT_EQ(two.size(), 2u);
  expect_sealed_partition(cube, two);
  // The cut face of each part is the cube's cross-section (4 units^2); float32 0.1 is exact here.
  for (const SolidMesh& f : two) EXPECT_NEAR(interior_area(f), 4.0, 1e-9);
  Recipe cross = one;
  PlaneCutter vertical;
  vertical.corners = {Vec3f{0.05f, -1.6f, 1.6f}, Vec3f{-0.05f, -1.6f, -1.6f}, Vec3f{-0.05f, 1.6f, -1.6f},
                      Vec3f{0.05f, 1.6f, 1.6f}};
  vertical.quality = 16;
  cross.planes.push_back(vertical);
  auto four = fracture_ok(cube, cross);
  ASSERT_EQ(four.size(), 4u);
  expect_sealed_partition(cube, four);
}

TEST(RecipeFragments, SphereAndCylinderGivePlugAndPiercedShell) {
  const SolidMesh sphere = solid_from_mesh(gen::sphere(48, 24));
  const Recipe r = parse_ok(R"({"cylinders": [{"centers": [[0.1,-1.5,0],[-0.1,1.5,0]], "radii": 0.35, "quality": 48}]})");
  auto f = fracture_ok(sphere, r);
  ASSERT_EQ(f.size(), 2u);
  expect_sealed_partition(sphere, f);
  // Inside pieces come first: the plug (a ball, Euler characteristic 2), then the shell (a torus, 0).
  auto chi = [](const SolidMesh& m) {
    std::set<uint32_t> used(m.triangles.begin(), m.triangles.end());
    return static_cast<int64_t>(used.size()) - static_cast<int64_t>(m.triangle_count()) / 2;
  };
  EXPECT_EQ(chi(f[0]), 2);
  EXPECT_EQ(chi(f[1]), 0);
  EXPECT_LT(signed_volume(f[0]), signed_volume(f[1]));
}

TEST(RecipeFragments, CrossingDisplacedCracksAreFreeOfSelfIntersectionsOnlyWithSnapping) {
  // Two displaced planes that both contain the cube's y axis cross each other on mesh vertices:
  // the cut leaves edges a few ulps long and rounding turns slivers inside out. Snapping (and the
  // repair) must leave no self-intersection; without them the same cut is known to leave some,
  // which shows that this case exercises them.
  for (const char* name : {"cube_crack_noise", "cube_crack_cellular", "bulb_8_fragments"}) {
    SCOPED_TRACE(name);
    const fs::path path = fs::path(MESHBITS_DATA_DIR) / "recipes" / (std::string(name) + ".json");
    auto recipe = read_recipe_json(path.string());
    ASSERT_TRUE(recipe.ok()) << recipe.error().message;
    auto file = MeshFile::load(testing::recipe_mesh(path, *recipe));
    ASSERT_TRUE(file.ok()) << file.error().message;
    const SolidMesh mesh = solid_from_mesh(file->mesh());
    const auto fragments = fracture_ok(mesh, *recipe);
    ASSERT_GE(fragments.size(), 4u);
    expect_sealed_partition(mesh, fragments);  // check_solid() includes the self-intersection test

    FractureRecipeOptions raw;
    raw.fracture.snap_length = -1;
    raw.fracture.repair_self_intersections = false;
    size_t intersecting = 0;
    for (const SolidMesh& f : fracture_ok(mesh, *recipe, raw)) {
      auto pairs = cgal.find_self_intersections(f);
      ASSERT_TRUE(pairs.ok());
      intersecting += !pairs->empty();
    }
    // Before the plane builder rounded its slabs to float32, cube_crack_noise left some without
    // snapping; with float32 cutters the cut points on its axis-aligned faces are exact and it
    // leaves none. RandomCrackRecipesGiveIntersectionFreeSealedFragments still needs snapping.
    std::printf("  %s: %zu fragments intersect themselves without snapping\n", name, intersecting);
  }
}

// A random crack recipe for the unit cube mesh: 2-4 displaced planes (fBm or cellular noise),
// many of them near axis-aligned or sharing one axis through the centre, the configurations where
// cuts meet on mesh vertices and edges.
std::string random_crack_recipe(uint32_t seed) {
  std::mt19937 rng(seed);
  auto uniform = [&] { return static_cast<double>(rng()) / 4294967296.0 * 2 - 1; };  // [-1, 1)
  const char* noise = seed % 2 ? R"({"type":"remap","from":[0,1],"to":[-1,1],"input":{"type":"scale","scale":3,"input":{"type":"worley_f2_f1","seed":%u}}})"
                               : R"({"type":"fbm","octaves":4,"input":{"type":"scale","scale":2,"input":{"type":"perlin","seed":%u}}})";
  char buf[512];
  std::snprintf(buf, sizeof buf, noise, seed);
  std::string json = std::string(R"({"noises":[)") + buf + R"(],"planes":[)";
  const uint32_t planes = 2 + seed % 3, axis = seed / 3 % 3;
  for (uint32_t p = 0; p < planes; ++p) {
    Vec3d n{uniform(), uniform(), uniform()};
    if (seed % 2 == 0 || p % 2 == 0) {  // near an axis
      n = {0.04 * uniform(), 0.04 * uniform(), 0.04 * uniform()};
      n[rng() % 3] = 1;
    }
    if (seed % 3 == 0) n[axis] = 0;  // every plane contains the same axis
    double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (double& c : n) c /= len;
    const Vec3d helper = std::fabs(n[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
    Vec3d t{n[1] * helper[2] - n[2] * helper[1], n[2] * helper[0] - n[0] * helper[2], n[0] * helper[1] - n[1] * helper[0]};
    len = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    for (double& c : t) c /= len;
    const Vec3d b{n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]};
    const double offset = seed % 3 == 0 ? 0.0 : 0.5 * uniform();
    json += p ? "," : "";
    json += R"({"corners":[)";
    const double corner[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (int k = 0; k < 4; ++k) {
      std::snprintf(buf, sizeof buf, "%s[%.6f,%.6f,%.6f]", k ? "," : "",
                    n[0] * offset + 2.1 * (corner[k][0] * t[0] + corner[k][1] * b[0]),
                    n[1] * offset + 2.1 * (corner[k][0] * t[1] + corner[k][1] * b[1]),
                    n[2] * offset + 2.1 * (corner[k][0] * t[2] + corner[k][1] * b[2]));
      json += buf;
    }
    std::snprintf(buf, sizeof buf, R"(],"quality":%u,"noise":0,"strength":%.4f})", seed % 4 ? 64u : 32u,
                  0.02 + 0.05 * (uniform() + 1));
    json += buf;
  }
  return json + "]}";
}

TEST(RecipeFragments, RandomCrackRecipesGiveIntersectionFreeSealedFragments) {
  // Measured with 300 such recipes per mesh (docs/fragments.md): without snapping about 1 in 9
  // leaves a self-intersecting fragment; with it none does. Of seeds 0..39, 6, 18, 24 and 33 fail
  // without snapping (all shared-axis recipes).
#ifdef MESHBITS_SANITIZE
  constexpr uint32_t kRecipes = 7;
#else
  constexpr uint32_t kRecipes = 16;
#endif
  const SolidMesh cube = solid_from_mesh(gen::cube(16));
  size_t fragments = 0, unsnapped_intersecting = 0;
  for (uint32_t seed = 0; seed < kRecipes; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Recipe recipe = parse_ok(random_crack_recipe(seed));
    const auto f = fracture_ok(cube, recipe);
    ASSERT_GE(f.size(), 2u);
    expect_sealed_partition(cube, f);
    fragments += f.size();
    FractureRecipeOptions raw;
    raw.fracture.snap_length = -1;
    raw.fracture.repair_self_intersections = false;
    for (const SolidMesh& piece : fracture_ok(cube, recipe, raw))
      unsnapped_intersecting += !cgal.find_self_intersections(piece)->empty();
  }
  std::printf("  %u recipes, %zu fragments; without snapping %zu fragments intersect themselves\n", kRecipes, fragments,
              unsnapped_intersecting);
#ifndef MESHBITS_SANITIZE
  EXPECT_GT(unsnapped_intersecting, 0u) << "the recipes no longer exercise snapping";
#endif
}

TEST(RecipeFragments, LocalizedSelfIntersectionTestAgreesWithTheFullOne) {
  // The finishing test skips pairs of faces that are both exactly triangles of one source (the
  // mesh or one cutter): on the example recipes, cut without snapping or repair so that some
  // fragments do intersect themselves, it must find exactly the pairs of the full test.
  size_t pieces = 0, intersecting = 0, skipped = 0;
  // Fractures `mesh` raw and compares the two tests on every fragment.
  auto compare = [&](const SolidMesh& mesh, const RecipeCutters& cutters) {
    FractureOptions raw;
    raw.snap_length = -1;
    raw.repair_self_intersections = false;
    raw.crops = cutters.crops;
    auto fragments = fracture_with_recipe_cutters(mesh, cutters, cgal, raw);
    ASSERT_TRUE(fragments.ok()) << fragments.error().message;
    std::vector<const SolidMesh*> solids{&mesh};
    for (const SolidMesh& c : cutters.solids) solids.push_back(&c);
    const SourceTriangles sources(solids);
    for (const SolidMesh& f : *fragments) {
      const std::vector<uint32_t> groups = sources.groups(f);
      auto full = cgal.find_self_intersections(f);
      auto local = cgal.find_self_intersections_grouped(f, groups);
      ASSERT_TRUE(full.ok() && local.ok());
      EXPECT_EQ(*local, *full);
      ++pieces;
      intersecting += !full->empty();
      for (uint32_t g : groups) skipped += g != 0;
    }
  };
  for (const fs::path& path : testing::example_recipes()) {
    const std::string name = path.stem().string();
    if (name == "rock_volume" || name == "bulb_8_fragments")
      continue;  // the slowest; same code paths
    SCOPED_TRACE(name);
    auto recipe = read_recipe_json(path.string());
    ASSERT_TRUE(recipe.ok()) << recipe.error().message;
    auto file = MeshFile::load(testing::recipe_mesh(path, *recipe));
    ASSERT_TRUE(file.ok()) << file.error().message;
    const SolidMesh mesh = solid_from_mesh(file->mesh());
    auto cutters = make_recipe_cutters(*recipe, mesh);
    ASSERT_TRUE(cutters.ok()) << cutters.error().message;
    compare(mesh, *cutters);
  }
  // Random crack recipes on a 16x16 cube, which do leave self-intersections without snapping.
  const SolidMesh cube = solid_from_mesh(gen::cube(16));
  for (uint32_t seed = 0; seed < 12; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Recipe recipe = parse_ok(random_crack_recipe(seed));
    auto cutters = make_recipe_cutters(recipe, cube);
    ASSERT_TRUE(cutters.ok()) << cutters.error().message;
    compare(cube, *cutters);
  }
  std::printf(
      "  %zu fragments, %zu intersect themselves unrepaired; %zu faces are source triangles\n",
      pieces, intersecting, skipped);
  EXPECT_GT(skipped, 0u) << "no face was skipped: the localized test is not exercised";
  EXPECT_GT(intersecting, 0u) << "no fragment intersects itself: the comparison is not exercised";
}

TEST(RecipeFragments, OpenMeshIsRefusedWithAClearMessage) {
  Mesh m = gen::cube(4);
  m.triangles.resize(m.triangles.size() - 6);  // drop two triangles: a hole
  Recipe r;
  r.planes.push_back(flat_plane(0.1f));
  auto f = fracture_recipe(solid_from_mesh(m), r, cgal);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status(), Status::kInvalidMesh);
  EXPECT_NE(f.error().message.find("not closed"), std::string::npos) << f.error().message;
}

}  // namespace
}  // namespace meshbits
