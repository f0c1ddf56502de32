// Sequential stand-in for tbb::task_arena in the WebAssembly build (no threads). See README.md.
#pragma once

namespace tbb {
class task_arena {
 public:
  explicit task_arena(int /*max_concurrency*/ = 0) {}
  template <class F>
  auto execute(const F& f) const {
    return f();
  }
};
namespace this_task_arena {
inline int max_concurrency() { return 1; }
}  // namespace this_task_arena
}  // namespace tbb
