// meshbits: procedural noise graph evaluation (include/meshbits/fracture/noise.hpp).
//
// Gradient noise is GLM's glm::perlin / glm::simplex (Gustavson's GLSL ports); seeds shift the
// domain inside GLM's 289-periodic permutation lattice. Value and cellular (Worley 1996) noise
// hash integer lattice coordinates with a 32-bit integer mixer, so results are identical on every
// platform up to float rounding.
#include "meshbits/fracture/noise.hpp"

#include "noise_internal.hpp"
#include "noise_ops.hpp"

#include <glm/gtc/noise.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <vector>

namespace meshbits {

namespace {

struct P3 {
  float x, y, z;
};

uint32_t mix32(uint32_t x) {
  // "lowbias32" integer finalizer: every input bit affects every output bit.
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

uint32_t hash3(int32_t x, int32_t y, int32_t z, uint32_t seed) {
  uint32_t h = mix32(seed ^ 0x9e3779b9U);
  h = mix32(h ^ static_cast<uint32_t>(x));
  h = mix32(h ^ static_cast<uint32_t>(y));
  h = mix32(h ^ static_cast<uint32_t>(z));
  return h;
}

// [0,1) from the top 24 bits.
float unit(uint32_t h) { return static_cast<float>(h >> 8) * (1.0f / 16777216.0f); }

// Sources see coordinates in [-1e6, 1e6] (NaN as 0): keeps float->int conversion defined and GLM's
// lattice arithmetic finite whatever a hostile graph does to the domain.
constexpr float kCoordLimit = 1.0e6f;
float safe(float v) {
  if (!(v == v)) return 0.0f;
  return std::clamp(v, -kCoordLimit, kCoordLimit);
}

int32_t ifloor(float v) { return static_cast<int32_t>(std::floor(v)); }

float quintic(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }
float lerp(float a, float b, float t) { return a + (b - a) * t; }

// Domain shift of the 289-periodic GLM lattice selected by the seed (per axis, 1/256 steps).
P3 seed_shift(uint32_t seed) {
  const float k = 289.0f / 16777216.0f;
  return {static_cast<float>(hash3(1, 0, 0, seed) >> 8) * k,
          static_cast<float>(hash3(0, 1, 0, seed) >> 8) * k,
          static_cast<float>(hash3(0, 0, 1, seed) >> 8) * k};
}

// glm::perlin(vec3)'s hash and gradient arithmetic, looked up. Its lattice values are
// integer-valued floats: mod289() of floor(p) is in [0, 289], and permute() (mod289 of
// (34x + 1)x) of an integer is again one, small, so their sums are exact and can be carried as
// ints. permute() of the integers in [-kPermuteRange, kPermuteRange) and the normalised gradient
// of the same integers are computed once with GLM's own expressions (componentwise float
// operations: the scalar lookup has the bits of GLM's vec4 arithmetic); any other argument
// (none occurs) falls back to those expressions.
constexpr int kPermuteRange = 2048;
struct PerlinTables {
  std::vector<int> permute;      // permute(i - kPermuteRange)
  std::vector<glm::vec3> grads;  // gradient(i - kPermuteRange)

  static float permute_formula(float x) { return glm::detail::permute(x); }
  // Lines "gx0 = ixy0 * T(1.0 / 7.0)" .. "g000 *= norm0.x" of glm::perlin(vec3), for one lane.
  static glm::vec3 gradient_formula(float h) {
    using T = float;
    const glm::vec4 ixy0(h);
    glm::vec4 gx0 = ixy0 * T(1.0 / 7.0);
    glm::vec4 gy0 = glm::fract(glm::floor(gx0) * T(1.0 / 7.0)) - T(0.5);
    gx0 = glm::fract(gx0);
    const glm::vec4 gz0 = glm::vec4(0.5) - glm::abs(gx0) - glm::abs(gy0);
    const glm::vec4 sz0 = glm::step(gz0, glm::vec4(0.0));
    gx0 -= sz0 * (glm::step(T(0), gx0) - T(0.5));
    gy0 -= sz0 * (glm::step(T(0), gy0) - T(0.5));
    glm::vec3 g(gx0.x, gy0.x, gz0.x);
    const glm::vec4 norm = glm::detail::taylorInvSqrt(glm::vec4(glm::dot(g, g)));
    g *= norm.x;
    return g;
  }
  PerlinTables() {
    permute.resize(2 * kPermuteRange);
    grads.resize(2 * kPermuteRange);
    for (int i = 0; i < 2 * kPermuteRange; ++i) {
      permute[static_cast<size_t>(i)] =
          static_cast<int>(permute_formula(static_cast<float>(i - kPermuteRange)));
      grads[static_cast<size_t>(i)] = gradient_formula(static_cast<float>(i - kPermuteRange));
    }
  }
  static bool in_table(int x) { return x >= -kPermuteRange && x < kPermuteRange; }
  int perm(int x) const {
    return in_table(x) ? permute[static_cast<size_t>(x + kPermuteRange)]
                       : static_cast<int>(permute_formula(static_cast<float>(x)));
  }
  glm::vec3 grad(int h) const {
    return in_table(h) ? grads[static_cast<size_t>(h + kPermuteRange)]
                       : gradient_formula(static_cast<float>(h));
  }
};

const PerlinTables& perlin_tables() {
  static const PerlinTables tables;  // thread-safe initialisation
  return tables;
}

}  // namespace

// glm::perlin(glm::vec3(x, y, z)) with the same bits (noise_internal.hpp): GLM's function with
// the lattice hashing and gradients looked up (PerlinTables), ~3x faster.
float perlin3(float x, float y, float z) {
  using T = float;
  const PerlinTables& t = perlin_tables();
  const glm::vec3 Position(x, y, z);
  glm::vec3 Pi0 = glm::floor(Position);
  glm::vec3 Pi1 = Pi0 + T(1);
  Pi0 = glm::detail::mod289(Pi0);
  Pi1 = glm::detail::mod289(Pi1);
  const glm::vec3 Pf0 = glm::fract(Position);
  const glm::vec3 Pf1 = Pf0 - T(1);
  // Integers in [0, 289] (see PerlinTables): the float sums below are these int sums.
  const int x0 = static_cast<int>(Pi0.x), x1 = static_cast<int>(Pi1.x);
  const int y0 = static_cast<int>(Pi0.y), y1 = static_cast<int>(Pi1.y);
  const int z0 = static_cast<int>(Pi0.z), z1 = static_cast<int>(Pi1.z);
  // ixy = permute(permute(ix) + iy) with ix = (x0, x1, x0, x1), iy = (y0, y0, y1, y1).
  const int px0 = t.perm(x0), px1 = t.perm(x1);
  const int h00 = t.perm(px0 + y0), h10 = t.perm(px1 + y0), h01 = t.perm(px0 + y1),
            h11 = t.perm(px1 + y1);
  // ixy0 = permute(ixy + iz0), ixy1 = permute(ixy + iz1), then their gradients.
  const glm::vec3 g000 = t.grad(t.perm(h00 + z0)), g100 = t.grad(t.perm(h10 + z0)),
                  g010 = t.grad(t.perm(h01 + z0)), g110 = t.grad(t.perm(h11 + z0));
  const glm::vec3 g001 = t.grad(t.perm(h00 + z1)), g101 = t.grad(t.perm(h10 + z1)),
                  g011 = t.grad(t.perm(h01 + z1)), g111 = t.grad(t.perm(h11 + z1));

  const T n000 = glm::dot(g000, Pf0);
  const T n100 = glm::dot(g100, glm::vec3(Pf1.x, Pf0.y, Pf0.z));
  const T n010 = glm::dot(g010, glm::vec3(Pf0.x, Pf1.y, Pf0.z));
  const T n110 = glm::dot(g110, glm::vec3(Pf1.x, Pf1.y, Pf0.z));
  const T n001 = glm::dot(g001, glm::vec3(Pf0.x, Pf0.y, Pf1.z));
  const T n101 = glm::dot(g101, glm::vec3(Pf1.x, Pf0.y, Pf1.z));
  const T n011 = glm::dot(g011, glm::vec3(Pf0.x, Pf1.y, Pf1.z));
  const T n111 = glm::dot(g111, Pf1);

  const glm::vec3 fade_xyz = glm::detail::fade(Pf0);
  const glm::vec4 n_z =
      glm::mix(glm::vec4(n000, n100, n010, n110), glm::vec4(n001, n101, n011, n111), fade_xyz.z);
  const glm::vec2 n_yz = glm::mix(glm::vec2(n_z.x, n_z.y), glm::vec2(n_z.z, n_z.w), fade_xyz.y);
  const T n_xyz = glm::mix(n_yz.x, n_yz.y, fade_xyz.x);
  return T(2.2) * n_xyz;
}

namespace {

// Gradient noise at p shifted by the seed's domain shift `s` (seed_shift()).
float gradient_shifted(bool simplex, P3 p, P3 s, bool is3d) {
  if (is3d) {
    const glm::vec3 q(p.x + s.x, p.y + s.y, p.z + s.z);
    return simplex ? glm::simplex(q) : perlin3(q.x, q.y, q.z);
  }
  const glm::vec2 q(p.x + s.x, p.y + s.y);
  return simplex ? glm::simplex(q) : glm::perlin(q);
}

float gradient(bool simplex, P3 p, uint32_t seed, bool is3d) {
  // The shift of the last seed this thread used (a graph's sources are evaluated over and over).
  thread_local uint32_t last_seed = 0;
  thread_local P3 last_shift = seed_shift(0);
  if (seed != last_seed) last_shift = seed_shift(seed), last_seed = seed;
  return gradient_shifted(simplex, p, last_shift, is3d);
}

float value_noise(P3 p, uint32_t seed, bool is3d) {
  const int32_t ix = ifloor(p.x), iy = ifloor(p.y);
  const float fx = quintic(p.x - std::floor(p.x)), fy = quintic(p.y - std::floor(p.y));
  auto v = [&](int32_t dx, int32_t dy, int32_t z) {
    return unit(hash3(ix + dx, iy + dy, z, seed)) * 2.0f - 1.0f;
  };
  if (!is3d) return lerp(lerp(v(0, 0, 0), v(1, 0, 0), fx), lerp(v(0, 1, 0), v(1, 1, 0), fx), fy);
  const int32_t iz = ifloor(p.z);
  const float fz = quintic(p.z - std::floor(p.z));
  const float a = lerp(lerp(v(0, 0, iz), v(1, 0, iz), fx), lerp(v(0, 1, iz), v(1, 1, iz), fx), fy);
  const float b =
      lerp(lerp(v(0, 0, iz + 1), v(1, 0, iz + 1), fx), lerp(v(0, 1, iz + 1), v(1, 1, iz + 1), fx), fy);
  return lerp(a, b, fz);
}

// F1 and F2 (Euclidean, cell units) with one jittered feature point per unit cell, searched in
// the 3x3(x3) neighbourhood.
void worley(P3 p, uint32_t seed, bool is3d, float* f1, float* f2) {
  const int32_t ix = ifloor(p.x), iy = ifloor(p.y), iz = is3d ? ifloor(p.z) : 0;
  float d1 = std::numeric_limits<float>::max(), d2 = d1;
  const int32_t zr = is3d ? 1 : 0;
  for (int32_t dz = -zr; dz <= zr; ++dz) {
    for (int32_t dy = -1; dy <= 1; ++dy) {
      for (int32_t dx = -1; dx <= 1; ++dx) {
        const int32_t cx = ix + dx, cy = iy + dy, cz = iz + dz;
        const uint32_t h = hash3(cx, cy, cz, seed);
        const float fx = static_cast<float>(cx) + unit(h) - p.x;
        const float fy = static_cast<float>(cy) + unit(mix32(h ^ 0x68bc21ebU)) - p.y;
        const float fz = is3d ? static_cast<float>(cz) + unit(mix32(h ^ 0x02e5be93U)) - p.z : 0.0f;
        const float d = fx * fx + fy * fy + fz * fz;
        if (d < d1) {
          d2 = d1;
          d1 = d;
        } else if (d < d2) {
          d2 = d;
        }
      }
    }
  }
  *f1 = std::sqrt(d1);
  *f2 = std::sqrt(d2);
}

// Rz * Ry * Rx * p, angles in degrees; double inside so the rotation is exact to float rounding.
P3 rotate(P3 p, const std::array<float, 4>& deg) {
  const double k = 3.14159265358979323846 / 180.0;
  const double cx = std::cos(deg[0] * k), sx = std::sin(deg[0] * k);
  const double cy = std::cos(deg[1] * k), sy = std::sin(deg[1] * k);
  const double cz = std::cos(deg[2] * k), sz = std::sin(deg[2] * k);
  double x = p.x, y = p.y, z = p.z;
  double t = cx * y - sx * z;  // about x
  z = sx * y + cx * z;
  y = t;
  t = cy * x + sy * z;  // about y
  z = -sy * x + cy * z;
  x = t;
  t = cz * x - sz * y;  // about z
  y = sz * x + cz * y;
  x = t;
  float out[3] = {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)};
  return {out[0], out[1], out[2]};
}

struct Evaluator {
  const std::vector<NoiseNode>& nodes;
  bool is3d;

