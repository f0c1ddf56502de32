// meshbits: fracture recipes end to end — the frame a fracture record is quantized in, the record
// inside a mesh's container, and a recipe's cutters as solids for fracture().
//
// Pipeline (docs/fracture.md, "End to end"):
//   encode: recipe --quantize(frame)--> record bytes --embed_records--> mesh bits
//   decode: mesh bits --read_payload--> record --decode(frame)--> quantized recipe
//           --make_recipe_cutters--> cutter solids --fracture()--> sealed fragments
// The frame is fracture_frame(): the mesh's bounding box with every slot bit cleared under the
// container's settings, so encoder and decoder derive it bit for bit from the mesh alone.
//
// Implemented in src/fracture/fracture_recipe.cpp (meshbits_fracture, TBB); the booleans go
// through a BooleanEngine (boolean.hpp). This header needs only the standard library and the
// header-only core.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "meshbits/core/container.hpp"
#include "meshbits/core/reservoir.hpp"
#include "meshbits/core/status.hpp"
#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/fracture_record.hpp"
#include "meshbits/fracture/fragments.hpp"
#include "meshbits/fracture/recipe.hpp"
#include "meshbits/fracture/solid_mesh.hpp"

namespace meshbits {

// --- Frame ------------------------------------------------------------------------------------

// The box a fracture record's coordinates are quantized in: Reservoir::masked_bounds(settings),
// i.e. the bounding box of every finite coordinate of the mesh (referenced by a triangle or not)
// with its slot bits under `settings` cleared. Embedding any container with `settings` changes
// only slot bits, so the frame of the encoded mesh equals the frame of the original, bit for bit;
// that is why embed_records() refuses to change the settings of a mesh that carries a fracture
// record. It differs from the true bounding box by less than the settings' displacement bound.
// O(vertices), no allocation.
inline BoundingBox fracture_frame(const Reservoir& reservoir, ReservoirSettings settings) {
  const auto b = reservoir.masked_bounds(settings);
  return {b[0], b[1]};
}

// --- Record -----------------------------------------------------------------------------------

// The record (type RecordType::kFracture) that stores `recipe` quantized in `frame`. Errors are
// those of encode() (fracture_record.hpp): kInvalidArgument with the JSON path of the bad value.
Result<Record> make_fracture_record(const Recipe& recipe, const BoundingBox& frame,
                                    std::string name = "fracture");

// Decodes a fracture record against `frame` (the same one it was made with). kInvalidArgument if
// `record` is not of type kFracture; otherwise decode()'s errors (kTruncated, kTrailingData,
// kUnsupportedVersion, kMalformedRecord, including a recipe over the work limits of recipe.hpp;
// kInvalidMesh when the record's frame check does not match `frame`: the mesh was edited since the
// fracture was encoded), the message prefixed with the record's name.
Result<Recipe> read_fracture_record(const Record& record, const BoundingBox& frame);

// Counts of a decoded record for reports: "2 planes, 1 cylinder, 0 volumes, 1 noise graph".
std::string describe_recipe(const Recipe& recipe);

// --- Cutters ----------------------------------------------------------------------------------

// How recipe cutters are tessellated for the boolean engine. The *shape* of a cutter is fixed by
// the recipe: a plane's sheet is P(u,v) + n * D(u,v), where D interpolates the noise sampled on
// the (quality + 1)^2 grid linearly over each grid triangle (cells split along their (u,v) to
// (u+1,v+1) diagonal); a cylinder is a prism over `quality` segments with the noise sampled at
// every vertex; a volume is marching tetrahedra on its quality^3 grid. Tessellation only refines
// a plane's grid: each cell is split into f x f sub-cells whose vertices lie on the coarse grid's
// triangles, so the cut surface is the same (exactly for flat planes and parallelogram quads; for
// a non-parallelogram displaced quad the interpolation follows the bilinear parametrisation) and
// no sheet triangle spans many mesh faces (CGAL slows down sharply when one does).
struct CutterTessellation {
  // Target edge length of a plane sheet cell, in mesh units. 0 (default): 64 x
  // typical_edge_length(mesh) (finer sheets cost more than they save: bench_fracture
  // BM_RecipeRebuild). A coarse cell of size c becomes ceil(c / plane_cell) sub-cells.
  double plane_cell = 0;
  // Upper bound on a plane's refined cells per side (2 * n^2 sheet triangles).
  uint32_t max_plane_cells = 512;
};

// Mean edge length of the triangles of `mesh` (each triangle's three edges, summed in order in
// double): deterministic for given bytes. 0 for an empty mesh. O(triangles).
double typical_edge_length(const SolidMesh& mesh);

// The cutters of a recipe, in record order; the three vectors have one entry per cutter.
struct RecipeCutters {
  std::vector<SolidMesh> solids;      // closed, outward-oriented, no self-intersection (checked)
  std::vector<std::string> elements;  // "planes[0]", "cylinders[1]", "volumes[0]": recipe paths
  // planes: grid cells per side after refinement; cylinders: segments; volumes: samples per axis
  std::vector<uint32_t> cells;
  // Per cutter: its crop to a piece's box (CutterCrop, cutter.hpp; planes with a convex
  // quadrilateral and volumes; empty for the others), passed to fracture() as
  // FractureOptions::crops by fracture_with_recipe_cutters().
  std::vector<CutterCrop> crops;
  size_t triangle_count() const {
    size_t n = 0;
    for (const SolidMesh& s : solids) n += s.triangle_count();
    return n;
  }
};

struct RecipeCutterOptions {
  CutterTessellation tessellation;
  // After building, every cutter is checked with check_closed() (closed, consistently oriented,
  // manifold, positive volume; the builders guarantee no self-intersection). With full_check,
  // check_solid(cutter, *engine) also runs the engine's zero-area and self-intersection tests
  // (O(n log n) per cutter); full_check without an engine is refused (kInvalidArgument).
  bool full_check = false;
  // false: skip even check_closed() (O(n log n) per cutter: ~8 ms for a 14k-triangle cylinder,
  // as much as a third of a small recipe's split). The builders guarantee closedness by
  // construction (tests/fracture checks them); decode_fracture() skips it, as the call a game
  // makes at the moment of impact. Ignored with full_check.
  bool check_closed = true;
  // The engine for full_check and for planes whose quadrilateral is not convex (the builder checks
  // those slabs for folds: PlaneCutterParams::engine); nullptr: such planes are refused.
  // fracture_recipe() fills it with its own engine when it is nullptr.
  const BooleanEngine* engine = nullptr;
};

// Builds the cutters of a valid (e.g. decoded, quantized) recipe in record order: every plane,
// then every cylinder, then every volume. Angles: volume rotations are degrees in the recipe and
// become radians for the builder; cylinder noise is evaluated at the builder's angle in radians.
// Volume fields are sampled on the quality^3 grid concurrently (TBB), noise values identical to a
// sequential run. `mesh` supplies the bounding box plane slabs close behind and the typical edge
// length for tessellation.
// Errors (each message starts with the element, e.g. "planes[1]: ..."): kInvalidArgument for a
// recipe that fails validate_recipe(), a cutter the builder rejects (a displacement that makes a
// radius <= 0, a volume whose field is nowhere above the threshold, a non-convex quad that
// folds), or a cutter whose box misses the mesh's; kInvalidMesh for a cutter that fails the
// closedness check (a bug, reported rather than passed to CGAL whose checks vanish under NDEBUG).
// Cost: O(cutter vertices) noise evaluations (volumes: quality^3) and O(cutter size) checks.
// Needs no engine unless options.full_check is set or a plane's quadrilateral is not convex.
Result<RecipeCutters> make_recipe_cutters(const Recipe& recipe, const SolidMesh& mesh,
                                          const RecipeCutterOptions& options = {});

struct FractureRecipeOptions {
  RecipeCutterOptions cutters;
  // Passed to fracture(); check_cutters is ignored (make_recipe_cutters checked them) and
  // check_input (default true) runs check_solid() on the mesh.
  FractureOptions fracture;
};

// make_recipe_cutters() then fracture(): the fragments of `mesh` (a closed solid, e.g.
// solid_from_mesh() of the encoded mesh) cut by the recipe. Guarantees are fracture()'s (sealed,
// volumes add up, input vertices bit-exact, same bytes for any thread count). Errors are those of
// both; a fracture() error about "cutter j" names the recipe element instead.
// `engine` does every boolean and test (and, unless options.cutters.engine is set, the cutters'
// checks).
Result<std::vector<SolidMesh>> fracture_recipe(const SolidMesh& mesh, const Recipe& recipe,
                                               const BooleanEngine& engine,
                                               const FractureRecipeOptions& options = {});

// fracture() on cutters made by make_recipe_cutters() (the second half of fracture_recipe(), for
// callers that time the phases). Error messages name recipe elements.
Result<std::vector<SolidMesh>> fracture_with_recipe_cutters(const SolidMesh& mesh,
                                                            const RecipeCutters& cutters,
                                                            const BooleanEngine& engine,
                                                            const FractureOptions& options = {});

}  // namespace meshbits
