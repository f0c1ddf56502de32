// Cutter solids: plane slabs, capped cylinders, marching-cubes volumes (see meshbits/fracture/cutter.hpp).
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/cutter.hpp"
#include "meshbits/fracture/marching_cubes.hpp"
#include "cell_table.hpp"
#include "volume_internal.hpp"

namespace meshbits {
namespace {

Vec3d add(const Vec3d& a, const Vec3d& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d mul(const Vec3d& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const Vec3d& a) { return std::sqrt(dot(a, a)); }
bool finite(const Vec3d& a) { return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]); }

uint32_t push_vertex(SolidMesh& m, const Vec3d& p) {
  m.positions.insert(m.positions.end(), p.begin(), p.end());
  return static_cast<uint32_t>(m.vertex_count() - 1);
}
void push_triangle(SolidMesh& m, uint32_t a, uint32_t b, uint32_t c) { m.triangles.insert(m.triangles.end(), {a, b, c}); }

// Builders orient every face consistently; this only guards the global sign (e.g. a mirrored
// placement) and rejects a solid with no volume.
Result<SolidMesh> finish(SolidMesh m, const char* what) {
  const double v = signed_volume(m);
  if (!std::isfinite(v) || v == 0)
    return Error{Status::kInvalidArgument, std::string(what) + ": the cutter has no volume (check its size and parameters)"};
  if (v < 0)
    for (size_t t = 0; t < m.triangle_count(); ++t) std::swap(m.triangles[3 * t + 1], m.triangles[3 * t + 2]);
  m.interior.clear();
  return m;
}

Error invalid(const std::string& message) { return Error{Status::kInvalidArgument, message}; }

Error too_many(const char* what, uint64_t triangles, uint64_t max, const char* detail) {
  return invalid(std::string(what) + ": it would have " + std::to_string(triangles) + " triangles" +
                 detail + ", more than the allowed " + std::to_string(max) + " triangles");
}

// ---- Rounding a cutter to float32 ---------------------------------------------------------------
// A cutter whose vertices are float32 values is left unchanged by the fragments' final rounding,
// so its faces stay exactly its own triangles in the fragments and the finishing test skips
// their pairs (SourceTriangles, boolean.hpp). Rounding moves vertices by up to half a float ulp,
// which could in principle fold a sliver or let two close parts touch: rounded_is_proper()
// proves, with floating-point predicates whose error bounds are checked, that the rounded solid
// has no zero-area triangle and no pair of triangles meeting other than in their shared vertices
// or edge. It is conservative (a pair it cannot prove proper fails it) and then the builder keeps
// the unrounded (double) cutter.

// Every coordinate rounded to float32 (through memory: STYLE.md, GCC 12.2 SLP).
void round_positions(SolidMesh& m) {
  for (double& c : m.positions) {
    const float f[1] = {static_cast<float>(c)};
    c = double{f[0]};
  }
}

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
struct TriangleRange {
  size_t first = 0, end = 0;
};
bool rounded_is_proper(const SolidMesh& m, std::span<const TriangleRange> known = {}) {
  const size_t nt = m.triangle_count();
  if (nt == 0) return false;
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
    for (int a = 0; a < 3; ++a) {  // plain comparisons: Box3::extend's fmin/fmax are calls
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

// Point (i, j) of the bilinear patch over corners c with q cells per side (undisplaced).
Vec3d bilinear_point(const std::array<Vec3d, 4>& c, uint32_t q, uint32_t i, uint32_t j) {
  const double s = double(i) / q, t = double(j) / q;
  Vec3d p{};
  for (int a = 0; a < 3; ++a)
    p[a] = (1 - s) * (1 - t) * c[0][a] + s * (1 - t) * c[1][a] + s * t * c[2][a] + (1 - s) * t * c[3][a];
  return p;
}

// Back cap point below patch point b: b projected on the plane through c0 normal to n, moved by
// cap_height along n.
Vec3d cap_point_below(const Vec3d& b, const Vec3d& c0, const Vec3d& n, double cap_height) {
  return add(sub(b, mul(n, dot(n, sub(b, c0)))), mul(n, cap_height));
}

// Wall vertex r of `rows` between a sheet border vertex and the cap vertex below it.
Vec3d wall_point(const Vec3d& top, const Vec3d& bottom, uint32_t r, uint32_t rows) {
  return add(top, mul(sub(bottom, top), double(r) / rows));
}

// What a convex slab's crop needs: the full slab's sheet vertices, cap plane and wall rows.
struct PlaneSlab {
  std::array<Vec3d, 4> c{};
  uint32_t q = 0;
  Vec3d n{};
  double cap_height = 0;
  uint32_t rows = 1;
  std::vector<double> sheet;  // (q + 1)^2 sheet vertices, row j = v, as in the full slab
  Vec3d e1{}, e2{};           // frame of the plane (footprints are compared in it)
  std::vector<double> foot;   // per grid point: (e1, e2) coordinates of the undisplaced patch

  Vec3d sheet_vertex(uint32_t i, uint32_t j) const {
    const double* p = &sheet[3 * (size_t{j} * (q + 1) + i)];
    return {p[0], p[1], p[2]};
  }

  // The sub-slab over cells [i0, i1) x [j0, j1) (vertex indices i0..i1, j0..j1): sheet, walls of
  // `rows` rows, back cap fan. The same construction as make_plane_cutter()'s (a height field over
  // a convex domain: the sub-quadrilateral of a convex bilinear patch is convex).
  SolidMesh build(uint32_t i0, uint32_t j0, uint32_t i1, uint32_t j1) const {
    SolidMesh m;
    const uint32_t w = i1 - i0 + 1;
    for (uint32_t j = j0; j <= j1; ++j)
      for (uint32_t i = i0; i <= i1; ++i) push_vertex(m, sheet_vertex(i, j));
    auto local = [&](uint32_t i, uint32_t j) { return (j - j0) * w + (i - i0); };
    for (uint32_t j = j0; j < j1; ++j)
      for (uint32_t i = i0; i < i1; ++i) {
        push_triangle(m, local(i, j), local(i + 1, j), local(i + 1, j + 1));
        push_triangle(m, local(i, j), local(i + 1, j + 1), local(i, j + 1));
      }
    std::vector<std::pair<uint32_t, uint32_t>> border;
    for (uint32_t i = i0; i < i1; ++i) border.emplace_back(i, j0);
    for (uint32_t j = j0; j < j1; ++j) border.emplace_back(i1, j);
    for (uint32_t i = i1; i > i0; --i) border.emplace_back(i, j1);
    for (uint32_t j = j1; j > j0; --j) border.emplace_back(i0, j);
    std::vector<uint32_t> cap_border(border.size());
    for (size_t k = 0; k < border.size(); ++k)
      cap_border[k] =
          push_vertex(m, cap_point_below(bilinear_point(c, q, border[k].first, border[k].second), c[0], n, cap_height));
    Vec3d b{};  // centre of the sub-quadrilateral's corners: inside it (convex)
    const Vec3d b00 = bilinear_point(c, q, i0, j0), b10 = bilinear_point(c, q, i1, j0);
    const Vec3d b11 = bilinear_point(c, q, i1, j1), b01 = bilinear_point(c, q, i0, j1);
    for (int ax = 0; ax < 3; ++ax) b[ax] = (b00[ax] + b10[ax] + b11[ax] + b01[ax]) / 4;
    const uint32_t centre = push_vertex(m, cap_point_below(b, c[0], n, cap_height));
    for (size_t k = 0; k < border.size(); ++k) push_triangle(m, cap_border[(k + 1) % border.size()], cap_border[k], centre);
    std::vector<uint32_t> column(border.size() * (rows + 1));
    for (size_t k = 0; k < border.size(); ++k) {
      const auto [i, j] = border[k];
      const Vec3d top = sheet_vertex(i, j), bottom = m.vertex(cap_border[k]);
      column[k * (rows + 1)] = local(i, j);
      for (uint32_t r = 1; r < rows; ++r) column[k * (rows + 1) + r] = push_vertex(m, wall_point(top, bottom, r, rows));
      column[k * (rows + 1) + rows] = cap_border[k];
    }
    for (size_t k = 0; k < border.size(); ++k) {
      const size_t k1 = (k + 1) % border.size();
      for (uint32_t r = 0; r < rows; ++r) {
        const uint32_t a = column[k * (rows + 1) + r], bb = column[k1 * (rows + 1) + r];
        const uint32_t cc = column[k1 * (rows + 1) + r + 1], d = column[k * (rows + 1) + r + 1];
        push_triangle(m, bb, a, d);
        push_triangle(m, bb, d, cc);
      }
    }
    return m;
  }

  std::optional<SolidMesh> crop(const Box3& box) const {
    if (box.empty()) return SolidMesh{};
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int k = 0; k < 8; ++k) {
      const Vec3d p{(k & 1 ? box.max : box.min)[0], (k & 2 ? box.max : box.min)[1], (k & 4 ? box.max : box.min)[2]};
      const double uv[2] = {dot(e1, p), dot(e2, p)};
      for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], uv[a]), hi[a] = std::max(hi[a], uv[a]);
    }
    // Rounding slack of the projections (the cell margin below covers the crop's own walls).
    const double slack = 1e-9 * (box.diagonal() + norm(c[0]) + norm(c[2]));
    for (int a = 0; a < 2; ++a) lo[a] -= slack, hi[a] += slack;
    const uint32_t side = q + 1;
    uint32_t ci0 = q, cj0 = q, ci1 = 0, cj1 = 0;  // selected cells, inclusive
    bool any = false;
    for (uint32_t j = 0; j < q; ++j)
      for (uint32_t i = 0; i < q; ++i) {
        double clo[2] = {INFINITY, INFINITY}, chi[2] = {-INFINITY, -INFINITY};
        for (uint32_t v : {j * side + i, j * side + i + 1, (j + 1) * side + i, (j + 1) * side + i + 1})
          for (int a = 0; a < 2; ++a) clo[a] = std::min(clo[a], foot[2 * v + a]), chi[a] = std::max(chi[a], foot[2 * v + a]);
        if (chi[0] < lo[0] || hi[0] < clo[0] || chi[1] < lo[1] || hi[1] < clo[1]) continue;
        any = true;
        ci0 = std::min(ci0, i), ci1 = std::max(ci1, i), cj0 = std::min(cj0, j), cj1 = std::max(cj1, j);
      }
    if (!any) return SolidMesh{};  // the box's footprint misses the slab's: the slab cannot meet it
    // One more cell around, so the crop's own walls stay a cell away from the box's footprint.
    const uint32_t i0 = ci0 > 0 ? ci0 - 1 : 0, j0 = cj0 > 0 ? cj0 - 1 : 0;
    const uint32_t i1 = std::min(q, ci1 + 2), j1 = std::min(q, cj1 + 2);
    if (i0 == 0 && j0 == 0 && i1 == q && j1 == q) return std::nullopt;
    SolidMesh m = build(i0, j0, i1, j1);
    if (flipped)
      for (size_t t = 0; t < m.triangle_count(); ++t) std::swap(m.triangles[3 * t + 1], m.triangles[3 * t + 2]);
    if (rounded) {  // built in double as the full slab was, then rounded as it was: the same bits
      round_positions(m);
      // build() puts the sheet's triangles first: the full slab's, proved with it; then the
      // back cap's fan, a disk in the cap plane (its own certificate).
      const size_t sheet_triangles = 2 * size_t{i1 - i0} * (j1 - j0);
      const size_t fan = 2 * size_t{(i1 - i0) + (j1 - j0)};
      std::vector<TriangleRange> known{{0, sheet_triangles}};
      if (sheet_is_height_field(m, sheet_triangles, fan, n)) known.push_back({sheet_triangles, sheet_triangles + fan});
      if (!rounded_is_proper(m, known))
        return std::nullopt;  // unproved: the full slab cuts instead
    }
    return m;
  }
  bool flipped = false;  // finish() reversed the full slab (mirrored corners): reverse crops too
  bool rounded = false;  // the full slab was rounded to float32: so are crops
};

}  // namespace

