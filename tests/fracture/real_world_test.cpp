// Real-world meshes through the fracture use-case API (issue 9, section 4): the exact repairs of
// prepare_mesh() (duplicate triangles, orientation), separate closed parts that overlap, and
// surface mode on an open mesh (the Stanford bunny of ../shared, skipped when absent).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/encode_fracture.hpp"
#include "meshbits/fracture/prepare_mesh.hpp"
#include "meshbits/io/mesh_file.hpp"
#include "testing/generate/lathe.hpp"
#include "testing/generate/primitives.hpp"
#include "testing/shared_data.hpp"
#include "testing/simple_obj.hpp"

namespace meshbits {
namespace {

const BooleanEngine& engine() { return cgal_boolean_engine(); }

std::string message_of(const Error& e) {
  return std::string(status_name(e.status)) + ": " + e.message;
}

Recipe recipe_named(const std::string& name) {
  auto r = read_recipe_json(std::string(MESHBITS_DATA_DIR) + "/recipes/" + name + ".json");
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : Recipe{};
}

// One plane (flat, quality 16) through the corners given.
Recipe plane_recipe(std::array<Vec3f, 4> corners) {
  Recipe r;
  PlaneCutter p;
  p.corners = corners;
  p.quality = 16;
  r.planes.push_back(p);
  return r;
}

MeshRef ref(Mesh& m) { return {m.positions, m.triangles, m.instances}; }

SolidMesh solid_of(const FragmentMesh& f) {
  SolidMesh s;
  s.positions.assign(f.positions.begin(), f.positions.end());
  s.triangles = f.triangles;
  s.interior = f.interior;
  return s;
}

double area_of(const SolidMesh& s) {
  double a = 0;
  for (size_t t = 0; t < s.triangle_count(); ++t) {
    const Vec3d p = s.vertex(s.triangles[3 * t]), q = s.vertex(s.triangles[3 * t + 1]),
                r = s.vertex(s.triangles[3 * t + 2]);
    const Vec3d u{q[0] - p[0], q[1] - p[1], q[2] - p[2]}, v{r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    a += std::hypot(u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0]) /
         2;
  }
  return a;
}

// Every fragment sealed, self-intersection free, volumes add up to the input's.
void expect_sealed(const DecodedFracture& d) {
  double sum = 0;
  for (size_t i = 0; i < d.fragments.size(); ++i) {
    ASSERT_TRUE(d.sealed[i]) << d.fragments[i].name;
    Result<void> ok = check_solid(solid_of(d.fragments[i]), engine(), d.fragments[i].name);
    EXPECT_TRUE(ok.ok()) << ok.error().message;
    EXPECT_GT(d.volumes[i], 0);
    sum += d.volumes[i];
  }
  EXPECT_NEAR(sum, d.input_volume, 1e-6 * d.input_volume);
}

void expect_same_fragments(const DecodedFracture& a, const DecodedFracture& b) {
  ASSERT_EQ(a.fragments.size(), b.fragments.size());
  for (size_t i = 0; i < a.fragments.size(); ++i) {
    EXPECT_EQ(a.fragments[i].name, b.fragments[i].name);
    EXPECT_EQ(a.fragments[i].positions, b.fragments[i].positions) << a.fragments[i].name;
    EXPECT_EQ(a.fragments[i].triangles, b.fragments[i].triangles) << a.fragments[i].name;
    EXPECT_EQ(a.fragments[i].interior, b.fragments[i].interior) << a.fragments[i].name;
  }
}

TEST(RealWorld, DuplicatedAndFlippedTriangles_AreRepairedAndGiveTheCleanMeshsFragments) {
  const Recipe recipe = recipe_named("vase_three_pieces");
  Mesh clean = generate::vase(48, 48);
  Mesh dirty = clean;
  // Two duplicated triangles (one with the other orientation), three flipped ones.
  for (uint32_t t : {10u, 500u}) {
    const uint32_t* v = &clean.triangles[3 * size_t{t}];
    if (t == 10) {
      dirty.triangles.insert(dirty.triangles.end(), {v[0], v[1], v[2]});
    } else {
      dirty.triangles.insert(dirty.triangles.end(), {v[0], v[2], v[1]});
    }
  }
  for (size_t t : {3, 700, 1500}) std::swap(dirty.triangles[3 * t + 1], dirty.triangles[3 * t + 2]);
  dirty.instances[0].triangle_count = static_cast<uint32_t>(dirty.triangles.size() / 3);
  // Today's check refuses it.
  EXPECT_FALSE(check_solid(solid_from_mesh(dirty), engine()).ok());

  ASSERT_TRUE(encode_fracture(ref(clean), recipe, engine()).ok());
  Result<EncodeFractureReport> enc = encode_fracture(ref(dirty), recipe, engine());
  ASSERT_TRUE(enc.ok()) << message_of(enc.error());
  EXPECT_EQ(enc->repair.duplicate_triangles, 2u);
  EXPECT_EQ(enc->repair.flipped_triangles, 3u);
  EXPECT_EQ(dirty.positions, clean.positions);  // the payload lives in positions only

  Result<DecodedFracture> want = decode_fracture(clean.positions, clean.triangles, engine());
  ASSERT_TRUE(want.ok()) << message_of(want.error());
  Result<DecodedFracture> got = decode_fracture(dirty.positions, dirty.triangles, engine());
  ASSERT_TRUE(got.ok()) << message_of(got.error());
  EXPECT_FALSE(want->repair.repaired());
  EXPECT_EQ(got->repair.duplicate_triangles, 2u);
  EXPECT_EQ(got->repair.flipped_triangles, 3u);
  EXPECT_EQ(got->repair.parts, 1u);
  EXPECT_EQ(got->repair.solid_parts, 1u);
  ASSERT_EQ(got->fragments.size(), 3u);
  expect_sealed(*got);
  expect_same_fragments(*got, *want);
  EXPECT_NEAR(got->input_volume, want->input_volume, 1e-12 * want->input_volume);
}

TEST(RealWorld, InvertedClosedMesh_IsTurnedOutward) {
  Mesh m = generate::sphere(32, 17);
  for (size_t t = 0; t < m.triangles.size() / 3; ++t)
    std::swap(m.triangles[3 * t + 1], m.triangles[3 * t + 2]);
  Result<PreparedMesh> p = prepare_mesh(solid_from_mesh(m), engine());
  ASSERT_TRUE(p.ok()) << message_of(p.error());
  EXPECT_EQ(p->report.flipped_triangles, m.triangles.size() / 3);
  ASSERT_EQ(p->parts.size(), 1u);
  EXPECT_TRUE(p->parts[0].solid);
  EXPECT_GT(signed_volume(p->parts[0].mesh), 0);
}

// Two closed spheres that overlap, in one mesh: one self-intersecting mesh for check_solid(),
// two solids for prepare_mesh(), each cut by the plane into two sealed fragments.
TEST(RealWorld, TwoOverlappingSpheres_AreFracturedAsTwoSolids) {
  Mesh a = generate::sphere(40, 21, 1.0);
  Mesh b = generate::sphere(40, 21, 0.8);
  for (size_t i = 0; i < b.positions.size(); i += 3) b.positions[i] += 1.2f;  // overlaps a
  Mesh m = a;
  generate::append(m, b);
  EXPECT_FALSE(check_solid(solid_from_mesh(m), engine()).ok());  // "intersects itself"
  const Recipe recipe = plane_recipe(
      {{{-1.5f, 0.1f, -1.5f}, {2.5f, 0.2f, -1.5f}, {2.5f, 0.2f, 1.5f}, {-1.5f, 0.1f, 1.5f}}});
  Result<EncodeFractureReport> enc = encode_fracture(ref(m), recipe, engine());
  ASSERT_TRUE(enc.ok()) << message_of(enc.error());
  EXPECT_EQ(enc->repair.parts, 2u);
  EXPECT_EQ(enc->repair.solid_parts, 2u);

  DecodeFractureOptions o;
  o.fracture.threads = 1;
  Result<DecodedFracture> d = decode_fracture(m.positions, m.triangles, engine(), o);
  ASSERT_TRUE(d.ok()) << message_of(d.error());
  EXPECT_EQ(d->repair.parts, 2u);
  EXPECT_EQ(d->repair.solid_parts, 2u);
  EXPECT_EQ(d->repair.surface_parts, 0u);
  ASSERT_EQ(d->fragments.size(), 4u);
  EXPECT_EQ(d->parts, (std::vector<uint32_t>{0, 0, 1, 1}));
  expect_sealed(*d);
  // The volume is that of the two spheres counted apart (their overlap twice).
  const Vec3d origin = bounds(solid_from_mesh(m)).center();
  const size_t split = a.positions.size();  // the encoded positions of each sphere
  a.positions.assign(m.positions.begin(), m.positions.begin() + static_cast<ptrdiff_t>(split));
  b.positions.assign(m.positions.begin() + static_cast<ptrdiff_t>(split), m.positions.end());
  const double va = signed_volume(solid_from_mesh(a), origin);
  const double vb = signed_volume(solid_from_mesh(b), origin);
  EXPECT_NEAR(d->input_volume, va + vb, 1e-9 * (va + vb));
  // Deterministic: same bytes on more threads.
  o.fracture.threads = 2;
  Result<DecodedFracture> again = decode_fracture(m.positions, m.triangles, engine(), o);
  ASSERT_TRUE(again.ok());
  expect_same_fragments(*d, *again);
}

// The Stanford bunny (../shared/meshes, 5 holes in its base): refused as a solid, cut as a
// surface in surface mode into open pieces whose areas add up to the input's.
TEST(RealWorld, OpenBunny_InSurfaceModeGivesOpenPieces) {
  const std::filesystem::path path = testing::shared_path("meshes/stanford-bunny.obj");
  if (path.empty()) GTEST_SKIP() << "../shared/meshes/stanford-bunny.obj is absent: skipped";
  Mesh m;
  std::string why;
  ASSERT_TRUE(testing::read_simple_obj(path.string(), m, &why)) << why;
  // Horizontal through the body (y = 0.11; the bunny spans y 0.033 .. 0.187).
  const Recipe recipe = plane_recipe({{{-0.12f, 0.11f, -0.09f},
                                       {0.09f, 0.11f, -0.09f},
                                       {0.09f, 0.11f, 0.09f},
                                       {-0.12f, 0.11f, 0.09f}}});
  FractureFailure failure;
  Mesh refused = m;
  Result<EncodeFractureReport> no = encode_fracture(ref(refused), recipe, engine(), {}, &failure);
  ASSERT_FALSE(no.ok());
  EXPECT_EQ(failure.step, FractureStep::kMesh);
  EXPECT_NE(no.error().message.find("not closed"), std::string::npos) << no.error().message;
  EXPECT_NE(no.error().message.find("--surface"), std::string::npos) << no.error().message;

  EncodeFractureOptions eo;
  eo.surface = true;
  Result<EncodeFractureReport> enc = encode_fracture(ref(m), recipe, engine(), eo);
  ASSERT_TRUE(enc.ok()) << message_of(enc.error());
  EXPECT_EQ(enc->repair.surface_parts, 1u);

  EXPECT_EQ(decode_fracture(m.positions, m.triangles, engine()).status(), Status::kInvalidMesh);
  DecodeFractureOptions o;
  o.surface = true;
  Result<DecodedFracture> d = decode_fracture(m.positions, m.triangles, engine(), o);
  ASSERT_TRUE(d.ok()) << message_of(d.error());
  EXPECT_EQ(d->repair.parts, 1u);
  EXPECT_EQ(d->repair.surface_parts, 1u);
  EXPECT_NE(d->repair.surface_reason.find("not closed"), std::string::npos);
  ASSERT_EQ(d->fragments.size(), 2u);
  const SolidMesh input = solid_from_mesh(m);
  double area = 0;
  for (size_t i = 0; i < d->fragments.size(); ++i) {
    const FragmentMesh& f = d->fragments[i];
    EXPECT_FALSE(d->sealed[i]);
    EXPECT_EQ(d->volumes[i], 0);
    const SolidMesh s = solid_of(f);
    EXPECT_FALSE(check_closed(s, f.name).ok()) << f.name << " is open";
    for (uint8_t flag : f.interior) EXPECT_EQ(flag, 0);  // no caps
    const Box3 box = bounds(s);
    // The plane's normal points down (corner order): inside, behind the sheet, is the top.
    if (i == 0) {
      EXPECT_GE(box.min[1], 0.11 - 1e-6);
    } else {
      EXPECT_LE(box.max[1], 0.11 + 1e-6);
    }
    area += area_of(s);
  }
  EXPECT_NEAR(area, area_of(input), 1e-6 * area_of(input));
  // The job API's counters and stream cover surface parts too; a cancel stops the cut.
  {
    FractureProgress progress;
    std::vector<size_t> streamed;
    progress.on_fragment = [&](size_t index, const SolidMesh& f) {
      streamed.push_back(index);
      EXPECT_GT(f.triangle_count(), 0u);
    };
    DecodeFractureOptions po = o;
    po.fracture.progress = &progress;
    ASSERT_TRUE(decode_fracture(m.positions, m.triangles, engine(), po).ok());
    EXPECT_EQ(streamed, (std::vector<size_t>{0, 1}));
    EXPECT_EQ(progress.finished.load(), 2u);
    EXPECT_EQ(progress.total.load(), 2u);
    EXPECT_GE(progress.splits.load(), 1u);
    FractureProgress stop;
    stop.cancel = true;
    po.fracture.progress = &stop;
    EXPECT_EQ(decode_fracture(m.positions, m.triangles, engine(), po).status(), Status::kCancelled);
    EXPECT_EQ(stop.splits.load(), 0u);
  }
  // Explode moves the pieces apart along the plane's normal.
  o.explode = 0.1;
  Result<DecodedFracture> x = decode_fracture(m.positions, m.triangles, engine(), o);
  ASSERT_TRUE(x.ok());
  expect_same_fragments(*d, *x);
  EXPECT_GT(x->fragments[0].offset[1], 0);
  EXPECT_LT(x->fragments[1].offset[1], 0);
}

// The glTF Duck (../shared/gltf): refused as a solid ("intersects itself"). It is not made of
// separate parts: one closed, consistently oriented shell with 4 pairs of crossing triangles, so
// no exact repair makes it a solid; surface mode cuts it into open pieces.
TEST(RealWorld, GltfDuck_IsOneSelfIntersectingShellCutInSurfaceMode) {
  const std::filesystem::path path = testing::shared_path("gltf/Duck/glTF-Binary/Duck.glb");
  if (path.empty()) GTEST_SKIP() << "../shared/gltf/Duck/glTF-Binary/Duck.glb is absent: skipped";
  Result<MeshFile> loaded = MeshFile::load(path);
  ASSERT_TRUE(loaded.ok()) << message_of(loaded.error());
  Mesh m;
  m.positions.assign(loaded->positions().begin(), loaded->positions().end());
  m.triangles = loaded->mesh().triangles;
  m.instances.resize(1);
  m.instances[0].triangle_count = static_cast<uint32_t>(m.triangles.size() / 3);
  const SolidMesh input = solid_from_mesh(m);
  EXPECT_TRUE(check_closed(input).ok());
  Result<void> as_solid = check_solid(input, engine());
  ASSERT_FALSE(as_solid.ok());
  EXPECT_NE(as_solid.error().message.find("intersects itself"), std::string::npos);
  const Recipe recipe =
      plane_recipe({{{-80, 90, -70}, {100, 90, -70}, {100, 70, 60}, {-80, 70, 60}}});
  EXPECT_FALSE(encode_fracture(ref(m), recipe, engine()).ok());
  EncodeFractureOptions eo;
  eo.surface = true;
  Result<EncodeFractureReport> enc = encode_fracture(ref(m), recipe, engine(), eo);
  ASSERT_TRUE(enc.ok()) << message_of(enc.error());
  DecodeFractureOptions o;
  o.surface = true;
  Result<DecodedFracture> d = decode_fracture(m.positions, m.triangles, engine(), o);
  ASSERT_TRUE(d.ok()) << message_of(d.error());
  EXPECT_EQ(d->repair.parts, 1u);
  EXPECT_EQ(d->repair.surface_parts, 1u);
  EXPECT_FALSE(d->repair.repaired());
  EXPECT_NE(d->repair.surface_reason.find("4 pairs"), std::string::npos)
      << d->repair.surface_reason;
  ASSERT_EQ(d->fragments.size(), 3u);
  double area = 0;
  for (const FragmentMesh& f : d->fragments) {
    const SolidMesh s = solid_of(f);
    EXPECT_FALSE(check_closed(s, f.name).ok()) << f.name << " is open";
    area += area_of(s);
  }
  const double want = area_of(solid_from_mesh(m));
  EXPECT_NEAR(area, want, 1e-6 * want);
}

// Encodes and decodes `recipe` (one plane x = const) into `m` in surface mode; expects every piece
// on one side of the plane (within the record's quantization, 1.6e-4 on the cow) and the pieces'
// areas to add up to the mesh's. Returns the decoded fracture (empty on failure).
std::optional<DecodedFracture> surface_cut_along_x(Mesh& m, const Recipe& recipe, float x) {
  EncodeFractureOptions eo;
  eo.surface = true;
  Result<EncodeFractureReport> enc = encode_fracture(ref(m), recipe, engine(), eo);
  EXPECT_TRUE(enc.ok()) << message_of(enc.error());
  if (!enc.ok()) return std::nullopt;
  DecodeFractureOptions o;
  o.surface = true;
  Result<DecodedFracture> d = decode_fracture(m.positions, m.triangles, engine(), o);
  EXPECT_TRUE(d.ok()) << message_of(d.error());
  if (!d.ok()) return std::nullopt;
  EXPECT_EQ(d->repair.split_vertices, enc->repair.split_vertices);
  double area = 0;
  for (const FragmentMesh& f : d->fragments) {
    const SolidMesh s = solid_of(f);
    const Box3 b = bounds(s);
    EXPECT_TRUE(b.max[0] <= x + 1e-3 || b.min[0] >= x - 1e-3) << f.name;
    area += area_of(s);
  }
  const double want = area_of(solid_from_mesh(m));
  EXPECT_NEAR(area, want, 1e-6 * want);
  return std::move(d).value();
}

// A square sheet with a triangular hole whose apex P touches the outer border: around P two fans
// of triangles meet at the point only (a pinched, non-manifold vertex) in one edge-connected part.
// Surface mode gives P a copy per fan (split_vertices) and cuts the sheet; before, the engine could
// not hold the surface ("has a non-manifold edge or vertex") although encode_fracture() accepted it.
TEST(RealWorld, PinchedVertexOfASurface_IsCopiedPerFanAndTheSurfaceIsCut) {
  Mesh m;
  //                 O0          P              O1         O2         O3         H1         H2
  m.positions = {0, 0, 0, 1.5f, 0, 0.3f, 3, 0, 0, 3, 3, 0.4f, 0, 3, 0.2f, 1, 1, 0.5f, 2, 1, 0.1f};
  m.triangles = {0, 1, 5, 1, 2, 6, 0, 5, 4, 5, 6, 4, 6, 3, 4, 6, 2, 3};
  // Three midpoint subdivisions (384 triangles): enough bits for the record; P stays pinched.
  for (int level = 0; level < 3; ++level) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto [it, added] = mid.emplace(key, static_cast<uint32_t>(m.positions.size() / 3));
      if (added)
        for (int k = 0; k < 3; ++k)
          m.positions.push_back(0.5f * (m.positions[3 * size_t{a} + k] + m.positions[3 * size_t{b} + k]));
      return it->second;
    };
    std::vector<uint32_t> finer;
    for (size_t t = 0; t < m.triangles.size(); t += 3) {
      const uint32_t a = m.triangles[t], b = m.triangles[t + 1], c = m.triangles[t + 2];
      const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      finer.insert(finer.end(), {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca});
    }
    m.triangles = std::move(finer);
  }
  m.instances.resize(1);
  m.instances[0].triangle_count = static_cast<uint32_t>(m.triangles.size() / 3);
  const SolidMesh input = solid_from_mesh(m);
  PrepareMeshOptions po;
  po.surface = true;
  Result<PreparedMesh> prepared = prepare_mesh(input, engine(), po);
  ASSERT_TRUE(prepared.ok()) << message_of(prepared.error());
  EXPECT_EQ(prepared->report.parts, 1u);
  EXPECT_EQ(prepared->report.surface_parts, 1u);
  EXPECT_EQ(prepared->report.split_vertices, 1u);
  ASSERT_EQ(prepared->parts.size(), 1u);
  const SolidMesh& part = prepared->parts[0].mesh;
  ASSERT_EQ(part.vertex_count(), input.vertex_count() + 1);
  // The copy (the last vertex) sits where P is.
  EXPECT_EQ(part.vertex(part.vertex_count() - 1), (Vec3d{1.5, 0, 0.3f}));
  // A closed mesh has no surface part, so nothing to copy.
  {
    const SolidMesh cube = solid_from_mesh(generate::box({0, 0, 0}, {1, 1, 1}, 2));
    Result<PreparedMesh> solid = prepare_mesh(cube, engine(), po);
    ASSERT_TRUE(solid.ok());
    EXPECT_EQ(solid->report.split_vertices, 0u);
  }
  // Vertical plane x = 0.7: a strip [0, 0.7] x [0, 3] and the rest (joined around the top).
  const Recipe recipe = plane_recipe({{{0.7f, -1, -1}, {0.7f, 4, -1}, {0.7f, 4, 2}, {0.7f, -1, 2}}});
  const std::optional<DecodedFracture> d = surface_cut_along_x(m, recipe, 0.7f);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->repair.split_vertices, 1u);
  EXPECT_EQ(d->fragments.size(), 2u);
}

