// meshbits fracture internals: the root of x in a union-find forest `parent` (path halving), used
// to group triangles into connected parts (prepare_mesh.cpp) and pieces (fragments.cpp).
#pragma once

#include <cstdint>
#include <vector>

namespace meshbits::fracture_detail {

inline uint32_t find_root(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

}  // namespace meshbits::fracture_detail
