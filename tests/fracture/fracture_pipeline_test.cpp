// The fracture pipeline through the BooleanEngine interface, without CGAL: fracture(),
// fracture_recipe() and make_recipe_cutters() on the limited plane test engine
// (tests/testing/plane_boolean_engine.hpp), engine errors, and, when the build has CGAL
// (MESHBITS_TEST_WITH_CGAL), the same cuts through cgal_boolean_engine() for comparison.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/cutter.hpp"
#include "meshbits/fracture/fracture_recipe.hpp"
#include "meshbits/fracture/fragments.hpp"
#include "testing/generate/lathe.hpp"
#include "testing/plane_boolean_engine.hpp"
#ifdef MESHBITS_TEST_WITH_CGAL
#include "meshbits/fracture/boolean_cgal.hpp"
#endif

namespace meshbits {
namespace {

namespace gen = generate;
using testing::PlaneBooleanEngine;

const PlaneBooleanEngine kPlanes;

// The cut planes x = 0.1, y = 0.2, z = 0.3 (axis, offset); none passes through a cube(4) vertex.
constexpr std::array<std::pair<int, float>, 3> kCuts = {{{0, 0.1f}, {1, 0.2f}, {2, 0.3f}}};

SolidMesh cube() { return solid_from_mesh(gen::cube(4)); }

// A flat slab whose sheet (a square 12 units wide, facing +axis) lies in the plane coordinate
// `axis` = offset: inside is the side below.
SolidMesh slab(int axis, double offset, const Box3& box) {
  PlaneCutterParams p;
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  const double su[4] = {-6, 6, 6, -6}, sv[4] = {-6, -6, 6, 6};
  for (int k = 0; k < 4; ++k) {
    p.corners[k][axis] = offset;
    p.corners[k][u] = su[k];
    p.corners[k][v] = sv[k];
  }
  p.quality = 4;
  auto r = make_plane_cutter(p, box);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : SolidMesh{};
}

std::vector<SolidMesh> slabs(size_t count) {
  std::vector<SolidMesh> out;
  for (size_t i = 0; i < count; ++i)
    out.push_back(slab(kCuts[i].first, kCuts[i].second, bounds(cube())));
  return out;
}

Recipe flat_recipe(size_t planes) {
  Recipe r;
  for (size_t i = 0; i < planes; ++i) {
    const int axis = kCuts[i].first, u = (axis + 1) % 3, v = (axis + 2) % 3;
    PlaneCutter p;
    const float su[4] = {-3, 3, 3, -3}, sv[4] = {-3, -3, 3, 3};
    for (int k = 0; k < 4; ++k) {
      p.corners[k][static_cast<size_t>(axis)] = kCuts[i].second;
      p.corners[k][static_cast<size_t>(u)] = su[k];
      p.corners[k][static_cast<size_t>(v)] = sv[k];
    }
    p.quality = 2;
    r.planes.push_back(p);
  }
  return r;
}

using Key = std::tuple<uint64_t, uint64_t, uint64_t>;
Key key(const Vec3d& p) {
  return {std::bit_cast<uint64_t>(p[0]), std::bit_cast<uint64_t>(p[1]),
          std::bit_cast<uint64_t>(p[2])};
}

// What fracture() guarantees, checked on `fragments` of the cube cut by the first `cuts` planes.
void expect_cube_fragments(const std::vector<SolidMesh>& fragments, size_t cuts,
                           const BooleanEngine& engine) {
  const SolidMesh input = cube();
  ASSERT_EQ(fragments.size(), size_t{1} << cuts);
  const Vec3d origin{0, 0, 0};
  double sum = 0;
  std::set<Key> vertices;
  for (size_t i = 0; i < fragments.size(); ++i) {
    const SolidMesh& f = fragments[i];
    const std::string name = "fragment " + std::to_string(i);
    auto ok = check_solid(f, engine, name);
    EXPECT_TRUE(ok.ok()) << ok.error().message;
    ASSERT_EQ(f.interior.size(), f.triangle_count()) << name;
    sum += signed_volume(f, origin);
    for (size_t v = 0; v < f.vertex_count(); ++v) vertices.insert(key(f.vertex(v)));
    size_t cut_faces = 0;
    for (size_t t = 0; t < f.triangle_count(); ++t) {
      // A cut face lies in one of the cut planes; a mesh face on the cube's surface.
      const Vec3d a = f.vertex(f.triangles[3 * t]), b = f.vertex(f.triangles[3 * t + 1]),
                  c = f.vertex(f.triangles[3 * t + 2]);
      bool on_cut = false, on_surface = false;
      for (size_t k = 0; k < cuts; ++k) {
        const auto [axis, offset] = kCuts[k];
        on_cut |= a[axis] == offset && b[axis] == offset && c[axis] == offset;
      }
      for (int axis = 0; axis < 3; ++axis)
        for (double side : {-1.0, 1.0})
          on_surface |= a[axis] == side && b[axis] == side && c[axis] == side;
      if (f.interior[t]) {
        ++cut_faces;
        EXPECT_TRUE(on_cut) << name << " triangle " << t
                            << " is flagged interior off every cut plane";
      } else {
        EXPECT_TRUE(on_surface) << name << " triangle " << t
                                << " is a mesh face off the cube's surface";
      }
    }
    EXPECT_GT(cut_faces, 0u) << name << " has no cut face";
  }
  const double volume = signed_volume(input, origin);
  EXPECT_DOUBLE_EQ(volume, 8.0);
  EXPECT_LE(std::fabs(sum - volume) / volume, 1e-9) << sum << " vs " << volume;
  // Every input vertex (among them the 8 corners) is in some fragment, bit-exact.
  for (size_t v = 0; v < input.vertex_count(); ++v)
    EXPECT_TRUE(vertices.count(key(input.vertex(v)))) << "input vertex " << v << " lost or moved";
  for (int corner = 0; corner < 8; ++corner)
    EXPECT_TRUE(vertices.count(
        key({corner & 1 ? 1.0 : -1.0, corner & 2 ? 1.0 : -1.0, corner & 4 ? 1.0 : -1.0})));
}

void expect_same_bytes(const std::vector<SolidMesh>& a, const std::vector<SolidMesh>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].positions, b[i].positions) << "fragment " << i;
    EXPECT_EQ(a[i].triangles, b[i].triangles) << "fragment " << i;
    EXPECT_EQ(a[i].interior, b[i].interior) << "fragment " << i;
  }
}

