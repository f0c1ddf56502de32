// Sequential stand-in for tbb::parallel_for(first, last, f) and parallel_for(range, body) in the
// WebAssembly build (no threads): src/fracture's results are the same for any thread count. See
// README.md.
#pragma once

namespace tbb {
// parallel_for(range, body): the body gets the whole range once (blocked_range.h).
template <class Range, class Body>
void parallel_for(const Range& range, const Body& body) {
  if (!range.empty()) body(range);
}

template <class Index, class F>
void parallel_for(Index first, Index last, const F& f) {
  for (Index i = first; i < last; ++i) f(i);
}
}  // namespace tbb
