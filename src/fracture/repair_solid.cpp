// round_solid_to_float(), remove_degenerate_triangles(), repair_self_intersections(): the clean-up
// of cut solids by edge flips and edge collapses that never move a vertex to a new position.
//
// Why collapses: an engine rounds every intersection point to double (CGAL's Epick does), and a
// file stores float32. Where a cut passes within rounding distance of a mesh vertex, a mesh edge or
// an earlier cut, it leaves edges a few ulps long; rounding can turn the slivers around them inside
// out so that they pierce a neighbour. Merging the ends of such an edge (the snap step of snap
// rounding, restricted to vertices the cut created) removes the sliver and cannot move any input
// vertex.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include "meshbits/core/bit_cast.hpp"
#include "meshbits/fracture/boolean.hpp"
#include "vec3_ops.hpp"

namespace meshbits {
namespace {

constexpr uint32_t kDead = UINT32_MAX;

using namespace fracture_detail::vec3;
// Distance of the vertex opposite the longest edge of triangle abc to that edge.
double height(const Vec3d& a, const Vec3d& b, const Vec3d& c);
double length_squared(const Vec3d& a, const Vec3d& b) {
  const Vec3d d = sub(a, b);
  return dot(d, d);
}

double height(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double longest = std::max({length_squared(a, b), length_squared(b, c), length_squared(c, a)});
  const Vec3d n = cross(sub(b, a), sub(c, a));
  return longest > 0 ? std::sqrt(dot(n, n) / longest) : 0;
}

struct Editor {
  SolidMesh& s;
  const BooleanEngine& engine;  // exact zero-area test
  const PositionSet* fixed;
  // Triangles around each vertex: a CSR built once (O(n), no hashing), plus the few vertices that
  // gained triangles through an edit. Entries are filtered on read (a triangle is around v while
  // it is alive and uses v), so losing a triangle needs no update.
  std::vector<uint32_t> start_, faces_;
  std::unordered_map<uint32_t, std::vector<uint32_t>> gained_;

  Vec3d p(uint32_t v) const { return s.vertex(v); }
  uint32_t* tri(uint32_t t) { return &s.triangles[3 * size_t{t}]; }
  const uint32_t* tri(uint32_t t) const { return &s.triangles[3 * size_t{t}]; }
  bool alive(uint32_t t) const { return s.triangles[3 * size_t{t}] != kDead; }
  bool uses(uint32_t t, uint32_t v) const { return alive(t) && (tri(t)[0] == v || tri(t)[1] == v || tri(t)[2] == v); }
  bool is_fixed(uint32_t v) const { return fixed != nullptr && fixed->contains(p(v)); }
  bool degenerate(uint32_t t) {
    const uint32_t* v = tri(t);
    return engine.is_degenerate_triangle(p(v[0]), p(v[1]), p(v[2]));
  }

  void build() {
    const size_t nv = s.vertex_count(), nt = s.triangle_count();
    start_.assign(nv + 1, 0);
    for (uint32_t v : s.triangles)
      if (v != kDead) ++start_[v + 1];
    for (size_t v = 0; v < nv; ++v) start_[v + 1] += start_[v];
    faces_.assign(start_[nv], 0);
    std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
    for (uint32_t t = 0; t < nt; ++t)
      if (alive(t))
        for (int k = 0; k < 3; ++k) faces_[fill[tri(t)[k]]++] = t;
    gained_.clear();
  }
  std::vector<uint32_t> faces_of(uint32_t v) const {
    std::vector<uint32_t> r;
    auto it = gained_.find(v);
    if (it != gained_.end()) {
      for (uint32_t f : it->second)
        if (uses(f, v)) r.push_back(f);
    } else {
      for (uint32_t i = start_[v]; i < start_[v + 1]; ++i)
        if (uses(faces_[i], v)) r.push_back(faces_[i]);
    }
    return r;
  }
  void gain(uint32_t v, uint32_t t) {
    auto it = gained_.find(v);
    if (it == gained_.end()) it = gained_.emplace(v, faces_of(v)).first;
    it->second.push_back(t);
  }
  // The live triangle with directed edge a -> b, or kDead.
  uint32_t face_with_edge(uint32_t a, uint32_t b) const {
    for (uint32_t f : faces_of(a))
      for (int k = 0; k < 3; ++k)
        if (tri(f)[k] == a && tri(f)[(k + 1) % 3] == b) return f;
    return kDead;
  }
  bool has_edge(uint32_t a, uint32_t b) const { return face_with_edge(a, b) != kDead || face_with_edge(b, a) != kDead; }

