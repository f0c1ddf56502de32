// meshbits: noise validation detail shared by src/fracture/noise.cpp and
// src/fracture/recipe_json.cpp (which maps a node index back to its JSON path), and the noise
// sources' fast paths. Not installed.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "meshbits/fracture/noise.hpp"

namespace meshbits {

struct NoiseIssue {
  size_t node;        // index of the offending node, SIZE_MAX for the whole graph
  std::string field;  // JSON field name ("octaves", "scale[1]"), may be empty
  std::string what;   // what is wrong (and what to do)
};

// First problem validate_noise_graph() would report, or nullopt. O(nodes).
std::optional<NoiseIssue> find_noise_issue(const NoiseGraph& graph);

// glm::perlin(glm::vec3(x, y, z)), the same bits for every finite input (tests/fracture/
// noise_test.cpp compares them), about 3x faster: the lattice hashing and the gradients are
// looked up. Thread-safe.
float perlin3(float x, float y, float z);

}  // namespace meshbits
