// meshbits: the fracture use cases on in-memory meshes — store a recipe in a mesh's bits, and
// rebuild the fragments (or only the cutters) from the mesh's own positions.
//
// encode_fracture(): recipe --quantize(frame)--> fracture record --embed--> mesh bits, then read
// back and build the cutters on the encoded mesh (so a recipe the decoder cannot build is refused).
// decode_fracture(): mesh bits --locate--> record --decode(frame)--> recipe --cutters--> fragments,
// ready for a game (float32, named, volumes, optional explode offsets).
// decode_cutters(): the same up to the cutters, for a host that cuts with its own boolean library.
// The frame and the record format: fracture_recipe.hpp, fracture_record.hpp, docs/fracture.md.
//
// Implemented in src/fracture/encode_fracture.cpp (meshbits::fracture, no CGAL: the booleans go
// through the BooleanEngine passed in, e.g. cgal_boolean_engine() of boolean_cgal.hpp). Every
// function returns a Result and never throws; positions and indices are treated as untrusted.
// Thread safety: reentrant (no shared state); calls on different meshes may run concurrently.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "meshbits/core/attributes.hpp"
#include "meshbits/core/inspect.hpp"
#include "meshbits/core/mesh.hpp"
#include "meshbits/core/payload.hpp"
#include "meshbits/core/records.hpp"
#include "meshbits/core/status.hpp"
#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/fracture_recipe.hpp"
#include "meshbits/fracture/fracture_record.hpp"
#include "meshbits/fracture/fragments.hpp"
#include "meshbits/fracture/prepare_mesh.hpp"
#include "meshbits/fracture/recipe.hpp"

