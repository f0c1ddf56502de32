// The redundant layout (core/redundancy.hpp, docs/format.md section 12): round trip, deleted
// vertices, flipped bits, a deleted largest coordinate, switching layouts, and files written
// without redundancy reading exactly as before.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "meshbits/core/checksum.hpp"
#include "meshbits/core/records.hpp"
#include "meshbits/core/redundancy.hpp"
#include "testing/point_meshes.hpp"
#include "testing/previous_default.hpp"

namespace meshbits {
namespace {

using testing::random_points;
using testing::seamed_sphere;

std::vector<Record> sample_records() {
  std::vector<uint8_t> blob(300);
  for (size_t i = 0; i < blob.size(); ++i) blob[i] = static_cast<uint8_t>(i * 37 + 11);
  return {make_text_record("note", "survives deletion and flipped bits"),
          make_blob_record("data", blob)};
}

EmbedOptions redundant(double r = kDefaultRedundancy) {
  EmbedOptions o;
  o.redundancy = r;
  return o;
}

// Removes each vertex with probability `fraction` (the positions of the others stay bit-exact,
// as gltf-transform simplify leaves them).
std::vector<float> delete_vertices(const std::vector<float>& p, double fraction, uint32_t seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution drop(fraction);
  std::vector<float> out;
  for (size_t v = 0; v < p.size() / 3; ++v) {
    if (!drop(rng)) out.insert(out.end(), {p[3 * v], p[3 * v + 1], p[3 * v + 2]});
  }
  return out;
}

// Flips `fraction` of the bits of the layout `lay` (random slot bits, in every member of the
// group, so that each flip reaches the reader).
void flip_layout_bits(std::vector<float>& p, const Layout& lay, double fraction, uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<uint64_t> start(lay.group_count() + 1, 0);  // first bit of each group
  for (size_t g = 0; g < lay.group_count(); ++g) {
    start[g + 1] = start[g] + lay.widths[3 * g] + lay.widths[3 * g + 1] + lay.widths[3 * g + 2];
  }
  const auto flips = static_cast<uint64_t>(fraction * double(lay.capacity_bits));
  for (uint64_t f = 0; f < flips; ++f) {
    const uint64_t bit = rng() % lay.capacity_bits;
    const auto g =
        static_cast<size_t>(std::upper_bound(start.begin(), start.end(), bit) - start.begin() - 1);
    uint64_t b = bit - start[g];
    size_t a = 0;
    while (b >= lay.widths[3 * g + a]) b -= lay.widths[3 * g + a++];
    for (uint32_t j = lay.group_start[g]; j < lay.group_start[g + 1]; ++j) {
      float& c = p[3 * size_t{lay.members[j]} + a];
      c = bits_float(float_bits(c) ^ (1u << b));
    }
  }
}

TEST(Redundancy, RoundTripsAndReportsTheLayout) {
  std::vector<float> p = seamed_sphere(64, 128);
  Result<WriteReport> rep = embed(p, sample_records(), redundant());
  ASSERT_TRUE(rep.ok()) << rep.error().message;
  ASSERT_TRUE(rep->redundancy);
  EXPECT_GE(rep->redundancy->parity_fraction(), 0.5);
  EXPECT_GT(rep->redundancy->cost_ratio(), 1.0);
  Result<LocatedPayload> got = locate(p);
  ASSERT_TRUE(got.ok()) << got.error().message;
  ASSERT_TRUE(got->redundancy);
  EXPECT_EQ(got->container.records, sample_records());
  EXPECT_EQ(got->redundancy->erased_symbols, got->redundancy->unheld_symbols);
  EXPECT_EQ(got->redundancy->corrected_symbols, 0u);
  // The plain layout sees nothing.
  EXPECT_EQ(read_payload(Reservoir(p), false).status(), Status::kNoPayload);
}

TEST(Redundancy, SurvivesDeletedVertices) {
  std::vector<float> p = seamed_sphere(64, 128);
  // At 2^-14 (the default before meshbits 0.3): today's 3-bit default gives this small mesh too few
  // cells per symbol for 10% deleted vertices.
  EmbedOptions o = redundant();
  o.settings = testing::previous_default_settings(p);
  ASSERT_TRUE(embed(p, sample_records(), o).ok());
  for (const double fraction : {0.02, 0.05, 0.10}) {
    for (uint32_t seed = 1; seed <= 5; ++seed) {
      const std::vector<float> cut = delete_vertices(p, fraction, seed);
      Result<LocatedPayload> got = locate(cut);
      ASSERT_TRUE(got.ok()) << fraction << " seed " << seed << ": " << got.error().message;
      EXPECT_EQ(got->container.records, sample_records());
    }
  }
}

TEST(Redundancy, RepairsOnePercentFlippedBits) {
  std::vector<float> p = random_points(10000, 3);
  Result<WriteReport> rep = embed(p, sample_records(), redundant());
  ASSERT_TRUE(rep.ok()) << rep.error().message;
  const Layout lay = Reservoir(p).layout(rep->settings);
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    std::vector<float> damaged = p;
    flip_layout_bits(damaged, lay, 0.01, seed);
    Result<LocatedPayload> got = locate(damaged);
    ASSERT_TRUE(got.ok()) << "seed " << seed << ": " << got.error().message;
    EXPECT_EQ(got->container.records, sample_records());
  }
  // Deleted vertices and flipped bits together.
  std::vector<float> both = delete_vertices(p, 0.02, 9);
  flip_layout_bits(both, Reservoir(both).layout(rep->settings), 0.01, 9);
  Result<LocatedPayload> got = locate(both);
  ASSERT_TRUE(got.ok()) << got.error().message;
  EXPECT_EQ(got->container.records, sample_records());
}

// A container as large as the mesh holds at the default redundancy (few cells per symbol, a
// quarter of the symbols held by no cell): 2% deleted vertices and 1% flipped bits are still
// repaired, by the Reed-Solomon code rather than by votes.
TEST(Redundancy, ALargestContainerSurvivesDeletionAndFlips) {
  std::vector<float> p0 = random_points(8000, 4);
  // Measured at 2^-14 (the default before meshbits 0.3; at today's 3 bits per axis a group holds
  // fewer cells and one seed of six fails).
  const auto dense_redundant = [&p0] {
    EmbedOptions o;
    o.redundancy = kDefaultRedundancy;
    o.settings = testing::previous_default_settings(p0);
    return o;
  };
  // The largest blob that fits, to within 1%: between a fifth and a third of the plain capacity.
  const uint64_t plain = Reservoir(p0).layout(*dense_redundant().settings).capacity_bits / 8;
  size_t lo = plain / 5, hi = plain / 3;
  while (hi - lo > plain / 300) {
    const size_t mid = (lo + hi) / 2;
    std::vector<float> q = p0;
    (embed(q, {make_blob_record("b", std::vector<uint8_t>(mid, 1))}, dense_redundant()).ok() ? lo : hi) =
        mid;
  }
  std::vector<uint8_t> blob(lo);
  for (size_t i = 0; i < blob.size(); ++i) blob[i] = static_cast<uint8_t>(i * 131 + 7);
  std::vector<float> p = p0;
  Result<WriteReport> rep = embed(p, {make_blob_record("b", blob)}, dense_redundant());
  ASSERT_TRUE(rep.ok()) << rep.error().message;
  const double plain_bytes = double(Reservoir(p0).layout(rep->settings).capacity_bits) / 8;
  std::printf(
      "largest redundant blob %zu bytes of %.0f plain; cost x%.2f; %llu cells for %llu symbols\n",
      lo, plain_bytes, rep->redundancy->cost_ratio(),
      static_cast<unsigned long long>(rep->redundancy->cells),
      static_cast<unsigned long long>(rep->redundancy->symbols));
  EXPECT_GT(double(lo), plain_bytes / 6);
  // The estimate info reports is within 25% of the measured largest container.
  EXPECT_NEAR(double(rep->redundancy->capacity_bytes_estimate()), double(lo), 0.25 * double(lo));
  int survived = 0;
  const int trials = 6;
  for (uint32_t seed = 1; seed <= trials; ++seed) {
    std::vector<float> damaged = delete_vertices(p, 0.02, seed);
    flip_layout_bits(damaged, Reservoir(damaged).layout(rep->settings), 0.01, seed);
    Result<LocatedPayload> got = locate(damaged);
    if (got.ok()) {
      ++survived;
      EXPECT_EQ(got->container.records[0].body, blob);
      EXPECT_GT(got->redundancy->corrected_symbols, 0u);
      EXPECT_GT(got->redundancy->erased_symbols, got->redundancy->unheld_symbols);
    } else {
      std::printf("seed %u: %s\n", seed, got.error().message.c_str());
    }
  }
  std::printf("survived %d of %d\n", survived, trials);
  EXPECT_EQ(survived, trials);
}

// The only vertex of the largest exponent is deleted: the mesh's e_ref drops, the stored one gives
// the slot widths back.
TEST(Redundancy, SurvivesDeletingTheLargestCoordinate) {
  std::vector<float> p = random_points(20000, 5, -0.9f, 0.9f);
  p.insert(p.begin(), {1.5f, 0.25f, 0.25f});
  const int e_ref = Reservoir(p).stats().e_ref;
  ASSERT_EQ(e_ref, 0);
  ASSERT_TRUE(embed(p, sample_records(), redundant()).ok());
  const std::vector<float> cut(p.begin() + 3, p.end());
  ASSERT_EQ(Reservoir(cut).stats().e_ref, -1);
  Result<LocatedPayload> got = locate(cut);
  ASSERT_TRUE(got.ok()) << got.error().message;
  EXPECT_EQ(got->container.records, sample_records());
  EXPECT_EQ(got->e_ref, e_ref);
  // Embedding again keeps the slot widths it was found with.
  std::vector<float> again = cut;
  ASSERT_TRUE(embed(again, {make_text_record("more", "x")}).ok());
  Result<LocatedPayload> back = locate(again);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->container.records.size(), 3u);
  EXPECT_TRUE(back->redundancy);
}

