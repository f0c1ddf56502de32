// The input surface's attributes and materials on the fragments (fragment_attributes.hpp, through
// decode_fracture() with DecodeFractureOptions::attributes; rules in docs/fragments.md):
// surface values are the input's interpolated at each fragment vertex (checked against an
// independent brute-force lookup), seams and hard edges stay split, unit vectors, materials,
// interior normals and the documented interior UV mapping for a plane, a cylinder and a volume,
// no change without attributes, the same bytes on 1 and 2 threads. Spot (../shared/meshes, it has
// UVs) is skipped when ../shared is absent.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "meshbits/fracture/boolean_cgal.hpp"
#include "meshbits/fracture/encode_fracture.hpp"
#include "meshbits/fracture/fragment_attributes.hpp"
#include "testing/generate/primitives.hpp"
#include "testing/shared_data.hpp"

namespace meshbits {
namespace {

const BooleanEngine& engine() { return cgal_boolean_engine(); }

std::string message_of(const Error& e) {
  return std::string(status_name(e.status)) + ": " + e.message;
}

MeshRef ref(Mesh& m) { return {m.positions, m.triangles, m.instances}; }

using V3 = std::array<double, 3>;
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double len(const V3& a) { return std::sqrt(dot(a, a)); }
V3 unit(const V3& a) {
  const double l = len(a);
  return {a[0] / l, a[1] / l, a[2] / l};
}
V3 f3(const Vec3f& v) { return {v[0], v[1], v[2]}; }

struct Input {
  Mesh mesh;
  SurfaceAttributes attributes;
};

V3 mesh_vertex(const Mesh& m, uint32_t v) {
  return {m.positions[3 * size_t{v}], m.positions[3 * size_t{v} + 1],
          m.positions[3 * size_t{v} + 2]};
}
V3 frag_vertex(const FragmentMesh& f, uint32_t v) {
  return {f.positions[3 * size_t{v}], f.positions[3 * size_t{v} + 1],
          f.positions[3 * size_t{v} + 2]};
}

// A UV-mapped sphere: the longitude-0 column stored twice (u = 0 and u = 1: a seam), poles with a
// u per triangle; NORMAL, TANGENT, TEXCOORD_0, COLOR_0 (u, v, 0.5, 1) and a 1-float "_HEIGHT";
// material = triangle % 3.
Input textured_sphere(uint32_t segments, uint32_t rings) {
  Input in;
  in.mesh = generate::uv_sphere(segments, rings, 1.0, true);
  const Mesh& m = in.mesh;
  const size_t nt = m.triangles.size() / 3;
  const uint32_t row = segments + 1;
  const uint32_t south = static_cast<uint32_t>(m.positions.size() / 3 - 1);
  auto uv_of = [&](uint32_t v, double& u, double& w) {
    if (v == 0 || v == south) return false;
    u = double((v - 1) % row) / segments;
    w = double((v - 1) / row + 1) / rings;
    return true;
  };
  AttributeChannel normal{"NORMAL", 3, {}}, tangent{"TANGENT", 4, {}}, uv{"TEXCOORD_0", 2, {}},
      color{"COLOR_0", 4, {}}, height{"_HEIGHT", 1, {}};
  for (size_t t = 0; t < nt; ++t) {
    double us[3], vs[3];
    bool known[3];
    double sum = 0;
    int n = 0;
    for (int k = 0; k < 3; ++k) {
      known[k] = uv_of(m.triangles[3 * t + k], us[k], vs[k]);
      if (known[k]) {
        sum += us[k];
        ++n;
      }
    }
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = m.triangles[3 * t + k];
      const V3 p = mesh_vertex(m, v);
      if (!known[k]) {
        us[k] = sum / n;
        vs[k] = v == 0 ? 0 : 1;
      }
      const V3 nn = unit(p);
      const double phi = 2 * std::numbers::pi * us[k];
      normal.values.insert(normal.values.end(), {float(nn[0]), float(nn[1]), float(nn[2])});
      tangent.values.insert(tangent.values.end(),
                            {float(-std::sin(phi)), 0.0f, float(-std::cos(phi)), 1.0f});
      uv.values.insert(uv.values.end(), {float(us[k]), float(vs[k])});
      color.values.insert(color.values.end(), {float(us[k]), float(vs[k]), 0.5f, 1.0f});
      height.values.push_back(float(p[1]));
    }
    in.attributes.materials.push_back(static_cast<int32_t>(t % 3));
  }
  in.attributes.channels = {normal, tangent, uv, color, height};
  return in;
}

// Spot (../shared/meshes/spot.obj): v, vt and f v/vt lines; TEXCOORD_0 per corner, materials
// triangle % 2.
bool read_spot(const std::filesystem::path& path, Input& in) {
  std::ifstream file(path);
  if (!file) return false;
  std::vector<float> vt;
  std::string line;
  AttributeChannel uv{"TEXCOORD_0", 2, {}};
  while (std::getline(file, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      float x, y, z;
      s >> x >> y >> z;
      in.mesh.positions.insert(in.mesh.positions.end(), {x, y, z});
    } else if (tag == "vt") {
      float u, v;
      s >> u >> v;
      vt.insert(vt.end(), {u, v});
    } else if (tag == "f") {
      std::string c;
      for (int k = 0; k < 3; ++k) {
        s >> c;
        const size_t slash = c.find('/');
        const long vi = std::stol(c.substr(0, slash)), ti = std::stol(c.substr(slash + 1));
        in.mesh.triangles.push_back(static_cast<uint32_t>(vi - 1));
        uv.values.insert(uv.values.end(), {vt[2 * static_cast<size_t>(ti - 1)],
                                           vt[2 * static_cast<size_t>(ti - 1) + 1]});
      }
      in.attributes.materials.push_back(
          static_cast<int32_t>((in.mesh.triangles.size() / 3 - 1) % 2));
    }
  }
  Instance inst;
  inst.triangle_count = static_cast<uint32_t>(in.mesh.triangles.size() / 3);
  in.mesh.instances.push_back(inst);
  in.attributes.channels = {uv};
  return !in.mesh.triangles.empty();
}

Recipe plane_recipe(std::array<Vec3f, 4> corners, uint32_t quality = 16) {
  Recipe r;
  PlaneCutter p;
  p.corners = corners;
  p.quality = quality;
  r.planes.push_back(p);
  return r;
}

Recipe recipe_named(const std::string& name) {
  auto r = read_recipe_json(std::string(MESHBITS_DATA_DIR) + "/recipes/" + name + ".json");
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : Recipe{};
}

// Encodes `recipe` into in.mesh and decodes it with the attributes.
DecodedFracture fracture_with(Input& in, const Recipe& recipe, uint32_t threads = 0,
                              bool with_attributes = true, bool surface = false) {
  EncodeFractureOptions eo;
  eo.surface = surface;
  Result<EncodeFractureReport> enc = encode_fracture(ref(in.mesh), recipe, engine(), eo);
  EXPECT_TRUE(enc.ok()) << message_of(enc.error());
  DecodeFractureOptions o;
  o.surface = surface;
  o.fracture.threads = threads;
  if (threads == 2) o.fracture.parallel_min_triangles = 0;  // force the parallel paths
  if (with_attributes) o.attributes = &in.attributes;
  Result<DecodedFracture> d = decode_fracture(in.mesh.positions, in.mesh.triangles, engine(), o);
  EXPECT_TRUE(d.ok()) << message_of(d.error());
  return d.ok() ? std::move(d).value() : DecodedFracture{};
}

const AttributeChannel* channel(const FragmentMesh& f, const char* name) {
  for (const AttributeChannel& c : f.attributes)
    if (c.name == name) return &c;
  return nullptr;
}

// --- the independent reference: brute-force source triangle, clamped barycentric interpolation

V3 closest_on_triangle(const V3& p, const V3& a, const V3& b, const V3& c,
                       std::array<double, 3>& bary) {
  // Minimise over the triangle by projecting, then clamping to edges when outside.
  const V3 v0 = sub(b, a), v1 = sub(c, a), v2 = sub(p, a);
  const double d00 = dot(v0, v0), d01 = dot(v0, v1), d11 = dot(v1, v1), d20 = dot(v2, v0),
               d21 = dot(v2, v1);
  const double den = d00 * d11 - d01 * d01;
  double y = (d11 * d20 - d01 * d21) / den, z = (d00 * d21 - d01 * d20) / den, x = 1 - y - z;
  if (x < 0 || y < 0 || z < 0) {  // closest point on the nearest edge
    double best = 1e300;
    const V3 q[3] = {a, b, c};
    for (int e = 0; e < 3; ++e) {
      const V3 s = q[e], t = q[(e + 1) % 3];
      const V3 d = sub(t, s);
      const double u = std::clamp(dot(sub(p, s), d) / dot(d, d), 0.0, 1.0);
      const V3 r{s[0] + u * d[0], s[1] + u * d[1], s[2] + u * d[2]};
      const double dist = len(sub(p, r));
      if (dist < best) {
        best = dist;
        std::array<double, 3> w{0, 0, 0};
        w[e] = 1 - u;
        w[(e + 1) % 3] = u;
        x = w[0];
        y = w[1];
        z = w[2];
      }
    }
  }
  bary = {x, y, z};
  return {x * a[0] + y * b[0] + z * c[0], x * a[1] + y * b[1] + z * c[1],
          x * a[2] + y * b[2] + z * c[2]};
}

struct Reference {
  const Input& in;
  std::vector<std::array<V3, 3>> tri;
  std::vector<std::array<V3, 2>> box;  // per triangle, grown by 1e-3 (the search radius)
  explicit Reference(const Input& input) : in(input) {
    const size_t nt = in.mesh.triangles.size() / 3;
    tri.resize(nt);
    box.resize(nt);
    for (size_t t = 0; t < nt; ++t) {
      for (int k = 0; k < 3; ++k) tri[t][k] = mesh_vertex(in.mesh, in.mesh.triangles[3 * t + k]);
      for (int a = 0; a < 3; ++a) {
        box[t][0][a] = std::min({tri[t][0][a], tri[t][1][a], tri[t][2][a]}) - 1e-3;
        box[t][1][a] = std::max({tri[t][0][a], tri[t][1][a], tri[t][2][a]}) + 1e-3;
      }
    }
  }
  // Input triangles within `slack` of the nearest to the face's centroid.
  std::vector<size_t> sources(const std::array<V3, 3>& face, double slack) const {
    const V3 c{(face[0][0] + face[1][0] + face[2][0]) / 3,
               (face[0][1] + face[1][1] + face[2][1]) / 3,
               (face[0][2] + face[1][2] + face[2][2]) / 3};
    std::vector<std::pair<double, size_t>> d;
    for (size_t t = 0; t < tri.size(); ++t) {
      if (c[0] < box[t][0][0] || c[0] > box[t][1][0] || c[1] < box[t][0][1] ||
          c[1] > box[t][1][1] || c[2] < box[t][0][2] || c[2] > box[t][1][2])
        continue;  // farther than 1e-3
      std::array<double, 3> b;
      const V3 q = closest_on_triangle(c, tri[t][0], tri[t][1], tri[t][2], b);
      const double dist = len(sub(q, c));
      if (dist < 1e-3) d.emplace_back(dist, t);
    }
    std::sort(d.begin(), d.end());
    std::vector<size_t> out;
    for (const auto& [dist, t] : d)
      if (dist <= d[0].first + slack) out.push_back(t);
    return out;
  }
  // Channel `c` of input triangle t interpolated at p (clamped barycentric).
  std::vector<double> value(const AttributeChannel& c, size_t t, const V3& p) const {
    std::array<double, 3> b;
    closest_on_triangle(p, tri[t][0], tri[t][1], tri[t][2], b);
    std::vector<double> v(c.components, 0);
    for (int k = 0; k < 3; ++k)
      for (uint32_t a = 0; a < c.components; ++a)
        v[a] += b[k] * c.values[(3 * t + k) * c.components + a];
    return v;
  }
};

// Every surface corner of every fragment carries its source triangle's interpolated values
// (UV within 1e-6, NORMAL/TANGENT after renormalising within 1e-5) and material.
void expect_surface_matches_input(const DecodedFracture& d, const Input& in, size_t& checked) {
  const Reference ref(in);
  checked = 0;
  for (const FragmentMesh& f : d.fragments) {
    ASSERT_EQ(f.materials.size(), f.triangle_count()) << f.name;
    for (size_t t = 0; t < f.triangle_count(); ++t) {
      if (f.interior[t]) {
        EXPECT_EQ(f.materials[t], kInteriorMaterial);
        continue;
      }
      const std::array<V3, 3> face{frag_vertex(f, f.triangles[3 * t]),
                                   frag_vertex(f, f.triangles[3 * t + 1]),
                                   frag_vertex(f, f.triangles[3 * t + 2])};
      const std::vector<size_t> sources = ref.sources(face, 1e-7);
      ASSERT_FALSE(sources.empty()) << f.name << " face " << t;
      bool any = false;
      std::string why;
      for (size_t s : sources) {
        bool ok = in.attributes.materials.empty() ? f.materials[t] == kNoMaterial
                                                  : f.materials[t] == in.attributes.materials[s];
        if (!ok) why = "material";
        for (const AttributeChannel& c : in.attributes.channels) {
          const AttributeChannel* out = channel(f, c.name.c_str());
          if (!out) {
            ok = false;
            why = "missing " + c.name;
            continue;
          }
          for (int k = 0; k < 3 && ok; ++k) {
            const uint32_t v = f.triangles[3 * t + k];
            std::vector<double> want = ref.value(c, s, face[k]);
            const bool unitv = c.name == "NORMAL" || c.name == "TANGENT";
            if (unitv) {
              const double l = len({want[0], want[1], want[2]});
              for (int a = 0; a < 3; ++a) want[a] /= l;
              if (c.name == "TANGENT") want[3] = want[3] < 0 ? -1 : 1;
            }
            for (uint32_t a = 0; a < c.components; ++a) {
              const double got = out->values[size_t{v} * c.components + a];
              if (std::fabs(got - want[a]) > (unitv ? 1e-5 : 1e-6)) {
                ok = false;
                why = c.name + " component " + std::to_string(a) + ": " + std::to_string(got) +
                      " vs " + std::to_string(want[a]);
              }
            }
          }
        }
        any |= ok;
      }
      EXPECT_TRUE(any) << f.name << " surface face " << t << ": " << why;
      ++checked;
    }
  }
}

void expect_unit_normals(const DecodedFracture& d) {
  for (const FragmentMesh& f : d.fragments) {
    const AttributeChannel* n = channel(f, "NORMAL");
    ASSERT_NE(n, nullptr) << f.name;
    ASSERT_EQ(n->values.size(), 3 * f.vertex_count());
    for (size_t v = 0; v < f.vertex_count(); ++v)
      EXPECT_NEAR(len({n->values[3 * v], n->values[3 * v + 1], n->values[3 * v + 2]}), 1, 1e-6);
    if (const AttributeChannel* tg = channel(f, "TANGENT"))
      for (size_t v = 0; v < f.vertex_count(); ++v) {
        EXPECT_NEAR(len({tg->values[4 * v], tg->values[4 * v + 1], tg->values[4 * v + 2]}), 1,
                    1e-6);
        EXPECT_EQ(std::fabs(tg->values[4 * v + 3]), 1.0f);
      }
  }
}

// Interior corners: (vertex position, uv, normal, tangent xyzw, face normal) for the checks.
struct InteriorCorner {
  V3 p, normal, face_normal, tangent;
  double u, v, w;
};
std::vector<std::array<InteriorCorner, 3>> interior_faces(const DecodedFracture& d) {
  std::vector<std::array<InteriorCorner, 3>> out;
  for (const FragmentMesh& f : d.fragments) {
    const AttributeChannel* uv = channel(f, "TEXCOORD_0");
    const AttributeChannel* n = channel(f, "NORMAL");
    const AttributeChannel* tg = channel(f, "TANGENT");
    for (size_t t = 0; t < f.triangle_count(); ++t) {
      if (!f.interior[t]) continue;
      std::array<InteriorCorner, 3> face;
      const V3 a = frag_vertex(f, f.triangles[3 * t]), b = frag_vertex(f, f.triangles[3 * t + 1]),
               c = frag_vertex(f, f.triangles[3 * t + 2]);
      const V3 fn = cross(sub(b, a), sub(c, a));
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = f.triangles[3 * t + k];
        InteriorCorner& ic = face[k];
        ic.p = frag_vertex(f, v);
        ic.face_normal = fn;
        ic.u = uv->values[2 * v];
        ic.v = uv->values[2 * v + 1];
        ic.normal = {n->values[3 * v], n->values[3 * v + 1], n->values[3 * v + 2]};
        if (tg) {
          ic.tangent = {tg->values[4 * v], tg->values[4 * v + 1], tg->values[4 * v + 2]};
          ic.w = tg->values[4 * v + 3];
        }
      }
      out.push_back(face);
    }
  }
  return out;
}

