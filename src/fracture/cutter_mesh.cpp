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
#include <tbb/parallel_for.h>

#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/cutter.hpp"
#include "meshbits/fracture/marching_cubes.hpp"
#include "proper_pairs.hpp"
#include "vec3_ops.hpp"
#include "volume_internal.hpp"
#include "solid_check_internal.hpp"

namespace meshbits {
namespace {

using fracture_detail::proved_proper;
using fracture_detail::sheet_is_height_field;
using fracture_detail::TriangleRange;

using namespace fracture_detail::vec3;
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
// which could in principle fold a sliver or let two close parts touch: proved_proper()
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
      if (!proved_proper(m, known))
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
    if (auto ok = fracture_detail::check_solid_hinted(*solid, *plane.engine, "plane cutter",
                                                     fracture_detail::kCutterSelfIntersectionHint);
        !ok)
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
  // Float32 vertices when that is proved safe (proved_proper()), so that the fragments'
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
  const bool use_rounded = plane.round_to_float && proved_proper(rounded, known);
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
      if (!proved_proper(m, known))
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
  const bool use_rounded = cyl.round_to_float && proved_proper(rounded, known);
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