TEST(Redundancy, TooMuchDamageIsAnErrorNeverData) {
  std::vector<float> p = seamed_sphere(32, 64);
  ASSERT_TRUE(embed(p, sample_records(), redundant(0.2)).ok());
  int errors = 0;
  for (uint32_t seed = 1; seed <= 10; ++seed) {
    const std::vector<float> cut = delete_vertices(p, 0.6, seed);
    Result<LocatedPayload> got = locate(cut);
    if (got.ok()) {
      EXPECT_EQ(got->container.records, sample_records());
    } else {
      ++errors;
      EXPECT_TRUE(got.status() == Status::kChecksumMismatch || got.status() == Status::kNoPayload)
          << got.error().message;
    }
  }
  EXPECT_GT(errors, 0);
}

TEST(Redundancy, RefusesAMeshTooSmallAndLeavesItUnchanged) {
  std::vector<float> p = testing::box24();
  const std::vector<float> before = p;
  Result<WriteReport> rep = embed(p, {make_text_record("n", "hi")}, redundant());
  EXPECT_EQ(rep.status(), Status::kDoesNotFit);
  EXPECT_EQ(p, before);
  std::vector<float> q = seamed_sphere(16, 32);
  const std::vector<float> q_before = q;
  std::vector<uint8_t> big(4000, 7);
  EXPECT_EQ(embed(q, {make_blob_record("big", big)}, redundant()).status(), Status::kDoesNotFit);
  EXPECT_EQ(q, q_before);
  EXPECT_EQ(embed(q, {make_blob_record("n", {1})}, redundant(0.95)).status(),
            Status::kInvalidArgument);
}