  float eval(size_t i, P3 p) const {
    const NoiseNode& n = nodes[i];
    auto in = [&](uint32_t j, P3 q) { return j < i ? eval(j, q) : 0.0f; };
    switch (n.op) {
      case NoiseOp::kPerlin:
      case NoiseOp::kSimplex:
        return gradient(n.op == NoiseOp::kSimplex, {safe(p.x), safe(p.y), safe(p.z)}, n.seed, is3d);
      case NoiseOp::kValue:
        return value_noise({safe(p.x), safe(p.y), safe(p.z)}, n.seed, is3d);
      case NoiseOp::kWorleyF1:
      case NoiseOp::kWorleyF2F1: {
        float f1 = 0, f2 = 0;
        worley({safe(p.x), safe(p.y), safe(p.z)}, n.seed, is3d, &f1, &f2);
        return n.op == NoiseOp::kWorleyF1 ? f1 : f2 - f1;
      }
      case NoiseOp::kLength:
        return std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
      case NoiseOp::kFbm:
      case NoiseOp::kRidged:
      case NoiseOp::kBillow: {
        // Octave i samples at p * lacunarity^i + i * kShift so that octaves do not all share the
        // lattice origin (gradient noise is 0 at every lattice point).
        static constexpr P3 kShift = {1.7f, 9.2f, 5.3f};
        float sum = 0, norm = 0, amp = 1, freq = 1;
        const uint32_t octaves = std::min<uint32_t>(n.octaves, 16);
        for (uint32_t o = 0; o < octaves; ++o) {
          const float fo = static_cast<float>(o);
          const P3 q = {p.x * freq + fo * kShift.x, p.y * freq + fo * kShift.y,
                        is3d ? p.z * freq + fo * kShift.z : p.z * freq};
          const float v = in(n.a, q);
          if (n.op == NoiseOp::kFbm) {
            sum += amp * v;
          } else if (n.op == NoiseOp::kRidged) {
            const float r = 1.0f - std::fabs(v);
            sum += amp * r * r;
          } else {
            sum += amp * (2.0f * std::fabs(v) - 1.0f);
          }
          norm += amp;
          amp *= n.p[1];
          freq *= n.p[0];
        }
        if (norm <= 0) return 0.0f;
        return n.op == NoiseOp::kRidged ? 2.0f * sum / norm - 1.0f : sum / norm;
      }
      case NoiseOp::kScale:
        return in(n.a, {p.x * n.p[0], p.y * n.p[1], p.z * n.p[2]});
      case NoiseOp::kOffset:
        return in(n.a, {p.x + n.p[0], p.y + n.p[1], p.z + n.p[2]});
      case NoiseOp::kRotate:
        return in(n.a, rotate(p, n.p));
      case NoiseOp::kWarp: {
        const float k = n.p[0];
        const float wx = in(n.b, p);
        const float wy = in(n.b, {p.x + 5.2f, p.y + 1.3f, p.z + 7.7f});
        const float wz = is3d ? in(n.b, {p.x + 1.7f, p.y + 9.2f, p.z + 3.1f}) : 0.0f;
        return in(n.a, {p.x + k * wx, p.y + k * wy, p.z + k * wz});
      }
      case NoiseOp::kAdd: return in(n.a, p) + in(n.b, p);
      case NoiseOp::kMultiply: return in(n.a, p) * in(n.b, p);
      case NoiseOp::kMin: return std::min(in(n.a, p), in(n.b, p));
      case NoiseOp::kMax: return std::max(in(n.a, p), in(n.b, p));
      case NoiseOp::kAbs: return std::fabs(in(n.a, p));
      case NoiseOp::kClamp: {
        // min/max rather than std::clamp: an unvalidated lo > hi must not be UB.
        return std::min(std::max(in(n.a, p), n.p[0]), n.p[1]);
      }
      case NoiseOp::kRemap: {
        const float d = n.p[1] - n.p[0];
        if (d == 0) return n.p[2];
        return n.p[2] + (in(n.a, p) - n.p[0]) / d * (n.p[3] - n.p[2]);
      }
      case NoiseOp::kConstant: return n.p[0];
    }
    return 0.0f;
  }
};

float finite_or_zero(float v) { return std::isfinite(v) ? v : 0.0f; }

// Evaluator::eval over n points at once (structure of arrays): node by node instead of point by
// point, so the graph is walked once per batch and each node's loop runs over plain arrays. Every
// point gets exactly the float operations Evaluator::eval gives it (same expressions, same
// order: the results are bit-identical, tested on random graphs in noise_test.cpp).
class BatchEvaluator {
 public:
  BatchEvaluator(const std::vector<NoiseNode>& nodes, bool is3d, size_t n)
      : nodes_(nodes), is3d_(is3d), n_(n), shift_(nodes.size()) {
    for (size_t i = 0; i < nodes.size(); ++i)
      if (nodes[i].op == NoiseOp::kPerlin || nodes[i].op == NoiseOp::kSimplex)
        shift_[i] = seed_shift(nodes[i].seed);
  }