Result<SolidMesh> make_plane_cutter(const PlaneCutterParams& plane, const Box3& mesh_bounds, CutterCrop* crop) {
  if (crop) *crop = CutterCrop{};
  const uint32_t q = plane.quality;
  if (q < 1 || q > 4096) return invalid("plane cutter: quality " + std::to_string(q) + " is outside [1, 4096]");
  if (mesh_bounds.empty() || !finite(mesh_bounds.min) || !finite(mesh_bounds.max))
    return invalid("plane cutter: the mesh bounding box is empty or not finite");
  const auto& c = plane.corners;
  for (const Vec3d& p : c)
    if (!finite(p)) return invalid("plane cutter: a corner is not finite");
  Vec3d n = cross(sub(c[2], c[0]), sub(c[3], c[1]));
  const double nlen = norm(n);
  if (!(nlen > 0)) return invalid("plane cutter: the four corners do not span a quadrilateral (zero normal)");
  n = mul(n, 1 / nlen);
  const uint64_t sheet_triangles = 2 * uint64_t{q} * q;
  if (plane.max_triangles && sheet_triangles > plane.max_triangles)
    return too_many("plane cutter", sheet_triangles, plane.max_triangles, " in its sheet");

  const uint32_t side = q + 1;
  auto bilinear = [&](uint32_t i, uint32_t j) { return bilinear_point(c, q, i, j); };

  SolidMesh m;
  // Sheet: vertex (i, j) is number j * side + i.
  double lowest = 0;  // lowest sheet height along n relative to c0
  for (uint32_t j = 0; j <= q; ++j)
    for (uint32_t i = 0; i <= q; ++i) {
      Vec3d p = bilinear(i, j);
      if (plane.displacement) {
        const double d = plane.displacement(-1 + 2.0 * i / q, -1 + 2.0 * j / q);
        if (!std::isfinite(d)) return invalid("plane cutter: the displacement is not finite at a sheet vertex");
        p = add(p, mul(n, d));
      }
      lowest = std::min(lowest, dot(n, sub(p, c[0])));
      push_vertex(m, p);
    }
  // Back cap height: behind every corner of the mesh box and every sheet vertex, with a margin.
  double deepest = lowest;
  for (int k = 0; k < 8; ++k) {
    const Vec3d corner{(k & 1 ? mesh_bounds.max : mesh_bounds.min)[0], (k & 2 ? mesh_bounds.max : mesh_bounds.min)[1],
                       (k & 4 ? mesh_bounds.max : mesh_bounds.min)[2]};
    deepest = std::min(deepest, dot(n, sub(corner, c[0])));
  }
  const double margin = std::max(0.01 * mesh_bounds.diagonal(), 1e-6 * (1 + norm(c[0])));
  const double cap_height = deepest - margin;
  // Convex (after projection along n) quads give a height field over a convex domain: the slab
  // cannot intersect itself, and its back cap may be a fan. Others are checked at the end.
  bool convex = true;
  for (int k = 0; k < 4; ++k)
    convex &= dot(cross(sub(c[(k + 1) % 4], c[k]), sub(c[(k + 2) % 4], c[(k + 1) % 4])), n) > 0;
  if (!convex && plane.engine == nullptr)
    return invalid(
        "plane cutter: the quadrilateral is not convex (seen along its normal), so the slab may "
        "fold, and "
        "checking that needs a boolean engine (PlaneCutterParams::engine); make the quadrilateral "
        "convex");
  auto sheet = [&](uint32_t i, uint32_t j) { return j * side + i; };
  auto cap_point = [&](uint32_t i, uint32_t j) { return cap_point_below(bilinear(i, j), c[0], n, cap_height); };
  for (uint32_t j = 0; j < q; ++j)
    for (uint32_t i = 0; i < q; ++i) {
      push_triangle(m, sheet(i, j), sheet(i + 1, j), sheet(i + 1, j + 1));
      push_triangle(m, sheet(i, j), sheet(i + 1, j + 1), sheet(i, j + 1));
    }
  // Border loop, counter-clockwise in (u, v) like the sheet's own border edges.
  std::vector<std::pair<uint32_t, uint32_t>> border;
  border.reserve(4 * q);
  for (uint32_t i = 0; i < q; ++i) border.emplace_back(i, 0);
  for (uint32_t j = 0; j < q; ++j) border.emplace_back(q, j);
  for (uint32_t i = q; i > 0; --i) border.emplace_back(i, q);
  for (uint32_t j = q; j > 0; --j) border.emplace_back(0, j);
  // Back cap: behind the mesh box, so it never cuts; a fan when convex, else the full grid.
  std::vector<uint32_t> cap_border(border.size());
  if (convex) {
    for (size_t k = 0; k < border.size(); ++k) cap_border[k] = push_vertex(m, cap_point(border[k].first, border[k].second));
    Vec3d b{};  // the bilinear centre, inside the convex domain
    for (int ax = 0; ax < 3; ++ax) b[ax] = (c[0][ax] + c[1][ax] + c[2][ax] + c[3][ax]) / 4;
    const uint32_t centre = push_vertex(m, add(sub(b, mul(n, dot(n, sub(b, c[0])))), mul(n, cap_height)));
    for (size_t k = 0; k < border.size(); ++k) push_triangle(m, cap_border[(k + 1) % border.size()], cap_border[k], centre);
  } else {
    const uint32_t cap0 = static_cast<uint32_t>(m.vertex_count());
    for (uint32_t j = 0; j <= q; ++j)
      for (uint32_t i = 0; i <= q; ++i) push_vertex(m, cap_point(i, j));
    auto cap = [&](uint32_t i, uint32_t j) { return cap0 + j * side + i; };
    for (uint32_t j = 0; j < q; ++j)
      for (uint32_t i = 0; i < q; ++i) {
        push_triangle(m, cap(i, j), cap(i + 1, j + 1), cap(i + 1, j));
        push_triangle(m, cap(i, j), cap(i, j + 1), cap(i + 1, j + 1));
      }
    for (size_t k = 0; k < border.size(); ++k) cap_border[k] = cap(border[k].first, border[k].second);
  }
  // Wall rows: square-ish cells (at most 4 * quality) where a wall may reach the mesh box; one
  // row when no wall strip's box touches it (the sheet covers the mesh: walls never cut).
  const double cell = (norm(sub(c[1], c[0])) + norm(sub(c[2], c[1])) + norm(sub(c[3], c[2])) + norm(sub(c[0], c[3]))) /
                      (4.0 * q);
  double tallest = 0;
  bool walls_touch = false;
  for (size_t k = 0; k < border.size(); ++k) {
    const size_t k1 = (k + 1) % border.size();
    Box3 strip;
    for (uint32_t v : {sheet(border[k].first, border[k].second), sheet(border[k1].first, border[k1].second),
                       cap_border[k], cap_border[k1]})
      strip.extend(m.vertex(v));
    walls_touch |= strip.overlaps(mesh_bounds);
    tallest = std::max(tallest, norm(sub(m.vertex(sheet(border[k].first, border[k].second)), m.vertex(cap_border[k]))));
  }
  const uint32_t rows =
      walls_touch ? static_cast<uint32_t>(std::clamp(std::ceil(tallest / std::max(cell, 1e-300)), 1.0, 4.0 * q)) : 1;
  const uint64_t total = m.triangle_count() + 2 * uint64_t{border.size()} * rows;
  if (plane.max_triangles && total > plane.max_triangles)
    return too_many(
        "plane cutter", total, plane.max_triangles,
        (" with " + std::to_string(rows) + " rows of walls where the sheet does not cover the mesh")
            .c_str());
  // column[k][r]: wall vertex r (0 = sheet, rows = cap) below border point k.
  std::vector<uint32_t> column(border.size() * (rows + 1));
  for (size_t k = 0; k < border.size(); ++k) {
    const auto [i, j] = border[k];
    const Vec3d top = m.vertex(sheet(i, j)), bottom = m.vertex(cap_border[k]);
    column[k * (rows + 1)] = sheet(i, j);
    for (uint32_t r = 1; r < rows; ++r) column[k * (rows + 1) + r] = push_vertex(m, wall_point(top, bottom, r, rows));
    column[k * (rows + 1) + rows] = cap_border[k];
  }
  for (size_t k = 0; k < border.size(); ++k) {
    const size_t k1 = (k + 1) % border.size();
    for (uint32_t r = 0; r < rows; ++r) {
      const uint32_t a = column[k * (rows + 1) + r], b = column[k1 * (rows + 1) + r];
      const uint32_t cc = column[k1 * (rows + 1) + r + 1], d = column[k * (rows + 1) + r + 1];
      push_triangle(m, b, a, d);
      push_triangle(m, b, d, cc);
    }
  }
  if (!convex) {
    auto solid = finish(std::move(m), "plane cutter");
    if (!solid) return solid;
    if (auto ok = check_solid(*solid, *plane.engine, "plane cutter"); !ok)
      return Error{Status::kInvalidArgument, ok.error().message + " (the quadrilateral is not convex)"};
    return solid;
  }
  std::shared_ptr<PlaneSlab> slab;
  if (crop) {
    slab = std::make_shared<PlaneSlab>();
    slab->c = c;
    slab->q = q;
    slab->n = n;
    slab->cap_height = cap_height;
    slab->rows = rows;
    slab->sheet.assign(m.positions.begin(),
                      m.positions.begin() + static_cast<std::ptrdiff_t>(3 * size_t{side} * side));
    const Vec3d helper = std::fabs(n[0]) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
    slab->e1 = cross(n, helper);
    slab->e1 = mul(slab->e1, 1 / norm(slab->e1));
    slab->e2 = cross(n, slab->e1);
    slab->foot.resize(2 * size_t{side} * side);
    for (uint32_t j = 0; j <= q; ++j)
      for (uint32_t i = 0; i <= q; ++i) {
        const Vec3d b = bilinear(i, j);
        slab->foot[2 * (size_t{j} * side + i)] = dot(slab->e1, b);
        slab->foot[2 * (size_t{j} * side + i) + 1] = dot(slab->e2, b);
      }
  }
  // Float32 vertices when that is proved safe (rounded_is_proper()), so that the fragments'
  // rounding leaves the cutter's faces as they are. The crop keeps the double sheet and rounds
  // what it builds the same way.
  SolidMesh rounded = m;
  round_positions(rounded);
  // The sheet's pairs among themselves by the height-field certificate (one orientation test per
  // triangle and the border), every other pair one by one.
  // The back cap's fan (convex slabs) likewise: a disk in the cap plane, its triangles all
  // sharing the centre (4 x quality of them: one cell of the proof's grid would hold them all).
  const auto sheet_count = static_cast<size_t>(sheet_triangles);
  std::vector<TriangleRange> known;
  if (sheet_is_height_field(rounded, 0, sheet_count, n)) known.push_back({0, sheet_count});
  if (sheet_is_height_field(rounded, sheet_count, border.size(), n))
    known.push_back({sheet_count, sheet_count + border.size()});
  const bool use_rounded = plane.round_to_float && rounded_is_proper(rounded, known);
  if (use_rounded) m = std::move(rounded);
  if (slab) {
    slab->flipped = signed_volume(m) < 0;
    slab->rounded = use_rounded;
  }
  Result<SolidMesh> full = finish(std::move(m), "plane cutter");
  if (crop) *crop = full ? CutterCrop([slab](const Box3& box) { return slab->crop(box); }) : CutterCrop{};
  return full;
}