#ifdef MESHBITS_TEST_WITH_CGAL
std::vector<double> volumes(const std::vector<SolidMesh>& fragments) {
  std::vector<double> v;
  for (const SolidMesh& f : fragments) v.push_back(signed_volume(f, {0, 0, 0}));
  return v;
}
#endif

// --- the test engine itself ---------------------------------------------------------------------

TEST(PlaneTestEngine, CollinearityTestIsExact) {
  // 3 * 0.1 rounds up: (0.30000000000000004, 0.1) is not on the line through (0, 0) and (3, 1),
  // though the double-precision cross product is 0.
  const Vec3d o{0, 0, 0}, d{3, 1, 0}, off{3 * 0.1, 0.1, 0};
  EXPECT_EQ(d[0] * off[1] - d[1] * off[0], 0.0);
  EXPECT_FALSE(kPlanes.is_degenerate_triangle(o, d, off));
  EXPECT_TRUE(kPlanes.is_degenerate_triangle({1, 2, 3}, {2, 4, 6}, {4, 8, 12}));
  EXPECT_TRUE(kPlanes.is_degenerate_triangle({0.1, 0.2, 0.3}, {0.1, 0.2, 0.3}, {5, 6, 7}));
  EXPECT_TRUE(kPlanes.is_degenerate_triangle({1e8 + 0.5, -3, 0.25}, {1e8 + 1.5, -2, 0.75},
                                             {1e8 + 3.5, 0, 1.75}));
  EXPECT_FALSE(kPlanes.is_degenerate_triangle({1e8 + 0.5, -3, 0.25}, {1e8 + 1.5, -2, 0.75},
                                              {1e8 + 3.5, 0, std::nextafter(1.75, 2.0)}));
  EXPECT_TRUE(kPlanes.is_degenerate_triangle({1e-300, 0, 0}, {2e-300, 0, 0}, {3e-300, 0, 0}));
  EXPECT_FALSE(kPlanes.is_degenerate_triangle({0, 0, 0}, {1, 0, 0}, {0, 1e-300, 0}));
#ifdef MESHBITS_TEST_WITH_CGAL
  EXPECT_FALSE(cgal_boolean_engine().is_degenerate_triangle(o, d, off));
#endif
}

