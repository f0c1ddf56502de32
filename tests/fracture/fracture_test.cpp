// Tests of the fracture geometry: generators, marching cubes, cutter solids, split, fragments.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <algorithm>
#include <array>

#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/cutter.hpp"
#include "meshbits/fracture/fragments.hpp"
#include "meshbits/fracture/marching_cubes.hpp"
#include "testing/generate/lathe.hpp"
#include "testing/simple_obj.hpp"

namespace meshbits {
namespace {

const BooleanEngine& cgal = cgal_boolean_engine();

namespace gen = generate;
using Cutters = std::vector<SolidMesh>;

#ifdef MESHBITS_SANITIZE
constexpr uint32_t kSphereSegments = 24, kSphereStacks = 12;
#else
constexpr uint32_t kSphereSegments = 96, kSphereStacks = 48;
#endif

double triangle_area(const SolidMesh& m, size_t t) {
  const Vec3d a = m.vertex(m.triangles[3 * t]), b = m.vertex(m.triangles[3 * t + 1]), c = m.vertex(m.triangles[3 * t + 2]);
  const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  return 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}
double interior_area(const SolidMesh& m) {
  double a = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    if (m.is_interior(t)) a += triangle_area(m, t);
  return a;
}
// Euler characteristic V - E + F of a closed triangle mesh (E = 3F/2).
int64_t euler_characteristic(const SolidMesh& m) {
  std::set<uint32_t> used(m.triangles.begin(), m.triangles.end());
  return static_cast<int64_t>(used.size()) - static_cast<int64_t>(m.triangle_count()) / 2;
}

SolidMesh sphere_solid(uint32_t segments = kSphereSegments, uint32_t stacks = kSphereStacks) {
  return solid_from_mesh(gen::sphere(segments, stacks));
}

SolidMesh plane_cutter(const Box3& box, Vec3d point, Vec3d normal, uint32_t quality,
                       std::function<double(double, double)> displacement = {},
                       bool round_to_float = true) {
  // A square of side 4x the box diagonal centred at `point`, facing `normal`.
  const double len = std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  for (double& c : normal) c /= len;
  Vec3d helper = std::fabs(normal[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
  Vec3d u{normal[1] * helper[2] - normal[2] * helper[1], normal[2] * helper[0] - normal[0] * helper[2],
          normal[0] * helper[1] - normal[1] * helper[0]};
  const double ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (double& c : u) c /= ul;
  const Vec3d v{normal[1] * u[2] - normal[2] * u[1], normal[2] * u[0] - normal[0] * u[2], normal[0] * u[1] - normal[1] * u[0]};
  const double h = 2 * box.diagonal();
  PlaneCutterParams p;
  const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
  for (int k = 0; k < 4; ++k)
    for (int a = 0; a < 3; ++a) p.corners[k][a] = point[a] + h * (su[k] * u[a] + sv[k] * v[a]);
  p.quality = quality;
  p.displacement = std::move(displacement);
  p.round_to_float = round_to_float;
  auto r = make_plane_cutter(p, box);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : SolidMesh{};
}

// The properties every fracture result must have (see fragments.hpp). Volumes are computed in
// double from the fragments' coordinates as returned (float32 values unless round_to_float is off).
void expect_sealed_partition(const SolidMesh& input, const std::vector<SolidMesh>& fragments, bool floats = true) {
  const Vec3d origin = bounds(input).center();
  const double v_in = signed_volume(input, origin);
  double v_sum = 0;
  for (size_t i = 0; i < fragments.size(); ++i) {
    const SolidMesh& f = fragments[i];
    auto ok = check_solid(f, cgal, "fragment " + std::to_string(i));
    EXPECT_TRUE(ok.ok()) << ok.error().message;
    EXPECT_EQ(f.interior.size(), f.triangle_count());
    if (floats) {
      for (double c : f.positions) ASSERT_EQ(c, double{static_cast<float>(c)}) << "fragment " << i << " is not float32";
    }
    v_sum += signed_volume(f, origin);
  }
  EXPECT_LE(std::fabs(v_sum - v_in) / v_in, 1e-6) << v_sum << " vs " << v_in;
  // Every input vertex used by a triangle is in some fragment, bit-exact (as double, hence as float).
  std::set<std::tuple<uint64_t, uint64_t, uint64_t>> out;
  for (const SolidMesh& f : fragments)
    for (size_t v = 0; v < f.vertex_count(); ++v)
      out.emplace(std::bit_cast<uint64_t>(f.positions[3 * v]), std::bit_cast<uint64_t>(f.positions[3 * v + 1]),
                  std::bit_cast<uint64_t>(f.positions[3 * v + 2]));
  size_t missing = 0;
  for (uint32_t v : std::set<uint32_t>(input.triangles.begin(), input.triangles.end()))
    missing += !out.count({std::bit_cast<uint64_t>(input.positions[3 * v]), std::bit_cast<uint64_t>(input.positions[3 * v + 1]),
                           std::bit_cast<uint64_t>(input.positions[3 * v + 2])});
  EXPECT_EQ(missing, 0u);
}

std::vector<SolidMesh> fracture_ok(const SolidMesh& mesh, const std::vector<SolidMesh>& cutters,
                                   FractureOptions options = {}) {
  auto r = fracture(mesh, cutters, cgal, options);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : std::vector<SolidMesh>{};
}

// --- generators ---------------------------------------------------------------------------------

TEST(Generators, AreClosedOutwardAndFreeOfSelfIntersections) {
  const std::pair<const char*, Mesh> meshes[] = {{"sphere", gen::sphere(48, 24)}, {"cube", gen::cube(8)},
                                                 {"log", gen::log(48)},           {"vase", gen::vase()},
                                                 {"bulb", gen::bulb()}};
  for (const auto& [name, mesh] : meshes) {
    const SolidMesh s = solid_from_mesh(mesh);
    EXPECT_EQ(s.vertex_count(), mesh.vertex_count()) << name << ": generators weld their vertices";
    auto ok = check_solid(s, cgal, name);
    EXPECT_TRUE(ok.ok()) << ok.error().message;
    const Box3 b = bounds(s);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(b.min[a], -1.0) << name;
      EXPECT_LE(b.max[a], 1.0) << name;
    }
  }
}

TEST(Generators, VolumesMatchAnalyticShapes) {
  EXPECT_EQ(signed_volume(solid_from_mesh(gen::cube(8))), 8.0);  // exact: every coordinate is k/8
  const double sphere = signed_volume(solid_from_mesh(gen::sphere(480, 181)));
  EXPECT_NEAR(sphere, 4.0 / 3.0 * std::numbers::pi, 2e-4 * sphere);  // inscribed polyhedron, h^2 error
  const double log = signed_volume(solid_from_mesh(gen::log(48)));
  EXPECT_NEAR(log, std::numbers::pi * 0.09 * 2, 0.003 * log);
  EXPECT_EQ(gen::sphere(480, 181).triangle_count(), 172800u);
}

TEST(Generators, BulbCapSpansTopOfBox) {
  const SolidMesh bulb = solid_from_mesh(gen::bulb());
  // Vertices with y >= 0.6 are the cap: radius exactly 0.3 on its side (or less on its top).
  for (size_t v = 0; v < bulb.vertex_count(); ++v) {
    const Vec3d p = bulb.vertex(v);
    if (p[1] >= 0.6 + 1e-6) {
      EXPECT_LE(std::hypot(p[0], p[2]), 0.3 + 1e-6);
    }
  }
  EXPECT_EQ(bounds(bulb).max[1], 1.0);
}

TEST(Generators, CommittedMeshFilesAreTheGeneratorsOutputBitExact) {
  const std::pair<const char*, Mesh> meshes[] = {{"sphere.obj", gen::sphere(48, 24)}, {"cube.obj", gen::cube(8)},
                                                 {"log.obj", gen::log(48)},           {"vase.obj", gen::vase(48, 48)},
                                                 {"bulb.obj", gen::bulb(48, 40)}};
  for (const auto& [name, mesh] : meshes) {
    const std::string path = std::string(MESHBITS_DATA_DIR) + "/meshes/" + name;
    Mesh read;
    std::string why;
    ASSERT_TRUE(testing::read_simple_obj(path, read, &why)) << why << " (run meshbits_generate_meshes)";
    ASSERT_EQ(read.positions.size(), mesh.positions.size()) << name;
    for (size_t i = 0; i < read.positions.size(); ++i)
      ASSERT_EQ(std::bit_cast<uint32_t>(read.positions[i]), std::bit_cast<uint32_t>(mesh.positions[i])) << name << " " << i;
    EXPECT_EQ(read.triangles, mesh.triangles) << name;
    EXPECT_LT(std::filesystem::file_size(path), 300u * 1024u) << name;
  }
}

// --- marching cubes -----------------------------------------------------------------------------

ScalarGrid sample(uint32_t n, const std::function<double(double, double, double)>& f) {
  ScalarGrid g;
  g.nx = g.ny = g.nz = n;
  g.origin = {-1, -1, -1};
  g.spacing = 2.0 / (n - 1);
  for (uint32_t k = 0; k < n; ++k)
    for (uint32_t j = 0; j < n; ++j)
      for (uint32_t i = 0; i < n; ++i) g.values.push_back(f(-1 + g.spacing * i, -1 + g.spacing * j, -1 + g.spacing * k));
  return g;
}

TEST(MarchingCubes, SphereFieldGivesClosedSolidWithSphereVolume) {
  const SolidMesh m = marching_cubes(sample(40, [](double x, double y, double z) { return 0.8 - std::sqrt(x * x + y * y + z * z); }), 0);
  auto ok = check_solid(m, cgal, "marching cubes sphere");
  EXPECT_TRUE(ok.ok()) << ok.error().message;
  const double expected = 4.0 / 3.0 * std::numbers::pi * 0.512;
  EXPECT_NEAR(signed_volume(m), expected, 0.01 * expected);
  EXPECT_EQ(connected_components(m).size(), 1u);
  EXPECT_EQ(euler_characteristic(m), 2);
}

TEST(MarchingCubes, RegionTouchingTheGridIsClosedByThePadding) {
  // Everything inside: the surface is the box half a cell beyond the samples.
  const uint32_t n = 9;
  const SolidMesh m = marching_cubes(sample(n, [](double, double, double) { return 1.0; }), 0);
  auto ok = check_solid(m, cgal, "full grid");
  EXPECT_TRUE(ok.ok()) << ok.error().message;
  const double half = 1 + 1.0 / (n - 1);
  const Box3 b = bounds(m);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(b.min[a], -half, 1e-12);
    EXPECT_NEAR(b.max[a], half, 1e-12);
  }
  // Between the sampled cube and the padded box (the tetrahedral interpolation bevels its edges).
  EXPECT_GT(signed_volume(m), 8.0);
  EXPECT_LT(signed_volume(m), 8 * half * half * half);
}

TEST(MarchingCubes, SaddlesAndThinFeaturesStayManifold) {
  // A noisy field with many saddles and samples exactly at the threshold.
  const SolidMesh m = marching_cubes(
      sample(24, [](double x, double y, double z) { return std::round(4 * std::sin(7 * x) * std::cos(5 * y) * std::sin(6 * z + x)) / 4; }), 0);
  auto ok = check_solid(m, cgal, "saddle field");
  EXPECT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_GT(connected_components(m).size(), 1u);
}

TEST(MarchingCubes, NoSampleInsideGivesEmptyMesh) {
  EXPECT_EQ(marching_cubes(sample(5, [](double, double, double) { return -1.0; }), 0).triangle_count(), 0u);
}

TEST(MarchingCubes, TriangleCountQueryEqualsTheBuiltSurface) {
  const std::vector<ScalarGrid> grids = {
      sample(40,
             [](double x, double y, double z) { return 0.8 - std::sqrt(x * x + y * y + z * z); }),
      sample(9, [](double, double, double) { return 1.0; }),
      sample(24,
             [](double x, double y, double z) {
               return std::round(4 * std::sin(7 * x) * std::cos(5 * y) * std::sin(6 * z + x)) / 4;
             }),
      sample(5, [](double, double, double) { return -1.0; })};
  for (const ScalarGrid& g : grids)
    EXPECT_EQ(marching_cubes_triangle_count(g, 0), marching_cubes(g, 0).triangle_count());
}

// --- cutters ------------------------------------------------------------------------------------

TEST(Cutters, TriangleBudgetIsCheckedBeforeTheCutterIsBuilt) {
  Box3 box;
  box.extend({-1, -1, -1});
  box.extend({1, 1, 1});
  PlaneCutterParams p;
  p.corners = {Vec3d{-2, -2, 0.25}, Vec3d{2, -2, 0.25}, Vec3d{2, 2, 0.25}, Vec3d{-2, 2, 0.25}};
  p.quality = 8;
  const auto full = make_plane_cutter(p, box);
  ASSERT_TRUE(full.ok());
  p.max_triangles = full->triangle_count();
  EXPECT_TRUE(make_plane_cutter(p, box).ok()) << "exactly the budget";
  p.max_triangles = full->triangle_count() - 1;
  auto over = make_plane_cutter(p, box);
  ASSERT_FALSE(over.ok());
  EXPECT_EQ(over.status(), Status::kInvalidArgument);
  EXPECT_NE(over.error().message.find("more than the allowed " + std::to_string(p.max_triangles)),
            std::string::npos)
      << over.error().message;
  // A sheet smaller than the mesh gets tall walls (up to 4 x quality rows): counted before they are
  // built.
  p.corners = {Vec3d{-0.5, -0.5, 0.25}, Vec3d{0.5, -0.5, 0.25}, Vec3d{0.5, 0.5, 0.25},
               Vec3d{-0.5, 0.5, 0.25}};
  p.max_triangles = 2 * 8 * 8 + 12 * 8;  // what a sheet with one row of walls has
  auto walls = make_plane_cutter(p, box);
  ASSERT_FALSE(walls.ok());
  EXPECT_NE(walls.error().message.find("rows of walls"), std::string::npos)
      << walls.error().message;

  VolumeCutterParams v;
  v.quality = 24;
  v.field = [](double x, double y, double z) { return 0.8 - std::sqrt(x * x + y * y + z * z); };
  const auto sphere = make_volume_cutter(v);
  ASSERT_TRUE(sphere.ok());
  v.max_triangles = sphere->triangle_count();
  EXPECT_TRUE(make_volume_cutter(v).ok());
  v.max_triangles = sphere->triangle_count() - 1;
  auto big = make_volume_cutter(v);
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.error().message.find("volumetric cutter: it would have " +
                                     std::to_string(sphere->triangle_count())),
            std::string::npos)
      << big.error().message;
}

TEST(Cutters, PlaneSlabIsClosedAndExtendsBehindTheMeshBox) {
  Box3 box;
  box.extend({-1, -1, -1});
  box.extend({1, 1, 1});
  PlaneCutterParams p;
  p.corners = {Vec3d{-2, -2, 0.25}, Vec3d{2, -2, 0.25}, Vec3d{2, 2, 0.25}, Vec3d{-2, 2, 0.25}};  // normal +z
  p.quality = 8;
  auto r = make_plane_cutter(p, box);
  ASSERT_TRUE(r.ok()) << r.error().message;
  auto ok = check_solid(*r, cgal, "slab");
  EXPECT_TRUE(ok.ok()) << ok.error().message;
  const Box3 b = bounds(*r);
  EXPECT_EQ(b.max[2], 0.25);                   // the sheet
  EXPECT_LT(b.min[2], -1 - 0.01 * box.diagonal() + 1e-12);  // the back cap: behind the box, inside = -n
  EXPECT_NEAR(signed_volume(*r), 16 * (0.25 - b.min[2]), 1e-9);
}

TEST(Cutters, DisplacedPlaneFollowsDisplacementAlongNormal) {
  Box3 box;
  box.extend({-1, -1, -1});
  box.extend({1, 1, 1});
  PlaneCutterParams p;
  p.corners = {Vec3d{-2, -2, 0}, Vec3d{2, -2, 0}, Vec3d{2, 2, 0}, Vec3d{-2, 2, 0}};
  p.quality = 16;
  p.displacement = [](double u, double v) { return 0.1 * u * v; };
  auto r = make_plane_cutter(p, box);
  ASSERT_TRUE(r.ok());
  // Sheet vertex (i, j) = j * 17 + i.
  const Vec3d corner = r->vertex(16 * 17 + 16);  // u = v = 1
  EXPECT_EQ(corner[2],
            double{0.1f});  // the builder rounds its vertices to float32 (proved safe here)
  for (double c : r->positions) EXPECT_EQ(c, double{static_cast<float>(c)});
  auto ok = check_solid(*r, cgal, "displaced slab");
  EXPECT_TRUE(ok.ok()) << ok.error().message;
}

TEST(Cutters, CylindersAndConesAreClosedSolids) {
  CylinderCutterParams c;
  c.center0 = {0.1, -2, 0};
  c.center1 = {0.1, 2, 0.2};
  c.radius0 = 0.3;
  c.radius1 = 0.3;
  c.segments = 32;
  auto r = make_cylinder_cutter(c);
  ASSERT_TRUE(r.ok()) << r.error().message;
  auto ok = check_solid(*r, cgal, "cylinder");
  EXPECT_TRUE(ok.ok()) << ok.error().message;
  const double length = std::sqrt(16 + 0.04);
  const double polygon = 0.5 * 32 * 0.09 * std::sin(2 * std::numbers::pi / 32);  // inscribed 32-gon
  // Vertices rounded to float32 (half an ulp, ~1e-8 here): the volume moves by ~1e-8.
  EXPECT_NEAR(signed_volume(*r), polygon * length, 1e-7);
  for (double x : r->positions) EXPECT_EQ(x, double{static_cast<float>(x)});
  c.radius1 = 0;  // a cone
  c.displacement = [](double angle, double t) { return 0.02 * std::sin(3 * angle) * (1 - t); };
  auto cone = make_cylinder_cutter(c);
  ASSERT_TRUE(cone.ok()) << cone.error().message;
  auto ok_cone = check_solid(*cone, cgal, "cone");
  EXPECT_TRUE(ok_cone.ok()) << ok_cone.error().message;
}

TEST(Cutters, BadParametersGiveClearErrors) {
  CylinderCutterParams c;
  c.center1 = c.center0;
  auto r = make_cylinder_cutter(c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("coincide"), std::string::npos);
  VolumeCutterParams v;
  v.field = [](double, double, double) { return -1.0; };
  auto e = make_volume_cutter(v);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("empty"), std::string::npos);
  PlaneCutterParams p;  // all corners at the origin
  Box3 box;
  box.extend({0, 0, 0});
  box.extend({1, 1, 1});
  auto z = make_plane_cutter(p, box);
  ASSERT_FALSE(z.ok());
  EXPECT_EQ(z.status(), Status::kInvalidArgument);
}

