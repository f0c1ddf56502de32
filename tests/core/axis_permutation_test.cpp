#include "meshbits/core/axis_permutation.hpp"

#include <gtest/gtest.h>

#include <random>
#include <set>

#include "meshbits/core/records.hpp"
#include "testing/previous_default.hpp"

namespace meshbits {
namespace {

// Determinant of the 3x3 signed permutation matrix M with file = M * encoded.
int determinant(const AxisPermutation& p) {
  int m[3][3] = {};
  for (int i = 0; i < 3; ++i)
    m[i][p.source[static_cast<size_t>(i)]] = (p.negated >> i) & 1 ? -1 : 1;
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
         m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

TEST(AxisPermutation, IndicesEnumerateThe48PermutationsIdentityFirst) {
  std::set<std::string> seen;
  for (unsigned t = 0; t < AxisPermutation::kCount; ++t) {
    const AxisPermutation p = AxisPermutation::from_index(t);
    EXPECT_EQ(p.index(), t);
    EXPECT_EQ(p.inverse().inverse(), p);
    EXPECT_EQ(p.is_reflection(), determinant(p) == -1) << p.describe();
    seen.insert(p.describe());
  }
  EXPECT_EQ(seen.size(), 48u);
  EXPECT_TRUE(AxisPermutation::from_index(0).is_identity());
  EXPECT_EQ(AxisPermutation{}.describe(), "(x, y, z)");
}

TEST(AxisPermutation, BlenderYUpToZUpIsXZMinusY) {
  AxisPermutation blender;
  blender.source = {0, 2, 1};
  blender.negated = 4;
  EXPECT_EQ(blender.describe(), "(x, z, -y)");
  const std::vector<float> enc = {1.5f, 2.5f, 3.5f, -0.0f, 7.0f, -8.0f};
  std::vector<float> file(enc.size());
  blender.map(enc, file);
  EXPECT_EQ(file, (std::vector<float>{1.5f, 3.5f, -2.5f, -0.0f, -8.0f, -7.0f}));
  EXPECT_FALSE(blender.is_reflection());
  const std::vector<float> back = blender.unmap(file);
  for (size_t i = 0; i < enc.size(); ++i) EXPECT_EQ(float_bits(back[i]), float_bits(enc[i]));
}

TEST(AxisPermutation, MapChangesOnlySignBitsAndRoundTripsEveryBit) {
  std::mt19937 rng(5);
  std::vector<float> enc(300);
  for (float& f : enc) f = bits_float(static_cast<uint32_t>(rng()));  // NaN, Inf, denormals too
  for (unsigned t = 0; t < AxisPermutation::kCount; ++t) {
    const AxisPermutation p = AxisPermutation::from_index(t);
    std::vector<float> file(enc.size());
    p.map(enc, file);
    for (size_t v = 0; v < enc.size(); v += 3) {
      for (size_t i = 0; i < 3; ++i) {
        EXPECT_EQ(float_bits(file[v + i]) & 0x7FFFFFFFu,
                  float_bits(enc[v + p.source[i]]) & 0x7FFFFFFFu);
      }
    }
    const std::vector<float> back = p.unmap(file);
    for (size_t i = 0; i < enc.size(); ++i) ASSERT_EQ(float_bits(back[i]), float_bits(enc[i]));
  }
}

// Meshes that exercise the shared probe: random, a coarse grid with repeated coordinates (ties
// within blocks), five x values in one binade (at 6000 vertices: blocks that reach past the
// sorted prefix at coarse settings, so the whole order is sorted), and zeros, negatives and
// non-finite values.
std::vector<float> probe_mesh(int kind, size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<float> p(3 * n);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_int_distribution<int> g(-4, 4);
  for (size_t i = 0; i < p.size(); ++i) {
    switch (kind) {
      case 0:
        p[i] = u(rng);
        break;
      case 1:
        p[i] = static_cast<float>(g(rng)) * 0.25f + (i % 3 == 1 ? 100.0f : 0.0f);
        break;
      case 2:
        p[i] = i % 3 == 0 ? 0.5f + 0.1f * static_cast<float>(rng() % 5) : u(rng);
        break;
      default: {
        const uint32_t r = static_cast<uint32_t>(rng()) % 16;
        p[i] = r == 0 ? 0.0f : r == 1 ? -0.0f : r == 2 ? INFINITY : u(rng) * 8.0f;
      }
    }
  }
  return p;
}

TEST(FirstStreamBits, EqualsTheLayoutOfEveryRelabelledCopy) {
  const std::vector<ReservoirSettings> cands = candidate_settings();
  for (int kind = 0; kind < 4; ++kind) {
    for (size_t n : {size_t{7}, size_t{400}, size_t{6000}}) {
      const std::vector<float> file = probe_mesh(kind, n, static_cast<uint32_t>(kind * 31 + n));
      const axis_detail::FirstBits fb = axis_detail::first_stream_bits(file);
      for (unsigned t = 0; t < AxisPermutation::kCount; ++t) {
        const AxisPermutation p = AxisPermutation::from_index(t);
        const Reservoir res(p.unmap(file));
        for (size_t c = 0; c < cands.size(); ++c) {
          const Layout lay = res.layout(cands[c], 16);
          int32_t want = -1;
          if (lay.capacity_bits >= 16) {
            const std::vector<uint8_t> b = read_slots(res.bits(), lay, 16);
            BitReader in(b, 16);
            want = static_cast<int32_t>(in.read(16));
          }
          ASSERT_EQ(fb[t][c], want)
              << "kind " << kind << " n " << n << " axes " << p.describe() << " candidate " << c;
        }
      }
    }
  }
}

std::vector<float> embedded_mesh(size_t n, uint32_t seed, Record r, bool previous_default = false) {
  std::vector<float> p = probe_mesh(0, n, seed);
  EmbedOptions o;
  if (previous_default) o.settings = testing::previous_default_settings(p);
  Result<WriteReport> w = embed(p, {std::move(r)}, o);
  EXPECT_TRUE(w.ok()) << w.error().message;
  return p;
}

TEST(Locate, FindsThePayloadUnderEveryRelabellingAndReportsIt) {
  const Record note = make_text_record("note", "relabelled but intact");
  const std::vector<float> enc = embedded_mesh(3000, 9, note);
  for (unsigned t = 0; t < AxisPermutation::kCount; ++t) {
    const AxisPermutation p = AxisPermutation::from_index(t);
    std::vector<float> file(enc.size());
    p.map(enc, file);
    Result<LocatedPayload> found = locate(file);
    ASSERT_TRUE(found.ok()) << p.describe() << ": " << found.error().message;
    // The file axis that becomes the encoded x (its sign too) and the order of the others always
    // show in the layout; the signs of the encoded y and z only when they order two groups of one
    // block, which on this mesh (distinct x everywhere) they never do: the first permutation that
    // reads the container is reported.
    const AxisPermutation undo = found->axes.inverse(), want = p.inverse();
    EXPECT_EQ(undo.source, want.source) << p.describe();
    EXPECT_EQ(undo.negated & 1, want.negated & 1) << p.describe();
    EXPECT_LE(found->axes.index(), p.index());
    ASSERT_EQ(found->container.records.size(), 1u);
    EXPECT_EQ(found->container.records[0].body, note.body);
  }
}

TEST(Locate, IdentifiesEveryRelabellingWhenBlocksHoldSeveralGroups) {
  // Few distinct values on every axis (like a grid or a scan's rows): the signs of the second and
  // third axes order groups within blocks, so every permutation reads differently.
  std::mt19937 rng(21);
  std::vector<float> enc(3 * 3000);
  for (float& f : enc) f = static_cast<float>(static_cast<int>(rng() % 64) - 32) / 8.0f + 0.01f;
  Result<WriteReport> w = embed(enc, {make_text_record("note", "grid")});
  ASSERT_TRUE(w.ok()) << w.error().message;
  for (unsigned t = 0; t < AxisPermutation::kCount; ++t) {
    const AxisPermutation p = AxisPermutation::from_index(t);
    std::vector<float> file(enc.size());
    p.map(enc, file);
    Result<LocatedPayload> found = locate(file);
    ASSERT_TRUE(found.ok()) << p.describe() << ": " << found.error().message;
    EXPECT_EQ(found->axes, p) << p.describe() << " found as " << found->axes.describe();
  }
}

TEST(Locate, AnUnrelabelledFileReadsAsReadPayloadDoes) {
  const std::vector<float> enc = embedded_mesh(2000, 4, make_text_record("k", "v"));
  Result<LocatedPayload> a = locate(enc);
  Result<LocatedPayload> b = read_payload(Reservoir(enc));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(a->axes.is_identity());
  EXPECT_EQ(a->container.records, b->container.records);
  EXPECT_EQ(a->bits, b->bits);
  EXPECT_EQ(a->groups_used, b->groups_used);
}

TEST(Locate, NoPayloadUnderAnyPermutation) {
  for (int kind = 0; kind < 3; ++kind) {
    const std::vector<float> p = probe_mesh(kind, 5000, 77);
    EXPECT_EQ(locate(p).status(), Status::kNoPayload);
  }
}

TEST(Locate, ADamagedRelabelledPayloadIsReportedWithItsAxes) {
  std::vector<float> enc =
      // At 2^-14 (the default before meshbits 0.3): at today's 3-bit default another relabelling,
      // (x, z, y), reads a valid header first and the message names that one.
      embedded_mesh(3000, 12, make_blob_record("b", std::vector<uint8_t>(200, 7)), true);
  // Damage a record bit (not the header): the checksum fails under the permutation that reads it.
  const Reservoir res(enc);
  Result<LocatedPayload> ok = read_payload(res);
  ASSERT_TRUE(ok.ok());
  const Layout lay = res.layout(ok->container.settings);
  // Flip the lowest slot bit of every member of that group (a group must stay consistent).
  const size_t g = ok->groups_used / 2;
  for (uint32_t q = lay.group_start[g]; q < lay.group_start[g + 1]; ++q) {
    const size_t m = lay.members[q];
    if (lay.widths[3 * g] > 0) enc[3 * m] = bits_float(float_bits(enc[3 * m]) ^ 1u);
  }
  AxisPermutation blender;
  blender.source = {0, 2, 1};
  blender.negated = 4;
  std::vector<float> file(enc.size());
  blender.map(enc, file);
  Result<LocatedPayload> bad = locate(file);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status(), Status::kChecksumMismatch) << bad.error().message;
  EXPECT_NE(bad.error().message.find("(x, z, -y)"), std::string::npos) << bad.error().message;
}

}  // namespace
}  // namespace meshbits