namespace {

// A cap: concentric scaled copies of the rim (indices into m, in order around), then a centre
// vertex; the top cap winds the other way. Rings spaced about `cell` apart.
void add_disc(SolidMesh& m, const std::vector<uint32_t>& rim, const Vec3d& centre, double radius, double cell,
              bool top) {
  const size_t S = rim.size();
  const uint32_t cap_rings = static_cast<uint32_t>(std::clamp(std::ceil(radius / cell), 1.0, 65536.0));
  std::vector<uint32_t> ring = rim, next(S);
  for (uint32_t i = 1; i < cap_rings; ++i) {
    const double s = 1 - double(i) / cap_rings;
    for (size_t j = 0; j < S; ++j) next[j] = push_vertex(m, add(centre, mul(sub(m.vertex(rim[j]), centre), s)));
    for (size_t j = 0; j < S; ++j) {
      const uint32_t A = ring[j], B = ring[(j + 1) % S], C = next[(j + 1) % S], D = next[j];
      if (top) {
        push_triangle(m, A, B, C);
        push_triangle(m, A, C, D);
      } else {
        push_triangle(m, B, A, D);
        push_triangle(m, B, D, C);
      }
    }
    ring.swap(next);
  }
  const uint32_t mid = push_vertex(m, centre);
  for (size_t j = 0; j < S; ++j) {
    if (top)
      push_triangle(m, ring[j], ring[(j + 1) % S], mid);
    else
      push_triangle(m, ring[(j + 1) % S], ring[j], mid);
  }
}

// The ranges [caps[0], caps[1]) and [caps[1], caps[2]) (a cylinder's two end caps, flat disks
// normal to `axis`; an apex end has none) that sheet_is_height_field() certifies.
std::vector<TriangleRange> certified_caps(const SolidMesh& m, const std::array<size_t, 3>& caps, const Vec3d& axis) {
  std::vector<TriangleRange> known;
  for (int c = 0; c < 2; ++c)
    if (caps[c + 1] > caps[c] && sheet_is_height_field(m, caps[c], caps[c + 1] - caps[c], axis))
      known.push_back({caps[c], caps[c + 1]});
  return known;
}

// What a cylinder's crop needs: its side ring vertices and frame. A crop keeps the rings whose
// axial slab meets the box's axial range, plus one each side, and closes them with flat caps in
// the planes of the end rings (each ring lies in its plane: the displacement is radial), which lie
// a ring spacing or more beyond the box; where it reaches an end, the end cap is the full one.
struct CylinderPlan {
  uint32_t S = 0, rings = 0;
  bool apex0 = false, apex1 = false;
  Vec3d center0{}, center1{}, axis{}, a{};
  double L = 0, radius0 = 0, radius1 = 0, cell = 0;
  std::vector<uint32_t> ring_start;
  std::vector<double> side;  // the full cylinder's side ring vertices