  // out[k] = node i at (x[k], y[k], z[k]), k < n.
  void eval(size_t i, const float* x, const float* y, const float* z, float* out, size_t depth) {
    const NoiseNode& nd = nodes_[i];
    const size_t n = n_;
    // A child reference that is not earlier in the list reads as 0, as in Evaluator::eval.
    auto in = [&](uint32_t j, const float* qx, const float* qy, const float* qz, float* o) {
      if (j < i)
        eval(j, qx, qy, qz, o, depth + 1);
      else
        std::fill(o, o + n, 0.0f);
    };
    switch (nd.op) {
      case NoiseOp::kPerlin:
      case NoiseOp::kSimplex: {
        const bool simplex = nd.op == NoiseOp::kSimplex;
        const P3 sh = shift_[i];
        for (size_t k = 0; k < n; ++k)
          out[k] = gradient_shifted(simplex, {safe(x[k]), safe(y[k]), safe(z[k])}, sh, is3d_);
        return;
      }
      case NoiseOp::kValue:
        for (size_t k = 0; k < n; ++k) out[k] = value_noise({safe(x[k]), safe(y[k]), safe(z[k])}, nd.seed, is3d_);
        return;
      case NoiseOp::kWorleyF1:
      case NoiseOp::kWorleyF2F1:
        for (size_t k = 0; k < n; ++k) {
          float f1 = 0, f2 = 0;
          worley({safe(x[k]), safe(y[k]), safe(z[k])}, nd.seed, is3d_, &f1, &f2);
          out[k] = nd.op == NoiseOp::kWorleyF1 ? f1 : f2 - f1;
        }
        return;
      case NoiseOp::kLength:
        for (size_t k = 0; k < n; ++k) out[k] = std::sqrt(x[k] * x[k] + y[k] * y[k] + z[k] * z[k]);
        return;
      case NoiseOp::kFbm:
      case NoiseOp::kRidged:
      case NoiseOp::kBillow: {
        static constexpr P3 kShift = {1.7f, 9.2f, 5.3f};
        float* qx = slot(depth, 0);
        float* qy = slot(depth, 1);
        float* qz = slot(depth, 2);
        float* v = slot(depth, 3);
        std::fill(out, out + n, 0.0f);  // the sums
        float norm = 0, amp = 1, freq = 1;
        const uint32_t octaves = std::min<uint32_t>(nd.octaves, 16);
        for (uint32_t o = 0; o < octaves; ++o) {
          const float fo = static_cast<float>(o);
          for (size_t k = 0; k < n; ++k) {
            qx[k] = x[k] * freq + fo * kShift.x;
            qy[k] = y[k] * freq + fo * kShift.y;
            qz[k] = is3d_ ? z[k] * freq + fo * kShift.z : z[k] * freq;
          }
          in(nd.a, qx, qy, qz, v);
          if (nd.op == NoiseOp::kFbm) {
            for (size_t k = 0; k < n; ++k) out[k] += amp * v[k];
          } else if (nd.op == NoiseOp::kRidged) {
            for (size_t k = 0; k < n; ++k) {
              const float r = 1.0f - std::fabs(v[k]);
              out[k] += amp * r * r;
            }
          } else {
            for (size_t k = 0; k < n; ++k) out[k] += amp * (2.0f * std::fabs(v[k]) - 1.0f);
          }
          norm += amp;
          amp *= nd.p[1];
          freq *= nd.p[0];
        }
        if (norm <= 0) {
          std::fill(out, out + n, 0.0f);
        } else if (nd.op == NoiseOp::kRidged) {
          for (size_t k = 0; k < n; ++k) out[k] = 2.0f * out[k] / norm - 1.0f;
        } else {
          for (size_t k = 0; k < n; ++k) out[k] = out[k] / norm;
        }
        return;
      }
      case NoiseOp::kScale:
      case NoiseOp::kOffset:
      case NoiseOp::kRotate: {
        float* qx = slot(depth, 0);
        float* qy = slot(depth, 1);
        float* qz = slot(depth, 2);
        for (size_t k = 0; k < n; ++k) {
          P3 q;
          if (nd.op == NoiseOp::kScale)
            q = {x[k] * nd.p[0], y[k] * nd.p[1], z[k] * nd.p[2]};
          else if (nd.op == NoiseOp::kOffset)
            q = {x[k] + nd.p[0], y[k] + nd.p[1], z[k] + nd.p[2]};
          else
            q = rotate({x[k], y[k], z[k]}, nd.p);
          qx[k] = q.x, qy[k] = q.y, qz[k] = q.z;
        }
        in(nd.a, qx, qy, qz, out);
        return;
      }
      case NoiseOp::kWarp: {
        const float kw = nd.p[0];
        float* qx = slot(depth, 0);
        float* qy = slot(depth, 1);
        float* qz = slot(depth, 2);
        float* wx = slot(depth, 3);
        float* wy = slot(depth, 4);
        float* wz = slot(depth, 5);
        in(nd.b, x, y, z, wx);
        for (size_t k = 0; k < n; ++k) qx[k] = x[k] + 5.2f, qy[k] = y[k] + 1.3f, qz[k] = z[k] + 7.7f;
        in(nd.b, qx, qy, qz, wy);
        if (is3d_) {
          for (size_t k = 0; k < n; ++k) qx[k] = x[k] + 1.7f, qy[k] = y[k] + 9.2f, qz[k] = z[k] + 3.1f;
          in(nd.b, qx, qy, qz, wz);
        } else {
          std::fill(wz, wz + n, 0.0f);
        }
        for (size_t k = 0; k < n; ++k)
          qx[k] = x[k] + kw * wx[k], qy[k] = y[k] + kw * wy[k], qz[k] = z[k] + kw * wz[k];
        in(nd.a, qx, qy, qz, out);
        return;
      }
      case NoiseOp::kAdd:
      case NoiseOp::kMultiply:
      case NoiseOp::kMin:
      case NoiseOp::kMax: {
        float* b = slot(depth, 0);
        in(nd.a, x, y, z, out);
        in(nd.b, x, y, z, b);
        for (size_t k = 0; k < n; ++k) {
          const float a = out[k];
          out[k] = nd.op == NoiseOp::kAdd        ? a + b[k]
                   : nd.op == NoiseOp::kMultiply ? a * b[k]
                   : nd.op == NoiseOp::kMin      ? std::min(a, b[k])
                                                 : std::max(a, b[k]);
        }
        return;
      }
      case NoiseOp::kAbs:
        in(nd.a, x, y, z, out);
        for (size_t k = 0; k < n; ++k) out[k] = std::fabs(out[k]);
        return;
      case NoiseOp::kClamp:
        in(nd.a, x, y, z, out);
        for (size_t k = 0; k < n; ++k) out[k] = std::min(std::max(out[k], nd.p[0]), nd.p[1]);
        return;
      case NoiseOp::kRemap: {
        const float d = nd.p[1] - nd.p[0];
        if (d == 0) {
          std::fill(out, out + n, nd.p[2]);
          return;
        }
        in(nd.a, x, y, z, out);
        for (size_t k = 0; k < n; ++k) out[k] = nd.p[2] + (out[k] - nd.p[0]) / d * (nd.p[3] - nd.p[2]);
        return;
      }
      case NoiseOp::kConstant:
        std::fill(out, out + n, nd.p[0]);
        return;
    }
    std::fill(out, out + n, 0.0f);
  }

