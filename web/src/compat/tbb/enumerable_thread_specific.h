// Sequential stand-in for tbb::enumerable_thread_specific in the WebAssembly build (no threads).
// See README.md. local() gives the one copy, made by the functor on first use.
#pragma once

#include <functional>
#include <optional>

namespace tbb {
template <class T>
class enumerable_thread_specific {
 public:
  template <class F>
  explicit enumerable_thread_specific(F make) : make_(std::move(make)) {}
  T& local() {
    if (!value_) value_.emplace(make_());
    return *value_;
  }

 private:
  std::function<T()> make_;
  std::optional<T> value_;
};
}  // namespace tbb