// --- fragments ----------------------------------------------------------------------------------

TEST(Fragments, CubeAndPlaneThroughItGiveTwo) {
  const SolidMesh cube = solid_from_mesh(gen::cube(4));
  const auto frags = fracture_ok(cube, {plane_cutter(bounds(cube), {0, 0, 0.1}, {0, 0, 1}, 16)});
  ASSERT_EQ(frags.size(), 2u);
  expect_sealed_partition(cube, frags);
  // Inside (below z = 0.1) first, then outside; each has one 2x2 interior face.
  EXPECT_NEAR(signed_volume(frags[0]), 4 * 1.1, 1e-6);  // z = 0.1 rounded to float32
  EXPECT_NEAR(signed_volume(frags[1]), 4 * 0.9, 1e-6);
  EXPECT_NEAR(interior_area(frags[0]), 4, 1e-12);
  EXPECT_NEAR(interior_area(frags[1]), 4, 1e-12);
}

TEST(Fragments, TwoCrossingPlanesThroughACubeGiveFour) {
  const SolidMesh cube = solid_from_mesh(gen::cube(4));
  const Box3 box = bounds(cube);
  const auto frags = fracture_ok(cube, {plane_cutter(box, {0.1, 0, 0}, {1, 0.2, 0}, 16),
                                        plane_cutter(box, {0, 0, -0.2}, {0.1, 0, 1}, 16)});
  ASSERT_EQ(frags.size(), 4u);
  expect_sealed_partition(cube, frags);
}