// The cow of ../shared has a pinched vertex (253): refused as a solid, cut in surface mode.
TEST(RealWorld, SharedCow_WithAPinchedVertexIsCutInSurfaceMode) {
  const std::filesystem::path path = testing::shared_path("meshes/cow.obj");
  if (path.empty()) GTEST_SKIP() << "../shared/meshes/cow.obj is absent: skipped";
  Mesh m;
  std::string why;
  ASSERT_TRUE(testing::read_simple_obj(path.string(), m, &why)) << why;
  const SolidMesh input = solid_from_mesh(m);
  Result<void> as_solid = check_solid(input, engine());
  ASSERT_FALSE(as_solid.ok());
  EXPECT_NE(as_solid.error().message.find("non-manifold"), std::string::npos)
      << as_solid.error().message;
  const Box3 box = bounds(input);
  const float x = static_cast<float>(0.5 * (box.min[0] + box.max[0]));
  const float y0 = static_cast<float>(box.min[1] - 1), y1 = static_cast<float>(box.max[1] + 1);
  const float z0 = static_cast<float>(box.min[2] - 1), z1 = static_cast<float>(box.max[2] + 1);
  const Recipe recipe = plane_recipe({{{x, y0, z0}, {x, y1, z0}, {x, y1, z1}, {x, y0, z1}}});
  const std::optional<DecodedFracture> d = surface_cut_along_x(m, recipe, x);
  ASSERT_TRUE(d);
  EXPECT_GE(d->repair.split_vertices, 1u);
  EXPECT_GE(d->fragments.size(), 2u);
}

}  // namespace
}  // namespace meshbits
