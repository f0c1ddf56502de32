// meshbits: per-vertex ambient occlusion (AO), baked by ray tracing with Embree 3.
//
// Definition (normative; docs/ao.md has the derivations and measurements):
// - AO of a vertex = fraction of cosine-weighted hemisphere rays around its normal that escape
//   the scene: 1 = unoccluded, 0 = fully occluded. This is 4x the per-vertex "quality" of
//   MeshLab's ambient-occlusion filter, so values are comparable with it.
// - Vertices with bit-identical float32 positions form one *position group*; a group has one
//   normal and one AO, so welded and duplicated seam vertices get identical values. The normal is
//   the area-weighted average of the faces that use any vertex of the group (sum of the faces'
//   cross products), computed exactly enough that the result does not depend on vertex order,
//   triangle order or the rotation of a triangle's corners.
// - Vertices used by no drawn face, and groups whose faces all have zero area (or cancel), have
//   no hemisphere: AO = 1.
// - Geometry is two-sided (no back-face culling). A ray starts at the vertex moved along its
//   normal by `bias` x the scene's bounding-box diagonal and is occluded by any hit closer than
//   `max_distance` x diagonal (infinite by default).
// - Scenes: Mesh::instances place triangle ranges in the world (glTF node transforms; an empty
//   list means one identity instance over all triangles). The scene is traced as placed, every
//   instance in world space, normals transformed by the inverse transpose (mirroring transforms
//   keep normals outward, as glTF's winding rule says). Triangles no instance draws are not in
//   the scene. A group drawn by several placements (distinct transforms) gets the AVERAGE of its
//   AO over those placements, each traced with the full ray count; instances with bit-identical
//   transforms are one placement (their faces share the normal).
// - Sampling: ray i of n uses point i of a Fibonacci lattice, a low-discrepancy set, rotated
//   (Cranley-Patterson) by a per-group shift derived from `seed`, the group's position bits and
//   the placement's transform bits, mapped to the cosine-weighted hemisphere (Malley: uniform
//   disc point lifted); AoHemisphereSampler below has the exact formula. The shift never depends
//   on vertex indices, so AO is the same for any vertex order, any thread count and every run.
//
// Implemented in src/ao/bake_ao_embree.cpp (Embree 3 + TBB); this header needs only the standard
// library.
#pragma once

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <vector>

#include "meshbits/core/bit_cast.hpp"
#include "meshbits/core/mesh.hpp"
#include "meshbits/core/status.hpp"

