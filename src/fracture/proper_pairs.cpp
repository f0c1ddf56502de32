// The conservative proof that a solid's triangles meet only in what they share (proper_pairs.hpp):
// error-bounded floating-point predicates, a hash grid, and the disk certificate.
#include "proper_pairs.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <unordered_map>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "cell_table.hpp"
#include "vec3_ops.hpp"

namespace meshbits::fracture_detail {
namespace {

using namespace vec3;

// Signs of determinants, certified: +1 / -1, or 0 when the rounding error bound does not exclude
// zero. The bounds are 1e-14 x the permanent, well above Shewchuk's (3.3e-16 and 7.8e-16).
constexpr double kErr = 1e-14;
int orient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  const double l = (bx - ax) * (cy - ay), r = (by - ay) * (cx - ax);
  const double det = l - r, bound = kErr * (std::fabs(l) + std::fabs(r));
  return det > bound ? 1 : det < -bound ? -1 : 0;
}
int orient2d_axis(int k, const Vec3d& a, const Vec3d& b,
                  const Vec3d& c) {  // projection dropping axis k
  const int x = (k + 1) % 3, y = (k + 2) % 3;
  return orient2d(a[x], a[y], b[x], b[y], c[x], c[y]);
}
int orient3d(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  const Vec3d u = sub(a, d), v = sub(b, d), w = sub(c, d);
  const double t1 = u[0] * (v[1] * w[2] - v[2] * w[1]), t2 = u[1] * (v[2] * w[0] - v[0] * w[2]),
               t3 = u[2] * (v[0] * w[1] - v[1] * w[0]);
  const double perm = std::fabs(u[0]) * (std::fabs(v[1] * w[2]) + std::fabs(v[2] * w[1])) +
                      std::fabs(u[1]) * (std::fabs(v[2] * w[0]) + std::fabs(v[0] * w[2])) +
                      std::fabs(u[2]) * (std::fabs(v[0] * w[1]) + std::fabs(v[1] * w[0]));
  const double det = t1 + t2 + t3, bound = kErr * perm;
  return det > bound ? 1 : det < -bound ? -1 : 0;
}

// Triangles sharing edge ab, with c and d their third vertices: they meet only along ab unless
// they are coplanar with c and d on the same side of ab. Proved when the four points are not
// coplanar, or when some axis projection puts c and d strictly on opposite sides of ab (that
// projection maps the common plane, if any, one to one).
bool edge_pair_proper(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) {
  if (orient3d(a, b, c, d) != 0) return true;
  for (int k = 0; k < 3; ++k) {
    const int sc = orient2d_axis(k, a, b, c), sd = orient2d_axis(k, a, b, d);
    if (sc != 0 && sd == -sc) return true;
  }
  return false;
}

// Triangles (v, a1, a2) and (v, b1, b2) sharing only vertex v meet only there when the plane of
// one has the other's two far vertices strictly on one side, or when in some axis projection
// that keeps the first triangle non-degenerate a line through v along one of the four edges at v
// has its own triangle's third vertex strictly on one side and the other triangle's two far
// vertices strictly on the other (then the projections meet only at v, and the projection is one
// to one on the first triangle).
bool vertex_pair_proper(const Vec3d& v, const Vec3d& a1, const Vec3d& a2, const Vec3d& b1,
                        const Vec3d& b2) {
  // A plane through v with normal w, a1 and a2 strictly on its positive side, b1 and b2 strictly
  // on its negative one, separates the triangles. (Any w is a valid normal; only the rounding of
  // the side tests matters, and it is bounded.)
  auto separated_by = [&](const Vec3d& w) {
    auto side = [&](const Vec3d& p) {
      double d = 0, scale = 0;
      for (int x = 0; x < 3; ++x) {
        d += w[x] * (p[x] - v[x]);
        scale += std::fabs(w[x]) * (std::fabs(p[x]) + std::fabs(v[x]));
      }
      const double err = 8 * kErr * scale;
      return d > err ? 1 : d < -err ? -1 : 0;
    };
    return side(a1) == 1 && side(a2) == 1 && side(b1) == -1 && side(b2) == -1;
  };
  if (separated_by(sub(add(a1, a2), add(b1, b2))))
    return true;  // between the centroids: cheap, usual
  const int s1 = orient3d(v, a1, a2, b1), s2 = orient3d(v, a1, a2, b2);
  if (s1 != 0 && s1 == s2) return true;
  const int t1 = orient3d(v, b1, b2, a1), t2 = orient3d(v, b1, b2, a2);
  if (t1 != 0 && t1 == t2) return true;
  // The plane through v normal to w = the sum of the unit directions from v to a1 and a2 minus
  // those to b1 and b2 (between the two triangles: it separates two triangles opposite each
  // other in a flat star, or a sheet's rim triangle from the next wall's): a1, a2 strictly on
  // its positive side and b1, b2 strictly on the negative one. (Any w is a valid normal; the
  // rounding of w does not matter, only that of the side tests, which is bounded.)
  auto unit = [&](const Vec3d& p) {
    const Vec3d d = sub(p, v);
    return mul(d, 1 / std::max(norm(d), 1e-300));
  };
  auto normalized = [](const Vec3d& d) { return mul(d, 1 / std::max(norm(d), 1e-300)); };
  const Vec3d ma = add(unit(a1), unit(a2)), mb = add(unit(b1), unit(b2));
  if (separated_by(sub(ma, mb))) return true;
  if (separated_by(sub(normalized(ma), normalized(mb)))) return true;  // between the two bisectors
  // The general candidate: w such that w.g > 0 for g = a1, a2, -b1, -b2 (directions from v) is
  // an interior point of the cone dual to theirs; the sum of its extreme rays (cross products of
  // two of the g that are >= 0 on the other two) is one when the cone has an interior.
  const Vec3d g[4] = {unit(a1), unit(a2), mul(unit(b1), -1), mul(unit(b2), -1)};
  Vec3d w{0, 0, 0};
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      Vec3d c = cross(g[i], g[j]);
      const double l = norm(c);
      if (!(l > 1e-12)) continue;
      c = mul(c, 1 / l);
      bool pos = true, neg = true;
      for (int k = 0; k < 4; ++k)
        if (k != i && k != j) pos &= dot(c, g[k]) >= -1e-12, neg &= dot(c, g[k]) <= 1e-12;
      if (pos)
        w = add(w, c);
      else if (neg)
        w = sub(w, c);
    }
  if (separated_by(w)) return true;
  for (int k = 0; k < 3; ++k) {
    if (orient2d_axis(k, v, a1, a2) == 0 && orient2d_axis(k, v, b1, b2) == 0) continue;
    const Vec3d* rays[4][4] = {
        {&a1, &a2, &b1, &b2}, {&a2, &a1, &b1, &b2}, {&b1, &b2, &a1, &a2}, {&b2, &b1, &a1, &a2}};
    for (const auto& r : rays) {  // line v -> r[0]; own third vertex r[1]; the other's r[2], r[3]
      const int own = orient2d_axis(k, v, *r[0], *r[1]);
      if (own == 0) continue;
      if (orient2d_axis(k, v, *r[0], *r[2]) == -own && orient2d_axis(k, v, *r[0], *r[3]) == -own)
        return true;
    }
  }
  return false;
}

