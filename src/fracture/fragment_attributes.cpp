// The input surface's attributes and materials carried onto fragments
// (include/meshbits/fracture/fragment_attributes.hpp; rules in docs/fragments.md).
#include "meshbits/fracture/fragment_attributes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "meshbits/core/bit_cast.hpp"
#include "meshbits/fracture/solid_mesh.hpp"
#include "vec3_ops.hpp"

namespace meshbits {
namespace {

using V3 = Vec3d;

using namespace fracture_detail::vec3;
// a / |a|, or `fallback` when a has no usable length.
V3 unit_or(const V3& a, const V3& fallback) {
  const double l = norm(a);
  return l > 1e-300 && std::isfinite(l) ? mul(a, 1 / l) : fallback;
}
// Some unit vector perpendicular to unit n.
V3 perpendicular(const V3& n) {
  const V3 e = std::fabs(n[0]) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0};
  return unit_or(cross(n, e), V3{0, 0, 1});
}

// Squared distance from p to triangle abc (closest point, Ericson's regions).
double distance2(const V3& p, const V3& a, const V3& b, const V3& c) {
  const V3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  auto d2 = [&](const V3& q) {
    const V3 d = sub(p, q);
    return dot(d, d);
  };
  const double d1 = dot(ab, ap), d2v = dot(ac, ap);
  if (d1 <= 0 && d2v <= 0) return d2(a);
  const V3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return d2(b);
  const double vc = d1 * d4 - d3 * d2v;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return d2(add(a, mul(ab, d1 / (d1 - d3))));
  const V3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return d2(c);
  const double vb = d5 * d2v - d1 * d6;
  if (vb <= 0 && d2v >= 0 && d6 <= 0) return d2(add(a, mul(ac, d2v / (d2v - d6))));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return d2(add(b, mul(sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6)))));
  const double denom = va + vb + vc;
  if (!(std::fabs(denom) > 0)) return std::min({d2(a), d2(b), d2(c)});
  const double v = vb / denom, w = vc / denom;
  return d2(add(a, add(mul(ab, v), mul(ac, w))));
}

// A triangle with the vertex numbers that make interpolation canonical (welded ids).
struct Tri {
  std::array<V3, 3> p;
  std::array<uint32_t, 3> id;
  V3 normal;  // unit (zero for a degenerate triangle)
};

// Interpolation weights of a point on a triangle: at a corner (within eps) that corner's value;
// within eps of an edge the edge's two corners in the order of their ids (so the two triangles
// sharing an edge give the same bytes for the same corner values); otherwise the barycentric
// coordinates of the point projected on the plane, clamped to the triangle.
struct Weights {
  uint32_t n = 0;
  std::array<uint32_t, 3> corner{};
  std::array<double, 3> w{};
};

Weights weights_at(const V3& p, const Tri& t, double eps) {
  Weights out;
  {
    int best = -1;
    double best_d = eps;
    for (int k = 0; k < 3; ++k) {
      const double d = norm(sub(p, t.p[k]));
      if (d <= best_d && (best < 0 || d < best_d || t.id[k] < t.id[best])) {
        best = k;
        best_d = d;
      }
    }
    if (best >= 0) {
      out.n = 1;
      out.corner[0] = static_cast<uint32_t>(best);
      out.w[0] = 1;
      return out;
    }
  }
  {
    int best = -1;
    double best_d = eps, best_t = 0;
    uint32_t best_a = 0, best_b = 0;
    for (int k = 0; k < 3; ++k) {
      uint32_t a = static_cast<uint32_t>(k), b = static_cast<uint32_t>((k + 1) % 3);
      if (t.id[b] < t.id[a]) std::swap(a, b);
      const V3 e = sub(t.p[b], t.p[a]);
      const double l2 = dot(e, e);
      if (!(l2 > 0)) continue;
      const double s = std::clamp(dot(sub(p, t.p[a]), e) / l2, 0.0, 1.0);
      const double d = norm(sub(p, add(t.p[a], mul(e, s))));
      if (d <= best_d) {
        best = k;
        best_d = d;
        best_t = s;
        best_a = a;
        best_b = b;
      }
    }
    if (best >= 0) {
      out.n = 2;
      out.corner = {best_a, best_b, 0};
      out.w = {1 - best_t, best_t, 0};
      return out;
    }
  }
  const V3 v0 = sub(t.p[1], t.p[0]), v1 = sub(t.p[2], t.p[0]), v2 = sub(p, t.p[0]);
  const double d00 = dot(v0, v0), d01 = dot(v0, v1), d11 = dot(v1, v1);
  const double d20 = dot(v2, v0), d21 = dot(v2, v1);
  const double denom = d00 * d11 - d01 * d01;
  double b1 = 1.0 / 3, b2 = 1.0 / 3;
  if (std::fabs(denom) > 0) {
    b1 = (d11 * d20 - d01 * d21) / denom;
    b2 = (d00 * d21 - d01 * d20) / denom;
  }
  double b0 = 1 - b1 - b2;
  b0 = std::max(b0, 0.0);
  b1 = std::max(b1, 0.0);
  b2 = std::max(b2, 0.0);
  const double s = b0 + b1 + b2;
  out.n = 3;
  out.corner = {0, 1, 2};
  out.w = {b0 / s, b1 / s, b2 / s};
  return out;
}

