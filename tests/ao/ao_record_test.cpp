// Tests of the AO record (include/meshbits/ao/ao_record.hpp): body round trips, the size query,
// every truncated prefix and garbled bodies (fresh allocations, so the sanitizer sees any
// over-read), distinct errors, canonical encoding, group mapping independent of vertex order, and
// the record inside a container embedded into a mesh.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include "meshbits/ao/ao_record.hpp"
#include "meshbits/ao/bake_ao.hpp"
#include "meshbits/core/payload.hpp"
#include "testing/generate/primitives.hpp"
#include "testing/point_meshes.hpp"
#include "testing/previous_default.hpp"

namespace meshbits {
namespace {

#ifdef MESHBITS_SANITIZE
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

AoRecord random_record(unsigned bits, size_t groups, uint32_t seed) {
  std::mt19937 rng(seed);
  AoRecord r;
  r.bits = bits;
  r.rays = 1 + rng() % kAoRecordMaxRays;
  r.seed = (uint64_t{rng()} << 32) | rng();
  r.values.resize(groups);
  for (auto& v : r.values) v = static_cast<uint16_t>(rng() & r.max_value());
  return r;
}

// Decodes `bytes` from a fresh heap block of exactly that size.
Result<AoRecord> decode_fresh(const std::vector<uint8_t>& bytes,
                              std::optional<uint64_t> groups = {}) {
  std::unique_ptr<uint8_t[]> copy(new uint8_t[bytes.size() + (bytes.empty() ? 1 : 0)]);
  if (!bytes.empty()) std::memcpy(copy.get(), bytes.data(), bytes.size());
  return decode_ao_record_body(std::span<const uint8_t>(copy.get(), bytes.size()), groups);
}

std::vector<uint8_t> encode(const AoRecord& r) {
  Result<std::vector<uint8_t>> b = encode_ao_record_body(r);
  EXPECT_TRUE(b.ok()) << b.error().message;
  return b.ok() ? *b : std::vector<uint8_t>{};
}

// Overwrites `n` bits at bit `pos` of `b` with `value` (LSB first, as the bitstream).
void poke(std::vector<uint8_t>& b, uint64_t pos, unsigned n, uint64_t value) {
  for (unsigned i = 0; i < n; ++i, ++pos) {
    const uint8_t m = static_cast<uint8_t>(1u << (pos & 7));
    if ((value >> i) & 1)
      b[pos >> 3] = static_cast<uint8_t>(b[pos >> 3] | m);
    else
      b[pos >> 3] = static_cast<uint8_t>(b[pos >> 3] & ~m);
  }
}

TEST(AoRecord, DefaultsMatchTheBaker) {
  EXPECT_EQ(std::bit_cast<uint32_t>(kAoRecordDefaultBias),
            std::bit_cast<uint32_t>(AoOptions{}.bias));
  EXPECT_EQ(kAoRecordMaxRays, kAoMaxRays);
  EXPECT_EQ(AoRecord{}.rays, kAoRaysDefault);
  EXPECT_EQ(std::bit_cast<uint32_t>(kAoRecordDefaultBias), 0x38D1B717u);
}

TEST(AoRecord, EncodeDecode_RoundTripsEveryFieldAndSizeQueryIsExact) {
  uint32_t seed = 1;
  for (unsigned bits : {1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 16u}) {
    for (size_t groups : {size_t{0}, size_t{1}, size_t{7}, size_t{1000}}) {
      AoRecord r = random_record(bits, groups, seed++);
      if (seed % 3 == 0) r.bias = 3e-3f;
      if (seed % 4 == 0) r.max_distance = 0.25f;
      if (seed % 5 == 0) r.seed = 0;
      if (seed % 7 == 0) r.seed = ~uint64_t{0};
      const std::vector<uint8_t> body = encode(r);
      EXPECT_EQ(body.size(), (ao_record_body_bits(r) + 7) / 8);
      EXPECT_EQ(ao_record_body_bits(r), ao_record_body_bits(r, groups));
      Result<AoRecord> back = decode_fresh(body, groups);
      ASSERT_TRUE(back.ok()) << back.error().message;
      EXPECT_EQ(*back, r) << "bits " << bits << " groups " << groups;
      for (size_t g = 0; g < groups; ++g)
        ASSERT_EQ(std::bit_cast<uint32_t>(back->ao(g)),
                  std::bit_cast<uint32_t>(dequantize_ao(r.values[g], bits)));
      // Without a mesh to compare with, too.
      EXPECT_TRUE(decode_fresh(body).ok());
    }
  }
}

TEST(AoRecord, HeaderCostMatchesTheDocumentedLayout) {
  AoRecord r;
  r.values.assign(10000, 0);
  // 4 + 5 + P5(256) 13 + P7(0) 7 + 2 flags + P6(10000) 19 = 50 (docs/format.md).
  EXPECT_EQ(ao_record_body_bits(r) - 6 * 10000u, 50u);
  r.bias = 2e-4f;
  r.max_distance = 1;
  EXPECT_EQ(ao_record_body_bits(r) - 6 * 10000u, 114u);
  AoRecord tiny;
  tiny.rays = 1;
  EXPECT_EQ(ao_record_body_bits(tiny), 29u);  // the smallest header
}

TEST(AoRecord, EveryTruncatedPrefixIsTruncatedNeverRead) {
  for (unsigned bits : {1u, 6u, 16u}) {
    AoRecord r = random_record(bits, 37, bits);
    r.bias = 5e-4f;
    r.max_distance = 2;
    const std::vector<uint8_t> body = encode(r);
    for (size_t n = 0; n < body.size(); ++n) {
      const std::vector<uint8_t> prefix(body.begin(), body.begin() + static_cast<ptrdiff_t>(n));
      Result<AoRecord> d = decode_fresh(prefix, 37);
      ASSERT_FALSE(d.ok()) << n;
      EXPECT_EQ(d.status(), Status::kTruncated) << n << ": " << d.error().message;
      EXPECT_NE(d.error().message.find("truncated"), std::string::npos) << d.error().message;
    }
  }
}

TEST(AoRecord, TrailingBytesBadWidthsVersionsAndGroupMismatchAreDistinctErrors) {
  AoRecord r = random_record(6, 100, 9);
  r.rays = 256;
  r.seed = 0;
  const std::vector<uint8_t> body = encode(r);
  // Trailing data.
  for (size_t extra : {1u, 2u, 100u}) {
    std::vector<uint8_t> longer = body;
    longer.resize(body.size() + extra, 0);
    EXPECT_EQ(decode_fresh(longer, 100).status(), Status::kTrailingData) << extra;
  }
  // Bit widths: bits field at stream bit 4, 5 bits wide.
  for (unsigned b = 0; b < 32; ++b) {
    if (ao_record_bits_valid(b)) continue;
    std::vector<uint8_t> bad = body;
    poke(bad, 4, 5, b);
    Result<AoRecord> d = decode_fresh(bad, 100);
    EXPECT_EQ(d.status(), Status::kMalformedRecord) << b;
    EXPECT_NE(d.error().message.find("bits per value"), std::string::npos) << d.error().message;
  }
  // Versions.
  for (unsigned v = 0; v < 16; ++v) {
    if (v == kAoRecordVersion) continue;
    std::vector<uint8_t> bad = body;
    poke(bad, 0, 4, v);
    EXPECT_EQ(decode_fresh(bad, 100).status(), Status::kUnsupportedVersion) << v;
  }
  // The mesh has another number of groups.
  Result<AoRecord> other = decode_fresh(body, 101);
  EXPECT_EQ(other.status(), Status::kInvalidMesh);
  EXPECT_NE(other.error().message.find("100 values"), std::string::npos) << other.error().message;
  EXPECT_NE(other.error().message.find("101 position groups"), std::string::npos)
      << other.error().message;
  EXPECT_EQ(decode_fresh(body, 99).status(), Status::kInvalidMesh);
  // Nonzero padding (43 + 6 x 100 = 643 bits: the last byte's top 5 bits are padding).
  ASSERT_EQ(ao_record_body_bits(r), 643u);
  std::vector<uint8_t> padded = body;
  padded.back() = static_cast<uint8_t>(padded.back() | 0x80);
  EXPECT_EQ(decode_fresh(padded, 100).status(), Status::kMalformedRecord);
}

TEST(AoRecord, OutOfRangeHeaderFieldsAreMalformed) {
  AoRecord r;
  r.values.assign(3, 1);
  const std::vector<uint8_t> body = encode(r);
  // Field positions: version 0..3, bits 4..8, rays P(5) at 9 (length 9: 5 + 8 bits), seed P(7)
  // at 22, flags at 29 and 30, groups P(6) at 31.
  {
    std::vector<uint8_t> bad = body;
    poke(bad, 9, 5, 0);  // rays length 0 -> rays = 0, then the following bits shift
    EXPECT_EQ(decode_fresh(bad).status(), Status::kMalformedRecord);
  }
  {
    std::vector<uint8_t> bad = body;
    poke(bad, 9, 5, 31);  // rays of 31 bits: more than 2^20
    Result<AoRecord> d = decode_fresh(bad);
    EXPECT_TRUE(d.status() == Status::kMalformedRecord || d.status() == Status::kTruncated)
        << d.error().message;
  }
  {
    std::vector<uint8_t> bad = body;
    poke(bad, 22, 7, 65);  // seed of 65 bits
    bad.resize(bad.size() + 16, 0);
    Result<AoRecord> d = decode_fresh(bad);
    EXPECT_EQ(d.status(), Status::kMalformedRecord);
    EXPECT_NE(d.error().message.find("seed"), std::string::npos) << d.error().message;
  }
  {
    std::vector<uint8_t> bad = body;
    poke(bad, 31, 6, 33);  // group count of 33 bits
    bad.resize(bad.size() + 16, 0);
    Result<AoRecord> d = decode_fresh(bad);
    EXPECT_EQ(d.status(), Status::kMalformedRecord);
    EXPECT_NE(d.error().message.find("group count"), std::string::npos) << d.error().message;
  }
  // Negative (including -0, a second spelling of 0), infinite and NaN bias or distance;
  // explicitly stored defaults.
  for (uint32_t pattern :
       {std::bit_cast<uint32_t>(-1.0f), 0x80000000u, 0x7F800000u, 0x7FC00000u, 0x38D1B717u, 0u}) {
    for (int which = 0; which < 2; ++which) {
      BitWriter w;
      w.write(1, 4);
      w.write(6, 5);
      w.write_prefixed(256, 5);
      w.write_prefixed(0, 7);
      if (which == 0) {
        w.write(1, 1);
        w.write(pattern, 32);
        w.write(0, 1);
      } else {
        w.write(0, 1);
        w.write(1, 1);
        w.write(pattern, 32);
      }
      w.write_prefixed(1, 6);
      w.write(5, 6);
      const std::vector<uint8_t> b = w.bytes();
      Result<AoRecord> d = decode_fresh(b, 1);
      const bool valid = (which == 0 && pattern == 0u) || (which == 1 && pattern == 0x38D1B717u);
      if (valid) {
        ASSERT_TRUE(d.ok()) << d.error().message;
        EXPECT_EQ(encode(*d), b);
      } else {
        EXPECT_EQ(d.status(), Status::kMalformedRecord) << which << " " << std::hex << pattern;
      }
    }
  }
}

TEST(AoRecord, GarbledBodiesNeverCrashAndWhatDecodesReencodesIdentically) {
  std::mt19937 rng(42);
  const int rounds = kSanitized ? 3000 : 20000;
  std::set<Status> seen;
  for (int i = 0; i < rounds; ++i) {
    AoRecord r = random_record(i % 2 ? 6u : 16u, rng() % 50, static_cast<uint32_t>(i));
    if (i % 3 == 0) r.max_distance = 0.5f;
    std::vector<uint8_t> body = encode(r);
    const int mode = i % 4;
    if (mode == 0 && !body.empty()) {  // flip 1..4 bits
      for (int k = 0, n = 1 + static_cast<int>(rng() % 4); k < n; ++k) {
        const size_t bit = rng() % (body.size() * 8);
        body[bit / 8] = static_cast<uint8_t>(body[bit / 8] ^ (1u << (bit % 8)));
      }
    } else if (mode == 1) {  // random bytes
      body.resize(rng() % 40);
      for (auto& b : body) b = static_cast<uint8_t>(rng());
    } else if (mode == 2 && !body.empty()) {  // random cut and random tail
      body.resize(rng() % body.size());
      for (int k = 0, n = static_cast<int>(rng() % 3); k < n; ++k)
        body.push_back(static_cast<uint8_t>(rng()));
    } else if (!body.empty()) {  // overwrite the header bytes
      for (size_t k = 0; k < std::min<size_t>(body.size(), 8); ++k)
        if (rng() % 2) body[k] = static_cast<uint8_t>(rng());
    }
    const std::optional<uint64_t> groups =
        rng() % 2 ? std::optional<uint64_t>(r.values.size()) : std::nullopt;
    Result<AoRecord> d = decode_fresh(body, groups);
    seen.insert(d.status());
    if (d.ok()) {
      ASSERT_EQ(encode(*d), body) << "round " << i;  // one encoding per record
      if (groups) {
        ASSERT_EQ(d->values.size(), *groups);
      }
    } else {
      ASSERT_FALSE(d.error().message.empty());
    }
  }
  for (Status s : {Status::kOk, Status::kTruncated, Status::kTrailingData, Status::kMalformedRecord,
                   Status::kUnsupportedVersion}) {
    EXPECT_TRUE(seen.count(s)) << status_name(s);
  }
}

TEST(AoRecord, EncodeRefusesInvalidFields) {
  AoRecord r;
  r.values = {0, 63};
  EXPECT_TRUE(encode_ao_record_body(r).ok());
  AoRecord bad = r;
  bad.bits = 9;
  EXPECT_EQ(encode_ao_record_body(bad).status(), Status::kInvalidArgument);
  bad = r;
  bad.values[1] = 64;
  EXPECT_EQ(encode_ao_record_body(bad).status(), Status::kInvalidArgument);
  bad = r;
  bad.rays = 0;
  EXPECT_EQ(encode_ao_record_body(bad).status(), Status::kInvalidArgument);
  bad.rays = kAoRecordMaxRays + 1;
  EXPECT_EQ(encode_ao_record_body(bad).status(), Status::kInvalidArgument);
  bad = r;
  bad.bias = -1e-4f;
  EXPECT_EQ(encode_ao_record_body(bad).status(), Status::kInvalidArgument);
  bad = r;
  bad.max_distance = INFINITY;
  EXPECT_EQ(encode_ao_record_body(bad).status(), Status::kInvalidArgument);
  bad = r;
  bad.bias = -0.0f;
  EXPECT_EQ(encode_ao_record_body(bad).status(), Status::kInvalidArgument);
  bad = r;
  bad.max_distance = -0.0f;
  EXPECT_EQ(encode_ao_record_body(bad).status(), Status::kInvalidArgument);
  Result<Record> rec = make_ao_record(r);
  ASSERT_TRUE(rec.ok());
  EXPECT_EQ(rec->type, RecordType::kAo);
  EXPECT_EQ(rec->name, "ao");
}

TEST(AoRecord, QuantizeValueMatchesQuantizeAoForEveryFloatStep) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.1f, 1.1f);
  for (unsigned bits = 1; bits <= 16; ++bits) {
    for (uint32_t q = 0; q <= (1u << bits) - 1; q += (bits > 10 ? 37 : 1)) {
      const float a = dequantize_ao(q, bits);
      ASSERT_EQ(quantize_ao_value(a, bits), quantize_ao(a, bits));
      ASSERT_EQ(quantize_ao_value(a, bits), q);
      const float mid = std::nextafter(static_cast<float>((q + 0.5) / ((1u << bits) - 1)), 0.0f);
      ASSERT_EQ(quantize_ao_value(mid, bits), quantize_ao(mid, bits));
    }
    for (int i = 0; i < 2000; ++i) {
      const float a = u(rng);
      ASSERT_EQ(quantize_ao_value(a, bits), quantize_ao(a, bits)) << a;
    }
  }
  EXPECT_EQ(quantize_ao_value(std::nan(""), 6), 0u);
}