  std::optional<SolidMesh> crop(const Box3& box) const {
    if (box.empty()) return SolidMesh{};
    double lo = INFINITY, hi = -INFINITY;
    for (int k = 0; k < 8; ++k) {
      const Vec3d p{(k & 1 ? box.max : box.min)[0], (k & 2 ? box.max : box.min)[1], (k & 4 ? box.max : box.min)[2]};
      const double t = dot(sub(p, center0), a) / L;
      lo = std::min(lo, t), hi = std::max(hi, t);
    }
    const double slack = 1e-9 * (1 + box.diagonal() / L);
    if (hi < -slack || lo > 1 + slack) return SolidMesh{};  // beyond the end planes
    const double R = static_cast<double>(rings);
    const int64_t first = std::max<int64_t>(0, static_cast<int64_t>(std::floor(std::max(lo, 0.0) * R)) - 1);
    const int64_t last =
        std::min<int64_t>(rings, static_cast<int64_t>(std::ceil(std::min(hi, 1.0) * R)) + 1);
    const auto k0 = static_cast<uint32_t>(first), k1 = static_cast<uint32_t>(last);
    if (k0 == 0 && k1 == rings) return std::nullopt;
    if (k0 >= k1) return std::nullopt;  // (cannot happen: the range spans two rings or more)
    auto is_apex = [&](uint32_t k) { return (k == 0 && apex0) || (k == rings && apex1); };
    SolidMesh m;
    std::vector<uint32_t> start(k1 - k0 + 1);
    for (uint32_t k = k0; k <= k1; ++k) {
      start[k - k0] = static_cast<uint32_t>(m.vertex_count());
      const uint32_t n = is_apex(k) ? 1 : S;
      for (uint32_t j = 0; j < n; ++j) {
        const double* q = &side[3 * (size_t{ring_start[k]} + j)];
        push_vertex(m, {q[0], q[1], q[2]});
      }
    }
    auto vertex = [&](uint32_t k, uint32_t j) { return is_apex(k) ? start[k - k0] : start[k - k0] + j % S; };
    for (uint32_t k = k0; k < k1; ++k)
      for (uint32_t j = 0; j < S; ++j) {
        if (!is_apex(k + 1)) push_triangle(m, vertex(k, j), vertex(k + 1, j + 1), vertex(k + 1, j));
        if (!is_apex(k)) push_triangle(m, vertex(k, j), vertex(k, j + 1), vertex(k + 1, j + 1));
      }
    const size_t side_triangles = m.triangle_count();  // the full cylinder's, proved with it
    std::array<size_t, 3> caps{};                          // where each cap starts, and the end
    auto cap = [&](uint32_t k, bool top) {
      if (is_apex(k)) return;
      std::vector<uint32_t> rim(S);
      for (uint32_t j = 0; j < S; ++j) rim[j] = vertex(k, j);
      if (k == 0) return add_disc(m, rim, center0, radius0, cell, false);       // the full end caps
      if (k == rings) return add_disc(m, rim, center1, radius1, cell, true);
      const double t = double(k) / rings;  // the ring's own centre and radius, as the builder's
      add_disc(m, rim, add(center0, mul(axis, t)), radius0 + (radius1 - radius0) * t, cell, top);
    };
    caps[0] = m.triangle_count();
    cap(k0, false);
    caps[1] = m.triangle_count();
    cap(k1, true);
    caps[2] = m.triangle_count();
    if (rounded) {  // built in double as the full cylinder was, then rounded as it was
      round_positions(m);
      std::vector<TriangleRange> known = certified_caps(m, caps, a);
      known.push_back({0, side_triangles});
      if (!rounded_is_proper(m, known))
        return std::nullopt;  // unproved: the full one cuts
    }
    if (signed_volume(m) < 0)  // as finish()
      for (size_t t = 0; t < m.triangle_count(); ++t) std::swap(m.triangles[3 * t + 1], m.triangles[3 * t + 2]);
    return m;
  }
  bool rounded = false;  // the full cylinder was rounded to float32: so are crops
};

}  // namespace