// Angle-weighted normal of every corner of a triangle mesh, over the faces around its vertex
// whose normals are within kAttributeCreaseDegrees of the corner's face (so creases stay hard).
// `faces_of` is a CSR of the faces around each vertex. Returns 3 doubles per corner.
// Only the corners of triangles with `wanted` set (empty: all) are computed (the others: 0).
std::vector<double> corner_normals(const std::vector<Tri>& tris, size_t vertex_count,
                                   const std::vector<uint8_t>& wanted = {}) {
  const size_t nt = tris.size();
  // Corners around each vertex (CSR, corner = 3 x triangle + k) and each corner's angle, once.
  std::vector<uint32_t> start(vertex_count + 1, 0), corners(3 * nt);
  for (const Tri& t : tris)
    for (uint32_t v : t.id) ++start[v + 1];
  for (size_t v = 0; v < vertex_count; ++v) start[v + 1] += start[v];
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) corners[fill[tris[t].id[k]]++] = static_cast<uint32_t>(3 * t + k);
  }
  std::vector<double> angle(3 * nt, -1);  // computed when first needed
  auto angle_of = [&](uint32_t corner) {
    double& a = angle[corner];
    if (a < 0) {
      const Tri& t = tris[corner / 3];
      const uint32_t k = corner % 3;
      const V3 e = unit_or(sub(t.p[(k + 1) % 3], t.p[k]), V3{0, 0, 0});
      const V3 f = unit_or(sub(t.p[(k + 2) % 3], t.p[k]), V3{0, 0, 0});
      a = std::acos(std::clamp(dot(e, f), -1.0, 1.0));
    }
    return a;
  };
  const double crease = std::cos(kAttributeCreaseDegrees * std::numbers::pi / 180);
  std::vector<double> out(9 * nt);
  for (size_t t = 0; t < nt; ++t) {
    if (!wanted.empty() && !wanted[t]) continue;
    const V3 nt_ = tris[t].normal;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = tris[t].id[k];
      V3 sum{0, 0, 0};
      for (uint32_t i = start[v]; i < start[v + 1]; ++i) {
        const V3& gn = tris[corners[i] / 3].normal;
        if (dot(gn, nt_) < crease) continue;
        sum = add(sum, mul(gn, angle_of(corners[i])));
      }
      const V3 n = unit_or(sum, nt_);
      for (int a = 0; a < 3; ++a) out[9 * t + 3 * k + a] = n[a];
    }
  }
  return out;
}

// Uniform grid over a box; each cell lists the items whose box overlaps it, in increasing order.
class Grid {
 public:
  void build(const Box3& domain, const std::vector<Box3>& boxes, double cell) {
    domain_ = domain;
    const V3 ext = sub(domain.max, domain.min);
    double h = std::max(cell, 1e-12 * (1 + norm(ext)));
    const double limit = 4.0 * static_cast<double>(boxes.size()) + 64;
    for (;;) {
      double cells = 1;
      for (int a = 0; a < 3; ++a) cells *= std::clamp(std::ceil(ext[a] / h), 1.0, 1024.0);
      if (cells <= limit) break;
      h *= 1.25;
    }
    for (int a = 0; a < 3; ++a)
      dims_[a] = static_cast<uint32_t>(std::clamp(std::ceil(ext[a] / h), 1.0, 1024.0));
    inv_h_ = 1 / h;
    const size_t cells = size_t{dims_[0]} * dims_[1] * dims_[2];
    start_.assign(cells + 1, 0);
    auto range = [&](const Box3& b, std::array<uint32_t, 3>& lo, std::array<uint32_t, 3>& hi) {
      if (!b.overlaps(domain_)) return false;
      for (int a = 0; a < 3; ++a) {
        lo[a] = index(b.min[a], a);
        hi[a] = index(b.max[a], a);
      }
      return true;
    };
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<uint32_t> fill;
      if (pass == 1) {
        for (size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
        items_.resize(start_[cells]);
        fill.assign(start_.begin(), start_.end() - 1);
      }
      for (size_t i = 0; i < boxes.size(); ++i) {
        std::array<uint32_t, 3> lo{}, hi{};
        if (!range(boxes[i], lo, hi)) continue;
        const size_t covered =
            size_t{hi[0] - lo[0] + 1} * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
        if (covered >
            kBigItemCells) {  // e.g. a plane slab's wall: listed once, seen by every query
          if (pass == 0) big_.push_back(static_cast<uint32_t>(i));
          continue;
        }
        for (uint32_t z = lo[2]; z <= hi[2]; ++z)
          for (uint32_t y = lo[1]; y <= hi[1]; ++y)
            for (uint32_t x = lo[0]; x <= hi[0]; ++x) {
              const size_t c = (size_t{z} * dims_[1] + y) * dims_[0] + x;
              if (pass == 0)
                ++start_[c + 1];
              else
                items_[fill[c]++] = static_cast<uint32_t>(i);
            }
      }
    }
  }
  // The items of the cell that holds p (clamped to the grid), then the items too big for cells.
  std::span<const uint32_t> at(const V3& p) const {
    if (start_.empty()) return {};
    const size_t c =
        (size_t{index(p[2], 2)} * dims_[1] + index(p[1], 1)) * dims_[0] + index(p[0], 0);
    return {items_.data() + start_[c], items_.data() + start_[c + 1]};
  }
  std::span<const uint32_t> big() const { return big_; }

 private:
  uint32_t index(double x, int a) const {
    const double f = std::floor((x - domain_.min[a]) * inv_h_);
    if (!(f > 0)) return 0;
    return static_cast<uint32_t>(std::min(f, static_cast<double>(dims_[a] - 1)));
  }
  Box3 domain_;
  std::array<uint32_t, 3> dims_{1, 1, 1};
  double inv_h_ = 1;
  std::vector<uint32_t> start_, items_, big_;
  static constexpr size_t kBigItemCells = 512;
};

Box3 box_of(const Tri& t, double pad) {
  Box3 b;
  for (const V3& p : t.p) b.extend(p);
  for (int a = 0; a < 3; ++a) {
    b.min[a] -= pad;
    b.max[a] += pad;
  }
  return b;
}

double mean_diagonal(const std::vector<Box3>& boxes, const Box3& domain) {
  double sum = 0;
  size_t n = 0;
  for (const Box3& b : boxes)
    if (b.overlaps(domain)) {
      sum += b.diagonal();
      ++n;
    }
  return n == 0 ? domain.diagonal() : sum / static_cast<double>(n);
}

