// Test-only: the default tolerance before meshbits 0.3, 2^(floor(log2 diagonal) - 14) (10 bits on an
// origin-centred mesh), for tests whose meshes need that capacity (the default became
// 2^(floor(log2 diagonal) - 21) for the default-tolerance promise, docs/render.md). The same
// rule as default_settings() (core/reservoir.hpp) with the old shift.
#pragma once

#include <algorithm>
#include <climits>
#include <cmath>
#include <span>

#include "meshbits/core/reservoir.hpp"

namespace meshbits::testing {

inline constexpr int kPreviousDefaultToleranceShift = -14;

inline ReservoirSettings previous_default_settings(const PositionStats& st) {
  if (st.e_ref == INT_MIN || !(st.diagonal > 0)) return ReservoirSettings::tolerance(0);
  const int t = std::ilogb(st.diagonal) + kPreviousDefaultToleranceShift;
  return ReservoirSettings::tolerance(std::clamp(t - st.e_ref, -kMaxToleranceOffset, 0));
}
inline ReservoirSettings previous_default_settings(std::span<const float> positions) {
  const Reservoir res(positions);
  return previous_default_settings(res.stats());
}

}  // namespace meshbits::testing