namespace meshbits {

// The step of encode_fracture() or decode_fracture() that failed, for callers that word their own
// messages (the CLI names the file at fault and adds what to do). The error's message is the
// failing step's own (e.g. check_solid()'s, quantize()'s).
enum class FractureStep : uint8_t {
  kNone,
  kOptions,   // an option out of its documented range (decode: explode)
  kMesh,      // positions or indices unusable, no triangles, a part not a closed solid
              // (prepare_mesh(); allowed with the surface option)
  kPayload,   // encode: the mesh carries a damaged payload; decode: no payload or a damaged one
  kRecord,    // decode: no fracture record by that name (find_record)
  kRecipe,    // encode: the recipe fails validate_recipe() against the mesh's bounding box
  kQuantize,  // encode: the recipe does not fit the record's range in the mesh's frame
  kDecode,    // decode: the fracture record does not decode (damaged, edited mesh: frame check)
  kEmbed,     // encode: embedding failed (kDoesNotFit: the mesh is too small; a bad name)
  kReadBack,  // encode: the internal read-back check failed (a bug)
  kCutters,   // the recipe's cutters do not build on the (encoded) mesh
  kFracture,  // decode: the booleans failed (fracture())
};

// Filled by encode_fracture()/decode_fracture() when given (optional; nullptr: not reported).
struct FractureFailure {
  FractureStep step = FractureStep::kNone;  // kNone on success
  std::string record;  // the fracture record's name once known (raw, unescaped), else empty
};

// --- encode -------------------------------------------------------------------------------------

struct EncodeFractureOptions {
  std::string name = "fracture";  // record name; a record of that name is replaced
  RecipeCutterOptions cutters;    // how the read-back check builds the cutters (as the decoder
                                  // will); engine nullptr: the `engine` argument
  bool discard_damaged = false;   // overwrite a damaged payload instead of failing (kPayload)
  // Reservoir settings to write with (e.g. tolerance_settings(): a larger tolerance holds more
  // bits). Unset: the container's, else the default tolerance. Settings other than the
  // container's are refused (kEmbed, kInvalidArgument) while it keeps an AO or another fracture
  // record, which is tied to its settings.
  std::optional<ReservoirSettings> settings;
  // Surface mode: accept parts that are not closed solids (prepare_mesh(), PrepareMeshOptions::
  // surface); decode such a mesh with DecodeFractureOptions::surface.
  bool surface = false;
};

struct EncodeFractureReport {
  WriteReport write;           // container bits, settings, measured displacement and its bound
  Recipe quantized;            // what the record stores (== decode_fracture_recipe() of the result)
  BitReport bits;              // bits per element, and what the paper's format would need
  BoundingBox frame;           // fracture_frame() the record is quantized in
  ReservoirSettings settings;  // the container's (those of an existing container, else default)
  int e_ref = 0;               // the mesh's reference exponent: settings.describe(e_ref)
  size_t record_bytes = 0;     // the fracture record's body
  size_t cutter_triangles = 0;  // of the cutters built on the encoded mesh
  double cutters_ms = 0;        // time to build them
  MeshRepairReport repair;      // what prepare_mesh() repaired (the mesh is not changed)
};

// Stores `recipe` as the fracture record options.name in `mesh.positions`, keeping the other
// records and the container's settings (a new container: the default tolerance).
// Steps, each a FractureStep on failure: the mesh must have finite positions, triangles with
// indices in range, and pass prepare_mesh() with `engine` (exact repairs of duplicate triangles and
// orientation, which the decoder repeats; every part a closed self-intersection-free solid unless
// options.surface; kMesh; the file keeps its triangles as they are); the recipe must pass validate_recipe() with the bounding box of the mesh's
// triangles (kRecipe) and fit the record's range in the frame (quantize(); kQuantize); an existing
// payload must be readable (kPayload, unless options.discard_damaged); the container must fit
// (kDoesNotFit) and the name be valid (kInvalidArgument) (kEmbed). Then it reads the container
// back (same settings, same frame, the record decodes to the quantized recipe; kReadBack) and
// builds the cutters on the encoded mesh (kCutters).
// Guarantees: only slot bits of positions change (displacement <= report.write.bound per axis);
// on any error `mesh.positions` is unchanged, bit for bit. `mesh.instances` is not used (the
// solid is the mesh in its own coordinates).
// Cost: prepare_mesh() (O(n log n), the self-intersection test dominates) + embed (O(n log n)) +
// read back + the cutters (make_recipe_cutters()); O(n) extra memory.
Result<EncodeFractureReport> encode_fracture(MeshRef mesh, const Recipe& recipe,
                                             const BooleanEngine& engine,
                                             const EncodeFractureOptions& options = {},
                                             FractureFailure* failure = nullptr);

// --- decode -------------------------------------------------------------------------------------

// The recipe of the fracture record find_record(container, kFracture, name) of the mesh whose
// positions are `positions` ("by name, else 'fracture', else the only fracture record"), decoded
// in the mesh's frame: the quantized recipe the encoder stored. Errors: those of locate()
// (kNoPayload, damaged payload), find_record() (kNotFound, kInvalidArgument for several fracture
// records and no name) and read_fracture_record() (kInvalidMesh when the mesh was edited since
// the encode: the frame check differs). No engine, no triangles needed. O(n log n).
Result<Recipe> decode_fracture_recipe(std::span<const float> positions, std::string_view name = {});

// The recipe of record `index` of a payload inspect_payload() (core/inspect.hpp) found, decoded in
// the mesh's frame (payload.frame, fracture_frame() of the inspected mesh): what `meshbits info`
// and `decode` describe for each fracture record, with no second locate. Errors: kInvalidArgument
// (index out of range, or not a fracture record), read_fracture_record()'s (a damaged record;
// kInvalidMesh when the mesh was edited since the encode: the frame check differs).
// Cost: O(record size); no engine, no triangles.
Result<Recipe> decode_fracture_record(const PayloadInspection& payload, size_t index);

// decode_fracture_recipe(), then make_recipe_cutters() on the mesh (positions + triangles, welded
// like solid_from_mesh(): it gives the plane slabs' extent and the tessellation's edge length):
// the cutter solids a host with its own boolean engine cuts the mesh with, exactly those
// decode_fracture() uses (given the same options; decode_fracture() sets options.engine to its
// engine when it is nullptr: set it to yours, or a plane whose quadrilateral is not convex is
// refused). The mesh is not checked for closedness (check_solid() it with your engine). Errors:
// decode_fracture_recipe()'s; kInvalidMesh for indices out of range or no triangles;
// make_recipe_cutters()'s. Cost: O(n log n) + the cutters.
Result<RecipeCutters> decode_cutters(std::span<const float> positions,
                                     std::span<const uint32_t> triangles,
                                     std::string_view name = {},
                                     const RecipeCutterOptions& options = {});

struct DecodeFractureOptions {
  std::string name;          // fracture record (empty: 'fracture', else the only fracture record)
  // threads etc.; check_input is ignored (the mesh is checked anyway). threads also bounds the
  // mesh check and the cutters (1: the calling thread only; 0: TBB's default arena).
  FractureOptions fracture;
  RecipeCutterOptions cutters;  // engine nullptr: the `engine` argument
  // Explode factor (for viewing; 0: no offset): each fragment's offset is
  //   explode x (the mesh's bounding-box diagonal) x s,   s = A / c,
  // where A is the vector area (sum of area x outward unit normal) of the fragment's faces that
  // came from the input's surface, and c the area of its cut faces. For a sealed fragment A is
  // minus the vector area of its cut faces, so s is the mean direction pointing away from the cut
  // surfaces that created it, of length <= 1: 1 for a piece cut off by one flat cut, shorter where
  // its cuts face opposite ways (the middle piece between two parallel cracks stays, its two
  // neighbours move apart from it), 0 for a piece wholly inside a volume cutter. Neighbours across
  // a cut move away from each other, so their boxes separate and their order along any stack is
  // kept. Surface-mode pieces have no cut faces: s = A / |A| (a unit vector, the direction a cap
  // over the piece's open rim would face away from). A part that stays in one piece does not move.
  // Finite, |explode| <= 1000 (else kInvalidArgument, kOptions).
  double explode = 0;
  // Surface mode (prepare_mesh(), PrepareMeshOptions::surface): parts that are not closed solids
  // (open meshes, self-intersecting shells) are cut along the cutters as open surfaces, without
  // caps; closed parts are still sealed. false: such a part is an error (kMesh).
  bool surface = false;
  // The input surface's vertex attributes and materials, indexed like `triangles` (one element per
  // triangle corner: MeshFile::surface_attributes()). Set: every FragmentMesh gets attributes and
  // materials (FragmentAttributeTransfer, fragment_attributes.hpp; rules in docs/fragments.md),
  // its vertices split where the attributes are (seams, hard edges, the crack's rim). A set that
  // does not fit the triangles (validate_surface_attributes()) is kInvalidArgument, kOptions.
  // nullptr: positions only, no cost.
  const SurfaceAttributes* attributes = nullptr;
};

// check_mesh and cutters run side by side when fracture.threads != 1 (their sum can exceed the
// time they took together).
struct FractureTimings {  // wall-clock milliseconds of decode_fracture()'s steps
  double decode = 0;      // locate the payload, find and decode the record
  double check_mesh = 0;  // prepare_mesh(): repairs and check_solid() of every part
  double cutters = 0;     // make_recipe_cutters()
  double fracture = 0;    // the booleans (fracture())
  double convert = 0;     // SolidMesh -> FragmentMesh, volumes, centroids (and attributes)
  double attributes = 0;  // part of convert: the attributes and materials (options.attributes)
};

struct DecodedFracture {
  std::string record;                   // the record used (raw name: escape_name() it to print)
  Recipe recipe;                        // as decoded (quantized)
  std::vector<FragmentMesh> fragments;  // "fragment_000", ... in fracture() order (see below)
  std::vector<double> volumes;  // one per fragment, signed, same origin as input_volume; 0 for a
                                // surface piece
  std::vector<uint32_t> parts;  // per fragment: the prepare_mesh() part it comes from
  std::vector<uint8_t> sealed;  // per fragment: 1 closed solid (cut faces capped), 0 open surface
  double input_volume = 0;      // of the solid parts (overlaps between parts count twice)
  size_t mesh_triangles = 0;    // of the solid (welded, referenced triangles)
  MeshRepairReport repair;      // prepare_mesh()'s report
  size_t cutter_triangles = 0;
  FractureTimings ms;
};

// The fragments of the mesh (positions + triangles, welded by position; the mesh's own
// coordinates: instances are not applied) cut by its fracture record, for a game to use
// directly: decode_fracture_recipe(positions, options.name), prepare_mesh() of the mesh with
// `engine` (exact repairs, parts), make_recipe_cutters() on the welded mesh, then per part in
// order the cutters whose box touches the part's: fracture() for a solid part (options.fracture;
// the input check is the one above), fracture_surface() for a surface part (options.surface),
// each part's fragments in order, then each fragment as a FragmentMesh: float32 positions (fracture() rounds
// them), interior flags (1 = cut face), name "fragment_" + index zero-padded to at least 3
// digits, offset by options.explode; with options.attributes, its attributes and materials
// (FragmentAttributeTransfer, its vertices split). Volumes are computed from the same origin (the mesh's box
// centre), so they add up to input_volume up to double rounding (relative ~1e-9).
// Guarantees are fracture()'s for every fragment of a solid part: closed, outward-oriented and
// self-intersection free (fragments of different parts may intersect each other, as the parts
// did); surface pieces are fracture_surface()'s; same bytes for any thread count. A mesh that is
// one solid needing no repair gives exactly the fragments of fracture() on it. Errors, each with its FractureStep:
// decode_fracture_recipe()'s (kPayload, kRecord, kDecode), kMesh (indices out of range, no
// triangles, prepare_mesh()'s: a part not a closed solid without options.surface), kCutters, kFracture (kUnsupported when a cut would leave a
// non-manifold piece). Cost: check_solid() + cutters + one split per (fragment, touching cutter)
// pair; parallel (options.fracture.threads).
Result<DecodedFracture> decode_fracture(std::span<const float> positions,
                                        std::span<const uint32_t> triangles,
                                        const BooleanEngine& engine,
                                        const DecodeFractureOptions& options = {},
                                        FractureFailure* failure = nullptr);

// decode_fracture()'s fragment names: "fragment_" + i, zero-padded to at least 3 digits (more when
// count - 1 has more).
std::string fragment_name(size_t i, size_t count);

// Fragments a host cut with its own boolean engine from decode_cutters(positions, triangles, name,
// cutter_options), given the input surface's `attributes` (indexed like `triangles`,
// validate_surface_attributes()): what decode_fracture() with DecodeFractureOptions::attributes
// gives, for these fragments. Each fragment: positions and triangles in the mesh's coordinates,
// `interior` = 1 for faces a cutter made (its name, offset and any attributes are replaced).
// Returned in the same order, named fragment_name(), with FragmentAttributeTransfer::apply()'s
// attributes, materials and split vertices (fragment_attributes.hpp: each surface face must lie
// within one input triangle, as corefinement output does); `volumes` signed, from the mesh box's
// centre like `input_volume` (DecodedFracture's). One locate and recipe decode; no engine.
// Errors: decode_cutters()'s, validate_surface_attributes()'s, apply()'s (kInvalidArgument for an
// index out of range or interior flags of the wrong size). Cost: O(n log n) + the cutters + O(t log
// t) per fragment of t triangles.
struct TransferredFragments {
  std::vector<FragmentMesh> fragments;
  std::vector<double> volumes;
  double input_volume = 0;
};
Result<TransferredFragments> transfer_fragment_attributes(
    std::span<const float> positions, std::span<const uint32_t> triangles,
    const SurfaceAttributes& attributes, std::vector<FragmentMesh> fragments,
    std::string_view name = {}, const RecipeCutterOptions& cutter_options = {});

}  // namespace meshbits