// Independent reference: group members by masked key with a std::map, average in sorted order.
std::map<std::array<uint32_t, 3>, double> reference_group_means(const std::vector<float>& xyz,
                                                                const Layout& lay,
                                                                const std::vector<float>& ao) {
  std::map<std::array<uint32_t, 3>, std::vector<float>> members;
  const std::vector<uint32_t> gov = lay.group_of_vertex(xyz.size() / 3);
  for (size_t v = 0; v < xyz.size() / 3; ++v) {
    std::array<uint32_t, 3> key{};
    for (size_t a = 0; a < 3; ++a) {
      const uint32_t u = float_bits(xyz[3 * v + a]);
      key[a] = u & ~low_mask(lay.widths[3 * size_t{gov[v]} + a]);
    }
    members[key].push_back(ao[v]);
  }
  std::map<std::array<uint32_t, 3>, double> out;
  for (auto& [k, vals] : members) {
    std::sort(vals.begin(), vals.end());
    double s = 0;
    for (float f : vals) s += f;
    out[k] = s / static_cast<double>(vals.size());
  }
  return out;
}

TEST(AoRecord, GroupValuesAreMeansOfMembersAndIndependentOfVertexOrder) {
  // Random points with exact duplicates, plus near-duplicates that differ only in slot bits (one
  // group, different per-vertex AO).
  std::vector<float> xyz = testing::random_points(3000, 11);
  std::mt19937 rng(12);
  for (size_t i = 0; i < 300; ++i) {
    const size_t v = rng() % 3000;
    float p[3] = {xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]};
    for (float& c : p)
      c = bits_float(float_bits(c) ^ (rng() & 3u));  // low 2 bits: inside every slot
    xyz.insert(xyz.end(), p, p + 3);
  }
  const size_t n = xyz.size() / 3;
  std::vector<float> ao(n);
  for (size_t v = 0; v < n; ++v) ao[v] = static_cast<float>(rng() % 1000) / 999.0f;
  const Reservoir res(xyz);
  const ReservoirSettings s = res.default_settings();
  const Layout lay = res.layout(s);
  AoRecord r;
  set_ao_record_values(r, lay, ao);
  ASSERT_EQ(r.values.size(), lay.group_count());
  ASSERT_LT(lay.group_count(), n);  // some groups have several members with different AO
  // Against the independent reference, in slot order (std::map order = unsigned lexicographic).
  const auto ref = reference_group_means(xyz, lay, ao);
  ASSERT_EQ(ref.size(), lay.group_count());
  size_t g = 0;
  for (const auto& [key, mean] : ref) {
    ASSERT_EQ(r.values[g], quantize_ao_value(mean, r.bits)) << g;
    ++g;
  }
  // Shuffle the vertices (and their AO): same record body.
  const std::vector<uint8_t> body = encode(r);
  for (uint32_t seed : {1u, 2u, 3u}) {
    const std::vector<uint32_t> perm = testing::random_permutation(n, seed);
    const std::vector<float> xyz2 = testing::permuted(xyz, perm);
    std::vector<float> ao2(n);
    for (size_t v = 0; v < n; ++v) ao2[v] = ao[perm[v]];
    const Reservoir res2(xyz2);
    AoRecord r2;
    set_ao_record_values(r2, res2.layout(s), ao2);
    EXPECT_EQ(encode(r2), body) << seed;
    // Per-vertex values follow their vertex.
    const std::vector<float> back = ao_record_vertex_values(r, lay, n);
    const std::vector<float> back2 = ao_record_vertex_values(r2, res2.layout(s), n);
    for (size_t v = 0; v < n; ++v) ASSERT_EQ(back2[v], back[perm[v]]);
  }
}

