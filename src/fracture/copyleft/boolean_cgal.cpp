// cgal_boolean_engine() (include/meshbits/fracture/boolean_cgal.hpp) and the benchmark baseline
// (raw_corefine.hpp) on CGAL Polygon_mesh_processing corefinement. This is the only meshbits file
// that includes CGAL (GPL-3.0-or-later); target meshbits_boolean_cgal.
#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <span>
#include <string>
#include <unordered_set>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/Polygon_mesh_processing/clip.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include "meshbits/fracture/boolean_cgal.hpp"
#include "../cell_table.hpp"
#include "../proper_pairs.hpp"
#include "raw_corefine.hpp"
#include "split_self_intersections.hpp"

namespace meshbits {
namespace {

// Epick: exact predicates (the combinatorics of the corefinement are exact), constructions in
// double (new intersection points are rounded once, to double). Measured against Epeck in
// bench/fracture_bench.cpp notes: see docs/fragments.md.
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using FaceIndex = SurfaceMesh::Face_index;
using VertexIndex = SurfaceMesh::Vertex_index;
using FlagMap = SurfaceMesh::Property_map<FaceIndex, uint8_t>;
namespace PMP = CGAL::Polygon_mesh_processing;

// Builds a CGAL mesh; false when a face cannot be added (non-manifold configuration).
bool to_surface_mesh(const SolidMesh& s, SurfaceMesh& out) {
  out.reserve(static_cast<SurfaceMesh::size_type>(s.vertex_count()),
              static_cast<SurfaceMesh::size_type>(s.triangles.size() / 2),
              static_cast<SurfaceMesh::size_type>(s.triangle_count()));
  for (size_t v = 0; v < s.vertex_count(); ++v)
    out.add_vertex(Point(s.positions[3 * v], s.positions[3 * v + 1], s.positions[3 * v + 2]));
  for (size_t t = 0; t < s.triangle_count(); ++t) {
    const auto f = out.add_face(VertexIndex(s.triangles[3 * t]), VertexIndex(s.triangles[3 * t + 1]),
                                VertexIndex(s.triangles[3 * t + 2]));
    if (f == SurfaceMesh::null_face()) return false;
  }
  return true;
}

SolidMesh from_surface_mesh(SurfaceMesh& sm, FlagMap flags) {
  if (sm.has_garbage()) sm.collect_garbage();
  SolidMesh s;
  s.positions.reserve(3 * sm.number_of_vertices());
  for (VertexIndex v : sm.vertices()) {
    const Point& p = sm.point(v);
    s.positions.insert(s.positions.end(), {p.x(), p.y(), p.z()});
  }
  s.triangles.reserve(3 * sm.number_of_faces());
  s.interior.reserve(sm.number_of_faces());
  for (FaceIndex f : sm.faces()) {
    for (VertexIndex v : sm.vertices_around_face(sm.halfedge(f))) s.triangles.push_back(static_cast<uint32_t>(v.idx()));
    s.interior.push_back(flags[f]);
  }
  canonicalize(s);  // CGAL's output order depends on heap addresses; the geometry does not
  return s;
}

// Carries the interior flag through the corefinement: subfaces inherit their face's flag, output
// faces copy the flag of the face they were copied from.
struct FlagState {
  const SurfaceMesh* mesh = nullptr;
  FlagMap mesh_flags, cutter_flags, inside_flags, outside_flags;
  const SurfaceMesh* inside = nullptr;
  uint8_t current = 0;
  FlagMap& of(const SurfaceMesh& tm) { return &tm == mesh ? mesh_flags : cutter_flags; }
};

struct FlagVisitor : PMP::Corefinement::Default_visitor<SurfaceMesh> {
  FlagState* state;
  explicit FlagVisitor(FlagState* s) : state(s) {}
  void before_subface_creations(FaceIndex f_old, SurfaceMesh& tm) { state->current = state->of(tm)[f_old]; }
  void after_subface_created(FaceIndex f_new, SurfaceMesh& tm) { state->of(tm)[f_new] = state->current; }
  void after_face_copy(FaceIndex f_old, const SurfaceMesh& tm_src, FaceIndex f_new, SurfaceMesh& tm_tgt) {
    FlagMap& target = &tm_tgt == state->inside ? state->inside_flags : state->outside_flags;
    target[f_new] = state->of(tm_src)[f_old];
  }
};

Error invalid(std::string_view what, const std::string& problem, const char* todo) {
  return Error{Status::kInvalidMesh, std::string(what) + ": " + problem + " (" + todo + ")"};
}

Result<SplitResult> cgal_split(const SolidMesh& mesh, const SolidMesh& cutter) {
  try {
    SurfaceMesh tm, tc, inside, outside;
    if (!to_surface_mesh(mesh, tm))
      return invalid("mesh", "has a non-manifold edge", "run check_closed() first");
    if (!to_surface_mesh(cutter, tc))
      return invalid("cutter", "has a non-manifold edge", "run check_closed() first");
    FlagState state;
    state.mesh = &tm;
    state.inside = &inside;
    state.mesh_flags = tm.add_property_map<FaceIndex, uint8_t>("f:interior", 0).first;
    state.cutter_flags = tc.add_property_map<FaceIndex, uint8_t>("f:interior", 1).first;
    state.inside_flags = inside.add_property_map<FaceIndex, uint8_t>("f:interior", 0).first;
    state.outside_flags = outside.add_property_map<FaceIndex, uint8_t>("f:interior", 0).first;
    if (!mesh.interior.empty())
      for (FaceIndex f : tm.faces()) state.mesh_flags[f] = mesh.interior[f.idx()];

    std::array<boost::optional<SurfaceMesh*>, 4> output;
    output[PMP::Corefinement::INTERSECTION] = &inside;
    output[PMP::Corefinement::TM1_MINUS_TM2] = &outside;
    const std::array<bool, 4> ok = PMP::corefine_and_compute_boolean_operations(
        tm, tc, output, PMP::parameters::visitor(FlagVisitor(&state)), PMP::parameters::default_values());
    if (!ok[PMP::Corefinement::INTERSECTION] || !ok[PMP::Corefinement::TM1_MINUS_TM2])
      return Error{Status::kUnsupported,
                   "split: the cut would produce a non-manifold piece (the cutter touches the mesh along an edge or "
                   "at a vertex); move the cutter slightly"};
    SplitResult r;
    r.inside = from_surface_mesh(inside, state.inside_flags);
    r.outside = from_surface_mesh(outside, state.outside_flags);
    return r;
  } catch (const std::exception& e) {
    return Error{Status::kUnsupported, std::string("split: the boolean engine failed: ") + e.what()};
  }
}

// Surface mode: PMP::split() cuts the surface along the cutter and separates it there (the
// cutter is not modified, so the surface may intersect itself elsewhere); each connected
// component then lies on one side of the cutter, found with the centroid of one of its faces that
// is not on the cutter's surface (Side_of_triangle_mesh, exact predicates).
Result<SplitResult> cgal_split_surface(const SolidMesh& surface, const SolidMesh& cutter) {
  try {
    SurfaceMesh tm, tc;
    if (!to_surface_mesh(surface, tm))
      return invalid("surface", "has a non-manifold edge or vertex", "repair the mesh");
    if (!to_surface_mesh(cutter, tc))
      return invalid("cutter", "has a non-manifold edge", "run check_closed() first");
    PMP::split(tm, tc, PMP::parameters::default_values(), PMP::parameters::do_not_modify(true));
    if (tm.has_garbage()) tm.collect_garbage();
    auto component = tm.add_property_map<FaceIndex, std::size_t>("f:component", 0).first;
    const std::size_t count = PMP::connected_components(tm, component);
    std::vector<int8_t> side(count, 0);  // 1 inside, -1 outside, 0 not yet known
    const CGAL::Side_of_triangle_mesh<SurfaceMesh, Kernel> where(tc);
    for (FaceIndex f : tm.faces()) {
      int8_t& s = side[component[f]];
      if (s != 0) continue;
      double c[3] = {0, 0, 0};
      for (VertexIndex v : tm.vertices_around_face(tm.halfedge(f))) {
        const Point& p = tm.point(v);
        c[0] += p.x() / 3, c[1] += p.y() / 3, c[2] += p.z() / 3;
      }
      const CGAL::Bounded_side b = where(Point(c[0], c[1], c[2]));
      if (b != CGAL::ON_BOUNDARY) s = b == CGAL::ON_BOUNDED_SIDE ? 1 : -1;
    }
    SplitResult r;
    for (int pass = 0; pass < 2; ++pass) {
      SolidMesh& out = pass == 0 ? r.inside : r.outside;
      const int8_t want = pass == 0 ? 1 : -1;
      std::vector<uint32_t> remap(tm.number_of_vertices(), UINT32_MAX);
      for (FaceIndex f : tm.faces()) {
        const int8_t s = side[component[f]] == 0 ? int8_t{1} : side[component[f]];  // on: inside
        if (s != want) continue;
        for (VertexIndex v : tm.vertices_around_face(tm.halfedge(f))) {
          if (remap[v.idx()] == UINT32_MAX) {
            remap[v.idx()] = static_cast<uint32_t>(out.vertex_count());
            const Point& p = tm.point(v);
            out.positions.insert(out.positions.end(), {p.x(), p.y(), p.z()});
          }
          out.triangles.push_back(remap[v.idx()]);
        }
        out.interior.push_back(0);
      }
      canonicalize(out);
    }
    return r;
  } catch (const std::exception& e) {
    return Error{Status::kUnsupported,
                 std::string("split_surface: the boolean engine failed: ") + e.what()};
  }
}

using FacePairs = std::vector<std::pair<uint32_t, uint32_t>>;

// The intersecting pairs among the triangles t of `solid` with tested[t] != 0, tested as a mesh of
// their own; appended to `pairs` as (smaller, larger) triangle indices (not sorted). With `group`
// (one per triangle of `solid`), pairs of one nonzero group are not needed. The conservative
// proof (proper_pairs.hpp) first: when it proves every needed pair proper there is none to find;
// otherwise CGAL's exact test. False when Surface_mesh cannot hold that subset of a manifold mesh
// (two fans meeting at a vertex, added in an unlucky order): the caller then tests the whole mesh.
bool subset_self_intersections(const SolidMesh& solid, const std::vector<uint8_t>& tested,
                               FacePairs& pairs, std::span<const uint32_t> group = {}) {
  SolidMesh sub;  // the tested faces, vertices in order of first use
  std::vector<uint32_t> face_of, sub_group, vertex_of(solid.vertex_count(), UINT32_MAX);
  for (uint32_t t = 0; t < solid.triangle_count(); ++t) {
    if (!tested[t]) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = solid.triangles[3 * size_t{t} + k];
      if (vertex_of[v] == UINT32_MAX) {
        vertex_of[v] = static_cast<uint32_t>(sub.vertex_count());
        sub.positions.insert(sub.positions.end(), &solid.positions[3 * size_t{v}],
                             &solid.positions[3 * size_t{v}] + 3);
      }
      sub.triangles.push_back(vertex_of[v]);
    }
    face_of.push_back(t);
    if (!group.empty()) sub_group.push_back(group[t]);
  }
  if (group.empty() ? fracture_detail::proved_proper(sub)
                    : fracture_detail::proved_proper_grouped(sub, sub_group))
    return true;
  SurfaceMesh sm;
  if (!to_surface_mesh(sub, sm)) return false;
  std::vector<std::pair<FaceIndex, FaceIndex>> found;
  PMP::self_intersections<CGAL::Sequential_tag>(sm, std::back_inserter(found));
  for (const auto& [fa, fb] : found) {
    const uint32_t a = face_of[fa.idx()], b = face_of[fb.idx()];
    pairs.emplace_back(std::min(a, b), std::max(a, b));
  }
  return true;
}

Result<std::vector<std::pair<uint32_t, uint32_t>>> cgal_self_intersections(
    const SolidMesh& solid, const PositionSet* fixed) {
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  try {
    bool whole = fixed == nullptr;
    if (!whole) {
      // Suspects: faces with a vertex that is not fixed. Tested: suspects and every face whose box
      // touches a suspect's (any pair involving a suspect is among them), as a mesh of their own.
      using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, uint32_t>;
      const size_t nt = solid.triangle_count();
      std::vector<uint8_t> is_new(solid.vertex_count());
      for (size_t v = 0; v < solid.vertex_count(); ++v) is_new[v] = !fixed->contains(solid.vertex(v));
      std::vector<CGAL::Bbox_3> boxes(nt);
      std::vector<Box> suspects;
      CGAL::Bbox_3 around;
      for (uint32_t t = 0; t < nt; ++t) {
        bool suspect = false;
        for (int k = 0; k < 3; ++k) {
          const uint32_t v = solid.triangles[3 * size_t{t} + k];
          const double* q = &solid.positions[3 * size_t{v}];
          boxes[t] += CGAL::Bbox_3(q[0], q[1], q[2], q[0], q[1], q[2]);
          suspect |= is_new[v] != 0;
        }
        if (suspect) {
          suspects.emplace_back(boxes[t], t);
          around += boxes[t];
        }
      }
      if (suspects.empty()) return pairs;
      // Faces near a suspect, found with a hash grid of the suspects' boxes (cell = twice their
      // mean size): a face is tested when its box shares a cell with a suspect's box. A superset
      // of the box overlaps (the exact test below sorts them out), found in O(n); CGAL's
      // box_intersection_d took ~40 ms for 10k suspects on a 68k-face piece.
      double size = 0;
      for (const Box& b : suspects)
        size += std::max({b.max_coord(0) - b.min_coord(0), b.max_coord(1) - b.min_coord(1), b.max_coord(2) - b.min_coord(2)});
      // At least 2^-20 of the region: cell indices stay below 2^21 for any input (points too).
      const double extent = std::max({around.xmax() - around.xmin(), around.ymax() - around.ymin(),
                                      around.zmax() - around.zmin(), 1e-300});
      const double cell = std::max(2 * size / static_cast<double>(suspects.size()), std::ldexp(extent, -20));
      std::unordered_set<uint64_t> cells;
      constexpr int64_t kMaxCells = 64;  // a face spanning more cells is simply tested
      auto cell_range = [&](const CGAL::Bbox_3& b, std::array<int64_t, 6>& r) {
        for (int a = 0; a < 3; ++a) {
          r[a] = static_cast<int64_t>(std::floor((b.min(a) - around.min(a)) / cell));
          r[3 + a] = static_cast<int64_t>(std::floor((b.max(a) - around.min(a)) / cell));
        }
        int64_t n = 1;  // number of cells, saturated above kMaxCells (no overflow)
        for (int a = 0; a < 3; ++a) n = std::min<int64_t>(n * (r[3 + a] - r[a] + 1), kMaxCells + 1);
        return n;
      };
      auto key = [](int64_t x, int64_t y, int64_t z) {
        return static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull ^ static_cast<uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^
               static_cast<uint64_t>(z) * 0x165667B19E3779F9ull;
      };
      std::vector<uint8_t> tested(nt);
      std::array<int64_t, 6> r{};
      bool any_huge = false;  // a suspect too large for the grid: test everything near any suspect
      for (const Box& b : suspects) {
        tested[b.info()] = 1;
        if (cell_range(boxes[b.info()], r) > kMaxCells) {
          any_huge = true;
          continue;
        }
        for (int64_t x = r[0]; x <= r[3]; ++x)
          for (int64_t y = r[1]; y <= r[4]; ++y)
            for (int64_t z = r[2]; z <= r[5]; ++z) cells.insert(key(x, y, z));
      }
      for (uint32_t t = 0; t < nt; ++t) {
        if (tested[t] || !CGAL::do_overlap(boxes[t], around)) continue;
        if (any_huge || cell_range(boxes[t], r) > kMaxCells) {
          tested[t] = 1;
          continue;
        }
        for (int64_t x = r[0]; x <= r[3] && !tested[t]; ++x)
          for (int64_t y = r[1]; y <= r[4] && !tested[t]; ++y)
            for (int64_t z = r[2]; z <= r[5] && !tested[t]; ++z)
              if (cells.count(key(x, y, z))) tested[t] = 1;
      }
      whole = !subset_self_intersections(solid, tested, pairs);
    }
    if (whole) {
      // On the threads of the caller's arena; the pairs are sorted and deduplicated below, so
      // the result does not depend on it.
      pairs.clear();
      SurfaceMesh sm;
      if (!to_surface_mesh(solid, sm)) return invalid("mesh", "has a non-manifold edge", "repair the mesh");
      std::vector<std::pair<FaceIndex, FaceIndex>> found;
      cgal_detail::split_self_intersections(sm, found);
      pairs.reserve(found.size());
      for (const auto& [fa, fb] : found) {
        const auto a = static_cast<uint32_t>(fa.idx()), b = static_cast<uint32_t>(fb.idx());
        pairs.emplace_back(std::min(a, b), std::max(a, b));
      }
    }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  } catch (const std::exception& e) {
    return Error{Status::kInvalidMesh, std::string("self-intersection test failed: ") + e.what()};
  }
  return pairs;
}

// Cell key -> bit mask (0 when absent).
class CellMasks {
 public:
  explicit CellMasks(size_t expected) : table_(expected) {}
  void add(uint64_t key, uint64_t bits) { table_.at(key) |= bits; }
  uint64_t get(uint64_t key) const {
    const uint64_t* bits = table_.find(key);
    return bits ? *bits : 0;
  }

