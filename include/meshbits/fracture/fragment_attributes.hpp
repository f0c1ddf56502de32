// meshbits: the input surface's vertex attributes and materials carried onto the fragments of a
// fracture (issue 9 section 1): every channel of a SurfaceAttributes (core/attributes.hpp) on
// every fragment vertex, a material per fragment triangle, and a documented NORMAL, TANGENT,
// TEXCOORD_n and COLOR_n for the faces the cuts created. The rules are in docs/fragments.md,
// "Attributes and materials".
//
// decode_fracture() (encode_fracture.hpp) calls this when DecodeFractureOptions::attributes is
// set; a host that cuts with its own engine (decode_cutters()) can call it on its own fragments.
// Implemented in src/fracture/fragment_attributes.cpp (meshbits_fracture, TBB, no CGAL).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "meshbits/core/attributes.hpp"
#include "meshbits/core/mesh.hpp"
#include "meshbits/core/status.hpp"
#include "meshbits/fracture/fracture_recipe.hpp"
#include "meshbits/fracture/recipe.hpp"

namespace meshbits {

// Crease angle of the normals this module computes (the input's own NORMALs are never smoothed):
// faces whose normals differ by more than this keep a hard edge. 60 degrees: a cube or a
// cylinder's cap stays sharp, a 6-segment cylinder or a noise-displaced sheet is smooth.
inline constexpr double kAttributeCreaseDegrees = 60;

// Checks `attributes` against a mesh of `triangle_count` triangles: every channel has a non-empty
// name used once, 1..4 components (NORMAL 3, TANGENT 4), exactly 3 x triangle_count elements
// (one per triangle corner) and finite values; `materials` is empty or has one entry per
// triangle. Errors: kInvalidArgument naming the channel ("attributes: channel 'TEXCOORD_0' has
// 100 elements, the mesh has 96 triangle corners"). O(values).
Result<void> validate_surface_attributes(const SurfaceAttributes& attributes,
                                         size_t triangle_count);

struct FragmentAttributeOptions {
  uint32_t threads =
      0;  // worker threads for apply() over many fragments: 0 = TBB default, 1 = caller
  // Fragments are processed concurrently only when they hold at least this many triangles in total.
  size_t parallel_min_triangles = 20000;
};

// What the attributes of fragments are made from: the input surface (positions, triangles and
// their per-corner attributes) and the cutters that cut it (their solids and recipe elements, to
// know which cutter made an interior face and its frame). Built once per fracture (grids over the
// input's and the cutters' triangles), then applied to each fragment, from any thread.
class FragmentAttributeTransfer {
 public:
  // `positions`/`triangles`: the mesh exactly as passed to decode_fracture() (indices checked
  // here), `attributes` indexed like `triangles` (validate_surface_attributes()); `recipe` and
  // `cutters`: the decoded recipe and make_recipe_cutters() of it (cutters.elements names each
  // solid's recipe element). Nothing is kept by reference: the arguments may go away after.
  // Errors: kInvalidArgument (validate_surface_attributes(), an index out of range, cutters'
  // vectors of different sizes). Cost: O(n + cutter triangles) time and memory (welding, the
  // generated normals, two uniform grids).
  static Result<FragmentAttributeTransfer> make(std::span<const float> positions,
                                                std::span<const uint32_t> triangles,
                                                const SurfaceAttributes& attributes,
                                                const Recipe& recipe, const RecipeCutters& cutters);

  // Fills fragment.attributes and fragment.materials and splits its vertices. The fragment's
  // positions are in the input mesh's coordinates (its offset is not applied), its interior flags
  // say which faces a cut made (decode_fracture()'s output).
  // Output: channels = the input's, in its order, then NORMAL and TEXCOORD_0 if the input lacks
  // them; one element per fragment vertex. Each original vertex becomes one vertex per distinct
  // attribute tuple of the corners around it (bit-identical tuples share a vertex; UV seams, hard
  // edges and the crack's rim split), numbered in the order of the original vertex, then of the
  // first corner using the tuple; triangles keep their order and corners, interior flags, name
  // and offset are unchanged. Materials: the source triangle's (kNoMaterial if the input has none)
  // for surface faces, kInteriorMaterial for cut faces.
  // Guarantees: a surface face's corner values are its source input triangle's corners
  // interpolated barycentrically at the vertex (the corner's own value at an input vertex, a
  // shared edge interpolated the same way from both sides); NORMAL and TANGENT xyz unit length,
  // TANGENT w = +-1; every value finite; deterministic bytes, whatever the thread count.
  // Errors: kInvalidArgument (a triangle index out of range, interior flags of the wrong size);
  // the fragment is unchanged then. Cost: O(t log t) for t fragment triangles (a grid lookup per
  // face, a sort of the corners), O(t x channel floats) memory.
  Result<void> apply(FragmentMesh& fragment) const;

  // apply() to every fragment, concurrently above options.parallel_min_triangles (TBB); the first
  // failing fragment's error, with its name. Same bytes for any thread count.
  Result<void> apply(std::span<FragmentMesh> fragments,
                     const FragmentAttributeOptions& options = {}) const;

  struct Impl;

 private:
  explicit FragmentAttributeTransfer(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

}  // namespace meshbits