Result<SolidMesh> make_cylinder_cutter(const CylinderCutterParams& cyl, CutterCrop* crop) {
  if (crop) *crop = CutterCrop{};
  const uint32_t S = cyl.segments;
  if (S < 3 || S > 65536) return invalid("cylinder cutter: segments " + std::to_string(S) + " is outside [3, 65536]");
  if (!finite(cyl.center0) || !finite(cyl.center1) || !std::isfinite(cyl.radius0) || !std::isfinite(cyl.radius1))
    return invalid("cylinder cutter: a centre or radius is not finite");
  if (cyl.radius0 < 0 || cyl.radius1 < 0 || (cyl.radius0 == 0 && cyl.radius1 == 0))
    return invalid("cylinder cutter: radii must be >= 0 and not both 0");
  const Vec3d axis = sub(cyl.center1, cyl.center0);
  const double L = norm(axis);
  if (!(L > 0)) return invalid("cylinder cutter: the two cap centres coincide");
  const Vec3d a = mul(axis, 1 / L);
  int least = 0;  // world axis least aligned with a (ties: x, y, z)
  for (int k = 1; k < 3; ++k)
    if (std::fabs(a[k]) < std::fabs(a[least])) least = k;
  Vec3d e{0, 0, 0};
  e[least] = 1;
  Vec3d e1 = cross(a, e);
  e1 = mul(e1, 1 / norm(e1));
  const Vec3d e2 = cross(a, e1);

  const double cell = 2 * std::numbers::pi * (cyl.radius0 + cyl.radius1) / 2 / S;
  const uint32_t rings = static_cast<uint32_t>(std::clamp(std::ceil(L / cell), 1.0, 65536.0));
  const bool apex0 = cyl.radius0 == 0, apex1 = cyl.radius1 == 0;
  SolidMesh m;
  // Side: ring k = 0..rings along the axis; ring_start[k] is its first vertex (an apex ring has
  // one vertex, the others S).
  std::vector<uint32_t> ring_start(rings + 1);
  for (uint32_t k = 0; k <= rings; ++k) {
    const double t = double(k) / rings;
    const Vec3d centre = add(cyl.center0, mul(axis, t));
    ring_start[k] = static_cast<uint32_t>(m.vertex_count());
    if ((k == 0 && apex0) || (k == rings && apex1)) {
      push_vertex(m, centre);
      continue;
    }
    const double r0 = cyl.radius0 + (cyl.radius1 - cyl.radius0) * t;
    for (uint32_t j = 0; j < S; ++j) {
      const double angle = 2 * std::numbers::pi * j / S;
      double r = r0;
      if (cyl.displacement) {
        const double d = cyl.displacement(angle, 2 * t - 1);
        if (!std::isfinite(d)) return invalid("cylinder cutter: the displacement is not finite at a side vertex");
        r += d;
      }
      if (!(r > 0)) return invalid("cylinder cutter: the displacement makes the radius <= 0 (reduce its strength)");
      push_vertex(m, add(centre, add(mul(e1, r * std::cos(angle)), mul(e2, r * std::sin(angle)))));
    }
  }
  auto is_apex = [&](uint32_t k) { return (k == 0 && apex0) || (k == rings && apex1); };
  auto side = [&](uint32_t k, uint32_t j) { return is_apex(k) ? ring_start[k] : ring_start[k] + j % S; };
  for (uint32_t k = 0; k < rings; ++k)
    for (uint32_t j = 0; j < S; ++j) {
      if (!is_apex(k + 1)) push_triangle(m, side(k, j), side(k + 1, j + 1), side(k + 1, j));
      if (!is_apex(k)) push_triangle(m, side(k, j), side(k, j + 1), side(k + 1, j + 1));
    }
  // Caps: concentric scaled copies of the rim, then a centre vertex. The top cap winds the other way.
  auto add_cap = [&](uint32_t rim_ring, const Vec3d& centre, double radius, bool top) {
    std::vector<uint32_t> rim(S);
    for (uint32_t j = 0; j < S; ++j) rim[j] = side(rim_ring, j);
    add_disc(m, rim, centre, radius, cell, top);
  };
  const size_t cap0_first = m.triangle_count();
  if (!apex0) add_cap(0, cyl.center0, cyl.radius0, false);
  const size_t cap1_first = m.triangle_count();
  if (!apex1) add_cap(rings, cyl.center1, cyl.radius1, true);
  // Float32 vertices when proved safe, as the plane slab's (the crop rounds what it builds).
  SolidMesh rounded = m;
  round_positions(rounded);
  // Each end cap is a disk in its ring's plane (sheet_is_height_field() along the axis); the
  // side and the pairs between the parts are proved one by one.
  const std::vector<TriangleRange> known = certified_caps(rounded, {cap0_first, cap1_first, m.triangle_count()}, a);
  const bool use_rounded = cyl.round_to_float && rounded_is_proper(rounded, known);
  if (crop) {
    auto plan = std::make_shared<CylinderPlan>();
    plan->S = S;
    plan->rings = rings;
    plan->apex0 = apex0;
    plan->apex1 = apex1;
    plan->center0 = cyl.center0;
    plan->center1 = cyl.center1;
    plan->axis = axis;
    plan->a = a;
    plan->L = L;
    plan->radius0 = cyl.radius0;
    plan->radius1 = cyl.radius1;
    plan->cell = cell;
    plan->ring_start = ring_start;
    const size_t side_vertices = ring_start[rings] + (apex1 ? 1 : S);
    plan->side.assign(m.positions.begin(), m.positions.begin() + 3 * static_cast<std::ptrdiff_t>(side_vertices));
    plan->rounded = use_rounded;
    *crop = [plan](const Box3& box) { return plan->crop(box); };
  }
  if (use_rounded) m = std::move(rounded);
  return finish(std::move(m), "cylinder cutter");
}

