// meshbits: the CGAL boolean engine (target meshbits::boolean_cgal, built with MESHBITS_WITH_CGAL).
//
// Licence: the target links CGAL's Polygon Mesh Processing package, which is GPL-3.0-or-later;
// so is every program that links meshbits::boolean_cgal. The rest of meshbits does not need it:
// fracture() takes any BooleanEngine (boolean.hpp). This header needs only the standard library.
#pragma once

#include "meshbits/fracture/boolean.hpp"

namespace meshbits {

// The engine on CGAL Polygon_mesh_processing corefinement with the Epick kernel (exact
// predicates, intersection points rounded once to double). name() is "cgal".
// split(): one corefine_and_compute_boolean_operations() call giving both parts, interior flags
// carried through a visitor. Cost O((n + m) log(n + m) + k) for n, m triangles and k intersecting
// triangle pairs; a cutter triangle that spans many mesh triangles makes the retriangulation slow
// (keep them comparable).
// find_self_intersections(): CGAL's exact self_intersections(); with `fixed`, only the faces with a
// vertex outside `fixed` and the faces near them (a hash grid of their boxes) are tested: O(k log
// k + n) for k such faces instead of O(n log n). find_self_intersections_grouped(): the faces of
// group 0, the faces near a face of another group (a hash grid of one group bit mask per cell)
// and they are tested together: O(n + k log k).
// is_degenerate_triangle(): Epick's exact Collinear_3.
// Thread safety: one shared immutable object; every call is reentrant. Never throws: CGAL
// exceptions become kUnsupported or kInvalidMesh.
const BooleanEngine& cgal_boolean_engine();

}  // namespace meshbits