 private:
  fracture_detail::CellTable<uint64_t> table_;
};

// find_self_intersections_grouped(): every pair except two faces of one nonzero group. Faces are
// binned in a hash grid (cell = twice the mean face size); each cell holds the OR of one bit per
// group present (bit 63: group 0, and groups beyond the 63rd distinct one). A face is tested when
// it is group 0 or a cell under its box holds another group's bit: then every face whose box
// touches its box is tested too (the pair shares that cell), so every pair with touching boxes
// and not of one group is among the tested faces, which are tested together as a mesh of their
// own (a superset of the pairs needed; the exact test sorts them out). Faces spanning more than
// 64 cells are compared with every face directly. O(n) plus the test of the faces near the cuts.
Result<std::vector<std::pair<uint32_t, uint32_t>>> cgal_grouped_self_intersections(
    const SolidMesh& solid, std::span<const uint32_t> group) {
  const size_t nt = solid.triangle_count();
  if (group.size() != nt)
    return Error{Status::kInvalidArgument,
                 "find_self_intersections_grouped: one group per triangle is needed"};
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  // The conservative floating-point proof first (proper_pairs.hpp): what it proves, CGAL's exact
  // test would find nothing in; what it cannot, CGAL decides.
  if (std::all_of(group.begin(), group.end(), [](uint32_t g) { return g == 0; }))
    return fracture_detail::proved_proper(solid) ? pairs : cgal_self_intersections(solid, nullptr);
  for (uint32_t v : solid.triangles)
    if (v >= solid.vertex_count())
      return invalid("mesh", "has an index out of range", "repair the mesh");
  try {
    constexpr uint64_t kAny = uint64_t{1} << 63;  // group 0 (tested against everything)
    std::vector<uint64_t> bit(nt);
    std::vector<uint32_t> seen;  // the groups given bits 0..62, in order of first use
    std::vector<CGAL::Bbox_3> boxes(nt);
    CGAL::Bbox_3 around;
    double size = 0;
    for (uint32_t t = 0; t < nt; ++t) {
      const uint32_t g = group[t];
      if (g == 0) {
        bit[t] = kAny;
      } else {
        size_t k = std::find(seen.begin(), seen.end(), g) - seen.begin();
        if (k == seen.size() && seen.size() < 63) seen.push_back(g);
        bit[t] = k < 63 ? uint64_t{1} << k : kAny;
      }
      for (int k = 0; k < 3; ++k) {
        const double* q = &solid.positions[3 * size_t{solid.triangles[3 * size_t{t} + k]}];
        boxes[t] += CGAL::Bbox_3(q[0], q[1], q[2], q[0], q[1], q[2]);
      }
      around += boxes[t];
      const CGAL::Bbox_3& b = boxes[t];
      size += std::max({b.xmax() - b.xmin(), b.ymax() - b.ymin(), b.zmax() - b.zmin()});
    }
    // At least 2^-20 of the region: cell indices stay below 2^21 (they are packed in the key).
    const double extent = std::max({around.xmax() - around.xmin(), around.ymax() - around.ymin(),
                                    around.zmax() - around.zmin(), 1e-300});
    const double cell = std::max(2 * size / static_cast<double>(nt), std::ldexp(extent, -20));
    constexpr int64_t kMaxCells = 64;
    auto cell_range = [&](const CGAL::Bbox_3& b, std::array<int64_t, 6>& r) {
      for (int a = 0; a < 3; ++a) {
        r[a] = static_cast<int64_t>(std::floor((b.min(a) - around.min(a)) / cell));
        r[3 + a] = static_cast<int64_t>(std::floor((b.max(a) - around.min(a)) / cell));
      }
      int64_t n = 1;
      for (int a = 0; a < 3; ++a) n = std::min<int64_t>(n * (r[3 + a] - r[a] + 1), kMaxCells + 1);
      return n;
    };
    auto key = [](int64_t x, int64_t y, int64_t z) {
      return (static_cast<uint64_t>(x) | static_cast<uint64_t>(y) << 21 |
              static_cast<uint64_t>(z) << 42) +
             1;
    };
    CellMasks cells(nt);
    std::vector<uint32_t> huge;
    std::array<int64_t, 6> r{};
    for (uint32_t t = 0; t < nt; ++t) {
      if (cell_range(boxes[t], r) > kMaxCells) {
        huge.push_back(t);
        continue;
      }
      for (int64_t x = r[0]; x <= r[3]; ++x)
        for (int64_t y = r[1]; y <= r[4]; ++y)
          for (int64_t z = r[2]; z <= r[5]; ++z) cells.add(key(x, y, z), bit[t]);
    }
    if (huge.size() * nt > (size_t{1} << 24)) return cgal_self_intersections(solid, nullptr);
    std::vector<uint8_t> tested(nt, 0);
    size_t count = 0;
    for (uint32_t t = 0; t < nt; ++t) {
      if (bit[t] == kAny) {
        tested[t] = 1;
      } else if (cell_range(boxes[t], r) <= kMaxCells) {
        uint64_t other = 0;
        for (int64_t x = r[0]; x <= r[3] && !other; ++x)
          for (int64_t y = r[1]; y <= r[4] && !other; ++y)
            for (int64_t z = r[2]; z <= r[5] && !other; ++z)
              other |= cells.get(key(x, y, z)) & ~bit[t];
        tested[t] = other != 0;
      }
    }
    for (uint32_t h : huge) {
      tested[h] = 1;
      for (uint32_t t = 0; t < nt; ++t)
        if (!tested[t] && (bit[t] != bit[h] || bit[h] == kAny) &&
            CGAL::do_overlap(boxes[t], boxes[h]))
          tested[t] = 1;
    }
    for (uint8_t x : tested) count += x;
    if (count == 0) return pairs;
    if (count == nt)
      return fracture_detail::proved_proper_grouped(solid, group) ? pairs
                                                                   : cgal_self_intersections(solid, nullptr);
    if (!subset_self_intersections(solid, tested, pairs, group)) return cgal_self_intersections(solid, nullptr);
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  } catch (const std::exception& e) {
    return Error{Status::kInvalidMesh, std::string("self-intersection test failed: ") + e.what()};
  }
  return pairs;
}

class CgalBooleanEngine final : public BooleanEngine {
 public:
  const char* name() const noexcept override { return "cgal"; }
  Result<SplitResult> split(const SolidMesh& mesh, const SolidMesh& cutter) const override {
    return cgal_split(mesh, cutter);
  }
  Result<SplitResult> split_surface(const SolidMesh& surface,
                                    const SolidMesh& cutter) const override {
    return cgal_split_surface(surface, cutter);
  }
  Result<std::vector<std::pair<uint32_t, uint32_t>>> find_self_intersections(
      const SolidMesh& solid, const PositionSet* fixed = nullptr) const override {
    return cgal_self_intersections(solid, fixed);
  }
  Result<std::vector<std::pair<uint32_t, uint32_t>>> find_self_intersections_grouped(
      const SolidMesh& solid, std::span<const uint32_t> group) const override {
    return cgal_grouped_self_intersections(solid, group);
  }
  bool is_degenerate_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c) const override {
    return Kernel::Collinear_3()(Point(a[0], a[1], a[2]), Point(b[0], b[1], b[2]),
                                 Point(c[0], c[1], c[2]));
  }
};

}  // namespace

const BooleanEngine& cgal_boolean_engine() {
  static const CgalBooleanEngine engine;  // stateless: sharing it across threads is safe
  return engine;
}

size_t raw_corefine_for_benchmark(const SolidMesh& mesh, const SolidMesh& cutter) {
  try {
    SurfaceMesh tm, tc, inside, outside;
    if (!to_surface_mesh(mesh, tm) || !to_surface_mesh(cutter, tc)) return 0;
    std::array<boost::optional<SurfaceMesh*>, 4> output;
    output[PMP::Corefinement::INTERSECTION] = &inside;
    output[PMP::Corefinement::TM1_MINUS_TM2] = &outside;
    const std::array<bool, 4> ok = PMP::corefine_and_compute_boolean_operations(tm, tc, output);
    if (!ok[PMP::Corefinement::INTERSECTION] || !ok[PMP::Corefinement::TM1_MINUS_TM2]) return 0;
    return inside.number_of_faces() + outside.number_of_faces();
  } catch (const std::exception&) {
    return 0;
  }
}

}  // namespace meshbits