  // Triangle t = (B, P, Q) with B on segment PQ: flip PQ with the neighbour (Q, P, D).
  // With min_height > 0, refused unless both new triangles are at least that high (so that
  // flipping a cap never makes another one and flips cannot cycle).
  bool flip(uint32_t t, int k, double min_height = 0) {
    const uint32_t B = tri(t)[k], P = tri(t)[(k + 1) % 3], Q = tri(t)[(k + 2) % 3];
    const uint32_t n = face_with_edge(Q, P);
    if (n == kDead) return false;
    uint32_t D = kDead;
    for (int j = 0; j < 3; ++j)
      if (tri(n)[j] != P && tri(n)[j] != Q) D = tri(n)[j];
    if (D == kDead || D == B || has_edge(B, D)) return false;
    if (engine.is_degenerate_triangle(p(B), p(P), p(D)) ||
        engine.is_degenerate_triangle(p(B), p(D), p(Q)))
      return false;
    // When B is near (not on) PQ the new faces bend the neighbour's surface to pass through B:
    // refuse if that turns either of them over.
    const Vec3d normal = cross(sub(p(P), p(Q)), sub(p(D), p(Q)));
    if (dot(normal, cross(sub(p(P), p(B)), sub(p(D), p(B)))) <= 0 ||
        dot(normal, cross(sub(p(D), p(B)), sub(p(Q), p(B)))) <= 0)
      return false;
    if (min_height > 0 && (height(p(B), p(P), p(D)) < min_height || height(p(B), p(D), p(Q)) < min_height)) return false;
    tri(t)[0] = B, tri(t)[1] = P, tri(t)[2] = D;
    tri(n)[0] = B, tri(n)[1] = D, tri(n)[2] = Q;
    // The new faces lie in the neighbour's plane: they inherit its flag.
    s.interior[t] = s.interior[n];
    gain(B, n);
    gain(D, t);
    return true;
  }

  // Merges B into A along edge A-B; A keeps its position. Refused (false) when the link condition
  // fails, when B would move but is fixed, or when a triangle around B would flip or degenerate.
  bool collapse(uint32_t A, uint32_t B) {
    const uint32_t t = face_with_edge(A, B), n = face_with_edge(B, A);
    if (t == kDead || n == kDead) return false;
    auto third = [&](uint32_t f) {
      for (int j = 0; j < 3; ++j)
        if (tri(f)[j] != A && tri(f)[j] != B) return tri(f)[j];
      return kDead;
    };
    const uint32_t X = third(t), Y = third(n);
    if (X == kDead || Y == kDead || X == Y) return false;
    // Link condition: the only common neighbours of A and B are X and Y.
    auto neighbours = [&](uint32_t v) {
      std::vector<uint32_t> r;
      for (uint32_t f : faces_of(v))
        for (int j = 0; j < 3; ++j)
          if (tri(f)[j] != v) r.push_back(tri(f)[j]);
      std::sort(r.begin(), r.end());
      r.erase(std::unique(r.begin(), r.end()), r.end());
      return r;
    };
    const std::vector<uint32_t> na = neighbours(A), nb = neighbours(B);
    std::vector<uint32_t> common;
    std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(common));
    if (common != std::vector<uint32_t>{std::min(X, Y), std::max(X, Y)}) return false;
    std::vector<uint32_t> moved;
    for (uint32_t f : faces_of(B))
      if (f != t && f != n) moved.push_back(f);
    if (p(A) != p(B)) {
      if (is_fixed(B)) return false;
      for (uint32_t f : moved) {
        Vec3d q[3], r[3];
        for (int j = 0; j < 3; ++j) {
          q[j] = p(tri(f)[j]);
          r[j] = tri(f)[j] == B ? p(A) : q[j];
        }
        if (engine.is_degenerate_triangle(r[0], r[1], r[2])) return false;
        if (dot(cross(sub(q[1], q[0]), sub(q[2], q[0])), cross(sub(r[1], r[0]), sub(r[2], r[0]))) <= 0) return false;
      }
    }
    tri(t)[0] = tri(t)[1] = tri(t)[2] = kDead;
    tri(n)[0] = tri(n)[1] = tri(n)[2] = kDead;
    for (uint32_t f : moved) {
      for (int j = 0; j < 3; ++j)
        if (tri(f)[j] == B) tri(f)[j] = A;
      gain(A, f);
    }
    return true;
  }