 private:
  static constexpr size_t kSlots = 6;  // arrays a node needs for itself (warp: q and w)
  // Array `s` of depth `depth` (n floats), kept for the batch: a node's children run one level
  // deeper, so they never overwrite what it is still reading.
  float* slot(size_t depth, size_t s) {
    if (depth >= scratch_.size()) scratch_.resize(depth + 1);
    std::vector<float>& v = scratch_[depth];
    if (v.empty()) v.resize(kSlots * n_);
    return v.data() + s * n_;
  }

  const std::vector<NoiseNode>& nodes_;
  bool is3d_;
  size_t n_;
  std::vector<P3> shift_;
  std::vector<std::vector<float>> scratch_;
};

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

const char* noise_op_name(NoiseOp op) {
  const NoiseOpInfo* info = noise_op_info(op);
  return info ? info->name : nullptr;
}

int noise_op_arity(NoiseOp op) {
  const NoiseOpInfo* info = noise_op_info(op);
  return info ? info->arity : -1;
}

double noise_cost(const NoiseGraph& graph) {
  std::vector<double> cost(graph.nodes.size(), 0.0);
  constexpr double kCap = 1e300;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const NoiseNode& n = graph.nodes[i];
    const double a = n.a < i ? cost[n.a] : 0.0, b = n.b < i ? cost[n.b] : 0.0;
    const NoiseOpInfo* info = noise_op_info(n.op);
    double c = a;  // an invalid op: as a unary one
    if (info && info->octaves)
      c = static_cast<double>(n.octaves) * a;
    else if (info)
      c = info->samples + (info->arity >= 1 ? a : 0.0) +
          (info->arity >= 2 ? info->second_input_weight * b : 0.0);
    cost[i] = std::min(c, kCap);
  }
  return cost.empty() ? 0.0 : cost.back();
}

double noise_operations(const NoiseGraph& graph) {
  std::vector<double> ops(graph.nodes.size(), 0.0);
  constexpr double kCap = 1e300;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const NoiseNode& n = graph.nodes[i];
    const NoiseOpInfo* info = noise_op_info(n.op);
    const int arity = info ? info->arity : -1;
    const double a = arity >= 1 && n.a < i ? ops[n.a] : 0.0,
                 b = arity >= 2 && n.b < i ? ops[n.b] : 0.0;
    double c = 1 + a + b;
    if (info && info->octaves)
      c = info->operations + static_cast<double>(std::min<uint32_t>(n.octaves, 16)) * a;
    else if (info)
      c = info->operations + a + info->second_input_weight * b;
    ops[i] = std::min(c, kCap);
  }
  return ops.empty() ? 0.0 : ops.back();
}