V3 face_normal(const V3& a, const V3& b, const V3& c) { return cross(sub(b, a), sub(c, a)); }

// The nearest triangle to a face, among the grid cell's candidates (all triangles when the cell
// is empty): the smallest distance from the face's centroid, then (within `tie` of it) the
// smallest sum of the corners' distances; then a triangle facing the face's way (when `orient`),
// then the lowest index (duplicates, coplanar overlaps). A candidate whose padded box misses the
// centroid is skipped unless nothing else is found.
uint32_t nearest(const std::vector<Tri>& tris, const std::vector<uint8_t>& valid,
                 const std::vector<Box3>& boxes, const Grid& grid, const std::array<V3, 3>& face,
                 double tie, bool orient) {
  const V3 c = mul(add(face[0], add(face[1], face[2])), 1.0 / 3);
  const V3 fn = face_normal(face[0], face[1], face[2]);
  struct Candidate {
    uint32_t index;
    double centre;
  };
  std::array<Candidate, 16> near{};
  size_t count = 0;
  uint32_t best = UINT32_MAX;
  double best_centre = 0;
  auto consider = [&](uint32_t i, bool box_test) {
    if (!valid[i]) return;
    if (box_test) {
      const Box3& b = boxes[i];
      if (c[0] < b.min[0] || c[0] > b.max[0] || c[1] < b.min[1] || c[1] > b.max[1] ||
          c[2] < b.min[2] || c[2] > b.max[2])
        return;
    }
    const Tri& t = tris[i];
    const double d = std::sqrt(distance2(c, t.p[0], t.p[1], t.p[2]));
    if (best != UINT32_MAX && d > best_centre + tie) return;
    if (best == UINT32_MAX || d < best_centre) {
      best = i;
      best_centre = d;
    }
    // Keep the candidates within `tie` of the best so far (they may tie with the final best).
    size_t k = 0;
    for (size_t j = 0; j < count; ++j)
      if (near[j].centre <= best_centre + tie) near[k++] = near[j];
    count = k;
    if (count < near.size()) near[count++] = {i, d};
  };
  auto scan = [&](bool box_test) {
    for (uint32_t i : grid.at(c)) consider(i, box_test);
    for (uint32_t i : grid.big()) consider(i, box_test);
  };
  scan(true);
  if (best == UINT32_MAX) scan(false);
  if (best == UINT32_MAX)
    for (uint32_t i = 0; i < tris.size(); ++i) consider(i, false);
  if (count <= 1) return best;
  // Near-ties (a face along an edge, duplicates, coplanar overlaps): the triangle whose plane
  // the face lies in (its normal aligned with the face's, facing the same way when `orient`,
  // better by more than 1e-3), else the one nearer to the face's corners, else the lowest index.
  const V3 fu = unit_or(fn, V3{0, 0, 0});
  uint32_t pick = UINT32_MAX;
  double pick_align = 0, pick_score = 0;
  for (size_t j = 0; j < count; ++j) {
    if (near[j].centre > best_centre + tie) continue;
    const Tri& t = tris[near[j].index];
    const double align = orient ? dot(fu, t.normal) : std::fabs(dot(fu, t.normal));
    double score = near[j].centre;
    for (const V3& q : face) score += std::sqrt(distance2(q, t.p[0], t.p[1], t.p[2])) / 3;
    const bool better = pick == UINT32_MAX || align > pick_align + 1e-3 ||
                        (align >= pick_align - 1e-3 &&
                         (score < pick_score || (score == pick_score && near[j].index < pick)));
    if (better) {
      pick = near[j].index;
      pick_align = align;
      pick_score = score;
    }
  }
  return pick;
}

enum class Kind : uint8_t { kNormal, kTangent, kTexcoord, kColor, kOther };

Kind kind_of(std::string_view name) {
  if (name == "NORMAL") return Kind::kNormal;
  if (name == "TANGENT") return Kind::kTangent;
  if (name.rfind("TEXCOORD_", 0) == 0) return Kind::kTexcoord;
  if (name.rfind("COLOR_", 0) == 0) return Kind::kColor;
  return Kind::kOther;
}

struct Channel {
  std::string name;
  uint32_t components = 0;
  Kind kind = Kind::kOther;
  bool generated = false;     // computed here (the input lacks it)
  std::vector<float> values;  // per input triangle corner
  uint32_t offset = 0;        // in the corner tuple
};

// Box projection: the two coordinates across the dominant axis of n (ties x, y, z):
// x -> (y, z), y -> (x, z), z -> (x, y).
std::array<int, 2> box_axes(const V3& n) {
  int k = 0;
  for (int a = 1; a < 3; ++a)
    if (std::fabs(n[a]) > std::fabs(n[k])) k = a;
  return k == 0   ? std::array<int, 2>{1, 2}
         : k == 1 ? std::array<int, 2>{0, 2}
                  : std::array<int, 2>{0, 1};
}

enum class CutterKind : uint8_t { kPlane, kCylinder, kVolume, kUnknown };

// A cutter's texture frame (docs/fragments.md, "Interior faces").
struct CutterFrame {
  CutterKind kind = CutterKind::kUnknown;
  V3 origin{0, 0, 0};
  std::array<V3, 3> axes{V3{1, 0, 0}, V3{0, 1, 0},
                         V3{0, 0, 1}};  // plane: U, V, N; volume: R columns
  // cylinder: axes = (u, w, axis), origin = c0
  double length = 0, r0 = 0, r1 = 0;
};

V3 to_v3(const Vec3f& v) { return {double{v[0]}, double{v[1]}, double{v[2]}}; }