TEST(Fragments, SphereAndCylinderThroughItGivePlugAndPiercedShell) {
  const SolidMesh sphere = sphere_solid();
  CylinderCutterParams c;
  c.center0 = {0.05, -1.5, 0.02};
  c.center1 = {0.05, 1.5, 0.02};
  c.radius0 = c.radius1 = 0.3;
  c.segments = 64;
  auto cyl = make_cylinder_cutter(c);
  ASSERT_TRUE(cyl.ok());
  const auto frags = fracture_ok(sphere, {*cyl});
  ASSERT_EQ(frags.size(), 2u);
  expect_sealed_partition(sphere, frags);
  EXPECT_EQ(euler_characteristic(frags[0]), 2);  // the plug: a ball
  EXPECT_EQ(euler_characteristic(frags[1]), 0);  // the shell with a tunnel: a torus
  EXPECT_LT(signed_volume(frags[0]), signed_volume(frags[1]));
}

TEST(Fragments, DisplacedPlaneCutIsSealed) {
  const SolidMesh sphere = sphere_solid();
  const auto frags = fracture_ok(
      sphere, {plane_cutter(bounds(sphere), {0.05, 0.1, 0}, {0.2, 1, 0.1}, 48,
                            [](double u, double v) { return 0.04 * std::sin(9 * u) * std::cos(7 * v); })});
  ASSERT_GE(frags.size(), 2u);
  expect_sealed_partition(sphere, frags);
}