TEST(PlaneTestEngine, FindsThePairsOfAPiercedCubeLikeCgal) {
  const SolidMesh c = cube();
  const PositionSet all(c);
  for (const PositionSet* fixed : {static_cast<const PositionSet*>(nullptr), &all}) {
    auto pairs = kPlanes.find_self_intersections(c, fixed);
    ASSERT_TRUE(pairs.ok()) << pairs.error().message;
    EXPECT_TRUE(pairs->empty());
  }
  EXPECT_TRUE(check_solid(c, kPlanes, "cube").ok());
  SolidMesh bad = c;  // the centre of the +z face pulled out through the -z face
  for (size_t v = 0; v < bad.vertex_count(); ++v)
    if (bad.vertex(v) == Vec3d{0, 0, 1}) bad.positions[3 * v + 2] = -1.5;
  auto full = kPlanes.find_self_intersections(bad);
  auto local = kPlanes.find_self_intersections(bad, &all);
  ASSERT_TRUE(full.ok() && local.ok());
  EXPECT_FALSE(full->empty());
  EXPECT_EQ(*full, *local);
  EXPECT_TRUE(std::is_sorted(full->begin(), full->end()));
  auto refused = check_solid(bad, kPlanes, "pierced cube");
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("intersects itself"), std::string::npos)
      << refused.error().message;
#ifdef MESHBITS_TEST_WITH_CGAL
  EXPECT_EQ(*full, *cgal_boolean_engine().find_self_intersections(bad));
#endif
}

TEST(PlaneTestEngine, SplitsACubeExactlyAlongAFlatSlab) {
  const SolidMesh c = cube();
  auto parts = kPlanes.split(c, slab(0, 0.1, bounds(c)));
  ASSERT_TRUE(parts.ok()) << parts.error().message;
  // The slab's sheet lies at x = 0.1f: the plane builder rounds its vertices to float32.
  const double x = double{0.1f};
  EXPECT_DOUBLE_EQ(signed_volume(parts->inside, {0, 0, 0}), (1 + x) * 4);   // x <= 0.1f
  EXPECT_DOUBLE_EQ(signed_volume(parts->outside, {0, 0, 0}), (1 - x) * 4);  // x >= 0.1f
  EXPECT_TRUE(check_solid(parts->inside, kPlanes, "inside").ok());
  EXPECT_TRUE(check_solid(parts->outside, kPlanes, "outside").ok());
}

TEST(PlaneTestEngine, RefusesWhatItCannotCutExactly) {
  const SolidMesh c = cube();
  // A non-convex mesh.
  const SolidMesh vase = solid_from_mesh(gen::vase());
  auto r1 = kPlanes.split(vase, slab(1, 0.05, bounds(vase)));
  ASSERT_FALSE(r1.ok());
  EXPECT_EQ(r1.error().status, Status::kUnsupported);
  EXPECT_NE(r1.error().message.find("not convex"), std::string::npos) << r1.error().message;
  // A cutter that is not flat where it meets the mesh (a cylinder).
  CylinderCutterParams cyl;
  cyl.center0 = {0, 0, -2};
  cyl.center1 = {0, 0, 2};
  cyl.radius0 = cyl.radius1 = 0.5;
  cyl.segments = 12;
  auto cylinder = make_cylinder_cutter(cyl);
  ASSERT_TRUE(cylinder.ok());
  auto r2 = kPlanes.split(c, *cylinder);
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.error().message.find("plane test engine"), std::string::npos);
  // Through fracture(): the engine's refusal is the error, with the cutter named.
  auto r3 = fracture(c, std::vector<SolidMesh>{*cylinder}, kPlanes);
  ASSERT_FALSE(r3.ok());
  EXPECT_EQ(r3.error().status, Status::kUnsupported);
  EXPECT_EQ(r3.error().message.rfind("cutter 0: plane test engine", 0), 0u) << r3.error().message;
  // A sheet that does not cover the cross-section (its walls would cut too).
  PlaneCutterParams small;
  small.corners = {Vec3d{0.1, -0.5, -0.5}, Vec3d{0.1, 0.5, -0.5}, Vec3d{0.1, 0.5, 0.5},
                   Vec3d{0.1, -0.5, 0.5}};
  small.quality = 2;
  auto small_slab = make_plane_cutter(small, bounds(c));
  ASSERT_TRUE(small_slab.ok());
  EXPECT_FALSE(kPlanes.split(c, *small_slab).ok());
}

