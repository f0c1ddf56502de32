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
  // Directed edges (from << 32 | to) with their position 3 t + k (edge k of triangle t runs from
  // corner k to corner k + 1), sorted; then each one's reverse, found by a merge with the
  // reversed keys sorted the same way (two sorts and linear passes instead of a binary search
  // per edge and per fan step: 3.8% of a 1-thread cube_crack_noise profile before, the input check
  // of bulb_4 6.0 -> 4.5 ms after).
  const size_t ne = 3 * nt;
  std::vector<std::pair<uint64_t, uint32_t>> edges(ne);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint64_t from = s.triangles[3 * t + k], to = s.triangles[3 * t + (k + 1) % 3];
      edges[3 * t + static_cast<size_t>(k)] = {from << 32 | to, static_cast<uint32_t>(3 * t + static_cast<size_t>(k))};
    }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i + 1 < ne; ++i)
    if (edges[i].first == edges[i + 1].first)
      return bad(what,
                 "edge " + std::to_string(edges[i].first >> 32) + "-" + std::to_string(edges[i].first & 0xffffffffu) +
                     " is used twice in the same direction (inconsistent orientation or a non-manifold edge)",
                 "orient the faces consistently and remove duplicate faces");
  // reverse_of[p]: the position of the edge running opposite to the edge at position p, or
  // UINT32_MAX (a boundary edge).
  std::vector<std::pair<uint64_t, uint32_t>> reversed(ne);
  for (size_t i = 0; i < ne; ++i) {
    const uint64_t key = edges[i].first;
    reversed[i] = {(key & 0xffffffffu) << 32 | key >> 32, edges[i].second};
  }
  std::sort(reversed.begin(), reversed.end());
  std::vector<uint32_t> reverse_of(ne, UINT32_MAX);
  size_t boundary = 0;
  for (size_t i = 0, j = 0; i < ne; ++i) {
    while (j < ne && edges[j].first < reversed[i].first) ++j;
    if (j < ne && edges[j].first == reversed[i].first)
      reverse_of[reversed[i].second] = edges[j].second;
    else
      ++boundary;
  }
  if (boundary != 0)
    return bad(what, "not closed: " + std::to_string(boundary) + " boundary edges",
               "fracture needs a watertight mesh: fill its holes first, e.g. MeshLab 'Close Holes'");
  // Manifold vertices: the triangles around each vertex form one fan. The corner of triangle t at
  // vertex v (t = v, b, c) is followed by the corner of the triangle across edge c -> v: the
  // reverse of that edge runs v -> c and starts at v's corner there.
  std::vector<uint32_t> corners_at(nv, 0);
  for (uint32_t v : s.triangles) ++corners_at[v];
  std::vector<uint8_t> vertex_seen(nv, 0);
  for (size_t c0 = 0; c0 < ne; ++c0) {
    const uint32_t v = s.triangles[c0];
    if (vertex_seen[v]) continue;
    vertex_seen[v] = 1;
    uint32_t steps = 0;
    size_t c = c0;
    do {
      ++steps;
      const size_t t = c / 3, k = c % 3;
      c = reverse_of[3 * t + (k + 2) % 3];  // edge prev -> v of t, reversed: v -> prev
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