TEST(Fragments, VolumetricCutIsSealed) {
  const SolidMesh sphere = sphere_solid();
  VolumeCutterParams v;
  v.field = [](double x, double y, double z) {
    return 0.6 - std::sqrt(x * x + y * y + z * z) + 0.1 * std::sin(5 * x + 1) * std::cos(4 * y) * std::sin(3 * z + 2);
  };
  v.quality = 20;
  v.position = {0.6, 0.3, 0.1};
  v.scale = 0.7;
  v.euler = {0.3, 0.5, 0.7};
  auto cutter = make_volume_cutter(v);
  ASSERT_TRUE(cutter.ok()) << cutter.error().message;
  const auto frags = fracture_ok(sphere, {*cutter});
  ASSERT_GE(frags.size(), 2u);
  expect_sealed_partition(sphere, frags);
}

TEST(Fragments, DoublePrecisionOutputIsSealedToo) {
  const SolidMesh sphere = sphere_solid();
  FractureOptions options;
  options.round_to_float = false;
  const auto frags = fracture_ok(sphere, {plane_cutter(bounds(sphere), {0.05, 0.1, 0}, {0.2, 1, 0.1}, 48,
                                                       [](double u, double v) { return 0.04 * std::sin(9 * u) * std::cos(7 * v); })},
                                 options);
  ASSERT_GE(frags.size(), 2u);
  expect_sealed_partition(sphere, frags, false);
}

TEST(RoundToFloat, RemovesZeroAreaTrianglesWithoutMovingVertices) {
  // Cube cut at z = 0.1 (not a float): in double, cut points on a face are off the cut line by an
  // ulp, so the retriangulation has slivers that collapse when rounded. Without snapping (which
  // would already merge them after the cut), the flips and zero-length collapses do it.
  // A double slab (round_to_float = false): a float32 one lies at z = 0.1f exactly, and its cut
  // points are exact.
  const SolidMesh cube = solid_from_mesh(gen::cube(4));
  FractureOptions options;
  options.round_to_float = false;
  options.snap_length = -1;
  const auto frags = fracture_ok(
      cube, {plane_cutter(bounds(cube), {0, 0, 0.1}, {0, 0, 1}, 16, {}, false)}, options);
  ASSERT_EQ(frags.size(), 2u);
  size_t collapsed_before = 0;
  for (const SolidMesh& f : frags) {
    const SolidMesh naive = round_to_float(f);
    for (size_t t = 0; t < naive.triangle_count(); ++t)
      collapsed_before += cgal.is_degenerate_triangle(naive.vertex(naive.triangles[3 * t]),
                                                      naive.vertex(naive.triangles[3 * t + 1]),
                                                      naive.vertex(naive.triangles[3 * t + 2]));
    auto r = round_solid_to_float(f, cgal);
    ASSERT_TRUE(r.ok()) << r.error().message;
    auto ok = check_solid(*r, cgal, "rounded fragment");
    EXPECT_TRUE(ok.ok()) << ok.error().message;
    // Same vertex positions (as float32) as the naive rounding, same volume.
    std::set<std::array<double, 3>> a, b;
    for (size_t v = 0; v < naive.vertex_count(); ++v) a.insert(naive.vertex(v));
    for (size_t v = 0; v < r->vertex_count(); ++v) b.insert(r->vertex(v));
    EXPECT_TRUE(std::includes(a.begin(), a.end(), b.begin(), b.end()));
    EXPECT_NEAR(signed_volume(*r, {0, 0, 0}), signed_volume(naive, {0, 0, 0}), 1e-12);
  }
  EXPECT_GT(collapsed_before, 0u) << "the case no longer exercises the repair";
}

// A closed cube with triangle `t` split 1-to-3 at a new vertex `n` (appended last).
SolidMesh split_triangle(SolidMesh s, size_t t, const Vec3d& n) {
  const uint32_t a = s.triangles[3 * t], b = s.triangles[3 * t + 1], c = s.triangles[3 * t + 2];
  const uint32_t v = static_cast<uint32_t>(s.vertex_count());
  s.positions.insert(s.positions.end(), n.begin(), n.end());
  s.triangles[3 * t + 2] = v;  // (a, b, v)
  s.triangles.insert(s.triangles.end(), {b, c, v, c, a, v});
  s.interior.assign(s.triangle_count(), 0);
  return s;
}

// The vertex of triangle `t` that is first, its neighbour along the first edge and the third one.
std::array<Vec3d, 3> corners(const SolidMesh& s, size_t t) {
  return {s.vertex(s.triangles[3 * t]), s.vertex(s.triangles[3 * t + 1]), s.vertex(s.triangles[3 * t + 2])};
}

bool has_position(const SolidMesh& s, const Vec3d& p) {
  for (size_t v = 0; v < s.vertex_count(); ++v)
    if (s.vertex(v) == p) return true;
  return false;
}

TEST(Canonicalize, GivesTheSameBytesForAnyVertexAndTriangleOrderAndKeepsCanonicalInput) {
  SolidMesh a = solid_from_mesh(gen::cube(3));
  a.interior.assign(a.triangle_count(), 0);
  for (size_t t = 0; t < a.triangle_count(); t += 3) a.interior[t] = 1;
  SolidMesh shuffled = a;
  // Reverse the vertex numbering, rotate every triangle, reverse the triangle order.
  const uint32_t nv = static_cast<uint32_t>(a.vertex_count());
  for (size_t v = 0; v < nv; ++v)
    for (int k = 0; k < 3; ++k) shuffled.positions[3 * v + k] = a.positions[3 * (nv - 1 - v) + k];
  const size_t nt = a.triangle_count();
  for (size_t t = 0; t < nt; ++t) {
    const size_t from = nt - 1 - t;
    for (int k = 0; k < 3; ++k) shuffled.triangles[3 * t + k] = nv - 1 - a.triangles[3 * from + (k + 1) % 3];
    shuffled.interior[t] = a.interior[from];
  }
  canonicalize(a);
  canonicalize(shuffled);
  EXPECT_EQ(shuffled.positions, a.positions);
  EXPECT_EQ(shuffled.triangles, a.triangles);
  EXPECT_EQ(shuffled.interior, a.interior);
  SolidMesh again = a;
  canonicalize(again);  // already canonical: unchanged
  EXPECT_EQ(again.positions, a.positions);
  EXPECT_EQ(again.triangles, a.triangles);
  EXPECT_EQ(again.interior, a.interior);
}