// --- tests -----------------------------------------------------------------------------------

const std::array<Vec3f, 4> kTiltedPlane{
    {{-1.5f, -0.2f, -1.5f}, {1.5f, 0.1f, -1.5f}, {1.5f, 0.3f, 1.5f}, {-1.5f, 0.0f, 1.5f}}};

TEST(FragmentAttributes, TexturedSphere_SurfaceIsTheInputInterpolated) {
  Input in = textured_sphere(48, 24);
  const DecodedFracture d = fracture_with(in, plane_recipe(kTiltedPlane));
  ASSERT_EQ(d.fragments.size(), 2u);
  size_t checked = 0;
  expect_surface_matches_input(d, in, checked);
  EXPECT_GT(checked, 2000u);
  expect_unit_normals(d);
  // Channels: the input's in order (nothing added: it has NORMAL and TEXCOORD_0).
  for (const FragmentMesh& f : d.fragments) {
    ASSERT_EQ(f.attributes.size(), 5u);
    EXPECT_EQ(f.attributes[0].name, "NORMAL");
    EXPECT_EQ(f.attributes[4].name, "_HEIGHT");
    for (const AttributeChannel& c : f.attributes) EXPECT_EQ(c.element_count(), f.vertex_count());
  }
}

// The seam (u = 0 and u = 1 at the same positions) stays split; identical tuples stay shared:
// at an input vertex inside a fragment there are exactly as many fragment vertices as the input
// has distinct corner tuples there.
TEST(FragmentAttributes, TexturedSphere_SeamsStaySplitAndEqualTuplesShared) {
  Input in = textured_sphere(48, 24);
  const DecodedFracture d = fracture_with(in, plane_recipe(kTiltedPlane));
  ASSERT_EQ(d.fragments.size(), 2u);
  // Input: distinct UVs per position.
  std::map<V3, std::vector<std::array<float, 2>>> input_uvs;
  const AttributeChannel& uv_in = in.attributes.channels[2];
  for (size_t i = 0; i < in.mesh.triangles.size(); ++i) {
    auto& list = input_uvs[mesh_vertex(in.mesh, in.mesh.triangles[i])];
    const std::array<float, 2> uv{uv_in.values[2 * i], uv_in.values[2 * i + 1]};
    if (std::find(list.begin(), list.end(), uv) == list.end()) list.push_back(uv);
  }
  size_t seam_vertices = 0, shared_vertices = 0;
  for (const FragmentMesh& f : d.fragments) {
    const AttributeChannel* uv = channel(f, "TEXCOORD_0");
    std::map<V3, std::vector<uint32_t>> at;  // surface-only positions -> fragment vertices
    std::map<V3, bool> touches_interior;
    for (size_t t = 0; t < f.triangle_count(); ++t)
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = f.triangles[3 * t + k];
        const V3 p = frag_vertex(f, v);
        if (f.interior[t]) touches_interior[p] = true;
        auto& list = at[p];
        if (std::find(list.begin(), list.end(), v) == list.end()) list.push_back(v);
      }
    for (const auto& [p, vertices] : at) {
      auto it = input_uvs.find(p);
      if (it == input_uvs.end() || touches_interior.count(p)) continue;
      if (p[1] == 1 || p[1] == -1) continue;  // the poles: a u per triangle
      // Each fragment vertex's UV is one of the input's there, exactly.
      for (uint32_t v : vertices) {
        const std::array<float, 2> got{uv->values[2 * v], uv->values[2 * v + 1]};
        EXPECT_NE(std::find(it->second.begin(), it->second.end(), got), it->second.end());
      }
      EXPECT_EQ(vertices.size(), it->second.size()) << p[0] << " " << p[1] << " " << p[2];
      (it->second.size() > 1 ? seam_vertices : shared_vertices) += 1;
    }
  }
  EXPECT_GT(seam_vertices, 10u);
  EXPECT_GT(shared_vertices, 500u);
}

