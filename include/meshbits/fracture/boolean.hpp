// meshbits: the boolean engine behind fracture, as a small runtime interface.
//
// BooleanEngine is what fracture() needs from a mesh-boolean library: split() a solid by a cutter
// solid into the part inside and the part outside it, the self-intersection test, and an exact
// collinearity predicate. meshbits ships one implementation, cgal_boolean_engine()
// (boolean_cgal.hpp, target meshbits::boolean_cgal: the only code that includes CGAL, GPL-3.0-or-
// later); an application plugs in its own engine by deriving from this class. Everything else in
// this header (checks and repairs) is engine-free code of meshbits_fracture that takes the engine
// explicitly. No CGAL type appears here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "meshbits/core/status.hpp"
#include "meshbits/fracture/solid_mesh.hpp"

namespace meshbits {

struct SplitResult {
  SolidMesh inside;   // mesh ∩ cutter   (empty when they do not overlap)
  SolidMesh outside;  // mesh \ cutter   (empty when the cutter swallows the mesh)
};

// The contract every engine implements (cgal_boolean_engine() does, tests/testing/ has a limited
// one for builds without CGAL). Implementations never throw across these calls and must be
// reentrant: fracture() calls one engine from several threads on different data.
class BooleanEngine {
 public:
  virtual ~BooleanEngine() = default;

  // Short engine name for messages and reports, e.g. "cgal".
  virtual const char* name() const noexcept = 0;

  // Splits the volume bounded by `mesh` along the surface of `cutter`.
  // Preconditions (check_solid() checks them, fracture() does): both closed, consistently
  // outward-oriented, free of self-intersections and of zero-area triangles.
  // Output: each part is closed and outward-oriented, vertices and triangles in canonicalize()
  // order. Faces that came from the cutter's surface get interior = 1; faces from the mesh keep
  // the mesh's flag (0 when mesh.interior is empty). Every vertex of `mesh` keeps its exact double
  // coordinates (it appears in one part, or in both when it lies on the cutter); new vertices are
  // intersection points rounded to double. Deterministic: the same inputs give the same bytes, on
  // any thread.
  // Errors: kInvalidMesh when a mesh cannot be represented (non-manifold edges), kUnsupported when
  // an output would be non-manifold (e.g. cutter and mesh touching along an edge), when the
  // engine cannot handle the configuration or fails.
  virtual Result<SplitResult> split(const SolidMesh& mesh, const SolidMesh& cutter) const = 0;

  // Surface mode (fracture_surface() in fragments.hpp): cuts the surface `surface` (a manifold,
  // consistently oriented triangle mesh, open or closed, no zero-area triangle; it may intersect
  // itself away from the cutter) along the surface of the closed `cutter`, WITHOUT caps: `inside`
  // holds the faces (subdivided along the cut) inside the cutter, `outside` the others; both are
  // open surfaces with the input's orientation, interior flags 0 (no face is created), vertices of `surface` exact, new vertices rounded to double, canonicalize() order,
  // deterministic. Errors: kInvalidMesh for a non-manifold surface; kUnsupported when the engine
  // fails or cannot cut open surfaces (the default: engines written before surface mode).
  virtual Result<SplitResult> split_surface(const SolidMesh& surface, const SolidMesh& cutter) const {
    (void)surface;
    (void)cutter;
    return Error{Status::kUnsupported, std::string("the boolean engine '")
                                           .append(name())
                                           .append("' cannot cut open surfaces (surface mode)")};
  }

  // Pairs of triangles (indices, first < second, sorted, no duplicates) that intersect other than
  // in a shared vertex or a shared edge (exact test). With `fixed`, an engine may test only the
  // pairs that involve a triangle with a vertex outside `fixed` (for a piece cut from a
  // self-intersection-free mesh by a self-intersection-free cutter, only those can intersect);
  // testing every pair is also correct. Errors: kInvalidMesh for a solid the engine cannot
  // represent (non-manifold).
  //
  // Beware: the `fixed` criterion misses a face that a repair made from three fixed vertices (an
  // edge collapse into a fixed vertex, a flip) and that is not a face of the input; fracture() uses
  // find_self_intersections_grouped() with SourceTriangles instead.
  virtual Result<std::vector<std::pair<uint32_t, uint32_t>>> find_self_intersections(
      const SolidMesh& solid, const PositionSet* fixed = nullptr) const = 0;