namespace meshbits {

// Ray-count presets. RMS error against a 4096-ray reference, in 6-bit steps (1/63): 0.80 at
// kAoRaysFast and 0.28 at kAoRaysDefault on the Stanford bunny, 1.05 and 0.37 on the armadillo
// (docs/ao.md has the table; error falls roughly as rays^-0.75).
inline constexpr uint32_t kAoRaysFast = 64;
inline constexpr uint32_t kAoRaysDefault = 256;
inline constexpr uint32_t kAoRaysExact = 1024;
inline constexpr uint32_t kAoMaxRays = 1u << 20;

// Largest accepted AoOptions::bias and max_distance (x bbox diagonal): an origin one diagonal off
// the surface is outside the scene already, and beyond these values the ray arithmetic in float32
// overflows.
inline constexpr float kAoMaxBias = 1.0f;
inline constexpr float kAoMaxDistance = 1e6f;

struct AoOptions {
  uint32_t rays = kAoRaysDefault;  // rays per vertex group and placement, 1..kAoMaxRays
  uint64_t seed = 0;               // same seed, same mesh -> same output bits
  float bias = 1e-4f;      // ray origin offset along the normal, x bbox diagonal; 0..kAoMaxBias
  float max_distance = 0;  // occluders farther than this x bbox diagonal are ignored;
                           // 0 = infinite
  unsigned threads = 0;    // worker threads, 0 = all available; never changes the result
  // Optional progress report: called on the thread that called bake_ao, at most about 10 times a
  // second, with the fraction of rays traced so far (0..1), and once with 1.0 at the end. Return
  // false to cancel: bake_ao then stops within a few milliseconds and returns kCancelled. It must
  // not throw and not call bake_ao itself.
  std::function<bool(double done_fraction)> progress;
};

// Bake AO for every vertex of `mesh` (the definition above). Output: one value in [0, 1] per
// vertex of Mesh::positions, in vertex order; exactly 0 or 1 when every ray is occluded or none.
// Deterministic: the output bits depend only on the mesh geometry (not on vertex or triangle
// order), the options other than `threads`/`progress`, and the Embree build and CPU ISA.
// Cost: rays x (vertex groups x placements drawing them) rays traced in packets of 16 with TBB
// over vertex groups (sequential below ~32k rays); plus an Embree BVH build (medium quality) of
// the placed scene, O(triangles) memory (~100 bytes per triangle). Thread-safe: concurrent calls
// are independent.
// Errors: kInvalidArgument (rays outside 1..kAoMaxRays, bias outside 0..kAoMaxBias,
// max_distance outside 0..kAoMaxDistance, NaN), kInvalidMesh (positions not a multiple of 3 floats,
// a non-finite coordinate, an index out of range, an instance range outside the triangles, a
// non-finite transform, or Embree rejecting the geometry), kUnsupported (a singular instance
// transform, Embree could not start on this CPU, or out of memory), kCancelled (the progress
// callback returned false). A mesh without triangles is valid: every vertex is unoccluded (AO = 1).
Result<std::vector<float>> bake_ao(const Mesh& mesh, const AoOptions& options = {});

// Fixed-point AO as stored in the AO record: round((2^bits - 1) * ao), bits in 1..16. Values
// outside [0, 1] are clamped; NaN gives 0. |dequantize_ao(quantize_ao(a, b), b) - a| <= half a
// step (0.5 / (2^b - 1)) for a in [0, 1], and quantize_ao(dequantize_ao(q, b), b) == q.
inline uint32_t quantize_ao(float ao, unsigned bits) {
  assert(bits >= 1 && bits <= 16);
  const double max = static_cast<double>((1u << bits) - 1);
  if (!(ao > 0)) return 0;  // also NaN
  if (ao >= 1) return (1u << bits) - 1;
  return static_cast<uint32_t>(std::floor(max * static_cast<double>(ao) + 0.5));
}

// q / (2^bits - 1) as float; q must be <= 2^bits - 1.
inline float dequantize_ao(uint32_t q, unsigned bits) {
  assert(bits >= 1 && bits <= 16 && q <= (1u << bits) - 1);
  return static_cast<float>(static_cast<double>(q) / static_cast<double>((1u << bits) - 1));
}

// ---------------------------------------------------------------------------------------------
// The sampling bake_ao uses, exposed so that tools, tests and benchmarks can trace exactly the
// same directions. Everything below is deterministic, allocation-free per ray, and bit-identical
// on every call.

// 64-bit mixing function (SplitMix64 finalizer).
inline uint64_t ao_mix64(uint64_t h) {
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ull;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebull;
  h ^= h >> 31;
  return h;
}

// Sampling key of a vertex group: from the seed, the group's float32 position bits (local space)
// and the placement key (0 for the identity transform, else a hash of the transform's bits).
inline uint64_t ao_group_key(uint64_t seed, const float position[3], uint64_t placement_key) {
  const uint64_t x = meshbits::bit_cast<uint32_t>(position[0]);
  const uint64_t y = meshbits::bit_cast<uint32_t>(position[1]);
  const uint64_t z = meshbits::bit_cast<uint32_t>(position[2]);
  uint64_t h = ao_mix64(seed ^ 0x6a09e667f3bcc909ull);
  h = ao_mix64(h ^ (x | (y << 32)));
  h = ao_mix64(h ^ z);
  return ao_mix64(h ^ placement_key);
}

// Placement key of a column-major 4x4 transform: 0 for the exact identity.
inline uint64_t ao_placement_key(const float transform[16]) {
  static constexpr float kIdentity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  bool identity = true;
  uint64_t h = 0x243f6a8885a308d3ull;
  for (int i = 0; i < 16; ++i) {
    identity = identity && meshbits::bit_cast<uint32_t>(transform[i]) ==
                               meshbits::bit_cast<uint32_t>(kIdentity[i]);
    h = ao_mix64(h ^ meshbits::bit_cast<uint32_t>(transform[i]));
  }
  return identity ? 0 : (h | 1);
}

// The n hemisphere directions of one vertex group. Construct once per ray count n (O(n) table,
// 12 bytes per ray); directions() is then a few multiplies and two square roots per ray.
// Point set: the Fibonacci lattice (i / n, frac(i / golden ratio)), i = 0..n-1 (the "sunflower"
// spiral once mapped to the disc), randomised per group by a Cranley-Patterson rotation by
// (s1 / n, s2), so every point is uniform on the unit square (unbiased) and the lattice structure
// is kept. Mapped to the cosine-weighted hemisphere around the unit normal N (Malley: uniform
// disc point lifted), with tangents T, B from N (Duff et al. 2017, "Building an Orthonormal
// Basis, Revisited"). For a group with key k:
//   s1 = (k >> 40) / 2^24,  s2 = ((k >> 16) & 0xffffff) / 2^24
//   a  = (i + s1) / n  (below 1),   phi = 2 pi (frac(i / golden ratio) + s2)
//   d  = sqrt(a) cos(phi) T + sqrt(a) sin(phi) B + sqrt(1 - a) N       (pdf cos(theta) / pi)
// with cos/sin(phi) evaluated by the angle-sum formula from float tables, so n . d >= 2^-12.
// Measured (docs/ao.md): ~7% lower RMS error than Cranley-Patterson-rotated Hammersley points at
// the same ray count, ~4x lower than independent random rays at 256 rays.
class AoHemisphereSampler {
 public:
  explicit AoHemisphereSampler(uint32_t n) : n_(n), u_(n), c_(n), s_(n) {
    assert(n >= 1);
    constexpr double kInvGolden = 0.61803398874989484820;  // 1 / golden ratio
    for (uint32_t i = 0; i < n; ++i) {
      u_[i] = static_cast<float>(static_cast<double>(i) / n);
      double v = static_cast<double>(i) * kInvGolden;
      v -= std::floor(v);
      c_[i] = static_cast<float>(std::cos(2 * std::numbers::pi * v));
      s_[i] = static_cast<float>(std::sin(2 * std::numbers::pi * v));
    }
  }