TEST(FragmentAttributes, Spot_SurfaceUVsAreTheInputsInterpolated) {
  MESHBITS_REQUIRE_SHARED(path, "meshes/spot.obj");
  Input in;
  ASSERT_TRUE(read_spot(path, in));
  Recipe recipe = plane_recipe(
      {{{-0.8f, 0.05f, -0.9f}, {0.8f, 0.15f, -0.9f}, {0.8f, 0.25f, 1.3f}, {-0.8f, 0.1f, 1.3f}}});
  CylinderCutter c;
  c.centers = {Vec3f{-0.8f, -0.25f, 0.2f}, Vec3f{0.8f, -0.2f, 0.3f}};
  c.radii = {0.15f, 0.15f};
  c.quality = 32;
  recipe.cylinders.push_back(c);
  const DecodedFracture d = fracture_with(in, recipe);
  ASSERT_GE(d.fragments.size(), 3u);
  size_t checked = 0;
  expect_surface_matches_input(d, in, checked);
  EXPECT_GT(checked, 5000u);
  expect_unit_normals(d);
  for (const FragmentMesh& f : d.fragments) {
    ASSERT_EQ(f.attributes.size(), 2u);  // TEXCOORD_0, and NORMAL made for it
    EXPECT_EQ(f.attributes[1].name, "NORMAL");
  }
  std::printf(
      "spot: %zu fragments, %zu surface faces checked; ms: fracture %.1f, convert %.1f "
      "(attributes %.1f)\n",
      d.fragments.size(), checked, d.ms.fracture, d.ms.convert, d.ms.attributes);
}