TEST(AoRecord, ZeroWidthGroupsAreIncludedAndDecodeToTheirValue) {
  // Vertices at the origin and with zero coordinates: slots of width 0 (a group with no capacity
  // still has an AO value).
  std::vector<float> xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0.5f, 0.5f, 0.5f};
  const Reservoir res(xyz);
  const Layout lay = res.layout(res.default_settings());
  ASSERT_EQ(lay.group_count(), 5u);
  bool has_zero_width = false;
  for (size_t g = 0; g < lay.group_count(); ++g)
    has_zero_width =
        has_zero_width || (lay.widths[3 * g] + lay.widths[3 * g + 1] + lay.widths[3 * g + 2] == 0);
  EXPECT_TRUE(has_zero_width);
  const std::vector<float> ao = {0.25f, 1, 1, 1, 0.75f, 0.5f};  // origin twice: mean 0.5
  AoRecord r;
  r.bits = 16;
  set_ao_record_values(r, lay, ao);
  const std::vector<float> back = ao_record_vertex_values(r, lay, 6);
  EXPECT_EQ(back[0], back[4]);
  EXPECT_NEAR(back[0], 0.5f, 1e-5f);
  EXPECT_NEAR(back[5], 0.5f, 1e-5f);
  EXPECT_EQ(back[1], 1.0f);
}

