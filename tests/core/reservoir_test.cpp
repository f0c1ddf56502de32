#include "meshbits/core/reservoir.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "testing/point_meshes.hpp"

namespace meshbits {
namespace {

using testing::random_points;
using testing::seamed_sphere;

std::vector<ReservoirSettings> some_settings() {
  return {ReservoirSettings::fixed(1),       ReservoirSettings::fixed(4),      ReservoirSettings::fixed(10),
          ReservoirSettings::fixed(23),      ReservoirSettings::tolerance(0),  ReservoirSettings::tolerance(-14),
          ReservoirSettings::tolerance(-20), ReservoirSettings::tolerance(-22)};
}

std::vector<uint8_t> random_bytes(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> b(n);
  for (auto& x : b) x = static_cast<uint8_t>(rng());
  return b;
}

// Zeroes the bits of the last byte beyond `bits` (a stream's padding).
void clear_unused_tail(std::vector<uint8_t>& v, uint64_t bits) {
  const size_t keep = static_cast<size_t>(bits % 8);
  if (keep == 0 || v.empty()) return;
  uint8_t& last = v[v.size() - 1];
  last = static_cast<uint8_t>(last & low_mask(static_cast<unsigned>(keep)));
}

TEST(SlotKernels, PackAndUnpackMatchTheScalarReference) {
  std::mt19937 rng(11);
  for (size_t n : {0u, 1u, 2u, 3u, 7u, 31u, 100u, 1001u}) {
    std::vector<uint8_t> widths(n);
    uint64_t total = 0;
    for (auto& w : widths) {
      w = static_cast<uint8_t>(rng() % 24);
      total += w;
    }
    const auto src = random_bytes(static_cast<size_t>((total + 7) / 8), static_cast<uint32_t>(n));
    std::vector<uint32_t> words(n), ref(n);
    for (size_t i = 0; i < n; ++i) words[i] = ref[i] = static_cast<uint32_t>(rng());
    pack_slots(words, widths, src);
    pack_slots_reference(ref, widths, src);
    ASSERT_EQ(words, ref) << "n=" << n;
    std::vector<uint8_t> out(src.size()), out_ref(src.size());
    unpack_slots(words, widths, out);
    unpack_slots_reference(words, widths, out_ref);
    ASSERT_EQ(out, out_ref) << "n=" << n;
    // Unpacking what was packed gives the stream back (its used bits).
    auto expect = src;
    clear_unused_tail(expect, total);
    clear_unused_tail(out, total);
    ASSERT_EQ(out, expect);
  }
}

TEST(Settings, HeaderByteRoundTripsForEveryCandidateAndRejectsTheRest) {
  std::set<uint8_t> bytes;
  for (const auto s : candidate_settings()) {
    ASSERT_TRUE(s.valid());
    const uint8_t b = s.to_byte();
    EXPECT_TRUE(bytes.insert(b).second);
    ASSERT_EQ(ReservoirSettings::from_byte(b), s);
  }
  EXPECT_EQ(candidate_settings().size(), 23u + 23u);
  int invalid = 0;
  for (int b = 0; b < 256; ++b) invalid += !ReservoirSettings::from_byte(static_cast<uint8_t>(b)).has_value();
  EXPECT_EQ(invalid, 256 - 46);
}

TEST(WidthTable, ToleranceModeMovesEveryCoordinateByLessThanTwoToTheT) {
  std::mt19937 rng(5);
  for (int e_ref : {-10, -1, 0, 3, 12}) {
    for (int d : {0, -5, -14, -22}) {
      const auto s = ReservoirSettings::tolerance(d);
      const WidthTable t = width_table(s, e_ref);
      const double tol = std::ldexp(1.0, e_ref + d);
      for (int i = 0; i < 20000; ++i) {
        uint32_t u = static_cast<uint32_t>(rng());
        if (!carries_data(u)) continue;
        const unsigned k = t[exponent_field(u)];
        const uint32_t moved = u ^ low_mask(k);  // flips every slot bit: the largest change
        ASSERT_EQ(exponent_field(moved), exponent_field(u));
        const double change = std::fabs(double{bits_float(moved)} - double{bits_float(u)});
        ASSERT_LT(change, tol);
        // And k is the largest such width (unless capped at 23).
        if (k < 23) {
          const double next = std::ldexp(std::ldexp(1.0, k + 1) - 1, static_cast<int>(exponent_field(u)) - 127 - 23);
          ASSERT_GE(next, tol);
        }
      }
    }
  }
}

TEST(Reservoir, CountsCoordinatesThatCannotCarryData) {
  std::vector<float> p = {0.0f, -0.0f, 1e-40f, std::numeric_limits<float>::infinity(),
                          std::numeric_limits<float>::quiet_NaN(), 1.5f};
  const Reservoir r(p);
  EXPECT_EQ(r.stats().vertices, 2u);
  EXPECT_EQ(r.stats().zeros, 2u);
  EXPECT_EQ(r.stats().denormals, 1u);
  EXPECT_EQ(r.stats().nonfinite, 2u);
  EXPECT_EQ(r.stats().usable, 1u);
  EXPECT_EQ(r.stats().e_ref, 0);
  EXPECT_EQ(r.capacity_bits(ReservoirSettings::fixed(8)), 8u);
}

// The defining properties of the layout: groups are exactly the classes of equal masked positions,
// in strictly increasing lexicographic order, and every vertex is in one group.
TEST(Layout, GroupsAreEqualMaskedPositionsInStrictlyIncreasingOrder) {
  auto p = random_points(3000, 1, -2, 2, 0.2);
  // Near-coincident vertices that differ only in low bits must fall into one group.
  for (size_t v = 0; v < 200; ++v) {
    p.push_back(bits_float(float_bits(p[3 * v]) ^ 1u));
    p.push_back(p[3 * v + 1]);
    p.push_back(p[3 * v + 2]);
  }
  const Reservoir r(p);
  for (const auto s : some_settings()) {
    const Layout lay = r.layout(s);
    ASSERT_TRUE(lay.complete);
    ASSERT_EQ(lay.members.size(), p.size() / 3);
    const WidthTable t = width_table(s, r.stats().e_ref);
    auto key = [&](uint32_t v) {
      std::array<uint32_t, 3> k{};
      for (size_t a = 0; a < 3; ++a) {
        const uint32_t u = float_bits(p[3 * size_t{v} + a]);
        k[a] = u & ~low_mask(t[exponent_field(u)]);
      }
      return k;
    };
    std::set<uint32_t> seen;
    std::array<uint32_t, 3> prev{};
    uint64_t cap = 0;
    for (size_t g = 0; g < lay.group_count(); ++g) {
      const auto k0 = key(lay.members[lay.group_start[g]]);
      for (uint32_t j = lay.group_start[g]; j < lay.group_start[g + 1]; ++j) {
        ASSERT_EQ(key(lay.members[j]), k0);
        ASSERT_TRUE(seen.insert(lay.members[j]).second);
      }
      if (g > 0) {
        ASSERT_LT(prev, k0);
      }
      prev = k0;
      for (size_t a = 0; a < 3; ++a) {
        const uint32_t u = float_bits(p[3 * size_t{lay.members[lay.group_start[g]]} + a]);
        ASSERT_EQ(lay.widths[3 * g + a], t[exponent_field(u)]);
        cap += lay.widths[3 * g + a];
      }
    }
    EXPECT_EQ(cap, lay.capacity_bits);
  }
}

TEST(Layout, PrefixLayoutIsAPrefixOfTheFullLayout) {
  const auto p = random_points(5000, 2);
  const Reservoir r(p);
  for (const auto s : some_settings()) {
    const Layout full = r.layout(s);
    for (uint64_t want : {uint64_t{1}, uint64_t{47}, uint64_t{1000}, full.capacity_bits, full.capacity_bits + 1}) {
      const Layout pre = r.layout(s, want);
      ASSERT_GE(pre.capacity_bits, std::min(want, full.capacity_bits));
      ASSERT_LE(pre.group_count(), full.group_count());
      for (size_t g = 0; g < pre.group_count(); ++g) {
        ASSERT_EQ(pre.group_start[g + 1], full.group_start[g + 1]);
        ASSERT_EQ(pre.widths[3 * g], full.widths[3 * g]);
      }
      ASSERT_TRUE(std::equal(pre.members.begin(), pre.members.end(), full.members.begin()));
      ASSERT_EQ(pre.complete, pre.group_count() == full.group_count());
    }
  }
}

// Slot order must not depend on vertex order: the positions of the groups, in order, are the same.
TEST(Layout, OrderIsIndependentOfVertexOrder) {
  const auto p = seamed_sphere(40, 64, 1.3f, 0.25f, -0.5f, 2.0f);
  const auto perm = testing::random_permutation(p.size() / 3, 9);
  const auto q = testing::permuted(p, perm);
  const Reservoir rp(p), rq(q);
  for (const auto s : some_settings()) {
    const Layout a = rp.layout(s), b = rq.layout(s);
    ASSERT_EQ(a.group_start, b.group_start);
    ASSERT_EQ(a.widths, b.widths);
    const WidthTable t = width_table(s, rp.stats().e_ref);
    auto masked = [&](const std::vector<float>& pts, uint32_t v, size_t c) {
      const uint32_t u = float_bits(pts[3 * size_t{v} + c]);
      return u & ~low_mask(t[exponent_field(u)]);
    };
    for (size_t g = 0; g < a.group_count(); ++g) {
      for (size_t c = 0; c < 3; ++c) {
        ASSERT_EQ(masked(p, a.members[a.group_start[g]], c), masked(q, b.members[b.group_start[g]], c));
      }
    }
  }
}

TEST(Slots, WriteReadRoundTripsEveryBitAtFullCapacity) {
  const auto base = random_points(2000, 3, -3, 5);
  for (const auto s : some_settings()) {
    auto p = base;
    const Reservoir r(p);
    const Layout lay = r.layout(s);
    const auto payload = random_bytes(static_cast<size_t>((lay.capacity_bits + 7) / 8), 4);
    write_slots(p, lay, payload, lay.capacity_bits);
    const Reservoir after(p);
    const Layout lay2 = after.layout(s);
    ASSERT_EQ(lay2.group_start, lay.group_start);  // writing never changes the grouping
    ASSERT_EQ(lay2.capacity_bits, lay.capacity_bits);
    auto back = read_slots(after.bits(), lay2, lay.capacity_bits);
    auto expect = payload;
    clear_unused_tail(expect, lay.capacity_bits);
    ASSERT_EQ(back, expect) << s.describe(r.stats().e_ref);
  }
}

TEST(Slots, BitsBeyondThePayloadAndUnusableCoordinatesAreUntouched) {
  auto base = random_points(1500, 6);
  // Coordinates that must never change.
  base[0] = 0.0f;
  base[4] = -0.0f;
  base[8] = 1e-41f;
  base[10] = std::numeric_limits<float>::infinity();
  base[13] = std::numeric_limits<float>::quiet_NaN();
  for (const auto s : some_settings()) {
    auto p = base;
    const Reservoir r(p);
    const Layout full = r.layout(s);
    const uint64_t bits = full.capacity_bits / 3 + 5;
    const auto payload = random_bytes(static_cast<size_t>((bits + 7) / 8), 8);
    write_slots(p, r.layout(s, bits), payload, bits);
    // Which (coordinate, bit) pairs may change: the first `bits` slot bits in slot order.
    std::vector<uint32_t> allowed(p.size(), 0);
    uint64_t left = bits;
    for (size_t g = 0; g < full.group_count() && left; ++g) {
      for (size_t a = 0; a < 3; ++a) {
        const uint64_t k = std::min<uint64_t>(full.widths[3 * g + a], left);
        left -= k;
        for (uint32_t j = full.group_start[g]; j < full.group_start[g + 1]; ++j) {
          allowed[3 * size_t{full.members[j]} + a] = low_mask(static_cast<unsigned>(k));
        }
      }
    }
    for (size_t i = 0; i < p.size(); ++i) {
      const uint32_t diff = float_bits(p[i]) ^ float_bits(base[i]);
      ASSERT_EQ(diff & ~allowed[i], 0u) << "coordinate " << i;
    }
    for (size_t i : {0u, 4u, 8u, 10u, 13u}) ASSERT_EQ(float_bits(p[i]), float_bits(base[i]));
  }
}

TEST(Slots, DuplicatedVerticesReceiveIdenticalBits) {
  const auto base = seamed_sphere(30, 48);
  for (const auto s : some_settings()) {
    auto p = base;
    const Reservoir r(p);
    const Layout lay = r.layout(s);
    const auto payload = random_bytes(static_cast<size_t>((lay.capacity_bits + 7) / 8), 12);
    write_slots(p, lay, payload, lay.capacity_bits);
    std::map<std::array<uint32_t, 3>, std::array<uint32_t, 3>> by_original;
    for (size_t v = 0; v < p.size() / 3; ++v) {
      const std::array<uint32_t, 3> o{float_bits(base[3 * v]), float_bits(base[3 * v + 1]), float_bits(base[3 * v + 2])};
      const std::array<uint32_t, 3> n{float_bits(p[3 * v]), float_bits(p[3 * v + 1]), float_bits(p[3 * v + 2])};
      auto [it, fresh] = by_original.emplace(o, n);
      if (!fresh) {
        ASSERT_EQ(it->second, n) << "vertex " << v;
      }
    }
    ASSERT_LT(by_original.size(), p.size() / 3);  // the sphere really has duplicates
  }
}

TEST(Displacement, MeasuredChangeIsWithinTheReportedBound) {
  for (uint32_t seed : {1u, 2u}) {
    const auto base = random_points(3000, seed, -7, 100);
    for (const auto s : some_settings()) {
      auto p = base;
      const Reservoir r(p);
      const Layout lay = r.layout(s);
      auto payload = random_bytes(static_cast<size_t>((lay.capacity_bits + 7) / 8), seed + 100);
      write_slots(p, lay, payload, lay.capacity_bits);
      const DisplacementBound b = r.max_displacement(s);
      std::array<double, 3> measured{};
      for (size_t i = 0; i < p.size(); ++i) {
        measured[i % 3] = std::max(measured[i % 3], std::fabs(double{p[i]} - double{base[i]}));
      }
      for (size_t a = 0; a < 3; ++a) {
        ASSERT_LE(measured[a], b.axis[a]) << s.describe(r.stats().e_ref) << " axis " << a;
        if (b.axis[a] > 0) {
          ASSERT_GT(measured[a], b.axis[a] / 4);  // the bound is tight, not vacuous
        }
      }
      if (s.mode == ReservoirSettings::Mode::kTolerance) {
        ASSERT_LT(b.max(), std::ldexp(1.0, r.tolerance_exponent(s)));
      }
    }
  }
}

TEST(DefaultSettings, AreAboutThreeBitsOnAnOriginCentredMeshAndWithinTheDiagonalBound) {
  const auto p = seamed_sphere(20, 32, 0.5f);  // extent 1 per axis, diagonal ~1.73
  const Reservoir r(p);
  const auto s = r.default_settings();
  EXPECT_EQ(s.mode, ReservoirSettings::Mode::kTolerance);
  const Layout lay = r.layout(s);
  // The largest coordinates (|x| in [0.5, 1), here exactly 0.5) get 3 bits, the next binade 4
  // (the default since meshbits 0.3, 2^-21 of the diagonal: docs/render.md; it was 10 and 11).
  const WidthTable t = width_table(s, r.stats().e_ref);
  EXPECT_EQ(t[127 - 1], 3);
  EXPECT_EQ(t[127 - 2], 4);
  EXPECT_LE(r.max_displacement(s).max(), r.stats().diagonal * std::ldexp(1.0, -21));
  // The Box of the glTF samples (24 vertices, 8 positions): 3 bits per coordinate (was 10).
  const Reservoir box(testing::box24());
  const Layout bl = box.layout(box.default_settings());
  EXPECT_EQ(bl.group_count(), 8u);
  EXPECT_EQ(bl.capacity_bits, 8u * 3u * 3u);
}

TEST(Tolerance, SettingsForToleranceRoundDownToAPowerOfTwo) {
  const auto p = random_points(100, 3, -1, 1);
  const Reservoir r(p);
  auto s = r.settings_for_tolerance(1e-4);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(r.tolerance_exponent(*s), -14);  // 2^-14 = 6.1e-5 <= 1e-4 < 2^-13
  EXPECT_LT(r.max_displacement(*s).max(), 1e-4);
  EXPECT_FALSE(r.settings_for_tolerance(0).ok());
  EXPECT_FALSE(r.settings_for_tolerance(-1).ok());
  EXPECT_FALSE(r.settings_for_tolerance(std::nan("")).ok());
  EXPECT_EQ(r.settings_for_tolerance(1e-30).status(), Status::kInvalidArgument);
  EXPECT_EQ(*r.settings_for_tolerance(1e6), ReservoirSettings::tolerance(0));
}

}  // namespace
}  // namespace meshbits