  // The pairs of find_self_intersections(solid), except that an engine may skip the pairs of two
  // triangles with the same nonzero group (the caller knows them not to intersect: e.g. both are
  // exactly triangles of one intersection-free source solid, SourceTriangles::groups()). `group`
  // has one entry per triangle; 0: tested against every triangle. Every pair that involves a
  // group-0 triangle, or two different groups, is tested. The default tests every pair (correct
  // for any engine). Errors: as find_self_intersections(); kInvalidArgument when group.size() is
  // not the triangle count.
  virtual Result<std::vector<std::pair<uint32_t, uint32_t>>> find_self_intersections_grouped(
      const SolidMesh& solid, std::span<const uint32_t> group) const {
    if (group.size() != solid.triangle_count())
      return Error{Status::kInvalidArgument,
                   "find_self_intersections_grouped: one group per triangle is needed"};
    return find_self_intersections(solid);
  }

  // Exact: are the three points collinear (zero area, including coincident points)?
  virtual bool is_degenerate_triangle(const Vec3d& a, const Vec3d& b, const Vec3d& c) const = 0;
};

// Checks what split() needs, explicitly (engines' own checks may vanish under NDEBUG): everything
// check_closed() checks, no zero-area triangle (engine.is_degenerate_triangle()), no
// self-intersection (engine.find_self_intersections()). `what` names the solid in the message,
// e.g. "cutter 3". Errors: kInvalidMesh with the first problem found and what to do (or the
// engine's error). The last two are first tried by a conservative floating-point proof
// (error-bounded predicates over the pairs whose boxes touch, in parallel; measured 0.2-0.5 us
// per triangle); only a mesh it cannot prove goes to the engine's exact tests. Cost O(n log n) +
// that proof, or the engine's self-intersection test, which then dominates.
Result<void> check_solid(const SolidMesh& solid, const BooleanEngine& engine,
                         std::string_view what = "mesh");

// The engine-free part of check_solid() (O(n log n) sort of the edges): finite coordinates,
// indices in range, no repeated vertex in a triangle, every edge shared by exactly two triangles
// that use it in opposite directions (closed, consistently oriented), manifold vertices, positive
// volume (outward orientation). For meshes that are intersection-free by construction (the
// cutter builders of cutter.hpp).
Result<void> check_closed(const SolidMesh& solid, std::string_view what = "mesh");

// The triangles of the solids a fracture starts from (the input mesh and its cutters), looked up
// by their three exact vertex positions (bit for bit, in any order and orientation), with the
// number of the solid each came from. Used to tell which faces of a cut piece are still exactly a
// triangle of an intersection-free source (no cut refined them, no repair changed them) and
// which must be tested for self-intersections (see groups()).
// The solids are referenced, not copied: they must outlive this object. Building costs
// O(total triangles) (a sort-free open-addressing table, 16 bytes per triangle); find() is O(1)
// expected. Immutable after construction: safe to share across threads.
class SourceTriangles {
 public:
  SourceTriangles() = default;
  // Source s is sources[s] (nullptr entries are skipped).
  explicit SourceTriangles(std::vector<const SolidMesh*> sources);
  static constexpr uint32_t kNone = UINT32_MAX;
  // The lowest-numbered source with a triangle whose positions are exactly {a, b, c}, or kNone.
  uint32_t find(const Vec3d& a, const Vec3d& b, const Vec3d& c) const;
  // Per triangle of `solid`: 1 + its source (find()) when it is exactly a source triangle, no
  // other triangle of `solid` has the same three positions, and none of its vertices shares its
  // position with another vertex of `solid`; 0 otherwise (a face a cut or a repair made, or a
  // degenerate configuration). Two triangles of the same nonzero group are (as point sets) two
  // distinct triangles of one source solid meeting, in `solid`, exactly where they meet in the
  // source; so they do not intersect when that source is free of self-intersections.
  // O(n log n) for n triangles.
  std::vector<uint32_t> groups(const SolidMesh& solid) const;