// Triangles with no common vertex are disjoint when some axis separates their projections by
// more than the dot products' rounding error: the face normals, the in-plane edge normals, the
// edge cross products (the separating axis theorem's candidates; any exact vector is a valid
// axis, so the rounding of the axis itself does not matter).
bool disjoint_pair_proper(const Vec3d* a, const Vec3d* b) {
  Vec3d ea[3], eb[3];
  for (int i = 0; i < 3; ++i) ea[i] = sub(a[(i + 1) % 3], a[i]), eb[i] = sub(b[(i + 1) % 3], b[i]);
  const Vec3d na = cross(ea[0], ea[1]), nb = cross(eb[0], eb[1]);
  auto separates = [&](const Vec3d& w) {
    double alo = INFINITY, ahi = -INFINITY, blo = INFINITY, bhi = -INFINITY, scale = 0;
    for (int i = 0; i < 3; ++i) {
      const double pa = dot(w, a[i]), pb = dot(w, b[i]);
      alo = std::min(alo, pa), ahi = std::max(ahi, pa), blo = std::min(blo, pb),
      bhi = std::max(bhi, pb);
      for (int x = 0; x < 3; ++x)
        scale = std::max({scale, std::fabs(w[x] * a[i][x]), std::fabs(w[x] * b[i][x])});
    }
    const double err = 8 * kErr * scale;
    return ahi + err < blo || bhi + err < alo;
  };
  if (separates(na) || separates(nb)) return true;
  for (int i = 0; i < 3; ++i)
    if (separates(cross(na, ea[i])) || separates(cross(nb, eb[i]))) return true;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (separates(cross(ea[i], eb[j]))) return true;
  return false;
}