// --- fracture() through the interface -----------------------------------------------------------

TEST(FracturePipeline, CubeByOneTwoThreeFlatPlanesGivesTwoFourEightSealedPieces) {
  for (size_t cuts = 1; cuts <= 3; ++cuts) {
    SCOPED_TRACE(std::to_string(cuts) + " planes");
    const std::vector<SolidMesh> cutters = slabs(cuts);
    FractureOptions one;
    one.threads = 1;
    auto a = fracture(cube(), cutters, kPlanes, one);
    ASSERT_TRUE(a.ok()) << a.error().message;
    expect_cube_fragments(*a, cuts, kPlanes);
    FractureOptions two;  // parallel at every size
    two.threads = 2;
    two.parallel_min_triangles = 0;
    auto b = fracture(cube(), cutters, kPlanes, two);
    ASSERT_TRUE(b.ok()) << b.error().message;
    expect_same_bytes(*a, *b);
  }
}

TEST(FracturePipeline, FullChecksOfInputCuttersAndFragmentsPass) {
  FractureOptions o;
  o.check_fragments = true;  // check_solid() of every fragment, through the engine
  auto r = fracture(cube(), slabs(3), kPlanes, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->size(), 8u);
}

TEST(FracturePipeline, RecipeOfThreeFlatPlanesGivesEightPieces) {
  const SolidMesh c = cube();
  for (size_t planes = 1; planes <= 3; ++planes) {
    SCOPED_TRACE(std::to_string(planes) + " recipe planes");
    const Recipe recipe = flat_recipe(planes);
    auto cutters = make_recipe_cutters(recipe, c);  // flat convex planes: no engine needed
    ASSERT_TRUE(cutters.ok()) << cutters.error().message;
    ASSERT_EQ(cutters->solids.size(), planes);
    EXPECT_EQ(cutters->elements[planes - 1], "planes[" + std::to_string(planes - 1) + "]");
    RecipeCutterOptions full;
    full.full_check = true;
    full.engine = &kPlanes;
    auto checked = make_recipe_cutters(recipe, c, full);
    ASSERT_TRUE(checked.ok()) << checked.error().message;
    for (size_t i = 0; i < planes; ++i)
      EXPECT_EQ(checked->solids[i].positions, cutters->solids[i].positions);

    FractureRecipeOptions one;
    one.fracture.threads = 1;
    auto a = fracture_recipe(c, recipe, kPlanes, one);
    ASSERT_TRUE(a.ok()) << a.error().message;
    expect_cube_fragments(*a, planes, kPlanes);
    FractureRecipeOptions two;
    two.fracture.threads = 2;
    two.fracture.parallel_min_triangles = 0;
    auto b = fracture_with_recipe_cutters(c, *cutters, kPlanes, two.fracture);
    ASSERT_TRUE(b.ok()) << b.error().message;
    expect_same_bytes(*a, *b);
#ifdef MESHBITS_TEST_WITH_CGAL
    // The same recipe through CGAL: the same pieces in the same order, the same volumes.
    auto g = fracture_recipe(c, recipe, cgal_boolean_engine());
    ASSERT_TRUE(g.ok()) << g.error().message;
    expect_cube_fragments(*g, planes, cgal_boolean_engine());
    const std::vector<double> vt = volumes(*a), vc = volumes(*g);
    ASSERT_EQ(vt.size(), vc.size());
    for (size_t i = 0; i < vt.size(); ++i) EXPECT_NEAR(vt[i], vc[i], 1e-9 * 8) << "fragment " << i;
#endif
  }
}