CutterFrame frame_of(const Recipe& recipe, std::string_view element) {
  CutterFrame f;
  auto index_of = [&](std::string_view prefix) -> std::optional<size_t> {
    if (element.rfind(prefix, 0) != 0 || element.size() < prefix.size() + 2 ||
        element.back() != ']')
      return std::nullopt;
    size_t i = 0;
    for (size_t k = prefix.size(); k + 1 < element.size(); ++k) {
      if (element[k] < '0' || element[k] > '9') return std::nullopt;
      i = i * 10 + static_cast<size_t>(element[k] - '0');
      if (i > (1u << 20)) return std::nullopt;
    }
    return i;
  };
  if (auto i = index_of("planes["); i && *i < recipe.planes.size()) {
    const auto& c = recipe.planes[*i].corners;
    const V3 c0 = to_v3(c[0]), c1 = to_v3(c[1]), c2 = to_v3(c[2]), c3 = to_v3(c[3]);
    const V3 n = unit_or(cross(sub(c2, c0), sub(c3, c1)), V3{0, 0, 1});
    V3 u = add(sub(c1, c0), sub(c2, c3));
    u = unit_or(sub(u, mul(n, dot(u, n))), perpendicular(n));
    const V3 v = cross(n, u);
    f.kind = CutterKind::kPlane;
    f.origin = mul(add(add(c0, c1), add(c2, c3)), 0.25);
    f.axes = {u, v, n};
  } else if (auto j = index_of("cylinders["); j && *j < recipe.cylinders.size()) {
    const CylinderCutter& cyl = recipe.cylinders[*j];
    const CylinderFrame cf = cylinder_frame(cyl);
    f.kind = CutterKind::kCylinder;
    f.origin = to_v3(cyl.centers[0]);
    f.axes = {to_v3(cf.u), to_v3(cf.w), to_v3(cf.axis)};
    f.length = norm(sub(to_v3(cyl.centers[1]), f.origin));
    f.r0 = cyl.radii[0];
    f.r1 = cyl.radii[1];
  } else if (auto k = index_of("volumes["); k && *k < recipe.volumes.size()) {
    const VolumeCutter& vol = recipe.volumes[*k];
    constexpr double kRad = std::numbers::pi / 180;
    const double cx = std::cos(vol.rotation[0] * kRad), sx = std::sin(vol.rotation[0] * kRad);
    const double cy = std::cos(vol.rotation[1] * kRad), sy = std::sin(vol.rotation[1] * kRad);
    const double cz = std::cos(vol.rotation[2] * kRad), sz = std::sin(vol.rotation[2] * kRad);
    // R = Rz * Ry * Rx (recipe.hpp); its columns are the grid's axes in mesh space.
    const double R[3][3] = {{cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx},
                            {sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx},
                            {-sy, cy * sx, cy * cx}};
    f.kind = CutterKind::kVolume;
    f.origin = to_v3(vol.position);
    for (int c = 0; c < 3; ++c) f.axes[c] = {R[0][c], R[1][c], R[2][c]};
  }
  return f;
}

// The interior texture mapping of one face of a cutter: per corner (u, v) and the world
// directions of increasing u and v there.
struct FaceMapping {
  std::array<std::array<double, 2>, 3> uv{};
  std::array<V3, 3> du{}, dv{};
};

FaceMapping map_face(const CutterFrame& f, const V3& cutter_normal, const std::array<V3, 3>& p) {
  FaceMapping m;
  auto planar = [&](const V3& a, const V3& b) {
    for (int k = 0; k < 3; ++k) {
      const V3 d = sub(p[k], f.origin);
      m.uv[k] = {dot(d, a), dot(d, b)};
      m.du[k] = a;
      m.dv[k] = b;
    }
  };
  auto boxed = [&] {
    const V3 local{dot(cutter_normal, f.axes[0]), dot(cutter_normal, f.axes[1]),
                   dot(cutter_normal, f.axes[2])};
    const std::array<int, 2> ab = box_axes(local);
    planar(f.axes[ab[0]], f.axes[ab[1]]);
  };
  switch (f.kind) {
    case CutterKind::kPlane: {
      const V3& U = f.axes[0];
      const V3& V = f.axes[1];
      const V3& N = f.axes[2];
      if (std::fabs(dot(cutter_normal, N)) >= 0.5)
        planar(U, V);
      else if (std::fabs(dot(cutter_normal, U)) >= std::fabs(dot(cutter_normal, V)))
        planar(V, N);
      else
        planar(U, N);
      break;
    }
    case CutterKind::kCylinder: {
      const V3& u = f.axes[0];
      const V3& w = f.axes[1];
      const V3& axis = f.axes[2];
      if (std::fabs(dot(cutter_normal, axis)) >= 0.9) {  // a cap
        planar(u, w);
        break;
      }
      const double two_pi = 2 * std::numbers::pi;
      auto theta_of = [&](const V3& q, bool& defined) {
        const V3 d = sub(q, f.origin);
        const double x = dot(d, u), y = dot(d, w);
        defined = std::hypot(x, y) > 0;
        double t = std::atan2(y, x);
        if (t < 0) t += two_pi;
        return t;
      };
      bool centre_defined = false;
      const double tc = theta_of(mul(add(p[0], add(p[1], p[2])), 1.0 / 3), centre_defined);
      for (int k = 0; k < 3; ++k) {
        bool defined = false;
        double t = theta_of(p[k], defined);
        if (!defined) t = tc;
        t += two_pi * std::round((tc - t) / two_pi);  // the branch nearest the face's centre
        const V3 d = sub(p[k], f.origin);
        const double s = dot(d, axis);
        const double r =
            f.length > 0 ? f.r0 + (f.r1 - f.r0) * std::clamp(s / f.length, 0.0, 1.0) : f.r0;
        m.uv[k] = {t * r, s};
        const V3 radial = unit_or(sub(d, mul(axis, s)), u);
        m.du[k] = cross(axis, radial);
        m.dv[k] = axis;
      }
      break;
    }
    case CutterKind::kVolume:
    case CutterKind::kUnknown:
      boxed();
      break;
  }
  return m;
}

