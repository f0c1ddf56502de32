// FractureJob (include/meshbits/fracture/fracture_job.hpp): decode_fracture() on a worker thread,
// with FractureProgress (fragments.hpp) for the counters, cancellation and completed fragments.
#include "meshbits/fracture/fracture_job.hpp"

#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

namespace meshbits {

struct FractureJob::State {
  std::vector<float> positions;
  std::vector<uint32_t> triangles;
  const BooleanEngine* engine = nullptr;
  DecodeFractureOptions options;
  FractureProgress progress;
  std::atomic<FractureJobState> state{FractureJobState::kRunning};

  std::mutex mutex;  // guards everything below
  std::condition_variable finished_cv;
  bool finished = false;
  std::vector<FractureJobFragment> ready;  // completed, not yet taken
  std::vector<size_t> delivered;           // indices queued so far (any order)
  std::optional<Result<DecodedFracture>> result;
  std::thread worker;

  void queue(size_t index, const SolidMesh& f) {  // called by fracture()'s workers
    FractureJobFragment out;
    out.index = index;
    out.positions = float_positions(f);
    out.triangles = f.triangles;
    out.interior = interior_flags(f);
    const std::lock_guard lock(mutex);
    delivered.push_back(index);
    ready.push_back(std::move(out));
  }

  void run() {
    // An exception (e.g. std::bad_alloc) must not escape the worker thread (std::terminate): it
    // becomes the job's error, as the synchronous call would have thrown it to its caller.
    Result<DecodedFracture> r = Error{Status::kUnsupported, "fracture job: not run"};
    try {
      r = decode_fracture(positions, triangles, *engine, options);
    } catch (const std::exception& e) {
      r = Error{Status::kUnsupported, std::string("fracture job: ").append(e.what())};
    } catch (...) {
      r = Error{Status::kUnsupported, "fracture job: unknown exception"};
    }
    const std::lock_guard lock(mutex);
    if (r) {
      // What fracture() did not hand out as it went (surface-mode pieces), in index order.
      std::vector<uint8_t> done(r->fragments.size(), 0);
      for (size_t i : delivered)
        if (i < done.size()) done[i] = 1;
      for (size_t i = 0; i < r->fragments.size(); ++i) {
        if (done[i]) continue;
        const FragmentMesh& m = r->fragments[i];
        ready.push_back({i, m.positions, m.triangles, m.interior});
      }
      state = FractureJobState::kDone;
    } else {
      ready.clear();  // not part of any result
      state = r.error().status == Status::kCancelled ? FractureJobState::kCancelled
                                                     : FractureJobState::kFailed;
    }
    result.emplace(std::move(r));
    positions = {};
    triangles = {};
    finished = true;
    finished_cv.notify_all();
  }
};

std::unique_ptr<FractureJob> FractureJob::start(std::span<const float> positions,
                                                std::span<const uint32_t> triangles,
                                                const BooleanEngine& engine,
                                                DecodeFractureOptions options) {
  std::unique_ptr<FractureJob> job(new FractureJob());
  auto s = std::make_shared<State>();
  s->positions.assign(positions.begin(), positions.end());
  s->triangles.assign(triangles.begin(), triangles.end());
  s->engine = &engine;
  s->options = std::move(options);
  s->options.fracture.progress = &s->progress;
  State* raw = s.get();
  s->progress.on_fragment = [raw](size_t index, const SolidMesh& f) { raw->queue(index, f); };
  job->state_ = s;
  s->worker = std::thread([raw] { raw->run(); });  // joined by ~FractureJob before s dies
  return job;
}

FractureJob::~FractureJob() {
  if (!state_) return;
  state_->progress.cancel = true;
  if (state_->worker.joinable()) state_->worker.join();
}

FractureJobProgress FractureJob::poll() const {
  FractureJobProgress p;
  p.state = state_->state.load();
  p.splits = state_->progress.splits.load();
  p.pieces = state_->progress.pieces.load();
  p.finished = state_->progress.finished.load();
  p.known = state_->progress.total.load();
  return p;
}

void FractureJob::cancel() { state_->progress.cancel = true; }

std::vector<FractureJobFragment> FractureJob::take_fragments() {
  const std::lock_guard lock(state_->mutex);
  return std::exchange(state_->ready, {});
}

void FractureJob::wait() {
  std::unique_lock lock(state_->mutex);
  state_->finished_cv.wait(lock, [&] { return state_->finished; });
}

const Result<DecodedFracture>& FractureJob::result() {
  wait();
  return *state_->result;  // written once, before `finished`; never changed after
}

}  // namespace meshbits
