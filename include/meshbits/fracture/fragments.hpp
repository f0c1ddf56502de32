// meshbits: rebuilding the fragments of a fractured solid from its cutters.
//
// Implemented in src/fracture/fragments.cpp (meshbits_fracture, TBB) on any BooleanEngine
// (boolean.hpp), e.g. cgal_boolean_engine() (boolean_cgal.hpp); this header needs only the
// standard library.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "meshbits/core/status.hpp"
#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/cutter.hpp"
#include "meshbits/fracture/solid_mesh.hpp"

namespace meshbits {

// Progress and cancellation of a running fracture() (the job API, fracture_job.hpp, uses it).
// Shared with the worker threads: the counters are atomics; on_fragment is called from a worker
// thread (several at once when fracture() runs in parallel), so it must be thread-safe.
struct FractureProgress {
  // Set by the caller at any time: fracture() stops before its next split or fragment finishing
  // step and returns kCancelled ("cancelled"), freeing everything it built.
  std::atomic<bool> cancel{false};
  std::atomic<uint64_t> splits{0};     // engine.split() calls done
  std::atomic<uint64_t> pieces{0};     // fragments the splitting phase has produced so far
  std::atomic<uint64_t> finished{0};   // fragments rounded, repaired and checked
  std::atomic<uint64_t> total{0};      // first_index + fragment count, once splitting is over
  // Added to the indices passed to on_fragment (decode_fracture() sets it to the index of the
  // part's first fragment; 0 for a lone fracture() call).
  std::atomic<uint64_t> first_index{0};
  // Called once per fragment as soon as it is final, with first_index + its index in the result
  // (indices are final: the splitting phase is over when the first call is made) and the
  // fragment itself, as it will appear in the returned vector. Optional.
  std::function<void(size_t index, const SolidMesh& fragment)> on_fragment;
};

struct FractureOptions {
  // Worker threads: 0 = TBB's default (all cores), 1 = run on the calling thread only.
  uint32_t threads = 0;
  // Fragments are split concurrently only when the pieces about to be cut, plus the next cutter
  // once per piece, hold at least this many triangles in total (and finished concurrently when the
  // fragments do); below it, task overhead outweighs the gain.
  // Measured (bench_fracture, 2 cores): a CGAL split of a few thousand triangles takes several
  // milliseconds, TBB's task overhead microseconds; 20000 (the old value) kept the example recipes
  // sequential.
  size_t parallel_min_triangles = 2000;
  // check_solid() the input mesh and every cutter before cutting (O(n log n) each; recommended
  // for data from a file). Without it, bad input makes split() fail or produce garbage.
  bool check_input = true;
  bool check_cutters = true;
  // The cutters come from make_*_cutter() (cutter.hpp), which guarantee no self-intersection:
  // check_cutters then runs only the O(n) check_closed() part (a 64x64 plane slab: ~2 ms instead
  // of ~30 ms).
  bool cutters_from_builders = false;
  // Round the fragments to float32 (round_solid_to_float() in boolean.hpp: zero-area triangles
  // the rounding creates are flipped or collapsed away). Off: coordinates stay double.
  bool round_to_float = true;
  // Snap length of the clean-up after every cut and after rounding (RepairOptions::snap_length in
  // boolean.hpp: shorter edges with an end the cut created are collapsed). 0: 2^-22 x the mesh's
  // bounding-box diagonal (2.4e-7 of it); negative: only zero-length edges.
  double snap_length = 0;
  // After rounding, find the self-intersections of every fragment and remove them by collapsing
  // short edges the cuts created (repair_self_intersections() in boolean.hpp); a fragment that
  // still intersects itself is an error. Every pair of faces is tested except two faces that are
  // exactly triangles of one source, the mesh or one cutter (SourceTriangles in boolean.hpp: such
  // a pair does not intersect since the source does not); so the faces near the cuts are tested:
  // O(n) + O(k log k) per fragment for k such faces. Plane and cylinder cutters are float32
  // (PlaneCutterParams::round_to_float), so their faces survive the rounding unchanged.
  bool repair_self_intersections = true;
  // check_solid() every output fragment over all of its faces (repair_self_intersections
  // already tests every pair that is not two faces of one source, which suffices for valid
  // input; this also catches input that was not checked). Costs about one self-intersection
  // test of the whole output.
  bool check_fragments = false;
  // Optional, one per cutter (or empty: none): cutter j is cropped to the box of every piece it
  // splits with crops[j] (CutterCrop in cutter.hpp, built by the cutter builders; an empty
  // function: not cropped), so a small piece is split by a small cutter. The crop is identical
  // to the full cutter over the piece's box, so the fragments are the same as without it (same
  // cut, same bytes: tests/fracture/fracture_test.cpp checks it on the example recipes); a crop
  // that misses the piece skips its split.
  std::span<const CutterCrop> crops;
  // Optional progress counters, cancellation and per-fragment callback (see FractureProgress).
  FractureProgress* progress = nullptr;
};

// Cuts `mesh` with `cutters` (closed solids, e.g. from cutter.hpp) and returns the fragments.
//
// Cutters apply in order to every current fragment whose bounding box touches theirs (and the box
// of at least one of their triangles: a fragment no cutter triangle comes near is wholly inside or
// outside and is left as it is, without a boolean); each split
// gives the part inside and the part outside the cutter (one engine.split()), and each connected
// component (faces joined by edges) of a part is a fragment.
// Order: a fragment is replaced in place by its pieces: inside components first, then outside
// ones, each list ordered by the component's first face. That order, and every byte of every
// fragment, is the same for any thread count.
// Guarantees for a closed, consistently oriented, self-intersection-free input: every fragment is
// closed and outward-oriented; the fragments' volumes add up to the input's (up to double rounding
// of the new vertices); every input vertex referenced by a triangle is in at least one fragment
// with its exact coordinates (several when it lies on a cut); faces that came from a cutter have
// interior = 1, faces from the mesh keep mesh.interior (0 if empty). Cuts are computed in double;
// with options.round_to_float (default) every output coordinate is a float32 value (new vertices
// moved by <= half an ulp) and no triangle has zero area; mesh_from_solid() then writes them
// exactly. Edges shorter than options.snap_length that a cut created are collapsed after every
// split and after rounding, and with options.repair_self_intersections (default) no fragment
// intersects itself: a fragment that cannot be repaired is an error, never returned. Fragments
// that share a cut face share its vertices except where one side's repair collapsed an edge the
// other side kept (then they differ by less than the snap length). Vertices and triangles of each
// fragment are in canonicalize() order.
// Errors: kInvalidMesh when the input is not a closed solid (open meshes such as the Stanford bunny
// are refused: fill their holes first) or a cutter is not (named "cutter i"); kInvalidArgument for
// a cutter whose bounding box misses the mesh's (it would cut nothing); kUnsupported when a cut
// would leave a non-manifold piece or a fragment keeps a self-intersection no short-edge collapse
// removes (move the cutter slightly); kCancelled when options.progress->cancel was set. Parallel
// across fragments (TBB) above options.parallel_min_triangles.
// Cost: one split per (fragment, touching cutter) pair, plus per fragment a self-intersection
// test of the faces that are not source triangles and of the source faces near them
// (O(n + k log k)), and once a table of the mesh's and cutters' triangles (O(total triangles)).
// Every boolean, zero-area and self-intersection test goes through `engine` (the engine's own
// errors are passed on, prefixed with the cutter or fragment); the guarantees above assume an
// engine that meets the BooleanEngine contract.
Result<std::vector<SolidMesh>> fracture(const SolidMesh& mesh, std::span<const SolidMesh> cutters,
                                        const BooleanEngine& engine,
                                        const FractureOptions& options = {});

// Surface mode: cuts `surface` (a part that is not a closed solid: open, or intersecting itself;
// manifold and consistently oriented, e.g. a surface part of prepare_mesh()) along the cutters,
// without caps, and returns the pieces: each an open shell made of the input's faces subdivided
// along the cuts (interior flags 0). Cutters apply in order to every piece whose box touches
// theirs (and one of their triangles'), through engine.split_surface(); each connected component
// of the part inside, then of the part outside, replaces the piece in place (fracture()'s order).
// Before cutting, zero-area triangles (exact test) are dropped; after, every coordinate is
// rounded to float32 and triangles the rounding makes zero-area are dropped (with
// options.round_to_float). No closedness, volume or self-intersection guarantee (the input has
// none); input vertices are kept bit-exact; same bytes on every run. A cutter whose box misses
// the surface's is skipped. Errors: the engine's (kUnsupported from an engine without surface
// mode, kInvalidMesh for a non-manifold surface), prefixed with the cutter. Sequential. Cost: one
// split_surface() per (piece, touching cutter) pair.
Result<std::vector<SolidMesh>> fracture_surface(const SolidMesh& surface,
                                                std::span<const SolidMesh> cutters,
                                                const BooleanEngine& engine,
                                                const FractureOptions& options = {});

// Connected components of a solid (faces joined by shared edges), ordered by their first face;
// each keeps its faces in input order and numbers its vertices by first use. O(n) for bounded vertex degree.
std::vector<SolidMesh> connected_components(const SolidMesh& solid);

}  // namespace meshbits
