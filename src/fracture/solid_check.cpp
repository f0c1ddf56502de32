// check_closed() (standard library only) and check_solid(): check_closed() plus a conservative
// proof (proper_pairs.hpp) or, when it cannot prove the mesh, the engine's exact zero-area and
// self-intersection tests (include/meshbits/fracture/boolean.hpp).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "meshbits/fracture/boolean.hpp"
#include "proper_pairs.hpp"
#include "solid_check_internal.hpp"

namespace meshbits {
namespace {

Error bad(std::string_view what, const std::string& problem, const char* todo) {
  return Error{Status::kInvalidMesh, std::string(what) + ": " + problem + " (" + todo + ")"};
}

}  // namespace

Result<void> check_closed(const SolidMesh& s, std::string_view what) {
  const size_t nv = s.vertex_count(), nt = s.triangle_count();
  if (s.positions.size() % 3 != 0 || s.triangles.size() % 3 != 0)
    return bad(what, "position or index array length is not a multiple of 3", "this is a bug in the caller");
  if (!s.interior.empty() && s.interior.size() != nt)
    return bad(what, "interior flags do not match the triangle count", "this is a bug in the caller");
  if (nt < 4) return bad(what, "fewer than 4 triangles cannot bound a volume", "pass a closed solid");
  for (double c : s.positions)
    if (!std::isfinite(c)) return bad(what, "a vertex coordinate is NaN or infinite", "fix the mesh or cutter parameters");
  for (size_t t = 0; t < nt; ++t) {
    const uint32_t a = s.triangles[3 * t], b = s.triangles[3 * t + 1], c = s.triangles[3 * t + 2];
    if (a >= nv || b >= nv || c >= nv)
      return bad(what, "triangle " + std::to_string(t) + " refers to a vertex that does not exist", "fix the indices");
    if (a == b || b == c || a == c)
      return bad(what, "triangle " + std::to_string(t) + " repeats a vertex", "remove degenerate triangles");
  }
  // Directed edges (from << 32 | to) with their triangle, sorted.
  std::vector<std::pair<uint64_t, uint32_t>> edges(3 * nt);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint64_t from = s.triangles[3 * t + k], to = s.triangles[3 * t + (k + 1) % 3];
      edges[3 * t + static_cast<size_t>(k)] = {from << 32 | to, static_cast<uint32_t>(t)};
    }
  std::sort(edges.begin(), edges.end());
  auto find = [&](uint64_t key) -> const std::pair<uint64_t, uint32_t>* {
    auto it = std::lower_bound(edges.begin(), edges.end(), std::pair<uint64_t, uint32_t>{key, 0});
    return it != edges.end() && it->first == key ? &*it : nullptr;
  };
  size_t boundary = 0;
  for (size_t i = 0; i < edges.size(); ++i) {
    if (i + 1 < edges.size() && edges[i].first == edges[i + 1].first)
      return bad(what,
                 "edge " + std::to_string(edges[i].first >> 32) + "-" + std::to_string(edges[i].first & 0xffffffffu) +
                     " is used twice in the same direction (inconsistent orientation or a non-manifold edge)",
                 "orient the faces consistently and remove duplicate faces");
    const uint64_t reverse = (edges[i].first & 0xffffffffu) << 32 | edges[i].first >> 32;
    if (!find(reverse)) ++boundary;
  }
  if (boundary != 0)
    return bad(what, "not closed: " + std::to_string(boundary) + " boundary edges",
               "fracture needs a watertight mesh: fill its holes first, e.g. MeshLab 'Close Holes'");
  // Manifold vertices: the triangles around each vertex form one fan. The corner of triangle t at
  // vertex v (t = v, b, c) is followed by the corner of the triangle across edge c -> v.
  std::vector<uint32_t> corners_at(nv, 0);
  for (uint32_t v : s.triangles) ++corners_at[v];
  std::vector<uint8_t> visited(3 * nt, 0);
  std::vector<uint8_t> vertex_seen(nv, 0);
  for (size_t c0 = 0; c0 < 3 * nt; ++c0) {
    const uint32_t v = s.triangles[c0];
    if (vertex_seen[v]) continue;
    vertex_seen[v] = 1;
    uint32_t steps = 0;
    size_t c = c0;
    do {
      visited[c] = 1;
      ++steps;
      const size_t t = c / 3, k = c % 3;
      const uint32_t prev = s.triangles[3 * t + (k + 2) % 3];
      const auto* e = find(uint64_t{v} << 32 | prev);  // edge v -> prev lives in the next triangle
      const size_t tn = e->second;
      size_t kn = 0;
      while (s.triangles[3 * tn + kn] != v) ++kn;
      c = 3 * tn + kn;
    } while (c != c0 && steps <= corners_at[v]);
    if (steps != corners_at[v])
      return bad(what, "vertex " + std::to_string(v) + " is non-manifold (two cones of faces meet at one point)",
                 "split the vertex or repair the mesh");
  }
  const double volume = signed_volume(s);
  if (!(volume > 0))
    return bad(what, volume < 0 ? "faces are oriented inwards (negative volume)" : "encloses no volume",
               "flip the faces so that they face outwards");
  return {};
}

Result<void> check_solid(const SolidMesh& s, const BooleanEngine& engine, std::string_view what) {
  return fracture_detail::check_solid_hinted(s, engine, what,
                                             fracture_detail::kMeshSelfIntersectionHint);
}

Result<void> fracture_detail::check_solid_hinted(const SolidMesh& s, const BooleanEngine& engine,
                                                 std::string_view what,
                                                 const char* self_intersection_hint) {
  if (auto r = check_closed(s, what); !r) return r;
  // The conservative floating-point proof first: when it proves every triangle non-degenerate
  // and every touching pair proper, the engine's exact tests would find nothing (the input check
  // of decode_fracture() on bulb, 5,664 triangles: 8.4 -> 5.8 ms). Otherwise they decide.
  if (fracture_detail::proved_proper(s)) return {};
  for (size_t t = 0; t < s.triangle_count(); ++t)
    if (engine.is_degenerate_triangle(s.vertex(s.triangles[3 * t]),
                                      s.vertex(s.triangles[3 * t + 1]),
                                      s.vertex(s.triangles[3 * t + 2])))
      return bad(what, "triangle " + std::to_string(t) + " has zero area (collinear vertices)",
                 "remove degenerate triangles");
  auto pairs = engine.find_self_intersections(s);
  if (!pairs)
    return Error{pairs.status(), std::string(what).append(": ").append(pairs.error().message)};
  if (!pairs->empty())
    return bad(what,
               std::string("intersects itself (triangles ")
                   .append(std::to_string(pairs->front().first))
                   .append(" and ")
                   .append(std::to_string(pairs->front().second))
                   .append(", ")
                   .append(std::to_string(pairs->size()))
                   .append(pairs->size() == 1 ? " pair)" : " pairs)"),
               self_intersection_hint);
  return {};
}

}  // namespace meshbits