std::optional<NoiseIssue> find_noise_issue(const NoiseGraph& graph) {
  auto issue = [](size_t node, std::string field, std::string what) {
    return std::optional<NoiseIssue>(NoiseIssue{node, std::move(field), std::move(what)});
  };
  if (graph.nodes.empty()) return issue(SIZE_MAX, "", "the noise graph has no nodes (add a source such as perlin)");
  if (graph.nodes.size() > kMaxNoiseNodes)
    return issue(SIZE_MAX, "", std::to_string(graph.nodes.size()) + " nodes, more than the limit of " +
                                   std::to_string(kMaxNoiseNodes) + " (simplify the graph)");
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const NoiseNode& n = graph.nodes[i];
    const NoiseOpInfo* info = noise_op_info(n.op);
    if (!info) return issue(i, "type", "unknown op " + std::to_string(static_cast<int>(n.op)));
    const int arity = info->arity;
    if (arity >= 1 && n.a >= i) return issue(i, "input", "refers to node " + std::to_string(n.a) + ", not an earlier node");
    if (arity == 2 && n.b >= i) return issue(i, "b", "refers to node " + std::to_string(n.b) + ", not an earlier node");
    if (arity < 1 && n.a != 0) return issue(i, "input", "set on a node without inputs");
    if (arity < 2 && n.b != 0) return issue(i, "b", "set on a node with fewer inputs");
    if (!info->seeded && n.seed != 0) return issue(i, "seed", "only noise sources have a seed");
    if (!info->octaves && n.octaves != 0) return issue(i, "octaves", "only fbm/ridged/billow have octaves");
    const int used = noise_op_parameters(*info);
    for (size_t k = 0; k < 4; ++k) {
      const float v = n.p[k];
      if (!std::isfinite(v)) return issue(i, "p[" + std::to_string(k) + "]", "not finite");
      if (static_cast<int>(k) >= used && v != 0)
        return issue(i, "p[" + std::to_string(k) + "]", "unused parameter, must be 0");
    }
    auto out = [&](std::string field, double v, double lo, double hi) -> std::optional<NoiseIssue> {
      if (v >= lo && v <= hi) return std::nullopt;
      return issue(i, std::move(field), fmt(v) + " is out of range [" + fmt(lo) + ", " + fmt(hi) + "]");
    };
    std::optional<NoiseIssue> r;
    if (info->octaves && (r = out("octaves", n.octaves, 1, 16))) return r;
    for (size_t f = 0; f < info->field_count; ++f) {
      const NoiseField& field = info->fields[f];
      for (size_t k = 0; k < field.count; ++k) {
        const std::string name =
            field.count == 1 ? std::string(field.key) : std::string(field.key) + "[" + std::to_string(k) + "]";
        if ((r = out(name, n.p[field.first + k], field.lo, field.hi))) return r;
      }
    }
    // What a range per component cannot say.
    if (n.op == NoiseOp::kClamp && n.p[0] > n.p[1])
      return issue(i, "min", fmt(n.p[0]) + " is above max " + fmt(n.p[1]) + " (swap them)");
    if (n.op == NoiseOp::kRemap && n.p[0] == n.p[1])
      return issue(i, "from", "the range is empty (give two different values)");
  }
  const double cost = noise_cost(graph);
  if (cost > kMaxNoiseCost)
    return issue(SIZE_MAX, "", "evaluation costs " + fmt(cost) + " source samples per point, more than the limit of " +
                                   fmt(kMaxNoiseCost) + " (use fewer octaves or less nesting)");
  const double ops = noise_operations(graph);
  if (ops > kMaxNoiseOperations)
    return issue(
        SIZE_MAX, "",
        "evaluation takes " + fmt(ops) + " node evaluations per point, more than the limit " +
            "kMaxNoiseOperations = " + std::to_string(static_cast<uint64_t>(kMaxNoiseOperations)) +
            " (a node shared by many inputs counts once per use: share less)");
  return std::nullopt;
}