// The sign of a x b - c x d (a 2D orientation from differences of projected points), or 0 when
// rounding could change it: every input carries an absolute error of at most `e` (the projection's
// and the subtraction's), the products and the difference round once more.
int certified_sign(double a, double b, double c, double d, double e) {
  constexpr double u = 0x1p-53;
  const double det = a * b - c * d;
  const double bound = (std::fabs(a) + std::fabs(b) + std::fabs(c) + std::fabs(d)) * e + 2 * e * e +
                       4 * u * (std::fabs(a * b) + std::fabs(c * d));
  return det > 2 * bound ? 1 : det < -2 * bound ? -1 : 0;
}

// Cell key -> dense id, in order of first insertion.
class CellIds {
 public:
  explicit CellIds(size_t expected) : table_(expected) {}
  uint32_t get_or_add(uint64_t key) {
    bool added = false;
    uint32_t& id = table_.at(key, &added);
    if (added) id = static_cast<uint32_t>(table_.size() - 1);
    return id;
  }
  uint32_t find(uint64_t key) const {  // UINT32_MAX when absent
    const uint32_t* id = table_.find(key);
    return id ? *id : UINT32_MAX;
  }
  size_t size() const { return table_.size(); }

 private:
  fracture_detail::CellTable<uint32_t> table_;
};

}  // namespace