TEST(FracturePipeline, RecipeCuttersNeedAnEngineOnlyForFullCheckAndNonConvexQuads) {
  const SolidMesh c = cube();
  RecipeCutterOptions full;
  full.full_check = true;  // without an engine
  auto r1 = make_recipe_cutters(flat_recipe(1), c, full);
  ASSERT_FALSE(r1.ok());
  EXPECT_EQ(r1.error().status, Status::kInvalidArgument);
  // A dart-shaped (non-convex) quad: its slab may fold, and only an engine can check that.
  Recipe dart = flat_recipe(1);
  dart.planes[0].corners[2] = {0.1f, -2, -2};
  auto r2 = make_recipe_cutters(dart, c);
  ASSERT_FALSE(r2.ok());
  EXPECT_EQ(r2.error().status, Status::kInvalidArgument);
  EXPECT_NE(r2.error().message.find("not convex"), std::string::npos) << r2.error().message;
  EXPECT_EQ(r2.error().message.rfind("planes[0]: ", 0), 0u) << r2.error().message;
}

// --- engine errors ------------------------------------------------------------------------------

// The plane engine with one operation made to fail.
class FailingEngine final : public BooleanEngine {
 public:
  enum class Fail { kSplit, kSelfIntersections };
  explicit FailingEngine(Fail fail) : fail_(fail) {}
  const char* name() const noexcept override { return "failing"; }
  Result<SplitResult> split(const SolidMesh& mesh, const SolidMesh& cutter) const override {
    if (fail_ == Fail::kSplit) return Error{Status::kUnsupported, "fake engine: split refused"};
    return kPlanes.split(mesh, cutter);
  }
  Result<std::vector<std::pair<uint32_t, uint32_t>>> find_self_intersections(
      const SolidMesh& solid, const PositionSet* fixed = nullptr) const override {
    if (fail_ == Fail::kSelfIntersections)
      return Error{Status::kInvalidMesh, "fake engine: test refused"};
    return kPlanes.find_self_intersections(solid, fixed);
  }
  bool is_degenerate_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c) const override {
    return kPlanes.is_degenerate_triangle(a, b, c);
  }

 private:
  Fail fail_;
};

TEST(FracturePipeline, EngineErrorsAreReturnedNotFragments) {
  const FailingEngine split_fails(FailingEngine::Fail::kSplit);
  auto r1 = fracture(cube(), slabs(2), split_fails);
  ASSERT_FALSE(r1.ok());
  EXPECT_EQ(r1.error().status, Status::kUnsupported);
  EXPECT_EQ(r1.error().message, "cutter 0: fake engine: split refused");
  auto r2 = fracture_recipe(cube(), flat_recipe(2), split_fails);
  ASSERT_FALSE(r2.ok());
  EXPECT_EQ(r2.error().message, "planes[0] (cutter 0): fake engine: split refused");

  const FailingEngine test_fails(FailingEngine::Fail::kSelfIntersections);
  // check_solid() of the input: the cube is proved proper without the engine (proper_pairs.hpp),
  // so the engine's test runs only for a mesh the proof cannot pass, here two overlapping cubes.
  // (The cube passes its check and fails at the first fragment's repair, which needs the engine.)
  auto proved = fracture(cube(), slabs(1), test_fails);
  ASSERT_FALSE(proved.ok());
  EXPECT_EQ(proved.error().message, "fragment 0: fake engine: test refused");
  SolidMesh overlapping = cube();
  {
    const SolidMesh second = cube();
    const auto base = static_cast<uint32_t>(overlapping.vertex_count());
    for (size_t i = 0; i < second.positions.size(); ++i)
      overlapping.positions.push_back(second.positions[i] + (i % 3 == 0 ? 0.5 : 0.25));
    for (uint32_t v : second.triangles) overlapping.triangles.push_back(base + v);
  }
  auto r3 = fracture(overlapping, slabs(1), test_fails);
  ASSERT_FALSE(r3.ok());
  EXPECT_EQ(r3.error().status, Status::kInvalidMesh);
  EXPECT_EQ(r3.error().message, "mesh: fake engine: test refused");
  FractureOptions unchecked;  // then the repair of the first fragment
  unchecked.check_input = false;
  unchecked.check_cutters = false;
  auto r4 = fracture(cube(), slabs(1), test_fails, unchecked);
  ASSERT_FALSE(r4.ok());
  EXPECT_EQ(r4.error().message, "fragment 0: fake engine: test refused");
}

}  // namespace
}  // namespace meshbits