// A box with no attributes gets NORMAL (60-degree crease: the faces stay flat, the edges hard)
// and TEXCOORD_0 (box projection in mesh coordinates); with per-face NORMALs given, the same.
TEST(FragmentAttributes, Box_HardEdgesAndMadeNormalsAndUVs) {
  for (bool given : {false, true}) {
    Input in;
    in.mesh = generate::box({-1, -1, -1}, {1, 1, 1}, 6);
    const size_t nt = in.mesh.triangles.size() / 3;
    if (given) {
      AttributeChannel n{"NORMAL", 3, {}};
      for (size_t t = 0; t < nt; ++t) {
        const V3 a = mesh_vertex(in.mesh, in.mesh.triangles[3 * t]),
                 b = mesh_vertex(in.mesh, in.mesh.triangles[3 * t + 1]),
                 c = mesh_vertex(in.mesh, in.mesh.triangles[3 * t + 2]);
        const V3 fn = unit(cross(sub(b, a), sub(c, a)));
        for (int k = 0; k < 3; ++k)
          n.values.insert(n.values.end(), {float(fn[0]), float(fn[1]), float(fn[2])});
      }
      in.attributes.channels.push_back(n);
    }
    const DecodedFracture d = fracture_with(
        in, plane_recipe({{{-2, -2, 0.3f}, {2, -2, 0.1f}, {2, 2, 0.2f}, {-2, 2, 0.35f}}}));
    ASSERT_EQ(d.fragments.size(), 2u);
    expect_unit_normals(d);
    for (const FragmentMesh& f : d.fragments) {
      ASSERT_EQ(f.attributes.size(), 2u);  // NORMAL (given or made), TEXCOORD_0 made
      const AttributeChannel* n = channel(f, "NORMAL");
      const AttributeChannel* uv = channel(f, "TEXCOORD_0");
      ASSERT_TRUE(n && uv);
      ASSERT_EQ(f.materials.size(), f.triangle_count());
      for (size_t t = 0; t < f.triangle_count(); ++t) {
        EXPECT_EQ(f.materials[t], f.interior[t] ? kInteriorMaterial : kNoMaterial);
        if (f.interior[t]) continue;
        const V3 a = frag_vertex(f, f.triangles[3 * t]), b = frag_vertex(f, f.triangles[3 * t + 1]),
                 c = frag_vertex(f, f.triangles[3 * t + 2]);
        const V3 fc = cross(sub(b, a), sub(c, a));
        const double longest = std::max({len(sub(b, a)), len(sub(c, b)), len(sub(a, c))});
        if (len(fc) < 1e-3 * longest * longest) continue;  // a sliver's own normal means nothing
        const V3 fn = unit(fc);
        int axis = 0;
        for (int k = 1; k < 3; ++k)
          if (std::fabs(fn[k]) > std::fabs(fn[axis])) axis = k;
        for (int k = 0; k < 3; ++k) {
          const uint32_t v = f.triangles[3 * t + k];
          const V3 got{n->values[3 * v], n->values[3 * v + 1], n->values[3 * v + 2]};
          V3 want{0, 0, 0};
          want[axis] = fn[axis] > 0 ? 1 : -1;
          EXPECT_GT(dot(got, want), 1 - 1e-7) << "flat faces, hard edges";
          if (!given) {  // box projection: the two coordinates across the dominant axis
            const V3 p = frag_vertex(f, v);
            const int ua = axis == 0 ? 1 : 0, va = axis == 2 ? 1 : 2;
            // (within the snap to the input's corners and edges: 2^-22 x the diagonal)
            EXPECT_NEAR(uv->values[2 * v], p[ua], 1e-6);
            EXPECT_NEAR(uv->values[2 * v + 1], p[va], 1e-6);
          }
        }
      }
    }
  }
}

