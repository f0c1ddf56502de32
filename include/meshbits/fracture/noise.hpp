// meshbits: procedural noise graphs used by fracture recipes (planes, cylinders, volumetric cuts).
//
// A NoiseGraph is a small expression DAG stored as a node list in topological order: a node's
// inputs are nodes with a LOWER index, and the graph's value is the value of its LAST node. Every
// node maps a point p (2D or 3D) to a float:
//
//   sources     perlin, simplex (GLM gradient noise), value (lattice value noise), worley_f1,
//               worley_f2_f1 (cellular, one feature point per unit cell), length (|p|)
//   fractal     fbm, ridged, billow: octaves, lacunarity, gain over input `a`
//   domain      scale, offset, rotate, warp: change p, then evaluate input `a`
//   arithmetic  add, multiply, min, max (a, b); abs, clamp, remap (a); constant
//
// Parameters per op (NoiseNode::p, unused entries must be 0):
//   perlin/simplex/value/worley_*  seed
//   fbm/ridged/billow  octaves in [1,16]; p[0] lacunarity in [1,4]; p[1] gain in [0,1]
//   scale    p[0..2] per-axis factor > 0 (new p = p * s)
//   offset   p[0..2] (new p = p + o)
//   rotate   p[0..2] Euler angles in degrees, new p = Rz*Ry*Rx * p (x applied first)
//   warp     p[0] strength k: new p = p + k * (b(p), b(p + d1), b(p + d2)) with fixed d1, d2
//   clamp    p[0] lo, p[1] hi (lo <= hi)
//   remap    p[0],p[1] from-range (distinct), p[2],p[3] to-range: linear, not clamped
//   constant p[0] value
//
// Output ranges (1e6 random samples, tests/fracture/noise_test.cpp checks them): perlin 2D [-0.97, 0.94],
// 3D [-1.09, 1.13] (GLM's 3D Perlin is scaled by 2.2 and slightly exceeds 1), simplex and value
// in [-1, 1] (+-1%), worley_f1 and worley_f2_f1 in [0, 1.25] (cell units). Fractals are
// normalised by the sum of octave amplitudes: fbm stays within its source's range, billow
// (2|n| - 1) and ridged (2 (1 - |n|)^2 - 1) within [-1, 1] for sources with |n| <= 1. Cost on this machine (loaded): ~200-800 ns per gradient sample (GLM), ~4x less for
// value noise.
// Determinism: a graph's value depends only on the graph (seeds included) and the point; the
// same build gives bit-identical results on every call and thread. Across compilers results agree
// to float rounding (no fast-math, no FMA contraction assumed). Evaluation is thread-safe (pure).
//
// 2D evaluation runs the same graph with p = (x, y, 0) and 2D sources that read (x, y) only, so
// a 2D graph is a true 2D noise (cheaper than a slice of the 3D one). Domain ops act in 3D in both
// modes: a rotation about z keeps 2D points in the plane.
#pragma once

#include <cstddef>
#include <cstdint>
#include <array>
#include <span>
#include <string>
#include <vector>

#include "meshbits/core/status.hpp"