// check_solid() first tries a conservative floating-point proof (src/fracture/proper_pairs.hpp)
// and asks the engine only when it fails. Counts the engine's calls, forwarding them to CGAL.
class CountingEngine final : public BooleanEngine {
 public:
  const char* name() const noexcept override { return "counting"; }
  Result<SplitResult> split(const SolidMesh& mesh, const SolidMesh& cutter) const override {
    return cgal.split(mesh, cutter);
  }
  Result<std::vector<std::pair<uint32_t, uint32_t>>> find_self_intersections(
      const SolidMesh& solid, const PositionSet* fixed = nullptr) const override {
    ++tests;
    return cgal.find_self_intersections(solid, fixed);
  }
  bool is_degenerate_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c) const override {
    return cgal.is_degenerate_triangle(a, b, c);
  }
  mutable size_t tests = 0;
};

// The exact verdict: closed, no zero-area triangle, no intersecting pair (CGAL, no proof).
bool exactly_proper(const SolidMesh& m) {
  if (!check_closed(m, "m").ok()) return false;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    if (cgal.is_degenerate_triangle(m.vertex(m.triangles[3 * t]), m.vertex(m.triangles[3 * t + 1]),
                                    m.vertex(m.triangles[3 * t + 2])))
      return false;
  auto pairs = cgal.find_self_intersections(m);
  return pairs.ok() && pairs->empty();
}

// Soundness of the proof: on 600 random closed meshes check_solid() gives the exact verdict, and
// a mesh the proof passes (no engine call) is exactly proper. Half are a coarse sphere with a few
// vertices moved at random by up to 60% of the radius (some fold or cross the surface); the other
// half move one vertex to just inside or just beyond a triangle on the far side (1e-6, 1e-10 or
// 1e-13 of the radius from its plane), so that faces nearly touch or barely cross. Both verdicts
// occur, and the proof passes most proper meshes (else it would not be a fast path).
TEST(CheckSolid, ProofAgreesWithTheExactTestOnRandomMeshes) {
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> unit(-1, 1);
  size_t proper = 0, improper = 0, proved = 0, near_proper = 0, near_improper = 0;
  for (int trial = 0; trial < 600; ++trial) {
    SolidMesh m = solid_from_mesh(gen::sphere(10, 6));
    const bool near = trial % 2 == 1;
    if (!near) {
      const double amount = 0.6 * (trial % 5 + 1) / 5;
      for (int k = 0; k < 1 + trial % 7; ++k) {
        const size_t v = static_cast<size_t>(rng() % m.vertex_count());
        for (int a = 0; a < 3; ++a) m.positions[3 * v + a] += amount * unit(rng);
      }
    } else {
      const auto v = static_cast<uint32_t>(rng() % m.vertex_count());
      const Vec3d p = m.vertex(v);
      size_t t = 0;  // a triangle facing away from v's side, without v
      for (int tries = 0; tries < 1000; ++tries) {
        t = rng() % m.triangle_count();
        const uint32_t* c = &m.triangles[3 * t];
        if (c[0] == v || c[1] == v || c[2] == v) continue;
        const Vec3d a = m.vertex(c[0]);
        if (a[0] * p[0] + a[1] * p[1] + a[2] * p[2] < 0) break;
      }
      const uint32_t* c = &m.triangles[3 * t];
      const Vec3d a = m.vertex(c[0]), b = m.vertex(c[1]), d = m.vertex(c[2]);
      Vec3d n{(b[1] - a[1]) * (d[2] - a[2]) - (b[2] - a[2]) * (d[1] - a[1]),
              (b[2] - a[2]) * (d[0] - a[0]) - (b[0] - a[0]) * (d[2] - a[2]),
              (b[0] - a[0]) * (d[1] - a[1]) - (b[1] - a[1]) * (d[0] - a[0])};
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      const double eps[3] = {1e-6, 1e-10, 1e-13};
      const double offset = (trial % 4 == 1 ? -1 : 1) * eps[(trial / 4) % 3];  // - inside, + beyond
      for (int k = 0; k < 3; ++k)
        m.positions[3 * size_t{v} + k] = (a[k] + b[k] + d[k]) / 3 + offset * n[k] / len;
    }
    if (signed_volume(m) <= 0) continue;
    const CountingEngine counting;
    const bool checked = check_solid(m, counting, "m").ok();
    const bool exact = exactly_proper(m);
    ASSERT_EQ(checked, exact) << "trial " << trial;
    if (checked && counting.tests == 0) {  // passed without the engine: by the proof
      ++proved;
      ASSERT_TRUE(exact) << "trial " << trial << ": the proof passed a mesh that is not proper";
    }
    ++(exact ? proper : improper);
    if (near) ++(exact ? near_proper : near_improper);
  }
  EXPECT_GT(improper, 100u) << proper << " proper, " << proved << " proved";
  EXPECT_GT(proper, 100u);
  EXPECT_GT(near_improper, 20u) << near_proper << " nearly touching and proper";
  EXPECT_GT(proved, proper / 2);
}

// Meshes of the repository and of ../shared: the proof passes the generated ones, and never one
// that the exact test rejects.
TEST(CheckSolid, ProofPassesTheExampleMeshes) {
  for (const char* name : {"sphere.obj", "cube.obj", "bulb.obj", "vase.obj", "log.obj"}) {
    Mesh mesh;
    ASSERT_TRUE(testing::read_simple_obj(std::string(MESHBITS_DATA_DIR) + "/meshes/" + name, mesh)) << name;
    const SolidMesh m = solid_from_mesh(mesh);
    const CountingEngine counting;
    EXPECT_TRUE(check_solid(m, counting, name).ok()) << name;
    EXPECT_EQ(counting.tests, 0u) << name << ": the proof did not pass it";
  }
  for (const char* name : {"spot.obj", "armadillo.obj", "cow.obj", "fandisk.obj", "rocker-arm.obj"}) {
    Mesh mesh;
    const std::string path = std::string(MESHBITS_SHARED_DIR) + "/meshes/" + name;
    if (!std::filesystem::exists(path) || !testing::read_simple_obj(path, mesh)) continue;
    const SolidMesh m = solid_from_mesh(mesh);
    const CountingEngine counting;
    const bool checked = check_solid(m, counting, name).ok();
    if (checked && counting.tests == 0) {
      EXPECT_TRUE(exactly_proper(m)) << name;
    }
    EXPECT_EQ(checked, exactly_proper(m)) << name;
  }
}

TEST(SelfIntersections, FullAndLocalTestsFindTheSamePairs) {
  const SolidMesh cube = solid_from_mesh(gen::cube(4));
  const PositionSet all(cube), none;
  for (const PositionSet* fixed : {static_cast<const PositionSet*>(nullptr), &all, &none}) {
    auto pairs = cgal.find_self_intersections(cube, fixed);
    ASSERT_TRUE(pairs.ok()) << pairs.error().message;
    EXPECT_TRUE(pairs->empty());
  }
  // Pull the centre vertex of the +z face through the cube and out of the -z face.
  SolidMesh bad = cube;
  size_t moved = SIZE_MAX;
  for (size_t v = 0; v < bad.vertex_count(); ++v)
    if (bad.vertex(v) == Vec3d{0, 0, 1}) moved = v;
  ASSERT_NE(moved, SIZE_MAX);
  bad.positions[3 * moved + 2] = -1.5;
  auto full = cgal.find_self_intersections(bad);
  auto local =
      cgal.find_self_intersections(bad, &all);  // only faces around the moved vertex are suspects
  ASSERT_TRUE(full.ok() && local.ok());
  EXPECT_FALSE(full->empty());
  EXPECT_EQ(*full, *local);
  for (auto [a, b] : *full) EXPECT_LT(a, b);
  EXPECT_FALSE(check_solid(bad, cgal, "pierced cube").ok());
}