struct BitsHash {
  size_t operator()(const std::array<uint32_t, 3>& k) const {
    return static_cast<size_t>((uint64_t{k[0]} * 0x9E3779B97F4A7C15ull) ^
                               (uint64_t{k[1]} * 0xC2B2AE3D27D4EB4Full) ^
                               (uint64_t{k[2]} * 0x165667B19E3779F9ull));
  }
};

std::array<uint32_t, 3> sorted(std::array<uint32_t, 3> k) {
  std::sort(k.begin(), k.end());
  return k;
}

float to_float(double x) {
  const float f = static_cast<float>(x);
  return f == 0 ? 0.0f : f;  // -0 -> +0: equal tuples compare equal bit for bit
}

}  // namespace

struct FragmentAttributeTransfer::Impl {
  // Input surface.
  std::vector<Tri> tris;
  std::vector<uint8_t> valid;  // non-degenerate, finite
  std::vector<int32_t> materials;
  std::vector<Channel> channels;
  uint32_t tuple = 0;       // floats per corner tuple
  std::vector<Box3> boxes;  // padded, per triangle (empty: not valid)
  Grid grid;
  // Exact lookups: welded vertex by position bits, a triangle by its sorted welded vertices (most
  // fragment surface faces are uncut input triangles).
  std::unordered_map<std::array<uint32_t, 3>, uint32_t, BitsHash> vertex_of;
  std::unordered_map<std::array<uint32_t, 3>, uint32_t, BitsHash> triangle_of;
  double eps = 0;  // snap distance of weights_at()
  // Cutters: every triangle of every cutter, its cutter, corner normals.
  std::vector<Tri> cutter_tris;
  std::vector<uint8_t> cutter_valid;
  std::vector<uint32_t> cutter_of;
  std::vector<double> cutter_normals;  // 9 per cutter triangle
  std::vector<Box3> cutter_boxes;
  // Exact lookups as for the input, on the cutters' vertices rounded to float32 (fragments are
  // rounded so): most cut faces are whole cutter triangles.
  std::unordered_map<std::array<uint32_t, 3>, uint32_t, BitsHash> cutter_vertex_of;
  std::unordered_map<std::array<uint32_t, 3>, uint32_t, BitsHash> cutter_triangle_of;
  std::vector<CutterFrame> frames;
  Grid cutter_grid;
};

Result<void> validate_surface_attributes(const SurfaceAttributes& a, size_t triangle_count) {
  auto fail = [](std::string m) { return Error{Status::kInvalidArgument, "attributes: " + m}; };
  for (size_t i = 0; i < a.channels.size(); ++i) {
    const AttributeChannel& c = a.channels[i];
    if (c.name.empty()) return fail("channel " + std::to_string(i) + " has no name");
    const std::string quoted = std::string("channel '").append(c.name).append("'");
    for (size_t j = 0; j < i; ++j)
      if (a.channels[j].name == c.name) return fail(quoted + " appears twice");
    if (c.components < 1 || c.components > 4)
      return fail(quoted + " has " + std::to_string(c.components) + " components (1 to 4)");
    const Kind k = kind_of(c.name);
    if ((k == Kind::kNormal && c.components != 3) || (k == Kind::kTangent && c.components != 4))
      return fail(quoted + " has " + std::to_string(c.components) + " components (" +
                  (k == Kind::kNormal ? "NORMAL has 3" : "TANGENT has 4") + ")");
    if (c.values.size() != size_t{c.components} * 3 * triangle_count)
      return fail(quoted + " has " + std::to_string(c.values.size()) + " floats, the mesh's " +
                  std::to_string(3 * triangle_count) + " triangle corners need " +
                  std::to_string(size_t{c.components} * 3 * triangle_count));
    for (size_t v = 0; v < c.values.size(); ++v)
      if (!std::isfinite(c.values[v]))
        return fail(quoted + ": value " + std::to_string(v) + " (corner " +
                    std::to_string(v / c.components) + ") is not finite");
  }
  if (!a.materials.empty() && a.materials.size() != triangle_count)
    return fail(std::to_string(a.materials.size()) + " materials for " +
                std::to_string(triangle_count) + " triangles (one per triangle, or none)");
  return {};
}