 private:
  struct Entry {
    uint64_t hash = 0;  // 0: empty slot
    uint32_t source = 0, triangle = 0;
  };
  std::vector<const SolidMesh*> sources_;
  std::vector<Entry> table_;  // power-of-two size, linear probing
};

// How the repairs below may change a cut solid.
struct RepairOptions {
  // Snap length, in mesh units: an edge shorter than this is collapsed (one end merged into the
  // other, which keeps its exact position) unless both ends are fixed. A cut creates such edges
  // where it passes within rounding distance of a mesh vertex, edge or earlier cut; rounding can
  // then fold the sliver through a neighbour. 0: only zero-length edges are collapsed.
  // fracture() uses 2^-22 x the mesh's bounding-box diagonal (2.4e-7 of it, a few float32 ulps).
  double snap_length = 0;
  // Positions that are never moved (the input mesh's vertices); nullptr: none is fixed.
  const PositionSet* fixed = nullptr;
  // repair_self_intersections(): the longest edge it may collapse (0: 64 x snap_length).
  double max_repair_length = 0;
  // repair_self_intersections(): the triangles of the intersection-free solids the piece was cut
  // from (the input mesh and the cutters, as they were split). With it, each round tests only the
  // pairs that are not two faces of one source (find_self_intersections_grouped() with
  // sources->groups()); nullptr: every pair is tested.
  const SourceTriangles* sources = nullptr;
};

// The repairs use engine.is_degenerate_triangle() (exact) for every zero-area test and, for
// repair_self_intersections(), engine.find_self_intersections().
//
// Rounds every coordinate of `solid` to float32 (what a glTF or OBJ file stores), then removes
// what the rounding breaks, never moving a vertex to a new position: edges shorter than
// options.snap_length (including those whose ends now coincide) are collapsed when the link
// condition allows and no neighbouring triangle flips or degenerates; a zero-area triangle whose
// middle vertex lies on its long edge is flipped with its neighbour across that edge (the two new
// triangles cover exactly the neighbour's old area), and so is a "cap" whose apex lies within
// options.snap_length of its long edge (the neighbour's surface then bends by at most that). The
// result is closed and consistently oriented; its volume differs from the input's by at most
// ~snap_length x the collapsed edges' neighbourhood area; fixed positions (and so the input
// mesh's vertices) stay bit-exact.
// Errors: kUnsupported when a zero-area triangle cannot be removed this way. It does NOT test
// self-intersections: repair_self_intersections() does. O(n) per pass, few passes.
Result<SolidMesh> round_solid_to_float(const SolidMesh& solid, const BooleanEngine& engine,
                                       std::string_view what = "fragment",
                                       const RepairOptions& options = {});

// The same repair without rounding: removes zero-area triangles (exact test) and collapses edges
// shorter than options.snap_length (caps are not flipped: between cuts that can bend a piece into
// one the next split rejects). An engine that rounds intersection points to double can yield a
// few on a piece an earlier cut produced; fracture() runs this after every split, before the next
// cut (engines require non-degenerate input). A solid with nothing to fix is returned as it is
// (same order); otherwise the result is in canonicalize() order, as is every result of
// round_solid_to_float().
Result<SolidMesh> remove_degenerate_triangles(const SolidMesh& solid, const BooleanEngine& engine,
                                              std::string_view what = "fragment",
                                              const RepairOptions& options = {});

// Removes self-intersections of a cut piece (after rounding) by collapsing, shortest first, the
// edges of the intersecting triangles that are at most options.max_repair_length long and have an
// end that is not fixed, and flipping those that are caps of at most that height, with the checks
// of round_solid_to_float(); repeats the test until none is left (at most 8 rounds). The kept end
// never moves, so fixed vertices stay bit-exact. `repaired` (optional) receives the number of
// collapsed edges.
// Errors: kUnsupported naming `what` and the number of pairs left when the collapses run out; the
// engine's errors. Cost: one engine.find_self_intersections_grouped(solid,
// options.sources->groups(solid)) per round with options.sources (only pairs that are not two
// faces of one source are tested: near the cuts), else find_self_intersections(solid,
// options.fixed).
Result<SolidMesh> repair_self_intersections(const SolidMesh& solid, const BooleanEngine& engine,
                                            std::string_view what, const RepairOptions& options,
                                            size_t* repaired = nullptr);

}  // namespace meshbits