TEST(AoRecord, EmbeddedRecordDecodesAgainstTheEncodedMeshAndKeepsOtherRecords) {
  const Mesh sphere = generate::uv_sphere(48, 24, 1.0, true);
  std::vector<float> xyz = sphere.positions;
  const size_t n = xyz.size() / 3;
  // A blob first, then the AO record (as encode-ao would do on an embedded file).
  Record blob{RecordType::kBlob, "id", {1, 2, 3, 4, 5}};
  ASSERT_TRUE(embed_records(xyz, {blob}).ok());
  const Reservoir before(xyz);
  Result<LocatedPayload> existing = read_payload(before);
  ASSERT_TRUE(existing.ok());
  const ReservoirSettings s = existing->container.settings;
  const Layout lay = before.layout(s);
  std::vector<float> ao(n);
  for (size_t v = 0; v < n; ++v) ao[v] = 0.5f + 0.5f * xyz[3 * v + 1];  // smooth in y
  AoRecord r;
  r.seed = 77;
  set_ao_record_values(r, lay, ao);
  Result<Record> rec = make_ao_record(r);
  ASSERT_TRUE(rec.ok());
  const uint64_t record_bits = 8 * rec->body.size();
  Result<WriteReport> rep = embed_records(xyz, {*rec});
  ASSERT_TRUE(rep.ok()) << rep.error().message;
  EXPECT_GE(rep->bits, record_bits);
  const Reservoir after(xyz);
  Result<LocatedPayload> p = read_payload(after);
  ASSERT_TRUE(p.ok()) << p.error().message;
  ASSERT_EQ(p->container.records.size(), 2u);
  EXPECT_EQ(p->container.records[0], blob);
  const Layout lay2 = after.layout(p->container.settings);
  EXPECT_EQ(lay2.group_start, lay.group_start);  // embedding never changes the groups
  EXPECT_EQ(lay2.members, lay.members);
  const Record* stored = p->container.find("ao");
  ASSERT_NE(stored, nullptr);
  Result<AoRecord> back = read_ao_record(*stored, lay2);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(*back, r);
  const std::vector<float> per_vertex = ao_record_vertex_values(*back, lay2, n);
  for (size_t v = 0; v < n; ++v) {
    ASSERT_EQ(per_vertex[v], dequantize_ao(quantize_ao(ao[v], 6), 6))
        << v;  // one position per group here
    ASSERT_LE(std::fabs(per_vertex[v] - ao[v]), 0.5f / 63 + 1e-6f);
  }
  // Against a layout of other settings the group count differs: the mismatch error.
  const Layout coarse = after.layout(ReservoirSettings::fixed(23));
  if (coarse.group_count() != lay2.group_count()) {
    EXPECT_EQ(read_ao_record(*stored, coarse).status(), Status::kInvalidMesh);
  }
  EXPECT_EQ(read_ao_record(blob, lay2).status(), Status::kInvalidArgument);
  // Other settings while the AO record is kept are refused by the one rule
  // (record_tied_to_settings(), shared with encode_ao()), and nothing is written.
  const std::vector<float> kept = xyz;
  EmbedOptions other;
  other.settings = ReservoirSettings::fixed(4);
  Result<WriteReport> refused = embed_records(xyz, {blob}, other);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status(), Status::kInvalidArgument);
  EXPECT_NE(refused.error().message.find("the mesh's ao record 'ao' is tied to its current settings"),
            std::string::npos)
      << refused.error().message;
  EXPECT_EQ(xyz, kept);
  // Writing the AO record itself anew under the new settings is not blocked by it.
  const std::string written[] = {"ao"};
  EXPECT_FALSE(record_tied_to_settings(p->container.records, written, p->container.settings, 0));
  EXPECT_TRUE(record_tied_to_settings(p->container.records, {}, p->container.settings, 0));
}