// A flat plane: interior UV = (dot(p - o, U), dot(p - o, V)) in the plane's frame (o the corners'
// mean, U along c1 - c0 + c2 - c3, N the plane normal, V = N x U); NORMAL = the side's +-N;
// TANGENT = U with w making N x T x w = V's direction; COLOR_0 white; other channels 0.
TEST(FragmentAttributes, Plane_InteriorFollowsThePlaneFrame) {
  Input in = textured_sphere(48, 24);
  const DecodedFracture d = fracture_with(in, plane_recipe(kTiltedPlane));
  ASSERT_EQ(d.recipe.planes.size(), 1u);
  const auto& c = d.recipe.planes[0].corners;  // the decoded (quantized) corners
  const V3 o{(c[0][0] + c[1][0] + c[2][0] + c[3][0]) / 4.0,
             (c[0][1] + c[1][1] + c[2][1] + c[3][1]) / 4.0,
             (c[0][2] + c[1][2] + c[2][2] + c[3][2]) / 4.0};
  const V3 N = unit(cross(sub(f3(c[2]), f3(c[0])), sub(f3(c[3]), f3(c[1]))));
  V3 U = sub(sub(f3(c[1]), f3(c[0])), sub(f3(c[3]), f3(c[2])));
  U = unit(sub(U, {N[0] * dot(U, N), N[1] * dot(U, N), N[2] * dot(U, N)}));
  const V3 V = cross(N, U);
  const auto faces = interior_faces(d);
  ASSERT_GT(faces.size(), 50u);
  for (const auto& face : faces)
    for (const InteriorCorner& ic : face) {
      const V3 q = sub(ic.p, o);
      EXPECT_NEAR(ic.u, dot(q, U), 2e-6);
      EXPECT_NEAR(ic.v, dot(q, V), 2e-6);
      const double side = dot(ic.face_normal, N) > 0 ? 1 : -1;
      EXPECT_GT(dot(ic.normal, N) * side, 1 - 1e-6);
      EXPECT_GT(dot(ic.tangent, U), 1 - 1e-6);
      EXPECT_GT(dot(cross(ic.normal, ic.tangent), V) * ic.w, 1 - 1e-5);
    }
  for (const FragmentMesh& f : d.fragments) {
    const AttributeChannel* color = channel(f, "COLOR_0");
    const AttributeChannel* h = channel(f, "_HEIGHT");
    for (size_t t = 0; t < f.triangle_count(); ++t)
      if (f.interior[t])
        for (int k = 0; k < 3; ++k) {
          const uint32_t v = f.triangles[3 * t + k];
          for (int a = 0; a < 4; ++a) EXPECT_EQ(color->values[4 * v + a], 1.0f);
          EXPECT_EQ(h->values[v], 0.0f);
        }
  }
}

