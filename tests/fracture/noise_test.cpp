// Noise graphs: determinism, seeds, value ranges, continuity, domain/arithmetic semantics and
// hostile graphs (include/meshbits/fracture/noise.hpp).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>
#include <vector>

#include <glm/gtc/noise.hpp>

#include "../../src/fracture/noise_internal.hpp"  // perlin3(), the fast path
#include "meshbits/fracture/noise.hpp"

namespace meshbits {
namespace {

NoiseNode source(NoiseOp op, uint32_t seed) {
  NoiseNode n;
  n.op = op;
  n.seed = seed;
  return n;
}

NoiseGraph single(NoiseOp op, uint32_t seed = 0) { return NoiseGraph{"", {source(op, seed)}}; }

NoiseGraph fractal(NoiseOp fop, NoiseOp src, uint32_t octaves, float lac = 2, float gain = 0.5f) {
  NoiseGraph g = single(src, 3);
  NoiseNode f;
  f.op = fop;
  f.a = 0;
  f.octaves = octaves;
  f.p = {lac, gain, 0, 0};
  g.nodes.push_back(f);
  return g;
}

std::vector<std::array<float, 3>> points(size_t n, float extent, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(-extent, extent);
  std::vector<std::array<float, 3>> p(n);
  for (auto& q : p) q = {d(rng), d(rng), d(rng)};
  return p;
}

constexpr NoiseOp kSources[] = {NoiseOp::kPerlin, NoiseOp::kSimplex, NoiseOp::kValue, NoiseOp::kWorleyF1,
                                NoiseOp::kWorleyF2F1};

TEST(Noise, Eval_SameGraphSameSeed_BitIdenticalValues) {
  const auto pts = points(2000, 10, 1);
  for (NoiseOp op : kSources) {
    const NoiseGraph a = single(op, 42), b = single(op, 42);
    for (const auto& p : pts) {
      ASSERT_EQ(std::bit_cast<uint32_t>(eval_noise(a, p[0], p[1], p[2])),
                std::bit_cast<uint32_t>(eval_noise(b, p[0], p[1], p[2])))
          << noise_op_name(op);
      ASSERT_EQ(std::bit_cast<uint32_t>(eval_noise(a, p[0], p[1])), std::bit_cast<uint32_t>(eval_noise(b, p[0], p[1])));
    }
  }
}

// perlin3() replaces glm::perlin(vec3) in the perlin source: a recipe's cutters (and so every
// fragment) must keep their bits. Every value equal, bit for bit, on the domains the sources see
// (|x| <= 1e6 plus the seed shift), at lattice points, near them and at multiples of 289.
TEST(Noise, Perlin3_EqualsGlmPerlinBitForBit) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> small(-3, 3), wide(-400, 700), huge(-1.0e6f, 1.0e6f + 289);
  size_t checked = 0, different = 0;
  auto check = [&](float x, float y, float z) {
    const float want = glm::perlin(glm::vec3(x, y, z)), got = perlin3(x, y, z);
    ++checked;
    if (std::bit_cast<uint32_t>(want) != std::bit_cast<uint32_t>(got)) ++different;
  };
  for (int i = 0; i < 200000; ++i) {
    check(small(rng), small(rng), small(rng));
    check(wide(rng), wide(rng), wide(rng));
    check(huge(rng), huge(rng), huge(rng));
  }
  for (int i = -600; i < 900; ++i)
    for (int j = -2; j <= 2; ++j) {
      const float f = static_cast<float>(i), g = static_cast<float>(j);
      check(f, g + 0.5f, 0.25f);
      check(f + 0.999f, 288.5f + g, 289.0f);
      check(f * 289.0f, -f * 289.0f + g, 1.0e6f);
      check(std::nextafter(f, -1e9f), std::nextafter(g, 1e9f), f * 0.5f);
    }
  EXPECT_EQ(different, 0u) << "of " << checked;
}

TEST(Noise, Eval_DifferentSeeds_DifferentValues) {
  const auto pts = points(2000, 10, 2);
  for (NoiseOp op : kSources) {
    for (bool is3d : {false, true}) {
      const NoiseGraph a = single(op, 1), b = single(op, 2);
      size_t differ = 0;
      for (const auto& p : pts) {
        const float va = is3d ? eval_noise(a, p[0], p[1], p[2]) : eval_noise(a, p[0], p[1]);
        const float vb = is3d ? eval_noise(b, p[0], p[1], p[2]) : eval_noise(b, p[0], p[1]);
        differ += std::fabs(va - vb) > 1e-3f;
      }
      EXPECT_GT(differ, pts.size() * 9 / 10) << noise_op_name(op) << (is3d ? " 3D" : " 2D");
    }
  }
}

struct Range {
  NoiseOp op;
  float lo, hi;  // documented bound
};

TEST(Noise, Sources_StayInDocumentedRanges_AndCoverThem) {
  const Range ranges[] = {{NoiseOp::kPerlin, -1.15f, 1.15f},  {NoiseOp::kSimplex, -1.02f, 1.02f},
                          {NoiseOp::kValue, -1.0f, 1.0f},     {NoiseOp::kWorleyF1, 0.0f, 1.25f},
                          {NoiseOp::kWorleyF2F1, 0.0f, 1.25f}};
  const auto pts = points(40000, 20, 3);
  for (const Range& r : ranges) {
    for (bool is3d : {false, true}) {
      const NoiseGraph g = single(r.op, 9);
      float lo = 1e9f, hi = -1e9f;
      for (const auto& p : pts) {
        const float v = is3d ? eval_noise(g, p[0], p[1], p[2]) : eval_noise(g, p[0], p[1]);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      EXPECT_GE(lo, r.lo) << noise_op_name(r.op) << (is3d ? " 3D" : " 2D");
      EXPECT_LE(hi, r.hi) << noise_op_name(r.op) << (is3d ? " 3D" : " 2D");
      // Not degenerate: the samples span at least half the documented range.
      EXPECT_GT(hi - lo, 0.5f * (r.hi - r.lo)) << noise_op_name(r.op) << (is3d ? " 3D" : " 2D");
    }
  }
}

TEST(Noise, Fractals_StayInMinusOneOne) {
  const auto pts = points(20000, 5, 4);
  for (NoiseOp f : {NoiseOp::kFbm, NoiseOp::kRidged, NoiseOp::kBillow}) {
    const NoiseGraph g = fractal(f, NoiseOp::kPerlin, 6, 2.0f, 0.6f);
    float lo = 1e9f, hi = -1e9f;
    for (const auto& p : pts) {
      const float v = eval_noise(g, p[0], p[1], p[2]);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    EXPECT_GE(lo, -1.15f) << noise_op_name(f);
    EXPECT_LE(hi, 1.15f) << noise_op_name(f);
    EXPECT_GT(hi - lo, 0.5f) << noise_op_name(f);
  }
}

// Lipschitz-style continuity: a step h changes the value by at most L*h. L from the noise's
// frequency content: gradient/value noise ~ a few per unit, Worley F1 is a distance (L = 1), an
// fBm of 5 octaves at lacunarity 2 is at most sum 2^i * 0.5^i * L0 ~ 5 L0.
TEST(Noise, Eval_IsContinuous) {
  struct Case {
    NoiseGraph g;
    float lipschitz;
  };
  const Case cases[] = {{single(NoiseOp::kPerlin, 5), 4.0f},
                        {single(NoiseOp::kSimplex, 5), 8.0f},
                        {single(NoiseOp::kValue, 5), 8.0f},
                        {single(NoiseOp::kWorleyF1, 5), 1.01f},
                        {fractal(NoiseOp::kFbm, NoiseOp::kPerlin, 5), 20.0f}};
  const auto pts = points(5000, 8, 6);
  const float h = 1e-3f;
  for (const Case& c : cases) {
    float worst = 0;
    for (const auto& p : pts) {
      const float v0 = eval_noise(c.g, p[0], p[1], p[2]);
      const float v1 = eval_noise(c.g, p[0] + h, p[1], p[2]);
      worst = std::max(worst, std::fabs(v1 - v0) / h);
    }
    EXPECT_LE(worst, c.lipschitz) << noise_op_name(c.g.nodes.back().op);
    EXPECT_GT(worst, 0.0f);
  }
}

TEST(Noise, DomainOps_TransformThePointBeforeTheInput) {
  const auto pts = points(500, 3, 7);
  NoiseGraph base = single(NoiseOp::kSimplex, 11);
  NoiseGraph scaled = base, offset = base, rotated = base;
  NoiseNode s;
  s.op = NoiseOp::kScale;
  s.p = {2.0f, 0.5f, 4.0f, 0};
  scaled.nodes.push_back(s);
  NoiseNode o;
  o.op = NoiseOp::kOffset;
  o.p = {1.25f, -3.0f, 0.5f, 0};
  offset.nodes.push_back(o);
  NoiseNode r;
  r.op = NoiseOp::kRotate;
  r.p = {0, 0, 90.0f, 0};
  rotated.nodes.push_back(r);
  for (const auto& p : pts) {
    EXPECT_EQ(eval_noise(scaled, p[0], p[1], p[2]), eval_noise(base, p[0] * 2.0f, p[1] * 0.5f, p[2] * 4.0f));
    EXPECT_EQ(eval_noise(offset, p[0], p[1], p[2]), eval_noise(base, p[0] + 1.25f, p[1] - 3.0f, p[2] + 0.5f));
    // 90 degrees about z: (x, y) -> (-y, x).
    EXPECT_NEAR(eval_noise(rotated, p[0], p[1], p[2]), eval_noise(base, -p[1], p[0], p[2]), 1e-5f);
    // A rotation about z keeps 2D points in the plane.
    EXPECT_NEAR(eval_noise(rotated, p[0], p[1]), eval_noise(base, -p[1], p[0]), 1e-5f);
  }
}

TEST(Noise, Arithmetic_MatchesItsDefinition) {
  NoiseGraph g;
  g.nodes.push_back(source(NoiseOp::kPerlin, 1));   // 0
  g.nodes.push_back(source(NoiseOp::kValue, 2));    // 1
  auto bin = [&](NoiseOp op) {
    NoiseGraph h = g;
    NoiseNode n;
    n.op = op;
    n.a = 0;
    n.b = 1;
    h.nodes.push_back(n);
    return h;
  };
  const NoiseGraph a = NoiseGraph{"", {g.nodes[0]}};
  NoiseGraph b = g;  // value of node 1 with node 0 unused
  const auto pts = points(500, 4, 8);
  const NoiseGraph add = bin(NoiseOp::kAdd), mul = bin(NoiseOp::kMultiply), mn = bin(NoiseOp::kMin),
                   mx = bin(NoiseOp::kMax);
  NoiseGraph abs = a, clamp = a, remap = a, constant;
  NoiseNode n;
  n.op = NoiseOp::kAbs;
  abs.nodes.push_back(n);
  n.op = NoiseOp::kClamp;
  n.p = {-0.25f, 0.5f, 0, 0};
  clamp.nodes.push_back(n);
  n.op = NoiseOp::kRemap;
  n.p = {-1.0f, 1.0f, 10.0f, 20.0f};
  remap.nodes.push_back(n);
  n = NoiseNode{};
  n.op = NoiseOp::kConstant;
  n.p = {-3.5f, 0, 0, 0};
  constant.nodes.push_back(n);
  for (const auto& p : pts) {
    const float va = eval_noise(a, p[0], p[1], p[2]), vb = eval_noise(b, p[0], p[1], p[2]);
    EXPECT_EQ(eval_noise(add, p[0], p[1], p[2]), va + vb);
    EXPECT_EQ(eval_noise(mul, p[0], p[1], p[2]), va * vb);
    EXPECT_EQ(eval_noise(mn, p[0], p[1], p[2]), std::min(va, vb));
    EXPECT_EQ(eval_noise(mx, p[0], p[1], p[2]), std::max(va, vb));
    EXPECT_EQ(eval_noise(abs, p[0], p[1], p[2]), std::fabs(va));
    EXPECT_EQ(eval_noise(clamp, p[0], p[1], p[2]), std::min(std::max(va, -0.25f), 0.5f));
    EXPECT_NEAR(eval_noise(remap, p[0], p[1], p[2]), 15.0f + 5.0f * va, 1e-5f);
    EXPECT_EQ(eval_noise(constant, p[0], p[1], p[2]), -3.5f);
  }
}

TEST(Noise, Warp_DisplacesTheDomain) {
  NoiseGraph g;
  g.nodes.push_back(source(NoiseOp::kPerlin, 1));  // 0: warped noise
  NoiseNode c;
  c.op = NoiseOp::kConstant;
  c.p = {0.5f, 0, 0, 0};
  g.nodes.push_back(c);  // 1: constant warp -> p + 0.25 on every axis
  NoiseNode w;
  w.op = NoiseOp::kWarp;
  w.a = 0;
  w.b = 1;
  w.p = {0.5f, 0, 0, 0};
  g.nodes.push_back(w);
  const NoiseGraph base = NoiseGraph{"", {g.nodes[0]}};
  for (const auto& p : points(200, 3, 9)) {
    EXPECT_EQ(eval_noise(g, p[0], p[1], p[2]), eval_noise(base, p[0] + 0.25f, p[1] + 0.25f, p[2] + 0.25f));
    EXPECT_EQ(eval_noise(g, p[0], p[1]), eval_noise(base, p[0] + 0.25f, p[1] + 0.25f));
  }
}

TEST(Noise, Batch_EqualsScalar) {
  const NoiseGraph g = fractal(NoiseOp::kRidged, NoiseOp::kWorleyF2F1, 3);
  const auto pts = points(300, 4, 10);
  std::vector<float> xyz, out(pts.size());
  for (const auto& p : pts) xyz.insert(xyz.end(), p.begin(), p.end());
  eval_noise(g, xyz, out);
  for (size_t i = 0; i < pts.size(); ++i)
    EXPECT_EQ(std::bit_cast<uint32_t>(out[i]), std::bit_cast<uint32_t>(eval_noise(g, pts[i][0], pts[i][1], pts[i][2])));
}

// The batch evaluator walks the graph node by node over arrays; every point must get exactly the
// scalar evaluator's bits. 400 random graphs over every op (random children, some referring
// forward, which reads as 0; remaps with an empty range; octaves 0..5), each on 64 points that
// include huge, tiny, negative-zero and NaN coordinates.
TEST(Noise, Batch_EqualsScalarOnRandomGraphsOfEveryOp) {
  std::mt19937 rng(20261222);
  auto pick = [&](uint32_t n) { return std::uniform_int_distribution<uint32_t>(0, n - 1)(rng); };
  std::uniform_real_distribution<float> param(-3, 3);
  size_t graphs = 0, ops_seen = 0;
  std::vector<int> seen(kNoiseOpCount, 0);
  while (graphs < 400) {
    NoiseGraph g;
    const uint32_t count = 1 + pick(9);
    for (uint32_t i = 0; i < count; ++i) {
      NoiseNode n;
      n.op = static_cast<NoiseOp>(pick(kNoiseOpCount));
      const uint32_t limit = i + (pick(8) == 0 ? 2 : 0);  // now and then a forward reference
      n.a = limit ? pick(limit) : 0;
      n.b = limit ? pick(limit) : 0;
      n.seed = pick(1000);
      n.octaves = pick(6);
      for (float& v : n.p) v = param(rng);
      if (n.op == NoiseOp::kRemap && pick(4) == 0) n.p[1] = n.p[0];
      if (n.op == NoiseOp::kFbm || n.op == NoiseOp::kRidged || n.op == NoiseOp::kBillow)
        n.p[0] = 1.5f + 0.5f * std::fabs(n.p[0]), n.p[1] = 0.2f + 0.1f * std::fabs(n.p[1]);
      g.nodes.push_back(n);
    }
    if (noise_operations(g) > 20000) continue;  // keep the test fast, not the graph valid
    ++graphs;
    for (const NoiseNode& n : g.nodes) seen[static_cast<size_t>(n.op)] = 1;
    std::vector<std::array<float, 3>> pts = points(60, 5, static_cast<uint32_t>(graphs));
    pts.push_back({1e30f, -1e30f, 3});
    pts.push_back({-0.0f, 1e-40f, -1e-30f});
    pts.push_back({std::nanf(""), 0.5f, 0.25f});
    pts.push_back({2e6f, -7e5f, 123456.75f});
    std::vector<float> xyz, xy, out(pts.size()), out2(pts.size());
    for (const auto& p : pts) xyz.insert(xyz.end(), p.begin(), p.end()), xy.insert(xy.end(), {p[0], p[1]});
    eval_noise(g, xyz, out);
    eval_noise_2d(g, xy, out2);
    for (size_t i = 0; i < pts.size(); ++i) {
      const float want = eval_noise(g, pts[i][0], pts[i][1], pts[i][2]);
      ASSERT_EQ(std::bit_cast<uint32_t>(out[i]), std::bit_cast<uint32_t>(want))
          << "graph " << graphs << " point " << i << ": " << out[i] << " vs " << want;
      const float want2 = eval_noise(g, pts[i][0], pts[i][1]);
      ASSERT_EQ(std::bit_cast<uint32_t>(out2[i]), std::bit_cast<uint32_t>(want2))
          << "2D: graph " << graphs << " point " << i << ": " << out2[i] << " vs " << want2;
    }
  }
  for (int s : seen) ops_seen += static_cast<size_t>(s);
  EXPECT_EQ(ops_seen, static_cast<size_t>(kNoiseOpCount));
}

TEST(Noise, Validate_RejectsForwardInputsAndRanges) {
  NoiseGraph g = fractal(NoiseOp::kFbm, NoiseOp::kPerlin, 4);
  EXPECT_TRUE(validate_noise_graph(g).ok());
  NoiseGraph fwd = g;
  fwd.nodes[1].a = 1;
  auto r = validate_noise_graph(fwd, "noises[0]");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("noises[0] (node 1, fbm).input"), std::string::npos) << r.error().message;
  NoiseGraph oct = g;
  oct.nodes[1].octaves = 17;
  r = validate_noise_graph(oct);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("octaves: 17 is out of range [1, 16]"), std::string::npos) << r.error().message;
  NoiseGraph bad = single(NoiseOp::kPerlin);
  bad.nodes[0].op = static_cast<NoiseOp>(99);
  EXPECT_FALSE(validate_noise_graph(bad).ok());
  EXPECT_FALSE(validate_noise_graph(NoiseGraph{}).ok());
}

TEST(Noise, Validate_BoundsEvaluationCost) {
  // fbm(16) of fbm(16) of fbm(16) of worley: 16^3 * 4 source samples per point > kMaxNoiseCost.
  NoiseGraph g = single(NoiseOp::kWorleyF1);
  for (uint32_t i = 0; i < 3; ++i) {
    NoiseNode f;
    f.op = NoiseOp::kFbm;
    f.a = i;
    f.octaves = 16;
    f.p = {2, 0.5f, 0, 0};
    g.nodes.push_back(f);
  }
  EXPECT_EQ(noise_cost(g), 16.0 * 16 * 16 * 4);
  const auto r = validate_noise_graph(g);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("limit"), std::string::npos);
  // A shared-node chain add(i-1, i-1) doubles the cost per node: 2^255 is capped, not overflowed.
  NoiseGraph chain = single(NoiseOp::kPerlin);
  for (uint32_t i = 1; i < kMaxNoiseNodes; ++i) {
    NoiseNode n;
    n.op = NoiseOp::kAdd;
    n.a = n.b = i - 1;
    chain.nodes.push_back(n);
  }
  EXPECT_GT(noise_cost(chain), kMaxNoiseCost);
  EXPECT_FALSE(validate_noise_graph(chain).ok());
}