namespace {

// R = Rz * Ry * Rx, row-major (VolumeCutterParams::euler, radians).
void rotation(const Vec3d& euler, double R[3][3]) {
  const double cx = std::cos(euler[0]), sx = std::sin(euler[0]);
  const double cy = std::cos(euler[1]), sy = std::sin(euler[1]);
  const double cz = std::cos(euler[2]), sz = std::sin(euler[2]);
  const double r[3][3] = {{cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx},
                          {sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx},
                          {-sy, cy * sx, cy * cx}};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) R[a][b] = r[a][b];
}

VolumeSampleRange sample_range(const double R[3][3], const Vec3d& position, double scale, const ScalarGrid& grid,
                               const Box3& box) {
  VolumeSampleRange out;
  if (box.empty()) {
    out.empty = true;
    return out;
  }
  // The box in sample units (R is orthonormal: grid point = R^T (p - position) / scale).
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (int k = 0; k < 8; ++k) {
    const Vec3d p{(k & 1 ? box.max : box.min)[0], (k & 2 ? box.max : box.min)[1], (k & 4 ? box.max : box.min)[2]};
    const Vec3d d = sub(p, position);
    for (int a = 0; a < 3; ++a) {
      const double g = (R[0][a] * d[0] + R[1][a] * d[1] + R[2][a] * d[2]) / scale;
      const double s = (g - grid.origin[a]) / grid.spacing;
      lo[a] = std::min(lo[a], s), hi[a] = std::max(hi[a], s);
    }
  }
  const int64_t n = grid.nx;  // nx = ny = nz
  out.all = true;
  for (int a = 0; a < 3; ++a) {
    if (!(hi[a] >= -1.5) || !(lo[a] <= static_cast<double>(n) + 0.5)) {  // beyond the padding
      out.empty = true;
      out.all = false;
      return out;
    }
    // Cells meeting the box have their corners in [floor(lo), floor(hi) + 1]; one more sample
    // each side keeps every cell over the box, and its neighbours, unchanged.
    const int64_t first = std::max<int64_t>(0, static_cast<int64_t>(std::floor(std::max(lo[a], -2.0))) - 1);
    const int64_t last =
        std::min<int64_t>(n - 1, static_cast<int64_t>(std::floor(std::min(hi[a], static_cast<double>(n) + 1))) + 2);
    out.first[a] = static_cast<uint32_t>(first);
    out.last[a] = static_cast<uint32_t>(last);
    out.all &= first == 0 && last == n - 1;
  }
  return out;
}