// A cylinder: side faces (theta x r, t) with theta from cylinder_frame()'s u towards w and t the
// distance along the axis from c0; the normal radial, smooth.
TEST(FragmentAttributes, Cylinder_InteriorIsThetaTimesRadiusAndAxialDistance) {
  Input in = textured_sphere(48, 24);
  const Recipe recipe = recipe_named("sphere_cylinder");
  ASSERT_EQ(recipe.cylinders.size(), 1u);
  const DecodedFracture d = fracture_with(in, recipe);
  ASSERT_GE(d.fragments.size(), 2u);
  const CylinderCutter& cyl = d.recipe.cylinders[0];  // the decoded (quantized) one
  const CylinderFrame fr = cylinder_frame(cyl);
  const V3 c0 = f3(cyl.centers[0]), axis = f3(fr.axis), u = f3(fr.u), w = f3(fr.w);
  const double L = len(sub(f3(cyl.centers[1]), c0));
  size_t side = 0;
  for (const auto& face : interior_faces(d)) {
    const V3 fn = unit(face[0].face_normal);
    if (std::fabs(dot(fn, axis)) >= 0.9) continue;  // a cap (none here: the caps are outside)
    ++side;
    for (const InteriorCorner& ic : face) {
      const V3 q = sub(ic.p, c0);
      const double t = dot(q, axis);
      const double r = cyl.radii[0] + (cyl.radii[1] - cyl.radii[0]) * std::clamp(t / L, 0.0, 1.0);
      const double theta = std::atan2(dot(q, w), dot(q, u));
      EXPECT_NEAR(ic.v, t, 2e-6);
      EXPECT_NEAR(std::remainder(ic.u / r - theta, 2 * std::numbers::pi), 0, 1e-5);
      const V3 radial = unit(sub(q, {axis[0] * t, axis[1] * t, axis[2] * t}));
      const double facing = dot(fn, radial) > 0 ? 1 : -1;
      EXPECT_GT(dot(ic.normal, radial) * facing, 0.995);  // smooth: within pi/64 of radial
      const V3 around = cross(axis, radial);
      EXPECT_GT(dot(ic.tangent, around), 0.99);
    }
  }
  EXPECT_GT(side, 100u);
}