Result<FragmentAttributeTransfer> FragmentAttributeTransfer::make(
    std::span<const float> positions, std::span<const uint32_t> triangles,
    const SurfaceAttributes& attributes, const Recipe& recipe, const RecipeCutters& cutters) {
  if (positions.size() % 3 != 0 || triangles.size() % 3 != 0)
    return Error{Status::kInvalidArgument, "attributes: positions or triangles are not triplets"};
  const size_t nt = triangles.size() / 3, nv = positions.size() / 3;
  if (Result<void> ok = validate_surface_attributes(attributes, nt); !ok) return ok.error();
  for (uint32_t v : triangles)
    if (v >= nv)
      return Error{Status::kInvalidArgument, "attributes: a triangle index is out of range"};
  if (cutters.elements.size() != cutters.solids.size())
    return Error{Status::kInvalidArgument,
                 "attributes: cutters.elements and cutters.solids differ in size"};
  auto impl = std::make_shared<Impl>();
  Impl& m = *impl;

  // Weld the input by exact position (as solid_from_mesh() does): canonical edge interpolation.
  std::vector<uint32_t> weld(nv, UINT32_MAX);
  size_t welded = 0;
  m.vertex_of.reserve(nv);
  for (uint32_t v : triangles) {
    if (weld[v] != UINT32_MAX) continue;
    const std::array<uint32_t, 3> bits{bit_cast<uint32_t>(positions[3 * size_t{v}]),
                                       bit_cast<uint32_t>(positions[3 * size_t{v} + 1]),
                                       bit_cast<uint32_t>(positions[3 * size_t{v} + 2])};
    auto [it, inserted] = m.vertex_of.emplace(bits, static_cast<uint32_t>(welded));
    if (inserted) ++welded;
    weld[v] = it->second;
  }
  m.tris.resize(nt);
  m.valid.assign(nt, 0);
  Box3 domain;
  for (size_t t = 0; t < nt; ++t) {
    Tri& tri = m.tris[t];
    bool finite = true;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = triangles[3 * t + k];
      tri.p[k] = {double{positions[3 * size_t{v}]}, double{positions[3 * size_t{v} + 1]},
                  double{positions[3 * size_t{v} + 2]}};
      tri.id[k] = weld[v];
      finite &=
          std::isfinite(tri.p[k][0]) && std::isfinite(tri.p[k][1]) && std::isfinite(tri.p[k][2]);
    }
    const V3 n = finite ? face_normal(tri.p[0], tri.p[1], tri.p[2]) : V3{0, 0, 0};
    tri.normal = unit_or(n, V3{0, 0, 0});
    m.valid[t] = finite && tri.id[0] != tri.id[1] && tri.id[1] != tri.id[2] &&
                 tri.id[0] != tri.id[2] && norm(tri.normal) > 0;
    if (m.valid[t]) {
      for (const V3& p : tri.p) domain.extend(p);
      m.triangle_of.emplace(sorted(tri.id), static_cast<uint32_t>(t));  // the first one kept
    }
  }
  if (domain.empty())
    return Error{Status::kInvalidArgument, "attributes: the mesh has no triangle with an area"};
  const double diagonal = domain.diagonal();
  m.eps = std::ldexp(diagonal, -22);  // fracture()'s default snap length
  const double pad = std::ldexp(diagonal, -14);
  for (int a = 0; a < 3; ++a) {
    domain.min[a] -= 2 * pad;
    domain.max[a] += 2 * pad;
  }
  {
    m.boxes.resize(nt);
    for (size_t t = 0; t < nt; ++t)
      if (m.valid[t]) m.boxes[t] = box_of(m.tris[t], pad);
    m.grid.build(domain, m.boxes, mean_diagonal(m.boxes, domain));
  }
  m.materials = attributes.materials;

  // Channels: the input's, then NORMAL and TEXCOORD_0 when it lacks them.
  for (const AttributeChannel& c : attributes.channels)
    m.channels.push_back({c.name, c.components, kind_of(c.name), false, c.values, 0});
  if (!attributes.find("NORMAL")) {
    const std::vector<double> n = corner_normals(m.tris, welded);
    Channel c{"NORMAL", 3, Kind::kNormal, true, std::vector<float>(n.size()), 0};
    for (size_t i = 0; i < n.size(); ++i) c.values[i] = to_float(n[i]);
    m.channels.push_back(std::move(c));
  }
  if (!attributes.find("TEXCOORD_0")) {
    Channel c{"TEXCOORD_0", 2, Kind::kTexcoord, true, std::vector<float>(6 * nt), 0};
    for (size_t t = 0; t < nt; ++t) {
      const std::array<int, 2> ab = box_axes(m.tris[t].normal);
      for (int k = 0; k < 3; ++k) {
        c.values[6 * t + 2 * k] = to_float(m.tris[t].p[k][ab[0]]);
        c.values[6 * t + 2 * k + 1] = to_float(m.tris[t].p[k][ab[1]]);
      }
    }
    m.channels.push_back(std::move(c));
  }
  for (Channel& c : m.channels) {
    c.offset = m.tuple;
    m.tuple += c.components;
  }

  // Cutters: their triangles near the mesh (welded by the solids' own vertex numbers, offset per
  // cutter; the others, e.g. a plane slab's back cap, can hold no cut face), smooth corner
  // normals, and texture frames.
  Box3 reach = domain;
  for (int a = 0; a < 3; ++a) {
    reach.min[a] -= 0.01 * diagonal;
    reach.max[a] += 0.01 * diagonal;
  }
  uint32_t base = 0;
  for (size_t j = 0; j < cutters.solids.size(); ++j) {
    const SolidMesh& s = cutters.solids[j];
    for (uint32_t v : s.triangles)
      if (v >= s.vertex_count())
        return Error{Status::kInvalidArgument, "attributes: a cutter index is out of range"};
    for (size_t t = 0; t < s.triangle_count(); ++t) {
      Tri tri;
      Box3 box;
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = s.triangles[3 * t + k];
        tri.p[k] = s.vertex(v);
        tri.id[k] = base + v;
        box.extend(tri.p[k]);
      }
      if (!box.overlaps(reach)) continue;
      tri.normal = unit_or(face_normal(tri.p[0], tri.p[1], tri.p[2]), V3{0, 0, 0});
      const bool valid = norm(tri.normal) > 0 && tri.id[0] != tri.id[1] && tri.id[1] != tri.id[2] &&
                         tri.id[0] != tri.id[2];
      if (valid) {
        std::array<uint32_t, 3> ids{};
        for (int k = 0; k < 3; ++k) {
          float f[3];  // through a float array (GCC 12 SLP trap, STYLE.md)
          for (int a = 0; a < 3; ++a) f[a] = static_cast<float>(tri.p[k][a]);
          ids[k] = m.cutter_vertex_of
                       .emplace(std::array<uint32_t, 3>{bit_cast<uint32_t>(f[0]),
                                                        bit_cast<uint32_t>(f[1]),
                                                        bit_cast<uint32_t>(f[2])},
                                tri.id[k])
                       .first->second;
        }
        m.cutter_triangle_of.emplace(sorted(ids), static_cast<uint32_t>(m.cutter_tris.size()));
      }
      m.cutter_valid.push_back(valid);
      m.cutter_tris.push_back(tri);
      m.cutter_of.push_back(static_cast<uint32_t>(j));
    }
    base += static_cast<uint32_t>(s.vertex_count());
    m.frames.push_back(frame_of(recipe, cutters.elements[j]));
  }
  m.cutter_boxes.resize(m.cutter_tris.size());
  std::vector<uint8_t> in_domain(m.cutter_tris.size(), 0);  // only these can hold a cut face
  for (size_t t = 0; t < m.cutter_boxes.size(); ++t)
    if (m.cutter_valid[t]) {
      m.cutter_boxes[t] = box_of(m.cutter_tris[t], pad);
      in_domain[t] = m.cutter_boxes[t].overlaps(domain);
    }
  m.cutter_grid.build(domain, m.cutter_boxes, mean_diagonal(m.cutter_boxes, domain));
  m.cutter_normals = corner_normals(m.cutter_tris, base, in_domain);
  return FragmentAttributeTransfer(std::move(impl));
}