TEST(Noise, HostileGraphs_NeverProduceNonFinite) {
  // Scale 255 nested 16 times sends the domain to infinity; multiply by 255 overflows floats.
  NoiseGraph g = single(NoiseOp::kWorleyF1);
  for (uint32_t i = 0; i < 16; ++i) {
    NoiseNode s;
    s.op = NoiseOp::kScale;
    s.a = i;
    s.p = {255, 255, 255, 0};
    g.nodes.push_back(s);
  }
  ASSERT_TRUE(validate_noise_graph(g).ok());
  NoiseGraph m = single(NoiseOp::kPerlin);
  NoiseNode c;
  c.op = NoiseOp::kConstant;
  c.p = {255, 0, 0, 0};
  for (uint32_t i = 0; i < 40; ++i) {
    m.nodes.push_back(c);
    NoiseNode mul;
    mul.op = NoiseOp::kMultiply;
    mul.a = static_cast<uint32_t>(m.nodes.size() - 2);
    mul.b = static_cast<uint32_t>(m.nodes.size() - 1);
    m.nodes.push_back(mul);
  }
  for (const auto& p : points(200, 2, 11)) {
    EXPECT_TRUE(std::isfinite(eval_noise(g, p[0], p[1], p[2])));
    EXPECT_TRUE(std::isfinite(eval_noise(g, p[0], p[1])));
    EXPECT_TRUE(std::isfinite(eval_noise(m, p[0], p[1], p[2])));
  }
}

}  // namespace
}  // namespace meshbits