Result<void> validate_noise_graph(const NoiseGraph& graph, const std::string& path) {
  const std::optional<NoiseIssue> issue = find_noise_issue(graph);
  if (!issue) return {};
  std::string where = path;
  if (issue->node != SIZE_MAX) {
    const char* name = noise_op_name(graph.nodes[issue->node].op);
    where += " (node " + std::to_string(issue->node) + (name ? std::string(", ") + name : "") + ")";
  }
  if (!issue->field.empty()) where += "." + issue->field;
  return Result<void>(Status::kInvalidArgument, where + ": " + issue->what);
}

float eval_noise(const NoiseGraph& graph, float x, float y) {
  if (graph.nodes.empty()) return 0.0f;
  const Evaluator e{graph.nodes, false};
  return finite_or_zero(e.eval(graph.nodes.size() - 1, {x, y, 0.0f}));
}

float eval_noise(const NoiseGraph& graph, float x, float y, float z) {
  if (graph.nodes.empty()) return 0.0f;
  const Evaluator e{graph.nodes, true};
  return finite_or_zero(e.eval(graph.nodes.size() - 1, {x, y, z}));
}

namespace {

// The batch forms: `dims` (2 or 3) floats per point in `points`; 2D points get z = 0, as the
// scalar eval_noise(graph, x, y).
void eval_batch(const NoiseGraph& graph, std::span<const float> points, size_t dims, std::span<float> out) {
  assert(points.size() == out.size() * dims);
  const size_t n = out.size();
  if (n == 0) return;
  if (graph.nodes.empty()) {
    std::fill(out.begin(), out.end(), 0.0f);
    return;
  }
  std::vector<float> soa(3 * n, 0.0f);  // x, y, z arrays
  for (size_t k = 0; k < n; ++k)
    for (size_t a = 0; a < dims; ++a) soa[a * n + k] = points[dims * k + a];
  BatchEvaluator e(graph.nodes, dims == 3, n);
  e.eval(graph.nodes.size() - 1, soa.data(), soa.data() + n, soa.data() + 2 * n, out.data(), 0);
  for (float& v : out) v = finite_or_zero(v);
}

}  // namespace

void eval_noise(const NoiseGraph& graph, std::span<const float> xyz, std::span<float> out) {
  eval_batch(graph, xyz, 3, out);
}

void eval_noise_2d(const NoiseGraph& graph, std::span<const float> xy, std::span<float> out) {
  eval_batch(graph, xy, 2, out);
}

}  // namespace meshbits
