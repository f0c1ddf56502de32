// Sequential stand-in for tbb::parallel_for(first, last, f) in the WebAssembly build (no threads):
// src/fracture's results are the same for any thread count. See README.md.
#pragma once

namespace tbb {
template <class Index, class F>
void parallel_for(Index first, Index last, const F& f) {
  for (Index i = first; i < last; ++i) f(i);
}
}  // namespace tbb