TEST(SelfIntersections, SourceGroupsCatchAFaceMadeOfFixedVerticesThatIsNoSourceTriangle) {
  // Two sources: a cube, and a small tetrahedron (a "cutter") below it with its tip at
  // (0, 0, -1.5). The piece: the cube with its top centre pulled down through the bottom to that
  // tip. Every vertex of the piece is a source position, so the old criterion (faces with a
  // vertex outside `fixed`) tests nothing; but the faces around the pulled vertex are no source
  // triangles (a repair can make such faces) and pierce the bottom.
  const SolidMesh cube = solid_from_mesh(gen::cube(4));
  SolidMesh tetra;
  tetra.positions = {0, 0, -1.5, 1, 0, -2, 0, 1, -2, 0, 0, -2.5};
  tetra.triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  if (signed_volume(tetra) < 0)
    for (size_t t = 0; t < 4; ++t)
      std::swap(tetra.triangles[3 * t + 1], tetra.triangles[3 * t + 2]);
  ASSERT_TRUE(check_solid(tetra, cgal, "tetrahedron").ok());
  SolidMesh piece = cube;
  for (size_t v = 0; v < cube.vertex_count(); ++v)
    if (cube.vertex(v) == Vec3d{0, 0, 1}) piece.positions[3 * v + 2] = -1.5;
  PositionSet fixed(cube);
  fixed.insert(tetra.vertex(0));
  for (size_t v = 0; v < piece.vertex_count(); ++v) ASSERT_TRUE(fixed.contains(piece.vertex(v)));
  auto full = cgal.find_self_intersections(piece);
  ASSERT_TRUE(full.ok());
  ASSERT_FALSE(full->empty());
  auto old = cgal.find_self_intersections(piece, &fixed);
  ASSERT_TRUE(old.ok());
  EXPECT_TRUE(old->empty()) << "the fixed-vertex criterion is expected to miss this case";
  const SourceTriangles sources({&cube, &tetra});
  const std::vector<uint32_t> groups = sources.groups(piece);
  size_t untouched = 0;
  for (size_t t = 0; t < piece.triangle_count(); ++t) {
    const uint32_t* v = &piece.triangles[3 * t];
    const bool pulled = piece.vertex(v[0])[2] == -1.5 || piece.vertex(v[1])[2] == -1.5 ||
                        piece.vertex(v[2])[2] == -1.5;
    EXPECT_EQ(groups[t], pulled ? 0u : 1u)
        << "triangle " << t;  // the others are the cube's (source 0)
    untouched += groups[t] == 1;
  }
  EXPECT_GT(untouched, piece.triangle_count() / 2);
  auto grouped = cgal.find_self_intersections_grouped(piece, groups);
  ASSERT_TRUE(grouped.ok()) << grouped.error().message;
  EXPECT_EQ(*grouped, *full);
  // The default implementation (every pair) agrees, and a group count mismatch is refused.
  EXPECT_EQ(*cgal.BooleanEngine::find_self_intersections_grouped(piece, groups), *full);
  EXPECT_EQ(cgal.find_self_intersections_grouped(piece, std::vector<uint32_t>(3)).status(),
            Status::kInvalidArgument);
  // The repair sees it with the sources (and cannot remove it: an error, not a silent pass);
  // with only the fixed positions it would pass the piece through unchanged.
  RepairOptions o;
  o.fixed = &fixed;
  o.max_repair_length = 1e-6;
  auto unchanged = repair_self_intersections(piece, cgal, "pierced cube", o);
  ASSERT_TRUE(unchanged.ok());
  EXPECT_EQ(unchanged->triangles, piece.triangles);
  o.sources = &sources;
  auto refused = repair_self_intersections(piece, cgal, "pierced cube", o);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status(), Status::kUnsupported);
}

TEST(SelfIntersections, SourceGroupsNeedUniquePositionsAndUniqueTriangles) {
  const SolidMesh cube = solid_from_mesh(gen::cube(2));
  const SourceTriangles sources({&cube});
  for (uint32_t g : sources.groups(cube)) EXPECT_EQ(g, 1u);
  EXPECT_EQ(sources.find(cube.vertex(cube.triangles[2]), cube.vertex(cube.triangles[0]),
                         cube.vertex(cube.triangles[1])),
            0u);  // any vertex order
  EXPECT_EQ(sources.find({9, 9, 9}, {8, 8, 8}, {7, 7, 7}), SourceTriangles::kNone);
  // Two copies of the cube side by side in one solid, sharing positions: nothing is a source
  // triangle any more (faces meeting at a shared position but not a shared vertex intersect).
  SolidMesh twice = cube;
  const uint32_t nv = static_cast<uint32_t>(cube.vertex_count());
  twice.positions.insert(twice.positions.end(), cube.positions.begin(), cube.positions.end());
  for (uint32_t v : cube.triangles) twice.triangles.push_back(v + nv);
  twice.interior.clear();
  for (uint32_t g : sources.groups(twice)) EXPECT_EQ(g, 0u);
  auto full = cgal.find_self_intersections(twice),
       grouped = cgal.find_self_intersections_grouped(twice, sources.groups(twice));
  ASSERT_TRUE(full.ok() && grouped.ok());
  EXPECT_FALSE(full->empty());
  EXPECT_EQ(*grouped, *full);
}

TEST(RoundToFloat, SnapsEdgesShorterThanTheSnapLengthAndNeverMovesFixedVertices) {
  // A new vertex 1e-9 from a cube vertex, inside one of its triangles (as a cut passing next to a
  // mesh vertex leaves it).
  const SolidMesh cube = solid_from_mesh(gen::cube(2));
  const auto c = corners(cube, 0);
  const Vec3d near{c[0][0] + 0.5e-9 * (c[1][0] + c[2][0] - 2 * c[0][0]), c[0][1] + 0.5e-9 * (c[1][1] + c[2][1] - 2 * c[0][1]),
                   c[0][2] + 0.5e-9 * (c[1][2] + c[2][2] - 2 * c[0][2])};
  const SolidMesh s = split_triangle(cube, 0, near);
  ASSERT_TRUE(check_solid(s, cgal, "split cube").ok());
  const PositionSet fixed(cube);
  RepairOptions snap;
  snap.snap_length = 1e-6;
  snap.fixed = &fixed;
  auto snapped = remove_degenerate_triangles(s, cgal, "split cube", snap);
  ASSERT_TRUE(snapped.ok()) << snapped.error().message;
  EXPECT_EQ(snapped->triangle_count(), cube.triangle_count());
  EXPECT_FALSE(has_position(*snapped, near));
  for (size_t v = 0; v < cube.vertex_count(); ++v) EXPECT_TRUE(has_position(*snapped, cube.vertex(v)));
  EXPECT_TRUE(check_solid(*snapped, cgal, "snapped").ok());
  EXPECT_NEAR(signed_volume(*snapped, {0, 0, 0}), signed_volume(cube, {0, 0, 0}), 1e-15);
  // Shorter snap length, or both ends fixed: the edge stays.
  snap.snap_length = 1e-10;
  EXPECT_EQ(remove_degenerate_triangles(s, cgal, "split cube", snap)->triangle_count(),
            s.triangle_count());
  PositionSet both(s);
  snap.snap_length = 1e-6;
  snap.fixed = &both;
  EXPECT_EQ(remove_degenerate_triangles(s, cgal, "split cube", snap)->triangle_count(),
            s.triangle_count());
  // Without a fixed set the smaller position is kept; either way no vertex moves to a new place.
  snap.fixed = nullptr;
  auto free_snap = round_solid_to_float(s, cgal, "split cube", snap);
  ASSERT_TRUE(free_snap.ok());
  EXPECT_EQ(free_snap->triangle_count(), cube.triangle_count());
  for (size_t v = 0; v < free_snap->vertex_count(); ++v)
    EXPECT_TRUE(has_position(s, free_snap->vertex(v)) || has_position(round_to_float(s), free_snap->vertex(v)));
}