// A volume (rock_volume on a box): box projection in the volume's frame: local
// q = R^T (p - position) in mesh units; the face's dominant local normal axis x -> (q_y, q_z),
// y -> (q_x, q_z), z -> (q_x, q_y).
TEST(FragmentAttributes, Volume_InteriorIsABoxProjectionInTheVolumesFrame) {
  Input in;
  in.mesh = generate::box({-1, -1, -1}, {1, 1, 1}, 8);
  const DecodedFracture d = fracture_with(in, recipe_named("rock_volume"));
  ASSERT_GE(d.fragments.size(), 2u);
  const VolumeCutter& vol = d.recipe.volumes[0];
  const double k = std::numbers::pi / 180;
  const double cx = std::cos(vol.rotation[0] * k), sx = std::sin(vol.rotation[0] * k);
  const double cy = std::cos(vol.rotation[1] * k), sy = std::sin(vol.rotation[1] * k);
  const double cz = std::cos(vol.rotation[2] * k), sz = std::sin(vol.rotation[2] * k);
  const double R[3][3] = {{cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx},
                          {sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx},
                          {-sy, cy * sx, cy * cx}};
  auto local = [&](const V3& p) {
    const V3 q = sub(p, f3(vol.position));
    return V3{R[0][0] * q[0] + R[1][0] * q[1] + R[2][0] * q[2],
              R[0][1] * q[0] + R[1][1] * q[1] + R[2][1] * q[2],
              R[0][2] * q[0] + R[1][2] * q[1] + R[2][2] * q[2]};
  };
  const auto faces = interior_faces(d);
  ASSERT_GT(faces.size(), 200u);
  size_t exact = 0;
  for (const auto& face : faces) {
    const V3 n =
        local(V3{face[0].face_normal[0] + vol.position[0], face[0].face_normal[1] + vol.position[1],
                 face[0].face_normal[2] + vol.position[2]});
    std::array<int, 3> order{0, 1, 2};
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return std::fabs(n[a]) > std::fabs(n[b]); });
    const bool tie = std::fabs(n[order[0]]) - std::fabs(n[order[1]]) < 1e-3 * len(n);
    bool any = false;
    for (int dominant : {order[0], order[1]}) {
      if (dominant != order[0] && !tie) break;
      const int a = dominant == 0 ? 1 : 0, b = dominant == 2 ? 1 : 2;
      bool ok = true;
      for (const InteriorCorner& ic : face) {
        const V3 q = local(ic.p);
        ok &= std::fabs(ic.u - q[a]) < 2e-6 && std::fabs(ic.v - q[b]) < 2e-6;
      }
      any |= ok;
    }
    EXPECT_TRUE(any);
    exact += any;
  }
  EXPECT_EQ(exact, faces.size());
  expect_unit_normals(d);
}

// A noise-displaced plane: the interior normals are smooth (one vertex per position over the cut
// surface) and split from the surface at the rim (no vertex shared by a surface and a cut face).
TEST(FragmentAttributes, DisplacedPlane_InteriorSmoothAndSplitAtTheRim) {
  Input in = textured_sphere(48, 24);
  const DecodedFracture d = fracture_with(in, recipe_named("sphere_plane_noise"));
  ASSERT_GE(d.fragments.size(), 2u);
  size_t smooth = 0;
  for (const FragmentMesh& f : d.fragments) {
    std::map<V3, std::vector<uint32_t>> interior_at;
    std::vector<uint8_t> surface_vertex(f.vertex_count(), 0);
    for (size_t t = 0; t < f.triangle_count(); ++t)
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = f.triangles[3 * t + k];
        if (!f.interior[t]) {
          surface_vertex[v] = 1;
          continue;
        }
        auto& list = interior_at[frag_vertex(f, v)];
        if (std::find(list.begin(), list.end(), v) == list.end()) list.push_back(v);
      }
    for (const auto& [p, vertices] : interior_at) {
      for (uint32_t v : vertices) EXPECT_FALSE(surface_vertex[v]) << "the rim is split";
      smooth += vertices.size() == 1;
    }
    // Off the rim the cut surface has one vertex per position: count positions with more.
    size_t split = 0;
    std::map<V3, bool> rim;
    for (size_t t = 0; t < f.triangle_count(); ++t)
      if (!f.interior[t])
        for (int k = 0; k < 3; ++k) rim[frag_vertex(f, f.triangles[3 * t + k])] = true;
    for (const auto& [p, vertices] : interior_at)
      if (!rim.count(p)) split += vertices.size() > 1;
    EXPECT_EQ(split, 0u) << f.name;
  }
  EXPECT_GT(smooth, 100u);
  expect_unit_normals(d);
}

// Surface mode (an open mesh: the sphere without its north cap): the open pieces carry the
// attributes the same way (no interior faces).
TEST(FragmentAttributes, OpenSurface_PiecesCarryTheAttributes) {
  Input in = textured_sphere(48, 24);
  const size_t drop = 48;  // the north cap's fan
  in.mesh.triangles.erase(in.mesh.triangles.begin(), in.mesh.triangles.begin() + 3 * drop);
  in.mesh.instances[0].triangle_count -= static_cast<uint32_t>(drop);
  in.attributes.materials.erase(in.attributes.materials.begin(),
                                in.attributes.materials.begin() + drop);
  for (AttributeChannel& c : in.attributes.channels)
    c.values.erase(c.values.begin(),
                   c.values.begin() + static_cast<ptrdiff_t>(3 * drop * c.components));
  const DecodedFracture d = fracture_with(in, plane_recipe(kTiltedPlane), 0, true, true);
  ASSERT_EQ(d.fragments.size(), 2u);
  EXPECT_EQ(d.sealed, (std::vector<uint8_t>{0, 0}));
  size_t checked = 0;
  expect_surface_matches_input(d, in, checked);
  EXPECT_GT(checked, 2000u);
  expect_unit_normals(d);
}