  // Collapses edge a-b keeping the fixed end, or else the end with the smaller position (the same
  // choice on both sides of a cut, whose pieces share these vertices), or else the other one.
  bool collapse_edge(uint32_t a, uint32_t b) {
    const bool fa = is_fixed(a), fb = is_fixed(b);
    const bool same = p(a) == p(b);
    if (fa && fb && !same) return false;
    uint32_t keep = a, drop = b;
    if (fb && !fa) std::swap(keep, drop);
    else if (fa == fb && p(b) < p(a)) std::swap(keep, drop);
    if (collapse(keep, drop)) return true;
    return (same || !(fa || fb)) && collapse(drop, keep);
  }

  // One attempt on a degenerate triangle; true if the mesh changed.
  bool fix(uint32_t t) {
    const uint32_t* v = tri(t);
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = v[k], b = v[(k + 1) % 3];
      if (p(a) == p(b)) return collapse_edge(a, b);
    }
    // Collinear, distinct: the middle vertex is the one where the other two lie on opposite sides.
    for (int k = 0; k < 3; ++k) {
      const Vec3d m = p(v[k]), a = p(v[(k + 1) % 3]), b = p(v[(k + 2) % 3]);
      if (dot(sub(a, m), sub(b, m)) < 0) return flip(t, k);
    }
    return false;
  }