Result<void> FragmentAttributeTransfer::apply(FragmentMesh& fragment) const {
  const Impl& m = *impl_;
  const size_t nv = fragment.vertex_count(), nt = fragment.triangle_count();
  if (fragment.positions.size() % 3 != 0 || fragment.triangles.size() % 3 != 0)
    return Error{Status::kInvalidArgument,
                 fragment.name + ": positions or triangles are not triplets"};
  for (uint32_t v : fragment.triangles)
    if (v >= nv)
      return Error{Status::kInvalidArgument, fragment.name + ": a triangle index is out of range"};
  if (!fragment.interior.empty() && fragment.interior.size() != nt)
    return Error{Status::kInvalidArgument,
                 fragment.name + ": interior flags do not match the triangles"};
  auto vertex = [&](uint32_t v) {
    return V3{double{fragment.positions[3 * size_t{v}]},
              double{fragment.positions[3 * size_t{v} + 1]},
              double{fragment.positions[3 * size_t{v} + 2]}};
  };
  // The triangle whose three vertices (by exact position) are those of face t, else UINT32_MAX.
  using Map = std::unordered_map<std::array<uint32_t, 3>, uint32_t, BitsHash>;
  // Each fragment vertex's input and cutter vertex number, looked up once (kUnknown: not yet).
  constexpr uint32_t kUnknown = UINT32_MAX - 1, kNone = UINT32_MAX;
  std::vector<uint32_t> input_id(nv, kUnknown), cutter_id(nv, kUnknown);
  auto exact = [&](const Map& vertex_of, const Map& triangle_of, std::vector<uint32_t>& id_of,
                   size_t t) {
    std::array<uint32_t, 3> ids{};
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = fragment.triangles[3 * t + k];
      if (id_of[v] == kUnknown) {
        const float* q = &fragment.positions[3 * size_t{v}];
        auto it = vertex_of.find(
            {bit_cast<uint32_t>(q[0]), bit_cast<uint32_t>(q[1]), bit_cast<uint32_t>(q[2])});
        id_of[v] = it == vertex_of.end() ? kNone : it->second;
      }
      if (id_of[v] == kNone) return UINT32_MAX;
      ids[k] = id_of[v];
    }
    auto it = triangle_of.find(sorted(ids));
    return it == triangle_of.end() ? UINT32_MAX : it->second;
  };
  const uint32_t C = m.tuple;
  std::vector<float> tuples(3 * nt * C);
  std::vector<int32_t> materials(nt);
  for (size_t t = 0; t < nt; ++t) {
    const std::array<V3, 3> face{vertex(fragment.triangles[3 * t]),
                                 vertex(fragment.triangles[3 * t + 1]),
                                 vertex(fragment.triangles[3 * t + 2])};
    const V3 fn = unit_or(face_normal(face[0], face[1], face[2]), V3{0, 0, 0});
    const bool interior = !fragment.interior.empty() && fragment.interior[t] != 0;
    float* out = &tuples[3 * t * C];
    if (!interior) {
      uint32_t s = exact(m.vertex_of, m.triangle_of, input_id, t);  // an uncut input triangle
      if (s == UINT32_MAX) s = nearest(m.tris, m.valid, m.boxes, m.grid, face, m.eps, true);
      materials[t] = m.materials.empty() ? kNoMaterial : m.materials[s];
      const Tri& src = m.tris[s];
      for (int k = 0; k < 3; ++k) {
        const Weights w = weights_at(face[k], src, m.eps);
        float* corner = out + static_cast<size_t>(k) * C;
        V3 normal = fn;
        for (const Channel& c : m.channels) {
          std::array<double, 4> v{0, 0, 0, 0};
          for (uint32_t i = 0; i < w.n; ++i) {
            const float* in = &c.values[(3 * static_cast<size_t>(s) + w.corner[i]) * c.components];
            for (uint32_t a = 0; a < c.components; ++a) v[a] += w.w[i] * double{in[a]};
          }
          if (c.kind == Kind::kNormal) {
            V3 n = unit_or({v[0], v[1], v[2]},
                           dot(src.normal, fn) < 0 ? mul(src.normal, -1) : src.normal);
            if (c.generated && dot(n, fn) < 0) n = mul(n, -1);
            v = {n[0], n[1], n[2], 0};
            normal = n;
          } else if (c.kind == Kind::kTangent) {
            const V3 tg = unit_or({v[0], v[1], v[2]}, perpendicular(unit_or(normal, V3{0, 0, 1})));
            v = {tg[0], tg[1], tg[2], v[3] < 0 ? -1.0 : 1.0};
          }
          for (uint32_t a = 0; a < c.components; ++a) corner[c.offset + a] = to_float(v[a]);
        }
      }
      continue;
    }
    materials[t] = kInteriorMaterial;
    // The cutter triangle the face lies on (none without cutters: the face's own plane, mapped by
    // the box projection in mesh axes).
    uint32_t s =
        exact(m.cutter_vertex_of, m.cutter_triangle_of, cutter_id, t);  // a whole cutter triangle
    if (s == UINT32_MAX && !m.cutter_tris.empty())
      s = nearest(m.cutter_tris, m.cutter_valid, m.cutter_boxes, m.cutter_grid, face, m.eps, false);
    const bool found = s != UINT32_MAX;
    const V3 cutter_normal = found ? m.cutter_tris[s].normal : fn;
    const double sign = dot(fn, cutter_normal) < 0 ? -1 : 1;
    const FaceMapping map =
        map_face(found ? m.frames[m.cutter_of[s]] : CutterFrame{}, cutter_normal, face);
    for (int k = 0; k < 3; ++k) {
      V3 sum = cutter_normal;
      if (found) {
        const Weights w = weights_at(face[k], m.cutter_tris[s], m.eps);
        sum = {0, 0, 0};
        for (uint32_t i = 0; i < w.n; ++i)
          for (int a = 0; a < 3; ++a)
            sum[a] += w.w[i] * m.cutter_normals[9 * size_t{s} + 3 * w.corner[i] + a];
      }
      const V3 n = mul(unit_or(sum, cutter_normal), sign);
      // Tangent: the direction of increasing u in the surface's tangent plane; w from v's side.
      const V3 du = sub(map.du[k], mul(n, dot(map.du[k], n)));
      const V3 tg = unit_or(du, unit_or(cross(map.dv[k], n), perpendicular(n)));
      const double handed = dot(cross(n, tg), map.dv[k]) < 0 ? -1 : 1;
      float* corner = out + static_cast<size_t>(k) * C;
      for (const Channel& c : m.channels) {
        std::array<double, 4> v{0, 0, 0, 0};
        switch (c.kind) {
          case Kind::kNormal:
            v = {n[0], n[1], n[2], 0};
            break;
          case Kind::kTangent:
            v = {tg[0], tg[1], tg[2], handed};
            break;
          case Kind::kTexcoord:
            v = {map.uv[k][0], map.uv[k][1], 0, 0};
            break;
          case Kind::kColor:
            v = {1, 1, 1, 1};
            break;
          case Kind::kOther:
            break;
        }
        for (uint32_t a = 0; a < c.components; ++a) corner[c.offset + a] = to_float(v[a]);
      }
    }
  }

  // Split vertices per distinct tuple: corners grouped by vertex (counting sort, corner order).
  std::vector<uint32_t> start(nv + 1, 0), corners(3 * nt);
  for (uint32_t v : fragment.triangles) ++start[v + 1];
  for (size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < 3 * nt; ++i)
      corners[fill[fragment.triangles[i]]++] = static_cast<uint32_t>(i);
  }
  auto same = [&](uint32_t a, uint32_t b) {
    const float* x = &tuples[size_t{a} * C];
    const float* y = &tuples[size_t{b} * C];
    for (uint32_t i = 0; i < C; ++i)
      if (bit_cast<uint32_t>(x[i]) != bit_cast<uint32_t>(y[i])) return false;
    return true;
  };
  std::vector<uint32_t> new_of_corner(3 * nt);
  std::vector<uint32_t> representative;  // a corner per new vertex
  std::vector<uint32_t> old_of_new;
  for (size_t v = 0; v < nv; ++v) {
    const size_t first_new = representative.size();
    for (uint32_t i = start[v]; i < start[v + 1]; ++i) {
      const uint32_t corner = corners[i];
      uint32_t found = UINT32_MAX;
      for (size_t n = first_new; n < representative.size() && found == UINT32_MAX; ++n)
        if (same(representative[n], corner)) found = static_cast<uint32_t>(n);
      if (found == UINT32_MAX) {
        found = static_cast<uint32_t>(representative.size());
        representative.push_back(corner);
        old_of_new.push_back(static_cast<uint32_t>(v));
      }
      new_of_corner[corner] = found;
    }
  }
  const size_t count = representative.size();
  std::vector<float> positions(3 * count);
  for (size_t n = 0; n < count; ++n)
    for (int a = 0; a < 3; ++a)
      positions[3 * n + a] = fragment.positions[3 * size_t{old_of_new[n]} + a];
  std::vector<AttributeChannel> channels(m.channels.size());
  for (size_t c = 0; c < m.channels.size(); ++c) {
    const Channel& in = m.channels[c];
    channels[c].name = in.name;
    channels[c].components = in.components;
    channels[c].values.resize(count * in.components);
    for (size_t n = 0; n < count; ++n)
      for (uint32_t a = 0; a < in.components; ++a)
        channels[c].values[n * in.components + a] =
            tuples[size_t{representative[n]} * C + in.offset + a];
  }
  fragment.positions = std::move(positions);
  for (size_t i = 0; i < 3 * nt; ++i) fragment.triangles[i] = new_of_corner[i];
  fragment.attributes = std::move(channels);
  fragment.materials = std::move(materials);
  return {};
}

Result<void> FragmentAttributeTransfer::apply(std::span<FragmentMesh> fragments,
                                              const FragmentAttributeOptions& options) const {
  std::vector<std::optional<Error>> errors(fragments.size());
  size_t triangles = 0;
  for (const FragmentMesh& f : fragments) triangles += f.triangle_count();
  auto one = [&](size_t i) {
    if (Result<void> r = apply(fragments[i]); !r) errors[i] = r.error();
  };
  auto all = [&] {
    if (options.threads != 1 && fragments.size() > 1 && triangles >= options.parallel_min_triangles)
      tbb::parallel_for(size_t{0}, fragments.size(), one);
    else
      for (size_t i = 0; i < fragments.size(); ++i) one(i);
  };
  if (options.threads > 1) {
    tbb::task_arena arena(static_cast<int>(options.threads));
    arena.execute(all);
  } else {
    all();
  }
  for (auto& e : errors)
    if (e) return *e;
  return {};
}

}  // namespace meshbits