// A volume cutter's grid and placement, for crops.
struct VolumeGrid {
  ScalarGrid grid;
  double threshold = 0;
  Vec3d position{};
  double scale = 1;
  double R[3][3] = {};
  VolumeSampleRange built;  // the samples the cutter was built from (the others are NaN in grid)

  // Marching cubes, then the placement (p_mesh = position + scale * R * p). `g` is `grid` or its
  // window from sample `first` (marching_cubes_window()).
  SolidMesh surface(const ScalarGrid& g, const std::array<int64_t, 3>& first = {0, 0, 0}) const {
    SolidMesh m = marching_cubes_window(g, threshold, first);
    for (size_t v = 0; v < m.vertex_count(); ++v) {
      const Vec3d p = m.vertex(v);
      for (int r = 0; r < 3; ++r)
        m.positions[3 * v + r] = position[r] + scale * (R[r][0] * p[0] + R[r][1] * p[1] + R[r][2] * p[2]);
    }
    return m;
  }

  // The grid with every sample outside `range` set to NaN gives the crop; its surface is that of
  // the window of the range plus one NaN sample each side (within the grid), which is all that
  // is copied and scanned (marching_cubes_window(): the same triangles in the same order).
  std::optional<SolidMesh> crop(const Box3& box) const {
    const VolumeSampleRange range = sample_range(R, position, scale, grid, box);
    if (range.empty) return SolidMesh{};
    if (range.all) return std::nullopt;
    // A range holding every sample the cutter was built from masks nothing more: the crop would
    // be the cutter itself (the same surface, oriented alike), so use it whole.
    bool covers = !built.empty;
    for (int a = 0; a < 3; ++a)
      covers = covers && (built.all ? range.first[a] == 0 && range.last[a] + 1 == grid.nx
                                    : range.first[a] <= built.first[a] && range.last[a] >= built.last[a]);
    if (covers) return std::nullopt;
    const int64_t n = grid.nx;
    std::array<int64_t, 3> lo{}, size{};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max<int64_t>(0, int64_t{range.first[a]} - 1);
      size[a] = std::min<int64_t>(n - 1, int64_t{range.last[a]} + 1) - lo[a] + 1;
    }
    ScalarGrid g;
    g.nx = static_cast<uint32_t>(size[0]);
    g.ny = static_cast<uint32_t>(size[1]);
    g.nz = static_cast<uint32_t>(size[2]);
    g.origin = grid.origin;
    g.spacing = grid.spacing;
    g.values.resize(static_cast<size_t>(size[0] * size[1] * size[2]));
    bool inside = false;
    for (int64_t k = 0; k < size[2]; ++k)
      for (int64_t j = 0; j < size[1]; ++j)
        for (int64_t i = 0; i < size[0]; ++i) {
          const int64_t fi = lo[0] + i, fj = lo[1] + j, fk = lo[2] + k;
          double& v = g.values[static_cast<size_t>((k * size[1] + j) * size[0] + i)];
          if (!range.contains(static_cast<uint32_t>(fi), static_cast<uint32_t>(fj), static_cast<uint32_t>(fk))) {
            v = std::numeric_limits<double>::quiet_NaN();
          } else {
            v = grid.values[static_cast<size_t>((fk * n + fj) * n + fi)];
            inside |= v > threshold;
          }
        }
    if (!inside) return SolidMesh{};  // no part of the region near the box
    SolidMesh m = surface(g, lo);
    if (signed_volume(m) < 0)  // as finish(): the placement may mirror
      for (size_t t = 0; t < m.triangle_count(); ++t) std::swap(m.triangles[3 * t + 1], m.triangles[3 * t + 2]);
    return m;
  }
};

}  // namespace