// A certificate that the `sheet` triangles of `m` from `first` on (a plane slab's sheet or back
// cap fan, a cylinder's end cap: a triangulated disk) meet only in the vertices and edges they
// share: under the linear map p -> (e1 . p, e2 . p)
// (e1, e2 spanning the plane normal to n), every one of them keeps one orientation and the
// sheet's border maps to a simple closed polygon. Then the map is injective on the sheet (the
// degree of a point inside the border polygon is 1, and each triangle covering it counts +1), so
// two sheet triangles can only meet where their images do, in what they share. Every test is
// error-bounded (certified_sign()); false when one cannot be proved or the border is not one loop
// (the caller then proves the pairs one by one). O(sheet) plus O(L^2) for L border edges (L <= 4096).
bool sheet_is_height_field(const SolidMesh& m, size_t first, size_t sheet, const Vec3d& n) {
  if (sheet == 0 || first + sheet > m.triangle_count()) return false;
  const int k = std::fabs(n[0]) < std::fabs(n[1]) ? (std::fabs(n[0]) < std::fabs(n[2]) ? 0 : 2)
                                                  : (std::fabs(n[1]) < std::fabs(n[2]) ? 1 : 2);
  Vec3d helper{0, 0, 0};
  helper[k] = 1;
  Vec3d e1 = cross(n, helper);
  e1 = mul(e1, 1 / norm(e1));
  const Vec3d e2 = cross(n, e1);
  const size_t nv = m.vertex_count();
  std::vector<double> uv(2 * nv, 0);
  std::vector<uint8_t> used(nv, 0);
  double e = 0;  // the projection's error bound, the same for every coordinate
  constexpr double u = 0x1p-53;
  for (size_t t = first; t < first + sheet; ++t)
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = m.triangles[3 * t + c];
      if (used[v]) continue;
      used[v] = 1;
      const Vec3d p = m.vertex(v);
      uv[2 * v] = dot(e1, p);
      uv[2 * v + 1] = dot(e2, p);
      for (const Vec3d& a : {e1, e2})
        e = std::max(e, 4 * u * (std::fabs(a[0] * p[0]) + std::fabs(a[1] * p[1]) + std::fabs(a[2] * p[2])));
    }
  // Differences of two projected values: 2e, plus their own rounding (kept below by the
  // magnitude term of certified_sign()); doubled once more for the subtraction itself.
  const double de = 2 * e + 4 * u * e;
  int orientation = 0;
  for (size_t t = first; t < first + sheet; ++t) {
    const uint32_t* v = &m.triangles[3 * t];
    const double a = uv[2 * v[1]] - uv[2 * v[0]], b = uv[2 * v[2] + 1] - uv[2 * v[0] + 1];
    const double c = uv[2 * v[1] + 1] - uv[2 * v[0] + 1], d = uv[2 * v[2]] - uv[2 * v[0]];
    const int sign = certified_sign(a, b, c, d, de + 2 * u * (std::fabs(a) + std::fabs(b) + std::fabs(c) + std::fabs(d)));
    if (sign == 0 || (orientation != 0 && sign != orientation)) return false;
    orientation = sign;
  }
  // The border: directed edges of the sheet whose reverse is not a sheet edge, one loop.
  std::unordered_map<uint64_t, uint32_t> edges;  // (a << 32 | b) -> count
  edges.reserve(3 * sheet);
  auto key = [](uint32_t a, uint32_t b) { return uint64_t{a} << 32 | b; };
  for (size_t t = first; t < first + sheet; ++t)
    for (int c = 0; c < 3; ++c) ++edges[key(m.triangles[3 * t + c], m.triangles[3 * t + (c + 1) % 3])];
  std::unordered_map<uint32_t, uint32_t> next;
  for (const auto& [ab, count] : edges) {
    const auto a = static_cast<uint32_t>(ab >> 32), b = static_cast<uint32_t>(ab);
    if (count != 1) return false;  // an edge used twice in one direction: not a disk
    if (edges.count(key(b, a))) continue;
    if (!next.emplace(a, b).second) return false;  // two border edges leave one vertex
  }
  if (next.size() < 3 || next.size() > 4096) return false;
  std::vector<uint32_t> loop;
  loop.reserve(next.size());
  uint32_t at = next.begin()->first;
  for (size_t i = 0; i < next.size(); ++i) {
    loop.push_back(at);
    const auto it = next.find(at);
    if (it == next.end()) return false;
    at = it->second;
  }
  if (at != loop[0]) return false;  // more than one loop
  const size_t L = loop.size();
  // A disk: V - E + F = 1 (E = (3F + L) / 2: interior edges counted from both sides).
  size_t vertices = 0;
  for (uint8_t x : used) vertices += x;
  if (2 * (vertices + sheet) != 3 * sheet + L + 2) return false;
  auto X = [&](size_t i) { return uv[2 * loop[i % L]]; };
  auto Y = [&](size_t i) { return uv[2 * loop[i % L] + 1]; };
  auto slack = [&](double a, double b, double c, double d) {
    return de + 2 * u * (std::fabs(a) + std::fabs(b) + std::fabs(c) + std::fabs(d));
  };
  // Orientation of point j against edge i -> i + 1: certified sign or 0.
  auto side = [&](size_t i, size_t j) {
    const double a = X(i + 1) - X(i), b = Y(j) - Y(i), c = Y(i + 1) - Y(i), d = X(j) - X(i);
    return certified_sign(a, b, c, d, slack(a, b, c, d));
  };
  for (size_t i = 0; i < L; ++i) {
    // Consecutive edges i, i + 1 share a vertex; they overlap beyond it only folding back on one
    // line: a certified turn, or a certified forward direction, excludes that.
    const double ax = X(i + 1) - X(i), ay = Y(i + 1) - Y(i), bx = X(i + 2) - X(i + 1), by = Y(i + 2) - Y(i + 1);
    const bool turns = side(i, i + 2) != 0;
    const double forward = ax * bx + ay * by;
    const double forward_bound = (std::fabs(ax) + std::fabs(ay) + std::fabs(bx) + std::fabs(by)) * slack(ax, ay, bx, by) * 2 +
                                 4 * u * (std::fabs(ax * bx) + std::fabs(ay * by));
    if (!turns && !(forward > 2 * forward_bound)) return false;
    // Edges that share no vertex: separated boxes (with the error), or a certified separating
    // line (one edge's two ends strictly on one side of the other's line).
    for (size_t j = i + 2; j < L; ++j) {
      if ((j + 1) % L == i) continue;  // the edge before i: adjacent
      const double lo1x = std::min(X(i), X(i + 1)), hi1x = std::max(X(i), X(i + 1));
      const double lo1y = std::min(Y(i), Y(i + 1)), hi1y = std::max(Y(i), Y(i + 1));
      const double lo2x = std::min(X(j), X(j + 1)), hi2x = std::max(X(j), X(j + 1));
      const double lo2y = std::min(Y(j), Y(j + 1)), hi2y = std::max(Y(j), Y(j + 1));
      if (hi1x + 2 * e < lo2x || hi2x + 2 * e < lo1x || hi1y + 2 * e < lo2y || hi2y + 2 * e < lo1y) continue;
      const int s1 = side(i, j), s2 = side(i, j + 1), s3 = side(j, i), s4 = side(j, i + 1);
      if ((s1 != 0 && s1 == s2) || (s3 != 0 && s3 == s4)) continue;
      return false;
    }
  }
  return true;
}