// Repairs `folded` (which must intersect itself) with the vertices of `input` fixed and
// collapses/flips up to 1e-6; expects an intersection-free solid that keeps every input vertex.
SolidMesh expect_repaired(const SolidMesh& folded, const SolidMesh& input, const char* what) {
  auto pairs = cgal.find_self_intersections(folded);
  EXPECT_TRUE(pairs.ok());
  EXPECT_FALSE(pairs.ok() && pairs->empty()) << what << ": the case no longer folds";
  const PositionSet fixed(input);
  RepairOptions o;
  o.fixed = &fixed;
  o.max_repair_length = 1e-6;
  size_t repaired = 0;
  auto r = repair_self_intersections(folded, cgal, what, o, &repaired);
  EXPECT_TRUE(r.ok()) << r.error().message;
  if (!r.ok()) return {};
  EXPECT_GE(repaired, 1u);
  EXPECT_TRUE(check_solid(*r, cgal, what).ok());
  for (size_t v = 0; v < input.vertex_count(); ++v) EXPECT_TRUE(has_position(*r, input.vertex(v)));
  return std::move(r).value();
}

TEST(RepairSelfIntersections, CollapsesTheShortEdgeOfAFoldedSliver) {
  // A new vertex 1e-9 from a cube vertex but just across one edge of the triangle it splits: the
  // sub-triangle on that edge is turned over and overlaps the neighbour (what rounding does to a
  // sliver).
  const SolidMesh cube = solid_from_mesh(gen::cube(2));
  const auto c = corners(cube, 0);  // edge c0-c1 is shared with the neighbour
  const Vec3d out{c[0][0] + 1e-9 * (c[1][0] - c[2][0]), c[0][1] + 1e-9 * (c[1][1] - c[2][1]),
                  c[0][2] + 1e-9 * (c[1][2] - c[2][2])};
  const SolidMesh folded = split_triangle(cube, 0, out);
  EXPECT_FALSE(has_position(expect_repaired(folded, cube, "folded cube"), out));
  // Nothing short enough to collapse: a clear error, not a silent pass.
  const PositionSet fixed(cube);
  RepairOptions o;
  o.fixed = &fixed;
  o.max_repair_length = 1e-12;
  auto refused = repair_self_intersections(folded, cgal, "folded cube", o);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status(), Status::kUnsupported);
  EXPECT_NE(refused.error().message.find("folded cube: "), std::string::npos) << refused.error().message;
  EXPECT_NE(refused.error().message.find("pairs of triangles intersect"), std::string::npos);
}

// Triangle 0 of a cube split 1-to-3 at a point `offset` from the midpoint of its first edge,
// towards its third vertex (offset > 0, a cap inside the triangle) or away from it (offset < 0:
// the cap is turned over onto the neighbour across that edge).
SolidMesh cube_with_cap(double offset) {
  const SolidMesh cube = solid_from_mesh(gen::cube(2));
  const auto c = corners(cube, 0);
  Vec3d n;
  for (int a = 0; a < 3; ++a) n[a] = (c[0][a] + c[1][a]) / 2 + offset * (c[2][a] - (c[0][a] + c[1][a]) / 2);
  return split_triangle(cube, 0, n);
}

TEST(RoundToFloat, FlipsCapsFlatterThanTheSnapLength) {
  const SolidMesh cube = solid_from_mesh(gen::cube(2));
  const PositionSet fixed(cube);
  RepairOptions snap;
  snap.snap_length = 1e-6;
  snap.fixed = &fixed;
  // Apex ~3e-7 from the edge: a few float32 ulps, so it survives rounding. Only the rounding
  // pass flips caps (between cuts, remove_degenerate_triangles() leaves them).
  const SolidMesh capped = round_to_float(cube_with_cap(3e-7));
  ASSERT_TRUE(check_solid(capped, cgal, "capped cube").ok());
  EXPECT_EQ(remove_degenerate_triangles(capped, cgal, "capped cube", snap)->triangle_count(),
            capped.triangle_count());
  auto r = round_solid_to_float(capped, cgal, "capped cube", snap);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->triangle_count(), capped.triangle_count());  // a flip: no vertex removed or moved
  EXPECT_EQ(r->vertex_count(), capped.vertex_count());
  EXPECT_TRUE(check_solid(*r, cgal, "flipped").ok());
  // No triangle is left flatter than the snap length.
  for (size_t t = 0; t < r->triangle_count(); ++t) {
    const auto q = corners(*r, t);
    double longest = 0;
    for (int k = 0; k < 3; ++k) {
      const Vec3d& a = q[k];
      const Vec3d& b = q[(k + 1) % 3];
      longest = std::max(longest, std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]));
    }
    EXPECT_GT(2 * triangle_area(*r, t) / longest, 1e-6) << "triangle " << t;
  }
  EXPECT_NEAR(signed_volume(*r, {0, 0, 0}), signed_volume(capped, {0, 0, 0}), 1e-6);
  // Turned over onto its neighbour: a self-intersection the repair removes with the same flip.
  expect_repaired(round_to_float(cube_with_cap(-3e-7)), cube, "folded cap");
}

std::vector<SolidMesh> six_cutters(const SolidMesh& mesh) {
  const Box3 box = bounds(mesh);
  std::vector<SolidMesh> cutters = {
      plane_cutter(box, {0, 0.1, 0}, {0.1, 1, 0.05}, 32, [](double u, double v) { return 0.03 * std::sin(6 * u + v); }),
      plane_cutter(box, {0.15, 0, 0}, {1, -0.1, 0.2}, 32),
      plane_cutter(box, {0, 0, -0.3}, {0.1, 0.2, 1}, 32),
      plane_cutter(box, {-0.4, 0, 0}, {1, 0.3, -0.1}, 32, [](double u, double v) { return 0.02 * std::cos(5 * u * v); }),
  };
  CylinderCutterParams c;
  c.center0 = {0.35, -1.5, 0.3};
  c.center1 = {0.3, 1.5, 0.35};
  c.radius0 = c.radius1 = 0.2;
  c.segments = 48;
  cutters.push_back(*make_cylinder_cutter(c));
  VolumeCutterParams v;
  v.field = [](double x, double y, double z) { return 0.7 - std::sqrt(x * x + y * y + z * z); };
  v.quality = 16;
  v.position = {-0.8, -0.6, 0.5};
  v.scale = 0.5;
  cutters.push_back(*make_volume_cutter(v));
  return cutters;
}

