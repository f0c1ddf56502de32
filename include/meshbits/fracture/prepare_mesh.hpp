// meshbits: the exact repairs a mesh from the wild gets before fracture, and its split into the
// parts fracture cuts (closed solids, and open surfaces in surface mode).
//
// Implemented in src/fracture/prepare_mesh.cpp (meshbits_fracture; the self-intersection and
// zero-area tests go through the BooleanEngine passed in). Standard library only in this header.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "meshbits/core/status.hpp"
#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/solid_mesh.hpp"

namespace meshbits {

// What prepare_mesh() repaired and how it classified the parts. Every repair is exact: no vertex
// moves, no triangle changes shape.
struct MeshRepairReport {
  size_t duplicate_triangles =
      0;  // removed: same three vertices as an earlier triangle (any order)
  size_t degenerate_triangles = 0;  // removed: a vertex repeated (welded positions), no area
  size_t flipped_triangles = 0;     // flipped: orientation made consistent, closed parts outward
  size_t parts = 0;                 // edge-connected components (after the removals)
  size_t solid_parts = 0;           // closed, outward, self-intersection-free: cut as solids
  size_t surface_parts = 0;         // the others: cut as open surfaces (surface mode only)
  std::string surface_reason;  // why the first surface part is not a solid (check_solid()'s words)
  // Copies of vertices where fans of a surface part meet only at the vertex (non-manifold, a
  // pinch) or along an edge used twice in one direction: each fan gets its own (same position),
  // so the surface can be cut. Solid parts never have any.
  size_t split_vertices = 0;
  bool repaired() const {
    return duplicate_triangles + degenerate_triangles + flipped_triangles != 0;
  }
};

struct MeshPart {
  SolidMesh mesh;      // the part's triangles, own vertices (numbered by first use), input order
  bool solid = false;  // passed check_solid(): sealed fragments; else an open (or bad) surface
};

struct PreparedMesh {
  std::vector<MeshPart> parts;  // in the order of their first triangle in the input
  MeshRepairReport report;
};

struct PrepareMeshOptions {
  // Accept parts that are not closed solids (open, non-manifold along an edge, not orientable,
  // self-intersecting, zero-area triangles) as surfaces. false: such a part is an error.
  bool surface = false;
};

// Repairs `mesh` (welded, e.g. solid_from_mesh()) exactly and splits it into the parts fracture
// cuts one by one:
// 1. triangles with a repeated vertex are removed (they enclose nothing), and so is every
//    triangle with the same three vertices as an earlier one, whatever its orientation (the first
//    is kept; a closed scan with duplicated faces becomes closed again);
// 2. parts: triangles joined by edges that exactly two triangles share (an edge shared by more
//    is a junction between parts, a vertex shared by two parts is copied into each), ordered by
//    their first triangle;
// 3. each part is oriented consistently (breadth-first from its first triangle, which keeps its
//    orientation), and a closed part with negative volume is turned inside out;
// 4. each closed part is check_solid()ed with `engine`: passing parts are solids, fractured on
//    their own (so separate parts may touch or overlap each other: a character's body, eyes and
//    buttons); the others are surfaces (the glTF Duck is one: a single closed shell whose
//    triangles cross in 4 places);
// 5. in each surface part, a vertex where fans of triangles meet only at that point, or along an
//    edge both use in one direction, gets a copy per fan (MeshRepairReport::split_vertices): the
//    surface is then a 2-manifold with boundary that the engine can cut (the cow of ../shared has
//    such a pinched vertex).
// A mesh that is one solid part needing no repair is returned as it is (same bytes).
// Errors: kInvalidMesh when a part is not a solid and !options.surface: for a one-part mesh the
// message is check_solid()'s ("mesh: not closed: 3 boundary edges (...)"), else it names the
// part ("part 2 of 3: ..."); either way it ends with how to cut it as a surface. The engine's
// errors. Cost: O(n log n) + one self-intersection test per closed part (together about
// check_solid() of the whole mesh). Deterministic; reentrant.
Result<PreparedMesh> prepare_mesh(const SolidMesh& mesh, const BooleanEngine& engine,
                                  const PrepareMeshOptions& options = {});

}  // namespace meshbits