TEST(Redundancy, SwitchingLayoutsLeavesOneContainer) {
  std::vector<float> p = seamed_sphere(64, 128);
  ASSERT_TRUE(embed(p, {make_text_record("a", "plain")}).ok());
  ASSERT_TRUE(embed(p, {make_text_record("b", "redundant")}, redundant()).ok());
  EXPECT_EQ(read_payload(Reservoir(p), false).status(), Status::kNoPayload);
  Result<LocatedPayload> got = locate(p);
  ASSERT_TRUE(got.ok() && got->redundancy);
  EXPECT_EQ(got->container.records.size(), 2u);
  // Unset keeps the redundant layout; 0 goes back to the plain one and destroys the preamble.
  ASSERT_TRUE(embed(p, {make_text_record("c", "kept")}).ok());
  ASSERT_TRUE(locate(p)->redundancy);
  ASSERT_TRUE(embed(p, {make_text_record("d", "plain again")}, redundant(0)).ok());
  EXPECT_EQ(read_redundant(Reservoir(p)).status(), Status::kNoPayload);
  got = locate(p);
  ASSERT_TRUE(got.ok());
  EXPECT_FALSE(got->redundancy);
  EXPECT_EQ(got->container.records.size(), 4u);
  // Other settings: the old preamble is destroyed as well.
  EmbedOptions other = redundant();
  other.settings = ReservoirSettings::fixed(4);
  ASSERT_TRUE(embed(p, {make_text_record("e", "fixed")}, redundant()).ok());
  ASSERT_TRUE(embed(p, {make_text_record("f", "fixed")}, other).ok());
  got = locate(p);
  ASSERT_TRUE(got.ok() && got->redundancy);
  EXPECT_EQ(got->container.settings, ReservoirSettings::fixed(4));
}

TEST(Redundancy, MeshWithoutPayloadHasNone) {
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    const std::vector<float> p = random_points(5000, seed);
    EXPECT_EQ(read_redundant(Reservoir(p)).status(), Status::kNoPayload);
    EXPECT_EQ(locate(p).status(), Status::kNoPayload);
  }
}

// A file written without redundancy is written and read exactly as before this layout existed:
// the positions after embedding equal (CRC-32 of their bytes) those the previous release wrote.
TEST(Redundancy, PlainFilesAreWrittenAndReadAsBefore) {
  std::vector<float> p = seamed_sphere(64, 128);
  EmbedOptions old;  // the settings the previous release wrote by default (2^-14)
  old.settings = testing::previous_default_settings(p);
  Result<WriteReport> rep = embed(p, sample_records(), old);
  ASSERT_TRUE(rep.ok());
  EXPECT_FALSE(rep->redundancy);
  const uint32_t crc =
      crc32({reinterpret_cast<const uint8_t*>(p.data()), p.size() * sizeof(float)});
  // Computed with the code of commit ccff1a8, before the redundant layout existed.
  EXPECT_EQ(crc, 0x36854983u) << std::hex << crc;
  Result<LocatedPayload> a = read_payload(Reservoir(p));
  Result<LocatedPayload> b = read_payload(Reservoir(p), false);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_FALSE(a->redundancy);
  EXPECT_EQ(a->container.records, b->container.records);
  EXPECT_EQ(a->bits, b->bits);
  EXPECT_EQ(a->groups_used, b->groups_used);
}

}  // namespace
}  // namespace meshbits