namespace meshbits {

// Stable numbering: the fracture record stores these values as 5-bit opcodes (docs/fracture.md).
enum class NoiseOp : uint8_t {
  kPerlin = 0,
  kSimplex = 1,
  kValue = 2,
  kWorleyF1 = 3,
  kWorleyF2F1 = 4,
  kLength = 5,
  kFbm = 6,
  kRidged = 7,
  kBillow = 8,
  kScale = 9,
  kOffset = 10,
  kRotate = 11,
  kWarp = 12,
  kAdd = 13,
  kMultiply = 14,
  kMin = 15,
  kMax = 16,
  kAbs = 17,
  kClamp = 18,
  kRemap = 19,
  kConstant = 20,
};
inline constexpr int kNoiseOpCount = 21;

// JSON / report name of an op ("perlin", "worley_f2_f1", ...); nullptr for an invalid value.
const char* noise_op_name(NoiseOp op);
// Number of node inputs (0, 1 or 2) an op reads; -1 for an invalid value.
int noise_op_arity(NoiseOp op);

struct NoiseNode {
  NoiseOp op = NoiseOp::kConstant;
  uint32_t a = 0;        // first input (node index < this node's), if arity >= 1
  uint32_t b = 0;        // second input (warp: the warp noise), if arity == 2
  uint32_t seed = 0;     // sources perlin/simplex/value/worley_*
  uint32_t octaves = 0;  // fbm/ridged/billow
  std::array<float, 4> p{};  // parameters, see the table above
  bool operator==(const NoiseNode&) const = default;
};

struct NoiseGraph {
  std::string name;              // optional, JSON only (not stored in the fracture record)
  std::vector<NoiseNode> nodes;  // topological order; the value is the last node's
  bool operator==(const NoiseGraph&) const = default;
};

inline constexpr size_t kMaxNoiseNodes = 256;
// Upper bound on source evaluations per point (fractal octaves multiply, warp costs 1 + 3x its
// warp input, worley counts as 4): a hostile record cannot make evaluation explode.
inline constexpr double kMaxNoiseCost = 4096.0;

// Upper bound on node evaluations per point (noise_operations()). kMaxNoiseCost bounds the source
// samples only; a record can share nodes, so a chain of add(x, x) over a constant would double the
// work with every node at no source cost. Equal to kMaxRecipeNoiseOperations (recipe.hpp): a
// graph above it could not be used by any cutter anyway.
inline constexpr double kMaxNoiseOperations = 33554432.0;

// Source evaluations one point costs (worley weighted 4), saturating; graph must be structurally
// valid (inputs < index). O(nodes).
double noise_cost(const NoiseGraph& graph);

// Node evaluations one point costs: every node of the graph expanded into a tree counts 1 each
// time it is evaluated (worley 4, as in noise_cost), so fractal octaves and warps multiply their
// inputs' counts. Unlike noise_cost() it is never 0 (constants and arithmetic count), which is what
// bounds the work of a recipe (recipe.hpp, kMaxRecipeNoiseWork). Saturates at 1e300; graph must be
// structurally valid (inputs < index). O(nodes), one allocation.
double noise_operations(const NoiseGraph& graph);

// Checks structure and parameter ranges: non-empty, <= kMaxNoiseNodes, valid ops, inputs
// < node index, unused fields zero, parameters finite and in the ranges above, cost <=
// kMaxNoiseCost, operations <= kMaxNoiseOperations. `path` prefixes messages, e.g. "noises[1]" ->
// "noises[1].nodes[3].gain: ...". Errors are kInvalidArgument. O(nodes).
Result<void> validate_noise_graph(const NoiseGraph& graph, const std::string& path = "noise");

// Value of the graph at a 2D / 3D point. The graph must have passed validate_noise_graph; an
// invalid graph never crashes (bad inputs read as 0) but its values are unspecified. Non-finite
// results are returned as 0. Cost: O(noise_cost(graph)) source evaluations, no allocation.
float eval_noise(const NoiseGraph& graph, float x, float y);
float eval_noise(const NoiseGraph& graph, float x, float y, float z);

// Batch forms: xyz holds 3 floats per point (xy 2, for the 2D value), out one float per point;
// they equal the scalar calls bit for bit and are faster (the graph is walked once per batch, each
// node looping over the points; rock_volume's cutters: 26-27 -> 19-20 ms on 2 threads). out.size() * 3 == xyz.size() (* 2 == xy.size()) is asserted. Allocates O(n * depth).
void eval_noise(const NoiseGraph& graph, std::span<const float> xyz, std::span<float> out);
void eval_noise_2d(const NoiseGraph& graph, std::span<const float> xy, std::span<float> out);

}  // namespace meshbits