  // Removes zero-area triangles; true if the mesh changed.
  bool fix_degenerate() {
    bool changed = false;
    for (uint32_t t = 0; t < s.triangle_count(); ++t)
      if (alive(t) && degenerate(t)) changed |= fix(t);
    return changed;
  }
  // True when a live triangle has an edge at most `max_length` long with an end that may move.
  bool any_edge_shorter(double max_length) {
    const double max2 = max_length * max_length;
    for (uint32_t t = 0; t < s.triangle_count(); ++t) {
      if (!alive(t)) continue;
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = tri(t)[k], b = tri(t)[(k + 1) % 3];
        if (length_squared(p(a), p(b)) <= max2 && (!is_fixed(a) || !is_fixed(b))) return true;
      }
    }
    return false;
  }
  size_t degenerate_count() {
    size_t n = 0;
    for (uint32_t t = 0; t < s.triangle_count(); ++t) n += alive(t) && degenerate(t);
    return n;
  }

  // Collapses the given edges, shortest first (ties by vertex numbers: deterministic); returns the
  // number collapsed. An edge whose ends were merged or removed meanwhile is skipped.
  size_t collapse_edges(std::vector<std::pair<uint32_t, uint32_t>> edges) {
    std::vector<std::pair<double, std::pair<uint32_t, uint32_t>>> by_length;
    for (auto [a, b] : edges) by_length.push_back({length_squared(p(a), p(b)), {std::min(a, b), std::max(a, b)}});
    std::sort(by_length.begin(), by_length.end());
    by_length.erase(std::unique(by_length.begin(), by_length.end()), by_length.end());
    size_t done = 0;
    for (const auto& [len2, e] : by_length)
      if (has_edge(e.first, e.second))
        done += collapse_edge(e.first, e.second);
    return done;
  }

  // Edges of the live triangles `faces` no longer than `max_length` with an end that may move.
  std::vector<std::pair<uint32_t, uint32_t>> short_edges(const std::vector<uint32_t>& faces, double max_length) {
    std::vector<std::pair<uint32_t, uint32_t>> r;
    const double max2 = max_length * max_length;
    for (uint32_t t : faces) {
      if (!alive(t)) continue;
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = tri(t)[k], b = tri(t)[(k + 1) % 3];
        if (length_squared(p(a), p(b)) <= max2 && (!is_fixed(a) || !is_fixed(b))) r.emplace_back(a, b);
      }
    }
    return r;
  }

  // Index of the vertex opposite the longest edge of t, and its distance to that edge.
  std::pair<int, double> apex(uint32_t t) const {
    const uint32_t* v = tri(t);
    int k = 0;
    double longest = -1;
    for (int j = 0; j < 3; ++j) {
      const double l = length_squared(p(v[(j + 1) % 3]), p(v[(j + 2) % 3]));
      if (l > longest) longest = l, k = j;
    }
    const Vec3d n = cross(sub(p(v[1]), p(v[0])), sub(p(v[2]), p(v[0])));
    return {k, std::sqrt(dot(n, n) / longest)};
  }
  // Caps: live triangles of `faces` whose apex lies within `max_height` of the opposite (longest)
  // edge but not on it. Rounding turns them over as easily as slivers with a short edge.
  std::vector<uint32_t> caps(const std::vector<uint32_t>& faces, double max_height) {
    std::vector<uint32_t> r;
    for (uint32_t t : faces)
      if (alive(t) && !degenerate(t) && apex(t).second < max_height) r.push_back(t);
    return r;
  }
  // Flips the long edge of each cap with its neighbour when both new triangles are at least
  // min_height high (no vertex moves; the neighbour's surface moves by at most the cap's height).
  // Returns the number flipped.
  size_t flip_caps(const std::vector<uint32_t>& faces, double max_height, double min_height) {
    size_t done = 0;
    for (uint32_t t : faces)
      if (alive(t) && !degenerate(t)) {
        const auto [k, h] = apex(t);
        if (h < max_height) done += flip(t, k, min_height);
      }
    return done;
  }

  // The live triangles and the vertices still used, in canonicalize() order.
  SolidMesh compact() const {
    SolidMesh out;
    std::vector<uint32_t> remap(s.vertex_count(), kDead);
    for (uint32_t t = 0; t < s.triangle_count(); ++t) {
      if (s.triangles[3 * size_t{t}] == kDead) continue;
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = s.triangles[3 * size_t{t} + k];
        if (remap[v] == kDead) {
          remap[v] = static_cast<uint32_t>(out.vertex_count());
          out.positions.insert(out.positions.end(), {s.positions[3 * size_t{v}], s.positions[3 * size_t{v} + 1],
                                                     s.positions[3 * size_t{v} + 2]});
        }
        out.triangles.push_back(remap[v]);
      }
      out.interior.push_back(s.interior[t]);
    }
    canonicalize(out);
    return out;
  }
};

Result<SolidMesh> clean(const SolidMesh& solid, const BooleanEngine& engine, bool to_float,
                        std::string_view what, const RepairOptions& options) {
  SolidMesh s = solid;
  if (to_float)
    for (double& c : s.positions) {
      const float f[1] = {static_cast<float>(c)};  // through memory: see STYLE.md (GCC 12.2 SLP)
      c = double{f[0]};
    }
  if (s.interior.empty()) s.interior.assign(s.triangle_count(), 0);
  // The adjacency is built only when something needs fixing: most pieces have no zero-area
  // triangle and no short edge.
  Editor e{s, engine, options.fixed, {}, {}, {}};
  bool built = false;
  std::vector<uint32_t> all(s.triangle_count());
  for (uint32_t t = 0; t < s.triangle_count(); ++t) all[t] = t;
  const double snap = options.snap_length > 0 ? std::nextafter(options.snap_length, 0.0) : 0;  // strictly shorter
  for (int pass = 0; pass < 16; ++pass) {
    const bool degenerate = e.degenerate_count() != 0;
    const bool short_edge = snap > 0 && e.any_edge_shorter(snap);
    // Caps are flipped only after rounding to float32: between cuts, bending a neighbour by up to the
    // snap length can make a piece the next corefinement rejects (seen: CGAL "Unauthorized
    // intersections of constraints" on a sphere with two displaced planes sharing an axis).
    const std::vector<uint32_t> caps = snap > 0 && to_float ? e.caps(all, snap) : std::vector<uint32_t>{};
    if (!degenerate && !short_edge && caps.empty()) break;
    if (!built) {
      e.build();
      built = true;
    }
    bool changed = degenerate && e.fix_degenerate();
    if (short_edge) changed |= e.collapse_edges(e.short_edges(all, snap)) != 0;
    if (!caps.empty()) changed |= e.flip_caps(caps, snap, snap) != 0;
    if (!changed) break;
  }
  if (!built) {  // nothing to fix: skip the copy (and, between cuts, the re-sort)
    if (to_float) canonicalize(s);
    return s;
  }
  if (const size_t left = e.degenerate_count(); left != 0)
    return Error{Status::kUnsupported,
                 std::string(what).append(": ").append(to_float ? "rounding to float32 leaves " : "the cut leaves ")
                     .append(std::to_string(left))
                     .append(" zero-area triangles that no flip or collapse removes (keep the double-precision "
                             "fragment, or move the cutter slightly)")};
  return e.compact();
}

}  // namespace

