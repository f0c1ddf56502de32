// meshbits (private): a conservative, fast proof that a solid's triangles meet only in the
// vertices and edges they share (no self-intersection, no zero-area triangle), with
// floating-point predicates whose rounding error is bounded. Used by the cutter builders (is a
// cutter still proper after rounding to float32?) and by check_solid() (a mesh proved here needs
// no exact test). Standard library and TBB only: no boolean engine.
#pragma once

#include <cstddef>
#include <span>

#include "meshbits/fracture/solid_mesh.hpp"

namespace meshbits::fracture_detail {

// Triangles [first, end) of a mesh.
struct TriangleRange {
  size_t first = 0, end = 0;
};

// A certificate that the `count` triangles of `m` from `first` on (a triangulated disk: a plane
// slab's sheet or back-cap fan, a cylinder's end cap) meet only in the vertices and edges they
// share: under the linear map onto the plane normal to `n`, every one of them keeps one
// orientation and the disk's border maps to a simple closed polygon, so the map is injective on
// the disk. Every test is error-bounded; false when one cannot be proved, or the triangles are no
// disk with one border loop of 3..4096 edges (then prove the pairs one by one). O(count + L^2).
bool sheet_is_height_field(const SolidMesh& m, size_t first, size_t count, const Vec3d& n);

// True when `m` (positions as they are) is proved free of zero-area triangles and of pairs of
// triangles meeting other than in their shared vertices or edge: every pair whose boxes touch
// (found with a hash grid) is proved proper, except pairs within one of the disjoint `known`
// ranges (already proved, e.g. by sheet_is_height_field()). Conservative: false when any pair,
// or any triangle, cannot be proved (two distinct vertices at one position, a sliver too thin
// for double precision, more than 2^16 grid cells under one triangle), which says nothing
// about the mesh (an exact test must decide). Pairs in parallel (TBB); O(n) for even triangle
// sizes: measured on 1 thread 0.18 us per triangle on a plane slab and a cylinder (9-14k
// triangles), 0.5 us on a marching-cubes surface (46,616 triangles, 24 ms).
bool proved_proper(const SolidMesh& m, std::span<const TriangleRange> known = {});

// The same with one group per triangle instead of ranges: pairs of one nonzero group are
// skipped (BooleanEngine::find_self_intersections_grouped()'s rule); false as well when `group`
// does not have one entry per triangle. True: the grouped test would find no pair.
bool proved_proper_grouped(const SolidMesh& m, std::span<const uint32_t> group);

}  // namespace meshbits::fracture_detail
