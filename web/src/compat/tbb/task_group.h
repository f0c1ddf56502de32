// Sequential stand-in for tbb::task_group in the WebAssembly build (no threads). See README.md.
// run() calls the function at once (an exception leaves run(), not wait()); wait() has nothing to
// wait for. src/fracture takes its sequential path anyway: this_task_arena::max_concurrency() is 1.
#pragma once

namespace tbb {
class task_group {
 public:
  template <class F>
  void run(const F& f) {
    f();
  }
  void wait() {}
};
}  // namespace tbb
