// meshbits: cutter solids. Each cutting primitive of a fracture recipe becomes a closed,
// outward-oriented SolidMesh; fracture() splits a mesh into the part inside each cutter and the
// part outside it.
//
// Displacements and fields are std::function: they are called once per cutter vertex or grid
// sample (never per mesh element), so recipes plug in their noise graphs. Every builder checks
// its parameters and the resulting solid's basic shape (finite, positive volume), and guarantees
// no self-intersection (by construction; a non-convex plane quad with the engine it is given), so
// check_closed() (boolean.hpp) is the whole precondition check fracture() needs for them.
// The parameter structs follow the conventions of recipe.hpp (PlaneCutter, CylinderCutter,
// VolumeCutter there are the recipe's quantized records; these are the geometry builder's inputs,
// in double, angles in radians). Implemented in src/fracture/cutter_mesh.cpp (standard library
// only).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>

#include "meshbits/core/status.hpp"
#include "meshbits/fracture/solid_mesh.hpp"

namespace meshbits {

class BooleanEngine;  // boolean.hpp

// A cutter cropped to a box (fracture() asks one per split, with the box of the piece it cuts):
// given a box B, a closed, outward-oriented, self-intersection-free solid whose triangles that
// meet B are exactly (bit for bit, same winding) the full cutter's triangles that meet B, and
// whose other triangles lie outside B; so cutting any piece inside B by it gives the same cut
// as the full cutter, and neighbouring pieces cropped differently still share their cut faces.
// Returns std::nullopt when no crop is smaller than the full cutter (use it), an empty solid when
// the cutter's surface cannot meet B (the piece is not cut). Deterministic for a given B; safe
// to call from several threads at once. Built alongside the full cutter by the builders below
// (out parameter `crop`), no check needed: the guarantees hold by construction.
using CutterCrop = std::function<std::optional<SolidMesh>(const Box3& box)>;

// A plane cut: a (possibly displaced) quadrilateral sheet, closed into a slab behind it.
struct PlaneCutterParams {
  // Corners c0..c3 of any quadrilateral, in order around it. The sheet is the bilinear patch
  // c(u,v) with u, v in [-1,1]: c(-1,-1) = c0, c(1,-1) = c1, c(1,1) = c2, c(-1,1) = c3.
  // Its front normal n = normalize((c2 - c0) x (c3 - c1)) (counter-clockwise corners face you).
  std::array<Vec3d, 4> corners{};
  // Grid cells per side of the sheet, >= 1 (2 * quality^2 sheet triangles). Keep cells no larger
  // than a few mesh triangles: a coarse cutter triangle that spans many mesh faces slows CGAL
  // down (measured: 7x on a 172,800-triangle sphere).
  uint32_t quality = 32;
  // Optional: distance along n (mesh units) as a function of (u, v) in [-1,1]^2. Called once per
  // sheet vertex, in row order (v outer, u inner).
  std::function<double(double u, double v)> displacement;
  // Most triangles the slab may have, 0 = no limit. Checked before the sheet (2 * quality^2) and
  // again before the walls are built (their rows are known only once the sheet is displaced).
  uint64_t max_triangles = 0;
  // Only for a quadrilateral that is not convex seen along n: the engine whose self-intersection
  // test checks the slab (it may fold). nullptr: such a quadrilateral is refused.
  const BooleanEngine* engine = nullptr;
  // Round the slab's vertices to float32 (convex quadrilaterals), when a conservative check proves
  // the rounded slab still free of zero-area triangles and self-intersections (otherwise it stays
  // double). A float32 cutter is left unchanged by the fragments' rounding, so fracture()'s
  // finishing test skips its faces (SourceTriangles, boolean.hpp). false: double, as computed.
  bool round_to_float = true;
};

// Slab solid of a plane cut: the displaced sheet (faces +n), skirt walls straight down -n from
// the sheet's border, and a flat back cap behind `mesh_bounds` (at least 1% of the box diagonal
// beyond its farthest corner and behind the deepest displaced vertex). "Inside" the cutter is
// the side behind the sheet (-n). The sheet should cover the mesh's silhouette: where it does not,
// the skirt walls cut too. Triangulation: each grid cell is split along its (u,v)->(u+1,v+1)
// diagonal, rows in order of v then u (fixed: the same parameters give the same bytes).
// Walls get as many rows as make square-ish cells (at most 4 * quality) when a wall strip's box
// touches the mesh box, else one row; the back cap is a fan from its centre (a full grid for a
// non-convex quad). Both lie outside the mesh when the sheet covers it, so they cost the boolean
// nothing. Guarantee: no self-intersection. A convex quad (seen along n) makes the slab a height
// field over a convex domain, intersection-free by construction; a non-convex one is checked
// with check_solid(slab, *plane.engine) here (kInvalidArgument if it folds, or if plane.engine is
// nullptr).
// Errors (kInvalidArgument): quality 0 or > 4096, non-finite or degenerate corners (zero normal),
// empty mesh_bounds, non-finite displacement, more triangles than max_triangles (the message says
// "more than the allowed N triangles"). Cost O(quality^2) vertices and calls (plus the walls:
// 8 * quality * rows triangles).
// With `crop`, *crop receives the slab's CutterCrop (convex quadrilaterals; empty function for a
// non-convex one): the sub-slab over the grid cells whose footprint (along n) meets the box's,
// widened by one cell, with the same back cap plane and wall rows (where the sub-grid reaches the
// sheet's border its walls are the full slab's). It keeps a copy of the sheet's vertices.
// O(quality^2) per crop for the footprint test plus the sub-slab's size.
// Vertices: computed in double, then rounded to float32 when plane.round_to_float and the
// rounded slab passes the builder's conservative intersection check (O(n) with a hash grid,
// ~0.5-1 us per triangle); crops are built the same way and rounded likewise (a crop that fails
// the check gives std::nullopt: the full slab is used), so they stay bit-identical to it.
Result<SolidMesh> make_plane_cutter(const PlaneCutterParams& plane, const Box3& mesh_bounds,
                                    CutterCrop* crop = nullptr);

// A cylinder (or truncated cone, or cone) cut: capped and subdivided along its axis.
struct CylinderCutterParams {
  Vec3d center0{0, 0, -1}, center1{0, 0, 1};  // cap centres c0 (t = -1) and c1 (t = +1)
  double radius0 = 1, radius1 = 1;            // cap radii >= 0, not both 0 (0 = cone apex)
  uint32_t segments = 64;                     // vertices around (>= 3, <= 65536)
  // Optional: radial push (mesh units) as a function of (angle in [0, 2 pi), t in [-1, 1] from
  // c0 to c1), like a label wrapped around. Called once per side vertex (not at a cone apex).
  // The caps' rims follow the displaced side; cap interiors are scaled copies of their rim.
  std::function<double(double angle, double t)> displacement;
  // Round the vertices to float32 when proved safe, as PlaneCutterParams::round_to_float.
  bool round_to_float = true;
};

// Closed cylinder solid. Frame as recipe.hpp's cylinder_frame(): axis a = normalize(c1 - c0),
// angle 0 along u = normalize(a x e) with e the world axis least aligned with a (ties: x, y, z),
// angle 90 degrees along a x u. Rings along the axis and on the caps are spaced about one segment
// width apart, so triangles are near-square.
// Errors (kInvalidArgument): segments out of range, non-finite values, coincident centres,
// a radius < 0 or both 0, a displaced radius <= 0 somewhere. Cost O(segments * (rings + cap rings)).
// With `crop`, *crop receives the cylinder's CutterCrop: the rings whose axial slab meets the
// box's axial range, plus one ring each side, closed by flat caps in the end rings' planes (the
// full caps where the range reaches an end). Keeps a copy of the side's vertices. O(crop size).
// Vertices rounded to float32 as the plane slab's (CylinderCutterParams::round_to_float).
Result<SolidMesh> make_cylinder_cutter(const CylinderCutterParams& cylinder, CutterCrop* crop = nullptr);

// A volumetric cut: the region {field > threshold} of a 3D field over [-1,1]^3, placed in the mesh.
struct VolumeCutterParams {
  // Sampled on quality^3 points spanning [-1,1]^3 (x fastest), once per sample.
  std::function<double(double x, double y, double z)> field;
  uint32_t quality = 32;  // samples per axis, 2..512
  double threshold = 0;
  // Placement: p_mesh = position + scale * R * p, R = Rz(euler[2]) * Ry(euler[1]) * Rx(euler[0])
  // (radians; rotate about x first, then y, then z, all about fixed axes).
  Vec3d position{0, 0, 0};
  double scale = 1;  // > 0
  Vec3d euler{0, 0, 0};
  // Most triangles the surface may have, 0 = no limit: counted on the sampled grid
  // (marching_cubes_triangle_count()) before the surface is built.
  uint64_t max_triangles = 0;
  // Optional (empty: the whole grid): build only the part of the cutter over this box, e.g. the
  // mesh's bounding box. Samples outside volume_sample_range(*this, region) are not evaluated
  // (the field is not called there) and count as outside, so the surface is the crop of the full
  // one to `region` (CutterCrop above): the same triangles over it, closed beyond it. Cutting a
  // mesh inside `region` gives the same fragments as with the whole cutter. The emptiness check
  // then counts only the evaluated samples.
  Box3 region;
};

// The samples of the volume's grid that its crop to `box` keeps (indices per axis, inclusive):
// every sample of every grid cell whose placed image meets the box, and one more sample on
// each side. `empty` when the box lies beyond the grid's padding, `all` when it is the whole grid.
struct VolumeSampleRange {
  std::array<uint32_t, 3> first{}, last{};
  bool empty = false, all = false;
  bool contains(uint32_t i, uint32_t j, uint32_t k) const {
    return !empty && i >= first[0] && i <= last[0] && j >= first[1] && j <= last[1] &&
           k >= first[2] && k <= last[2];
  }
};
VolumeSampleRange volume_sample_range(const VolumeCutterParams& volume, const Box3& box);

// Marching-cubes solid (marching_cubes.hpp: closed, manifold, no self-intersection by
// construction; no zero-area triangle). Where the region reaches the sampling box the surface is
// closed half a cell beyond it. The field may give several disjoint pieces: one cutter.
// Errors (kInvalidArgument): quality out of range, scale <= 0, non-finite placement, no sample
// inside the region ("the cutter is empty"), more triangles than max_triangles ("more than the
// allowed N triangles"). Cost O(quality^3) calls, memory 8 * quality^3 bytes.
// With `crop`, *crop receives the volume's CutterCrop: marching cubes on the same grid with every
// sample more than one sample outside the box's grid-space range set to NaN (outside), so cells
// over the box keep their triangles exactly and the surface closes inside the widened range.
// It keeps a copy of the samples (8 * quality^3 bytes). O(quality^3) per crop.
Result<SolidMesh> make_volume_cutter(const VolumeCutterParams& volume, CutterCrop* crop = nullptr);

}  // namespace meshbits
