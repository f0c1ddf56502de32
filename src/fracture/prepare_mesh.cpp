// prepare_mesh(): exact repairs and the split into parts
// (include/meshbits/fracture/prepare_mesh.hpp).
#include "meshbits/fracture/prepare_mesh.hpp"

#include <algorithm>
#include <array>
#include <numeric>
#include <string>
#include <utility>
#include <vector>
#include "union_find.hpp"

namespace meshbits {
namespace {

using fracture_detail::find_root;

// One use of an undirected edge (lo, hi) by a triangle, forward when it runs lo -> hi.
struct EdgeUse {
  uint64_t key;  // lo << 32 | hi
  uint32_t face;
  uint8_t forward;
  bool operator<(const EdgeUse& o) const { return key != o.key ? key < o.key : face < o.face; }
};

std::vector<EdgeUse> edge_uses(const std::vector<uint32_t>& tris) {
  std::vector<EdgeUse> uses(tris.size());
  for (size_t t = 0; t < tris.size() / 3; ++t)
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t a = tris[3 * t + k], b = tris[3 * t + (k + 1) % 3];
      uses[3 * t + k] = {uint64_t{std::min(a, b)} << 32 | std::max(a, b), static_cast<uint32_t>(t),
                         static_cast<uint8_t>(a < b)};
    }
  std::sort(uses.begin(), uses.end());
  return uses;
}

// Gives each fan of triangles around a vertex of `m` its own copy of the vertex, so that a
// halfedge mesh (the engine's Surface_mesh) can hold the part: where fans meet at a vertex only
// (a pinched, non-manifold vertex) and where they meet along an edge its two triangles use in one
// direction (a part step 3 could not orient). Two triangles are joined across an edge when they are
// its only two users, in opposite directions. The fan with a vertex's first corner keeps the
// vertex; copies are appended in corner order (deterministic). Returns the number of copies.
size_t split_fans(SolidMesh& m) {
  const size_t nt = m.triangle_count();
  std::vector<uint32_t> parent(3 * nt);  // corner 3 t + k: triangle t's k-th vertex
  std::iota(parent.begin(), parent.end(), 0u);
  auto corner = [&](uint32_t t, uint32_t v) {
    const size_t c = 3 * size_t{t};
    return static_cast<uint32_t>(m.triangles[c] == v ? c : m.triangles[c + 1] == v ? c + 1 : c + 2);
  };
  const std::vector<EdgeUse> uses = edge_uses(m.triangles);
  for (size_t i = 0; i < uses.size();) {
    size_t j = i + 1;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    if (j - i == 2 && uses[i].forward != uses[i + 1].forward)
      for (const uint32_t v : {static_cast<uint32_t>(uses[i].key >> 32), static_cast<uint32_t>(uses[i].key)}) {
        const uint32_t a = find_root(parent, corner(uses[i].face, v));
        const uint32_t b = find_root(parent, corner(uses[i + 1].face, v));
        parent[std::max(a, b)] = std::min(a, b);
      }
    i = j;
  }
  const size_t nv = m.vertex_count();
  std::vector<uint32_t> keeper(nv, UINT32_MAX), copy(3 * nt, UINT32_MAX);
  size_t copies = 0;
  for (uint32_t c = 0; c < 3 * nt; ++c) {
    const uint32_t v = m.triangles[c], r = find_root(parent, c);
    if (keeper[v] == UINT32_MAX) keeper[v] = r;
    if (r == keeper[v]) continue;
    if (copy[r] == UINT32_MAX) {
      copy[r] = static_cast<uint32_t>(m.vertex_count());
      m.positions.insert(m.positions.end(), {m.positions[3 * size_t{v}], m.positions[3 * size_t{v} + 1],
                                             m.positions[3 * size_t{v} + 2]});
      ++copies;
    }
    m.triangles[c] = copy[r];
  }
  return copies;
}

std::string hint_surface() {
  return " (or cut it as an open surface, without caps: --surface, "
         "PrepareMeshOptions::surface)";
}

}  // namespace