VolumeSampleRange volume_sample_range(const VolumeCutterParams& vol, const Box3& box) {
  ScalarGrid grid;
  grid.nx = grid.ny = grid.nz = vol.quality;
  grid.origin = {-1, -1, -1};
  grid.spacing = 2.0 / (vol.quality - 1);
  double R[3][3];
  rotation(vol.euler, R);
  return sample_range(R, vol.position, vol.scale, grid, box);
}

namespace {

// make_volume_cutter() and make_volume_cutter_from_samples(): `samples` empty: call vol.field
// for every sample of the region; else they are its values (moved into the grid, no copy).
Result<SolidMesh> volume_cutter(const VolumeCutterParams& vol, std::vector<double>* samples, CutterCrop* crop) {
  if (crop) *crop = CutterCrop{};
  const uint32_t q = vol.quality;
  if (q < 2 || q > 512) return invalid("volumetric cutter: quality " + std::to_string(q) + " is outside [2, 512]");
  if (!samples && !vol.field) return invalid("volumetric cutter: no field");
  if (!(vol.scale > 0) || !std::isfinite(vol.scale)) return invalid("volumetric cutter: scale must be finite and > 0");
  if (!finite(vol.position) || !finite(vol.euler) || !std::isfinite(vol.threshold))
    return invalid("volumetric cutter: position, rotation or threshold is not finite");
  const size_t count = size_t{q} * q * q;
  if (samples && samples->size() != count)
    return invalid("volumetric cutter: " + std::to_string(samples->size()) + " samples given for a grid of " +
                   std::to_string(count));
  auto plan = std::make_shared<VolumeGrid>();
  ScalarGrid& grid = plan->grid;
  grid.nx = grid.ny = grid.nz = q;
  grid.origin = {-1, -1, -1};
  grid.spacing = 2.0 / (q - 1);
  if (samples)
    grid.values = std::move(*samples);
  else
    grid.values.resize(count);
  plan->threshold = vol.threshold;
  plan->position = vol.position;
  plan->scale = vol.scale;
  rotation(vol.euler, plan->R);
  VolumeSampleRange range;
  range.all = true;
  if (!vol.region.empty()) range = sample_range(plan->R, plan->position, plan->scale, grid, vol.region);
  plan->built = range;
  size_t inside = 0;
  for (uint32_t k = 0; k < q; ++k)
    for (uint32_t j = 0; j < q; ++j)
      for (uint32_t i = 0; i < q; ++i) {
        double& value = grid.values[(size_t{k} * q + j) * q + i];
        if (!range.all && !range.contains(i, j, k)) {
          value = std::numeric_limits<double>::quiet_NaN();  // outside the region: not evaluated
          continue;
        }
        const double v = samples ? value : vol.field(-1 + grid.spacing * i, -1 + grid.spacing * j, -1 + grid.spacing * k);
        if (!std::isfinite(v)) return invalid("volumetric cutter: the field is not finite at a grid sample");
        value = v;
        inside += v > vol.threshold;
      }
  if (inside == 0)
    return invalid("volumetric cutter: the cutter is empty (no sample of the field is above the threshold)");
  if (vol.max_triangles) {
    const uint64_t triangles = marching_cubes_triangle_count(grid, vol.threshold);
    if (triangles > vol.max_triangles)
      return too_many("volumetric cutter", triangles, vol.max_triangles, " in its surface");
  }
  Result<SolidMesh> full = finish(plan->surface(grid), "volumetric cutter");
  if (crop && full) *crop = [plan](const Box3& box) { return plan->crop(box); };
  return full;
}

}  // namespace

Result<SolidMesh> make_volume_cutter(const VolumeCutterParams& vol, CutterCrop* crop) {
  return volume_cutter(vol, nullptr, crop);
}

Result<SolidMesh> make_volume_cutter_from_samples(const VolumeCutterParams& vol, std::vector<double> samples,
                                                  CutterCrop* crop) {
  return volume_cutter(vol, &samples, crop);
}

}  // namespace meshbits