TEST(Fragments, SixCuttersGiveSealedPartition) {
  const SolidMesh sphere = sphere_solid();
  const auto frags = fracture_ok(sphere, six_cutters(sphere));
  EXPECT_GE(frags.size(), 12u);
  expect_sealed_partition(sphere, frags);
}

TEST(Fragments, OutputIsIdenticalForOneAndTwoThreadsAndRepeatedRuns) {
  const SolidMesh sphere = sphere_solid();
  const auto cutters = six_cutters(sphere);
  FractureOptions one;
  one.threads = 1;
  FractureOptions two;
  two.threads = 2;
  two.parallel_min_triangles = 0;  // force the parallel path
  const auto a = fracture_ok(sphere, cutters, one);
  const auto b = fracture_ok(sphere, cutters, two);
  const auto c = fracture_ok(sphere, cutters, two);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), c.size());
  for (size_t i = 0; i < a.size(); ++i) {
    // Same bits: compare the doubles' representations, indices and flags.
    ASSERT_EQ(a[i].positions.size(), b[i].positions.size());
    for (size_t k = 0; k < a[i].positions.size(); ++k) {
      ASSERT_EQ(std::bit_cast<uint64_t>(a[i].positions[k]), std::bit_cast<uint64_t>(b[i].positions[k]));
      ASSERT_EQ(std::bit_cast<uint64_t>(a[i].positions[k]), std::bit_cast<uint64_t>(c[i].positions[k]));
    }
    EXPECT_EQ(a[i].triangles, b[i].triangles);
    EXPECT_EQ(a[i].interior, b[i].interior);
    EXPECT_EQ(a[i].triangles, c[i].triangles);
  }
}

TEST(Fragments, FragmentInsideALaterCutterStaysWhole) {
  // The second slab (z < 0.5) swallows the lower half whole and cuts the upper half.
  const SolidMesh cube = solid_from_mesh(gen::cube(4));
  const Box3 box = bounds(cube);
  const auto frags = fracture_ok(cube, {plane_cutter(box, {0, 0, 0}, {0, 0, 1}, 16),
                                        plane_cutter(box, {0, 0, 0.5}, {0, 0, 1}, 16)});
  EXPECT_EQ(frags.size(), 3u);
  expect_sealed_partition(cube, frags);
}

// --- errors -------------------------------------------------------------------------------------

TEST(Fracture, RefusesOpenMeshWithClearMessage) {
  SolidMesh open = sphere_solid(16, 8);
  open.triangles.resize(open.triangles.size() - 3);
  auto r = fracture(open, Cutters{}, cgal);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status(), Status::kInvalidMesh);
  EXPECT_NE(r.error().message.find("not closed"), std::string::npos) << r.error().message;
}

TEST(Fracture, RejectsOpenSelfIntersectingAndOutsideCutters) {
  const SolidMesh cube = solid_from_mesh(gen::cube(2));
  SolidMesh open = solid_from_mesh(gen::cube(2, 0.5));
  open.triangles.resize(open.triangles.size() - 3);
  auto r1 = fracture(cube, Cutters{open}, cgal);
  ASSERT_FALSE(r1.ok());
  EXPECT_NE(r1.error().message.find("cutter 0"), std::string::npos) << r1.error().message;
  EXPECT_NE(r1.error().message.find("not closed"), std::string::npos) << r1.error().message;

  // Two overlapping cubes in one solid: closed and oriented, but self-intersecting.
  SolidMesh twice = solid_from_mesh(gen::cube(2, 0.5));
  SolidMesh other = solid_from_mesh(gen::cube(2, 0.5));
  const uint32_t base = static_cast<uint32_t>(twice.vertex_count());
  for (size_t i = 0; i < other.positions.size(); ++i) twice.positions.push_back(other.positions[i] + (i % 3 == 0 ? 0.3 : 0.1));
  for (uint32_t v : other.triangles) twice.triangles.push_back(base + v);
  auto r2 =
      fracture(cube, Cutters{plane_cutter(bounds(cube), {0, 0, 0}, {0, 0, 1}, 4), twice}, cgal);
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.error().message.find("cutter 1: intersects itself"), std::string::npos) << r2.error().message;

  SolidMesh far = solid_from_mesh(gen::cube(2, 0.5));
  for (size_t i = 0; i < far.positions.size(); i += 3) far.positions[i] += 10;
  auto r3 = fracture(cube, Cutters{far}, cgal);
  ASSERT_FALSE(r3.ok());
  EXPECT_EQ(r3.status(), Status::kInvalidArgument);
  EXPECT_NE(r3.error().message.find("outside the mesh"), std::string::npos) << r3.error().message;

  SolidMesh inward = solid_from_mesh(gen::cube(2, 0.5));
  for (size_t t = 0; t < inward.triangle_count(); ++t) std::swap(inward.triangles[3 * t + 1], inward.triangles[3 * t + 2]);
  auto r4 = fracture(cube, Cutters{inward}, cgal);
  ASSERT_FALSE(r4.ok());
  EXPECT_NE(r4.error().message.find("inwards"), std::string::npos) << r4.error().message;
}

// --- shared meshes (skipped without ../shared) --------------------------------------------------

bool load_shared(const char* name, Mesh& mesh) {
  const std::string path = std::string(MESHBITS_SHARED_DIR) + "/meshes/" + name;
  if (!std::filesystem::exists(path)) return false;
  std::string why;
  EXPECT_TRUE(testing::read_simple_obj(path, mesh, &why)) << why;
  return true;
}

TEST(SharedMeshes, SpotCutByDisplacedPlaneAndCylinderIsSealed) {
  Mesh spot;
  if (!load_shared("spot.obj", spot)) GTEST_SKIP() << "shared mesh spot.obj not found under " MESHBITS_SHARED_DIR;
  const SolidMesh s = solid_from_mesh(spot);
  const Box3 box = bounds(s);
  CylinderCutterParams c;
  c.center0 = {0, 0.2, -1.2};
  c.center1 = {0.05, 0.25, 1.5};
  c.radius0 = c.radius1 = 0.15;
  c.segments = 48;
  const auto frags = fracture_ok(s, {plane_cutter(box, {0, 0.1, 0.1}, {0.1, 1, 0.3}, 48,
                                                  [](double u, double v) { return 0.02 * std::sin(8 * u) * std::sin(5 * v); }),
                                     *make_cylinder_cutter(c)});
  EXPECT_GE(frags.size(), 3u);
  expect_sealed_partition(s, frags);
}

TEST(SharedMeshes, OpenBunnyIsRefused) {
  Mesh bunny;
  if (!load_shared("stanford-bunny.obj", bunny))
    GTEST_SKIP() << "shared mesh stanford-bunny.obj not found under " MESHBITS_SHARED_DIR;
  const SolidMesh s = solid_from_mesh(bunny);
  auto r = fracture(s, Cutters{plane_cutter(bounds(s), bounds(s).center(), {0, 1, 0}, 8)}, cgal);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("not closed"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace meshbits