Result<PreparedMesh> prepare_mesh(const SolidMesh& mesh, const BooleanEngine& engine,
                                  const PrepareMeshOptions& options) {
  PreparedMesh out;
  MeshRepairReport& rep = out.report;
  const size_t nv = mesh.vertex_count();
  const size_t nt_in = mesh.triangle_count();
  for (uint32_t v : mesh.triangles)
    if (v >= nv)
      return Error{Status::kInvalidMesh, "mesh: a triangle refers to a vertex that does not exist"};

  // 1. Repeated-vertex and duplicate triangles (the first of each vertex set is kept).
  std::vector<uint32_t> kept;  // input triangle numbers
  kept.reserve(nt_in);
  {
    std::vector<std::pair<std::array<uint32_t, 3>, uint32_t>> sorted;
    sorted.reserve(nt_in);
    for (uint32_t t = 0; t < nt_in; ++t) {
      std::array<uint32_t, 3> v{mesh.triangles[3 * size_t{t}], mesh.triangles[3 * size_t{t} + 1],
                                mesh.triangles[3 * size_t{t} + 2]};
      if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) {
        ++rep.degenerate_triangles;
        continue;
      }
      std::sort(v.begin(), v.end());
      sorted.push_back({v, t});
    }
    std::sort(sorted.begin(), sorted.end());
    for (size_t i = 0; i < sorted.size(); ++i) {
      if (i > 0 && sorted[i].first == sorted[i - 1].first) {
        ++rep.duplicate_triangles;
        continue;
      }
      kept.push_back(sorted[i].second);
    }
    std::sort(kept.begin(), kept.end());
  }
  const size_t nt = kept.size();
  std::vector<uint32_t> tris(3 * nt);
  for (size_t i = 0; i < nt; ++i)
    for (size_t k = 0; k < 3; ++k) tris[3 * i + k] = mesh.triangles[3 * size_t{kept[i]} + k];

  // 2. Parts: union over edges used by exactly two triangles.
  const std::vector<EdgeUse> uses = edge_uses(tris);
  std::vector<uint32_t> parent(nt);
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<uint8_t> open_or_junction(nt, 0);  // a triangle with an edge not shared by exactly 2
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    if (j - i == 2) {
      const uint32_t ra = find_root(parent, uses[i].face), rb = find_root(parent, uses[i + 1].face);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    } else {
      for (size_t k = i; k < j; ++k) open_or_junction[uses[k].face] = 1;
    }
    i = j;
  }
  std::vector<uint32_t> part_of(nt), part_of_root(nt, UINT32_MAX);
  size_t parts = 0;
  for (uint32_t t = 0; t < nt; ++t) {
    const uint32_t r = find_root(parent, t);
    if (part_of_root[r] == UINT32_MAX) part_of_root[r] = static_cast<uint32_t>(parts++);
    part_of[t] = part_of_root[r];
  }
  rep.parts = parts;

  // 3. Orientation: breadth-first over the two-triangle edges, from each part's first triangle.
  std::vector<uint8_t> visited(nt, 0), flip(nt, 0), orientable(parts, 1), closed(parts, 1);
  {
    // Neighbours across two-triangle edges, with "same direction" when both use it the same way.
    std::vector<std::array<uint32_t, 3>> across(nt, {UINT32_MAX, UINT32_MAX, UINT32_MAX});
    std::vector<std::array<uint8_t, 3>> same(nt);
    std::vector<uint8_t> slot(nt, 0);
    for (size_t i = 0; i < uses.size();) {
      size_t j = i;
      while (j < uses.size() && uses[j].key == uses[i].key) ++j;
      if (j - i == 2) {
        const EdgeUse& a = uses[i];
        const EdgeUse& b = uses[i + 1];
        const uint8_t s = a.forward == b.forward;
        across[a.face][slot[a.face]] = b.face;
        same[a.face][slot[a.face]++] = s;
        across[b.face][slot[b.face]] = a.face;
        same[b.face][slot[b.face]++] = s;
      }
      i = j;
    }
    std::vector<uint32_t> queue;
    for (uint32_t t0 = 0; t0 < nt; ++t0) {
      if (visited[t0]) continue;
      visited[t0] = 1;
      queue.assign(1, t0);
      for (size_t q = 0; q < queue.size(); ++q) {
        const uint32_t t = queue[q];
        for (int k = 0; k < slot[t]; ++k) {
          const uint32_t u = across[t][k];
          const uint8_t want = static_cast<uint8_t>(flip[t] ^ same[t][k]);  // u's flip
          if (!visited[u]) {
            visited[u] = 1;
            flip[u] = want;
            queue.push_back(u);
          } else if (flip[u] != want) {
            orientable[part_of[t]] = 0;
          }
        }
      }
    }
    for (uint32_t t = 0; t < nt; ++t)
      if (open_or_junction[t]) closed[part_of[t]] = 0;
  }

  // A mesh that is one part needing no repair is returned as it is (step 4): known here, without
  // extracting it, when no triangle was removed or flipped, every vertex is used (the part's
  // bounds, hence its signed volume, are then the mesh's) and it is not inside out.
  bool any_flip = false;
  for (uint32_t t = 0; t < nt && !any_flip; ++t) any_flip = flip[t] && orientable[part_of[t]];
  bool as_is = parts == 1 && nt == nt_in && !any_flip;
  if (as_is) {
    std::vector<uint8_t> used(nv, 0);
    for (uint32_t v : tris) used[v] = 1;
    as_is = std::all_of(used.begin(), used.end(), [](uint8_t u) { return u != 0; }) &&
            !(closed[0] && orientable[0] && signed_volume(mesh) < 0);
  }

  // Extract the parts (own vertices, numbered by first use), flipped where step 3 says.
  std::vector<MeshPart> result(parts);
  if (!as_is) {
    std::vector<uint32_t> remap(nv, UINT32_MAX), owner(nv, UINT32_MAX);
    for (uint32_t t = 0; t < nt; ++t) {
      const uint32_t p = part_of[t];
      SolidMesh& m = result[p].mesh;
      uint32_t v[3] = {tris[3 * size_t{t}], tris[3 * size_t{t} + 1], tris[3 * size_t{t} + 2]};
      if (flip[t] && orientable[p]) std::swap(v[1], v[2]);
      for (uint32_t x : v) {
        if (owner[x] != p) {
          owner[x] = p;
          remap[x] = static_cast<uint32_t>(m.vertex_count());
          m.positions.insert(m.positions.end(),
                             {mesh.positions[3 * size_t{x}], mesh.positions[3 * size_t{x} + 1],
                              mesh.positions[3 * size_t{x} + 2]});
        }
        m.triangles.push_back(remap[x]);
      }
      m.interior.push_back(mesh.is_interior(kept[t]) ? 1 : 0);
    }
  }
  std::vector<uint8_t> inverted(parts, 0);
  for (size_t p = 0; p < parts && !as_is; ++p) {
    SolidMesh& m = result[p].mesh;
    if (closed[p] && orientable[p] && signed_volume(m) < 0) {
      inverted[p] = 1;
      for (size_t t = 0; t < m.triangle_count(); ++t)
        std::swap(m.triangles[3 * t + 1], m.triangles[3 * t + 2]);
    }
  }
  for (uint32_t t = 0; t < nt; ++t) {
    const uint32_t p = part_of[t];
    rep.flipped_triangles += ((flip[t] && orientable[p]) ? 1 : 0) ^ inverted[p];
  }

  // 4. Solids and surfaces.
  const bool untouched = parts == 1 && !rep.repaired();  // as_is implies it
  for (size_t p = 0; p < parts; ++p) {
    const std::string what = parts == 1 ? std::string("mesh")
                                        : std::string("part ")
                                              .append(std::to_string(p + 1))
                                              .append(" of ")
                                              .append(std::to_string(parts));
    Result<void> ok = check_solid(untouched ? mesh : result[p].mesh, engine, what);
    if (ok) {
      result[p].solid = true;
      ++rep.solid_parts;
      continue;
    }
    if (ok.status() != Status::kInvalidMesh) return ok.error();
    if (!options.surface) return Error{Status::kInvalidMesh, ok.error().message + hint_surface()};
    if (rep.surface_reason.empty()) rep.surface_reason = ok.error().message;
    ++rep.surface_parts;
  }
  if (untouched) {
    result[0].mesh = mesh;
    if (result[0].mesh.interior.empty()) result[0].mesh.interior.assign(nt, 0);
  }
  for (MeshPart& part : result)
    if (!part.solid) rep.split_vertices += split_fans(part.mesh);
  out.parts = std::move(result);
  return out;
}

}  // namespace meshbits
