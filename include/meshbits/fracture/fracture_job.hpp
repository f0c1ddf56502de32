// meshbits: decode_fracture() as a background job for a game loop: start it on a worker thread,
// poll its progress or cancel it from the game thread, and take fragments as they complete.
//
// Implemented in src/fracture/fracture_job.cpp (meshbits_fracture, std::thread); the booleans go
// through the BooleanEngine given to start() (cgal_boolean_engine() in boolean_cgal.hpp).
//
//   auto job = FractureJob::start(mesh.positions, mesh.triangles, cgal_boolean_engine());
//   // every frame:
//   for (FractureJobFragment& f : job->take_fragments()) spawn_debris(f.index, f.positions, ...);
//   if (job->poll().state != FractureJobState::kRunning) { const auto& r = job->result(); ... }
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "meshbits/core/status.hpp"
#include "meshbits/fracture/boolean.hpp"
#include "meshbits/fracture/encode_fracture.hpp"

namespace meshbits {

enum class FractureJobState {
  kRunning,    // the worker is still working
  kDone,       // finished: result() holds the fragments
  kFailed,     // finished with an error: result() holds it
  kCancelled,  // cancel() was called before it finished: result() is a kCancelled error
};

// A snapshot of a job's progress (poll()); counters only grow.
struct FractureJobProgress {
  FractureJobState state = FractureJobState::kRunning;
  uint64_t splits = 0;    // engine.split() calls done so far
  uint64_t pieces = 0;    // fragments the splitting has produced so far (before finishing)
  uint64_t finished = 0;  // fragments rounded, repaired and delivered to take_fragments()
  uint64_t known = 0;     // fragments whose final index is known (0 while the first part splits)
};

// One completed fragment, as take_fragments() hands it out. `index` is its final index in
// result().fragments, and positions (float32), triangles and interior are exactly those of
// result().fragments[index] without DecodeFractureOptions::attributes (with them, result() holds
// the same geometry with vertices split along attribute seams, so its numbering differs); the
// rest of a FragmentMesh (name, offset, surface attributes and materials) and the volumes come
// with result(). An exception inside the worker ends the job as kFailed (kUnsupported). Fragments of a surface-mode part (not sealed)
// are delivered when the job finishes.
struct FractureJobFragment {
  size_t index = 0;
  std::vector<float> positions;
  std::vector<uint32_t> triangles;
  std::vector<uint8_t> interior;
};

class FractureJob {
 public:
  // Starts decode_fracture(positions, triangles, engine, options) on a new worker thread and
  // returns at once. The job copies positions and triangles; `engine` and anything `options`
  // points to (e.g. surface attributes) must outlive the job. options.fracture.progress is the
  // job's own (a value given there is ignored). Errors: none here; decode_fracture()'s come with
  // result(). Cost: one thread; the work of decode_fracture() (options.fracture.threads workers).
  static std::unique_ptr<FractureJob> start(std::span<const float> positions,
                                            std::span<const uint32_t> triangles,
                                            const BooleanEngine& engine,
                                            DecodeFractureOptions options = {});

  // Cancels the job if it is still running and waits for the worker to stop (between two splits
  // or two fragment finishing steps: at most one split of latency).
  ~FractureJob();
  FractureJob(const FractureJob&) = delete;
  FractureJob& operator=(const FractureJob&) = delete;

  // Non-blocking snapshot of the state and counters. O(1).
  FractureJobProgress poll() const;

  // Asks the worker to stop; returns at once. The job then ends as kCancelled (unless it had
  // already finished: then cancel() changes nothing), result() is a kCancelled error ("cancelled")
  // and every intermediate mesh is freed. Fragments already taken stay valid (they are copies).
  void cancel();

  // The fragments completed since the last call, in completion order (not index order when
  // fracture() runs on several threads), each exactly once over the job's life; once the job is
  // finished, a last call returns whatever is left (including surface-mode pieces). Empty when
  // the job failed or was cancelled before they were final. Non-blocking. O(fragments returned).
  std::vector<FractureJobFragment> take_fragments();

  // Blocks until the job is finished, then returns decode_fracture()'s result: the same
  // DecodedFracture (same bytes) as the synchronous call with the same arguments, except the
  // timings; or its error (kCancelled when cancelled).
  const Result<DecodedFracture>& result();

  // Blocks until the job is finished.
  void wait();

  struct State;  // shared with the worker (src/fracture/fracture_job.cpp)

 private:
  FractureJob() = default;
  std::shared_ptr<State> state_;
};

}  // namespace meshbits