Result<SolidMesh> round_solid_to_float(const SolidMesh& solid, const BooleanEngine& engine,
                                       std::string_view what, const RepairOptions& options) {
  return clean(solid, engine, true, what, options);
}

Result<SolidMesh> remove_degenerate_triangles(const SolidMesh& solid, const BooleanEngine& engine,
                                              std::string_view what, const RepairOptions& options) {
  return clean(solid, engine, false, what, options);
}

namespace {

using Position = std::array<uint64_t, 3>;  // a position's bits (positions compare bit for bit)
Position bits_of(const Vec3d& p) {
  return {meshbits::bit_cast<uint64_t>(p[0]), meshbits::bit_cast<uint64_t>(p[1]),
          meshbits::bit_cast<uint64_t>(p[2])};
}
// The three positions sorted (a key independent of the vertex order and orientation) and its
// hash (never 0: 0 marks an empty slot).
std::array<Position, 3> sorted_key(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  std::array<Position, 3> k{bits_of(a), bits_of(b), bits_of(c)};
  std::sort(k.begin(), k.end());
  return k;
}
uint64_t hash_key(const std::array<Position, 3>& k) {
  uint64_t h = 0x243F6A8885A308D3ull;
  for (const Position& p : k)
    for (uint64_t w : p) {
      h ^= w;
      h *= 0x9E3779B97F4A7C15ull;
      h ^= h >> 29;
    }
  return h == 0 ? 1 : h;
}

}  // namespace

SourceTriangles::SourceTriangles(std::vector<const SolidMesh*> sources)
    : sources_(std::move(sources)) {
  size_t total = 0;
  for (const SolidMesh* s : sources_)
    if (s) total += s->triangle_count();
  size_t size = 16;
  while (size < 2 * total) size *= 2;
  table_.assign(size, Entry{});
  const size_t mask = size - 1;
  for (uint32_t src = 0; src < sources_.size(); ++src) {
    const SolidMesh* s = sources_[src];
    if (!s) continue;
    for (uint32_t t = 0; t < s->triangle_count(); ++t) {
      const uint32_t* v = &s->triangles[3 * size_t{t}];
      const auto key = sorted_key(s->vertex(v[0]), s->vertex(v[1]), s->vertex(v[2]));
      const uint64_t h = hash_key(key);
      size_t i = h & mask;
      while (table_[i].hash != 0) i = (i + 1) & mask;  // duplicates kept: find() takes the first
      table_[i] = Entry{h, src, t};
    }
  }
}

uint32_t SourceTriangles::find(const Vec3d& a, const Vec3d& b, const Vec3d& c) const {
  if (table_.empty()) return kNone;
  const auto key = sorted_key(a, b, c);
  const uint64_t h = hash_key(key);
  const size_t mask = table_.size() - 1;
  uint32_t best = kNone;
  for (size_t i = h & mask; table_[i].hash != 0; i = (i + 1) & mask) {
    const Entry& e = table_[i];
    if (e.hash != h || e.source >= best) continue;
    const SolidMesh& s = *sources_[e.source];
    const uint32_t* v = &s.triangles[3 * size_t{e.triangle}];
    if (sorted_key(s.vertex(v[0]), s.vertex(v[1]), s.vertex(v[2])) == key) best = e.source;
  }
  return best;
}