// docs/format.md section 10, "Example": the Box sample's 8 corners, AO 1 everywhere.
TEST(AoRecord, DocumentedExampleBytes) {
  std::vector<float> xyz;
  for (int rep = 0; rep < 3; ++rep) {
    for (int i = 0; i < 8; ++i) {
      xyz.insert(xyz.end(), {i & 1 ? 0.5f : -0.5f, i & 2 ? 0.5f : -0.5f, i & 4 ? 0.5f : -0.5f});
    }
  }
  const Reservoir res(xyz);
  // The documented example is at tolerance 2^-14 (docs/format.md section 9: the default before
  // meshbits 0.3; today's default holds only 72 bits here).
  const ReservoirSettings settings = testing::previous_default_settings(res.stats());
  const Layout lay = res.layout(settings);
  ASSERT_EQ(lay.group_count(), 8u);
  EXPECT_EQ(lay.capacity_bits, 240u);
  AoRecord r;
  set_ao_record_values(r, lay, std::vector<float>(24, 1.0f));
  EXPECT_EQ(encode(r), (std::vector<uint8_t>{0x61, 0x12, 0x00, 0x00, 0x02, 0xFF, 0xFF, 0xFF, 0xFF,
                                             0xFF, 0xFF}));
  Container c;
  c.settings = settings;
  c.records.push_back(*make_ao_record(r));
  EXPECT_EQ(serialized_bits(c), 199u);
}

TEST(AoRecord, TooSmallMeshDoesNotFit) {
  // One triangle: 9 coordinates of 9..13 bits hold less than the container needs (header 47,
  // record overhead 63 with the name "ao", body 56 bits).
  std::vector<float> xyz = {0.1f, 0.2f, 0.3f, 1.1f, 0.2f, 0.3f, 0.1f, 1.2f, 0.3f};
  const Reservoir res(xyz);
  const Layout lay = res.layout(res.default_settings());
  AoRecord r;
  set_ao_record_values(r, lay, std::vector<float>(3, 1.0f));
  Result<Record> rec = make_ao_record(r);
  ASSERT_TRUE(rec.ok());
  const std::vector<float> before = xyz;
  Result<WriteReport> rep = embed_records(xyz, {*rec});
  EXPECT_EQ(rep.status(), Status::kDoesNotFit);
  EXPECT_EQ(xyz, before);
}

}  // namespace
}  // namespace meshbits