// Without attributes nothing changes; with them, the same triangles at the same positions.
TEST(FragmentAttributes, WithoutAttributes_FragmentsAreUnchanged) {
  Input in = textured_sphere(48, 24);
  const Recipe recipe = plane_recipe(kTiltedPlane);
  ASSERT_TRUE(encode_fracture(ref(in.mesh), recipe, engine()).ok());
  DecodeFractureOptions o;
  o.explode = 0.1;
  Result<DecodedFracture> plain =
      decode_fracture(in.mesh.positions, in.mesh.triangles, engine(), o);
  ASSERT_TRUE(plain.ok()) << message_of(plain.error());
  o.attributes = &in.attributes;
  Result<DecodedFracture> rich = decode_fracture(in.mesh.positions, in.mesh.triangles, engine(), o);
  ASSERT_TRUE(rich.ok()) << message_of(rich.error());
  EXPECT_EQ(plain->ms.attributes, 0);
  ASSERT_EQ(plain->fragments.size(), rich->fragments.size());
  EXPECT_EQ(plain->volumes, rich->volumes);
  for (size_t i = 0; i < plain->fragments.size(); ++i) {
    const FragmentMesh& a = plain->fragments[i];
    const FragmentMesh& b = rich->fragments[i];
    EXPECT_TRUE(a.attributes.empty());
    EXPECT_TRUE(a.materials.empty());
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.offset, b.offset);
    EXPECT_EQ(a.interior, b.interior);
    ASSERT_EQ(a.triangles.size(), b.triangles.size());
    EXPECT_GE(b.vertex_count(), a.vertex_count());
    for (size_t c = 0; c < a.triangles.size(); ++c)
      EXPECT_EQ(frag_vertex(a, a.triangles[c]), frag_vertex(b, b.triangles[c]));
  }
}

TEST(FragmentAttributes, OneAndTwoThreads_SameBytes) {
  Input a = textured_sphere(48, 24), b = textured_sphere(48, 24);
  Recipe recipe = plane_recipe(kTiltedPlane);
  CylinderCutter c;
  c.centers = {Vec3f{0.1f, -1.5f, 0.0f}, Vec3f{-0.1f, 1.5f, 0.0f}};
  c.radii = {0.35f, 0.35f};
  c.quality = 32;
  recipe.cylinders.push_back(c);
  const DecodedFracture one = fracture_with(a, recipe, 1);
  const DecodedFracture two = fracture_with(b, recipe, 2);
  ASSERT_GE(one.fragments.size(), 4u);
  ASSERT_EQ(one.fragments.size(), two.fragments.size());
  for (size_t i = 0; i < one.fragments.size(); ++i) {
    const FragmentMesh& x = one.fragments[i];
    const FragmentMesh& y = two.fragments[i];
    EXPECT_EQ(x.positions, y.positions);
    EXPECT_EQ(x.triangles, y.triangles);
    EXPECT_EQ(x.materials, y.materials);
    ASSERT_EQ(x.attributes.size(), y.attributes.size());
    for (size_t k = 0; k < x.attributes.size(); ++k) {
      ASSERT_EQ(x.attributes[k].values.size(), y.attributes[k].values.size());
      EXPECT_EQ(std::memcmp(x.attributes[k].values.data(), y.attributes[k].values.data(),
                            4 * x.attributes[k].values.size()),
                0)
          << x.name << " " << x.attributes[k].name;
    }
  }
}

TEST(FragmentAttributes, AttributesThatDoNotFit_AreRefused) {
  Input in = textured_sphere(24, 12);
  ASSERT_TRUE(encode_fracture(ref(in.mesh), plane_recipe(kTiltedPlane), engine()).ok());
  in.attributes.channels[2].values.pop_back();
  DecodeFractureOptions o;
  o.attributes = &in.attributes;
  FractureFailure failure;
  Result<DecodedFracture> d =
      decode_fracture(in.mesh.positions, in.mesh.triangles, engine(), o, &failure);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status(), Status::kInvalidArgument);
  EXPECT_EQ(failure.step, FractureStep::kOptions);
  EXPECT_NE(d.error().message.find("TEXCOORD_0"), std::string::npos) << d.error().message;
  in = textured_sphere(24, 12);
  in.attributes.channels[0].components = 4;  // NORMAL has 3
  EXPECT_FALSE(validate_surface_attributes(in.attributes, in.mesh.triangles.size() / 3).ok());
  in = textured_sphere(24, 12);
  in.attributes.materials.pop_back();
  EXPECT_FALSE(validate_surface_attributes(in.attributes, in.mesh.triangles.size() / 3).ok());
  in = textured_sphere(24, 12);
  in.attributes.channels[1].values[7] = std::nanf("");
  EXPECT_FALSE(validate_surface_attributes(in.attributes, in.mesh.triangles.size() / 3).ok());
}

}  // namespace
}  // namespace meshbits