// True when the closed solid `m` (float32-rounded) is proved free of zero-area triangles and of
// self-intersections: every pair of triangles that can meet is proved to meet only in what they
// share (edge_pair_proper, vertex_pair_proper, disjoint_pair_proper). Triangles are binned in a
// hash grid (cell 2x the median triangle size) in every cell their box covers, or, for a triangle
// whose box covers more than 8 cells (a fan's long triangles), in the cells its plane crosses
// (column by column along the plane's steepest axis, with a generous slack): a superset of the
// cells the triangle meets, so two triangles that meet share a cell. Each pair sharing a cell is
// examined once (a stamp per triangle). O(n) for triangles of even size. False as well when a
// triangle would need more than 2^16 cells (the caller then keeps the double cutter).
// `known`: disjoint ranges [first, end) of triangles known to be proper among themselves (a
// sheet_is_height_field() disk, or a crop's triangles that are bit for bit the certified full
// cutter's, sharing vertices as there): pairs within one range are skipped, every other pair is
// proved.
namespace {

// proved_proper() and proved_proper_grouped(): pairs within one known range, or of one nonzero
// group (`group` empty: none), are skipped.
bool prove(const SolidMesh& m, std::span<const TriangleRange> known, std::span<const uint32_t> group) {
  const size_t nt = m.triangle_count();
  if (nt == 0) return false;
  if (!group.empty() && group.size() != nt) return false;
  // known_end[s]: the end of the known range holding s, or s + 1: the pairs (s, t), s < t <
  // known_end[s], are skipped.
  std::vector<uint32_t> known_end(nt);
  for (size_t t = 0; t < nt; ++t) known_end[t] = static_cast<uint32_t>(t + 1);
  for (const TriangleRange& r : known)
    for (size_t t = r.first; t < std::min(r.end, nt); ++t) known_end[t] = static_cast<uint32_t>(std::min(r.end, nt));
  std::vector<Box3> boxes(nt);
  Box3 around;
  std::vector<double> sizes(nt);
  for (size_t t = 0; t < nt; ++t) {
    const uint32_t* v = &m.triangles[3 * t];
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) return false;
    const Vec3d p[3] = {m.vertex(v[0]), m.vertex(v[1]), m.vertex(v[2])};
    bool area = false;
    for (int k = 0; k < 3 && !area; ++k) area = orient2d_axis(k, p[0], p[1], p[2]) != 0;
    if (!area) return false;       // zero area, or too thin to prove otherwise
    for (int a = 0; a < 3; ++a) {
      boxes[t].min[a] = std::min({p[0][a], p[1][a], p[2][a]});
      boxes[t].max[a] = std::max({p[0][a], p[1][a], p[2][a]});
      around.min[a] = std::min(around.min[a], boxes[t].min[a]);
      around.max[a] = std::max(around.max[a], boxes[t].max[a]);
    }
    sizes[t] = std::max({boxes[t].max[0] - boxes[t].min[0], boxes[t].max[1] - boxes[t].min[1],
                         boxes[t].max[2] - boxes[t].min[2]});
  }
  // The median size, not the mean: a slab's few long wall and fan triangles would inflate the
  // mean and crowd the sheet's cells (an 8,960-triangle slab: 322 cells, 2.4x the visits).
  std::nth_element(sizes.begin(), sizes.begin() + static_cast<std::ptrdiff_t>(nt / 2), sizes.end());
  const double size = sizes[nt / 2];
  const double extent = std::max({around.max[0] - around.min[0], around.max[1] - around.min[1],
                                  around.max[2] - around.min[2]});
  if (!(extent > 0) || !std::isfinite(extent)) return false;
  const double cell = std::max(2 * size, std::ldexp(extent, -18));
  auto index = [&](double x, int a) {
    return static_cast<int64_t>(std::floor((x - around.min[a]) / cell));
  };
  auto key = [](int64_t x, int64_t y, int64_t z) {
    return (static_cast<uint64_t>(x) | static_cast<uint64_t>(y) << 21 |
            static_cast<uint64_t>(z) << 42) +
           1;
  };
  // Cells hold several triangles each (2x the median size): a table for nt / 2 that grows when
  // needed (4 x nt was 6 MB of fresh pages for a 46k-triangle cutter: 13 of its 37 ms).
  CellIds ids(nt / 2);
  std::vector<uint32_t> tri_start(nt + 1, 0), tri_cells;  // per triangle: its cell ids (CSR)
  tri_cells.reserve(4 * nt);
  for (uint32_t t = 0; t < nt; ++t) {
    const Box3& b = boxes[t];
    int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = index(b.min[a], a), hi[a] = index(b.max[a], a);
    const int64_t count = (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
    const size_t first = tri_cells.size();
    if (count <= 8) {
      for (int64_t x = lo[0]; x <= hi[0]; ++x)
        for (int64_t y = lo[1]; y <= hi[1]; ++y)
          for (int64_t z = lo[2]; z <= hi[2]; ++z)
            tri_cells.push_back(ids.get_or_add(key(x, y, z)));
    } else {
      const uint32_t* v = &m.triangles[3 * size_t{t}];
      const Vec3d p0 = m.vertex(v[0]);
      const Vec3d n = cross(sub(m.vertex(v[1]), p0), sub(m.vertex(v[2]), p0));
      int k = 0;  // steepest axis: the plane is a graph over the other two
      for (int a = 1; a < 3; ++a)
        if (std::fabs(n[a]) > std::fabs(n[k])) k = a;
      const int x = (k + 1) % 3, y = (k + 2) % 3;
      const Vec3d corner[3] = {p0, m.vertex(v[1]), m.vertex(v[2])};
      const double sign = n[k] > 0 ? 1 : -1;  // the projection's orientation (its area is n[k] / 2)
      // Slack: the triangle lies within rounding error (~1e-16 of the box) of the plane through
      // p0 with normal n; 1e-9 of the box (plus a millionth of a cell) is far more.
      const double slack =
          1e-9 * (extent + std::fabs(p0[0]) + std::fabs(p0[1]) + std::fabs(p0[2])) + 1e-6 * cell;
      for (int64_t i = lo[x]; i <= hi[x]; ++i)
        for (int64_t j = lo[y]; j <= hi[y]; ++j) {
          // The column's rectangle, clipped to the box; the plane's extreme heights are at its
          // corners.
          const double x0 = std::max(b.min[x], around.min[x] + static_cast<double>(i) * cell);
          const double x1 = std::min(b.max[x], around.min[x] + static_cast<double>(i + 1) * cell);
          const double y0 = std::max(b.min[y], around.min[y] + static_cast<double>(j) * cell);
          const double y1 = std::min(b.max[y], around.min[y] + static_cast<double>(j + 1) * cell);
          // Columns the triangle's projection misses (some edge has the whole rectangle beyond
          // it by more than the slack) hold none of it: a long thin triangle's box is mostly
          // empty.
          bool misses = false;
          for (int e = 0; e < 3 && !misses; ++e) {
            const Vec3d& P = corner[e];
            const Vec3d& Q = corner[(e + 1) % 3];
            const double ex = Q[x] - P[x], ey = Q[y] - P[y];
            const double limit = -slack * std::sqrt(ex * ex + ey * ey);
            double most = -INFINITY;  // the largest inward distance of a corner, times |PQ|
            for (double cx : {x0, x1})
              for (double cy : {y0, y1})
                most = std::max(most, (ex * (cy - P[y]) - ey * (cx - P[x])) * sign);
            misses = most < limit;
          }
          if (misses) continue;
          double zlo = INFINITY, zhi = -INFINITY;
          for (double cx : {x0, x1})
            for (double cy : {y0, y1}) {
              const double z = p0[k] - (n[x] * (cx - p0[x]) + n[y] * (cy - p0[y])) / n[k];
              zlo = std::min(zlo, z), zhi = std::max(zhi, z);
            }
          const int64_t k0 = std::max(lo[k], index(zlo - slack, k)),
                        k1 = std::min(hi[k], index(zhi + slack, k));
          for (int64_t c = k0; c <= k1; ++c) {
            int64_t q[3];
            q[x] = i, q[y] = j, q[k] = c;
            tri_cells.push_back(ids.get_or_add(key(q[0], q[1], q[2])));
          }
          if (tri_cells.size() - first > (size_t{1} << 16)) return false;
        }
    }
    tri_start[t + 1] = static_cast<uint32_t>(tri_cells.size());
  }
  std::vector<uint32_t> start(ids.size() + 1, 0), items(tri_cells.size());
  for (uint32_t c : tri_cells) ++start[c + 1];
  for (size_t i = 0; i < ids.size(); ++i) start[i + 1] += start[i];
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (uint32_t t = 0; t < nt; ++t)
      for (uint32_t i = tri_start[t]; i < tri_start[t + 1]; ++i) items[fill[tri_cells[i]]++] = t;
  }
  auto proper = [&](uint32_t s, uint32_t t) {
    const uint32_t* a = &m.triangles[3 * size_t{s}];
    const uint32_t* b = &m.triangles[3 * size_t{t}];
    int shared = 0, ia = -1, ib = -1;  // ia, ib: positions of one shared vertex
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (a[i] == b[j]) ++shared, ia = i, ib = j;
    if (shared == 3) return false;  // the same triangle twice
    if (shared == 2) {
      int ca = 0, cb = 0;
      for (int i = 0; i < 3; ++i) {
        if (a[i] != b[0] && a[i] != b[1] && a[i] != b[2]) ca = i;
        if (b[i] != a[0] && b[i] != a[1] && b[i] != a[2]) cb = i;
      }
      return edge_pair_proper(m.vertex(a[(ca + 1) % 3]), m.vertex(a[(ca + 2) % 3]), m.vertex(a[ca]),
                              m.vertex(b[cb]));
    }
    if (shared == 1)
      return vertex_pair_proper(m.vertex(a[ia]), m.vertex(a[(ia + 1) % 3]),
                                m.vertex(a[(ia + 2) % 3]), m.vertex(b[(ib + 1) % 3]),
                                m.vertex(b[(ib + 2) % 3]));
    const Vec3d pa[3] = {m.vertex(a[0]), m.vertex(a[1]), m.vertex(a[2])};
    const Vec3d pb[3] = {m.vertex(b[0]), m.vertex(b[1]), m.vertex(b[2])};
    return disjoint_pair_proper(pa, pb);
  };
  // The pairs, in parallel over s (the answer is one boolean: the same for any split).
  std::atomic<bool> failed{false};
  tbb::enumerable_thread_specific<std::vector<uint32_t>> stamps(
      [nt] { return std::vector<uint32_t>(nt, UINT32_MAX); });
  tbb::parallel_for(
      tbb::blocked_range<uint32_t>(0, static_cast<uint32_t>(nt), 1024),
      [&](const tbb::blocked_range<uint32_t>& r) {
        // stamp[t] == s: pair (s, t) done. One array per thread, not per range (an O(n)
        // allocation per range of 1,024 was 8 MB of fresh pages on a 46k-triangle volume).
        std::vector<uint32_t>& stamp = stamps.local();
        for (uint32_t s = r.begin(); s != r.end() && !failed.load(std::memory_order_relaxed); ++s)
          for (uint32_t i = tri_start[s]; i < tri_start[s + 1]; ++i) {
            const uint32_t c = tri_cells[i];
            // A cell's triangles are in increasing order: walk down to the first one <= s.
            for (uint32_t j = start[c + 1]; j > start[c] && items[j - 1] > s; --j) {
              const uint32_t t = items[j - 1];
              if (t < known_end[s]) break;  // s and t in one known range, and every t below
              if (!group.empty() && group[s] != 0 && group[s] == group[t]) continue;
              if (stamp[t] == s) continue;
              stamp[t] = s;
              if (boxes[s].overlaps(boxes[t]) && !proper(s, t)) {
                failed = true;
                return;
              }
            }
          }
      });
  if (failed) return false;
  return true;
}

}  // namespace

bool proved_proper(const SolidMesh& m, std::span<const TriangleRange> known) { return prove(m, known, {}); }

bool proved_proper_grouped(const SolidMesh& m, std::span<const uint32_t> group) {
  return prove(m, {}, group);
}


}  // namespace meshbits::fracture_detail