std::vector<uint32_t> SourceTriangles::groups(const SolidMesh& solid) const {
  const size_t nv = solid.vertex_count(), nt = solid.triangle_count();
  std::vector<uint32_t> group(nt, 0);
  if (table_.empty()) return group;
  // Vertices sharing a position: their faces stay group 0 (a source has one vertex per position,
  // so two faces meeting at such a point do not meet as their source triangles do). Canonical
  // solids (fracture()'s) have their vertices sorted already.
  std::vector<uint32_t> order(nv);
  for (uint32_t v = 0; v < nv; ++v) order[v] = v;
  // (Compared as numbers: -0 and +0 count as one position, which only adds tests.)
  auto less = [&](uint32_t a, uint32_t b) { return solid.vertex(a) < solid.vertex(b); };
  if (!std::is_sorted(order.begin(), order.end(), less))
    std::stable_sort(order.begin(), order.end(), less);
  std::vector<uint8_t> shared(nv, 0);
  for (size_t i = 1; i < nv; ++i)
    if (solid.vertex(order[i]) == solid.vertex(order[i - 1]))
      shared[order[i]] = shared[order[i - 1]] = 1;
  // Faces that are source triangles; a vertex triple used twice (two faces on one triangle) is
  // group 0 on both.
  std::vector<std::pair<std::array<uint32_t, 3>, uint32_t>> found;
  for (uint32_t t = 0; t < nt; ++t) {
    const uint32_t* v = &solid.triangles[3 * size_t{t}];
    if (v[0] >= nv || v[1] >= nv || v[2] >= nv || shared[v[0]] || shared[v[1]] || shared[v[2]])
      continue;
    const uint32_t src = find(solid.vertex(v[0]), solid.vertex(v[1]), solid.vertex(v[2]));
    if (src == kNone) continue;
    group[t] = src + 1;
    std::array<uint32_t, 3> k{v[0], v[1], v[2]};
    std::sort(k.begin(), k.end());
    found.emplace_back(k, t);
  }
  std::sort(found.begin(), found.end());
  for (size_t i = 1; i < found.size(); ++i)
    if (found[i].first == found[i - 1].first)
      group[found[i].second] = group[found[i - 1].second] = 0;
  return group;
}

Result<SolidMesh> repair_self_intersections(const SolidMesh& solid, const BooleanEngine& engine,
                                            std::string_view what, const RepairOptions& options,
                                            size_t* repaired) {
  const double max_length = options.max_repair_length > 0 ? options.max_repair_length : 64 * options.snap_length;
  SolidMesh s = solid;
  if (s.interior.empty()) s.interior.assign(s.triangle_count(), 0);
  size_t collapsed = 0;
  for (int round = 0;; ++round) {
    // With the sources, every pair is tested except two faces that are (as point sets) two
    // triangles of one source, which that source's own freedom from self-intersections covers
    // (SourceTriangles::groups()); it does not matter how such a face came to be (untouched, or
    // remade by a repair), and every other face a repair below makes is group 0.
    auto pairs = options.sources
                     ? engine.find_self_intersections_grouped(s, options.sources->groups(s))
                     : engine.find_self_intersections(s, options.fixed);
    if (!pairs) return Error{pairs.status(), std::string(what).append(": ").append(pairs.error().message)};
    if (pairs->empty()) break;
    size_t done = 0;
    if (round < 8) {
      std::vector<uint32_t> faces;
      for (auto [a, b] : *pairs) faces.insert(faces.end(), {a, b});
      Editor e{s, engine, options.fixed, {}, {}, {}};
      e.build();
      done = e.collapse_edges(e.short_edges(faces, max_length));
      // Here any flip whose new triangles are not degenerate will do: the cap is the problem.
      done += e.flip_caps(faces, max_length, std::numeric_limits<double>::min());
      for (int pass = 0; pass < 16 && e.fix_degenerate(); ++pass) {
      }
      if (done != 0 && e.degenerate_count() == 0) s = e.compact();
      else done = 0;
    }
    if (done == 0)
      return Error{Status::kUnsupported,
                   std::string(what).append(": ").append(std::to_string(pairs->size()))
                       .append(" pairs of triangles intersect after rounding and no edge collapse or cap flip up to ")
                       .append(std::to_string(max_length))
                       .append(" removes them (move or reshape the cutter slightly)")};
    collapsed += done;
  }
  if (repaired) *repaired = collapsed;
  return s;
}

}  // namespace meshbits