  uint32_t size() const { return n_; }

  // Per-group state: shift and tangent frame.
  struct Frame {
    float s1;                // radial shift, already divided by n
    float cs, ss;            // cos/sin of the angular shift
    float t[3], b[3], n[3];  // tangent, bitangent, normal
  };

  Frame frame(uint64_t key, const float normal[3]) const {
    Frame f{};
    f.s1 = static_cast<float>(static_cast<double>(key >> 40) * 0x1p-24 / n_);
    const double s2 = static_cast<double>((key >> 16) & 0xffffffu) * 0x1p-24;
    f.cs = static_cast<float>(std::cos(2 * std::numbers::pi * s2));
    f.ss = static_cast<float>(std::sin(2 * std::numbers::pi * s2));
    const float nx = normal[0], ny = normal[1], nz = normal[2];
    const float sign = std::copysign(1.0f, nz);
    const float a = -1.0f / (sign + nz);
    const float b = nx * ny * a;
    f.t[0] = 1.0f + sign * nx * nx * a;
    f.t[1] = sign * b;
    f.t[2] = -sign * nx;
    f.b[0] = b;
    f.b[1] = sign + ny * ny * a;
    f.b[2] = -ny;
    f.n[0] = nx;
    f.n[1] = ny;
    f.n[2] = nz;
    return f;
  }

  // Directions first .. first + count - 1 (first + count <= n) into x[], y[], z[] (SoA).
  void directions(const Frame& f, uint32_t first, uint32_t count, float* x, float* y,
                  float* z) const {
    assert(first + count <= n_);
    const float* u = u_.data() + first;
    const float* c = c_.data() + first;
    const float* s = s_.data() + first;
    for (uint32_t j = 0; j < count; ++j) {
      const float a = std::min(u[j] + f.s1, 0x1.fffffep-1f);  // (i + s1) / n < 1
      const float r = std::sqrt(a);
      const float h = std::sqrt(1.0f - a);
      const float dx = r * (c[j] * f.cs - s[j] * f.ss);
      const float dy = r * (s[j] * f.cs + c[j] * f.ss);
      x[j] = dx * f.t[0] + dy * f.b[0] + h * f.n[0];
      y[j] = dx * f.t[1] + dy * f.b[1] + h * f.n[1];
      z[j] = dx * f.t[2] + dy * f.b[2] + h * f.n[2];
    }
  }

 private:
  uint32_t n_;
  std::vector<float> u_, c_, s_;
};

// Unit normal of every vertex's position group (the definition above) for the identity
// placement (all triangles), in vertex order; (0, 0, 0) for vertices used by no face or whose
// group has zero total area. Same bits as bake_ao uses for a mesh with one identity instance.
// Errors as bake_ao for invalid meshes. Cost O(vertices + triangles), no Embree.
Result<std::vector<float>> ao_vertex_normals(const Mesh& mesh);

}  // namespace meshbits
