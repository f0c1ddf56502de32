#include "meshbits/core/container.hpp"

#include <gtest/gtest.h>

#include <random>

#include "meshbits/core/payload.hpp"
#include "testing/point_meshes.hpp"
#include "testing/previous_default.hpp"

namespace meshbits {
namespace {

Record text(std::string name, std::string value) {
  return {RecordType::kText, std::move(name), std::vector<uint8_t>(value.begin(), value.end())};
}
Record blob(std::string name, size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> b(n);
  for (auto& x : b) x = static_cast<uint8_t>(rng());
  return {RecordType::kBlob, std::move(name), std::move(b)};
}

Result<Container> parse(std::span<const uint8_t> bytes, uint64_t bits) {
  BitReader in(bytes, bits);
  Result<ContainerHeader> h = read_header(in);
  if (!h.ok()) return Result<Container>(h.error());
  return read_records(in, *h);
}

TEST(Container, SerializeParseRoundTripsEveryRecord) {
  Container c;
  c.settings = ReservoirSettings::tolerance(-14);
  c.records = {text("note", "hello, mesh"), blob("", 0, 1), blob("data.bin", 1000, 2),
               {RecordType{9}, "future", {1, 2, 3}}};  // an unknown type is carried opaquely
  ASSERT_TRUE(validate(c).ok());
  const BitWriter w = serialize(c);
  EXPECT_EQ(w.bit_count(), serialized_bits(c));
  Result<Container> back = parse(w.bytes(), w.bit_count());
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->settings, c.settings);
  EXPECT_EQ(back->records, c.records);
}

TEST(Container, OneSmallRecordCostsAtMost96BitsOfOverhead) {
  Container c;
  c.settings = ReservoirSettings::fixed(10);
  for (size_t n = 0; n <= 15; ++n) {
    c.records = {blob("", n, 3)};
    const uint64_t overhead = serialized_bits(c) - 8 * n;
    EXPECT_LE(overhead, 96u) << n;
  }
  c.records = {blob("", 15, 3)};
  EXPECT_EQ(serialized_bits(c) - 120, 94u);
}

TEST(Container, ValidateRejectsWhatCannotBeWritten) {
  Container c;
  c.settings = ReservoirSettings::fixed(4);
  EXPECT_FALSE(validate(c).ok());  // no records
  c.records = {text("a", "x"), text("a", "y")};
  EXPECT_FALSE(validate(c).ok());  // duplicate names
  c.records = {text(std::string(128, 'n'), "x")};
  EXPECT_FALSE(validate(c).ok());
  c.records = {text("bad\x01name", "x")};
  EXPECT_FALSE(validate(c).ok());
  c.records = {text("t", "\xff\xfe")};
  EXPECT_FALSE(validate(c).ok());  // text that is not UTF-8
  c.records = {{RecordType{0}, "zero", {}}};
  EXPECT_FALSE(validate(c).ok());
  c.records = {text("ok", "caf\xc3\xa9")};
  EXPECT_TRUE(validate(c).ok());
  c.settings = ReservoirSettings::fixed(24);
  EXPECT_FALSE(validate(c).ok());
}

// Every prefix of a valid container, in a fresh allocation of exactly its size (ASan catches any
// over-read), is refused: header cut -> kNoPayload, records cut -> kTruncated.
TEST(Container, EveryTruncatedPrefixIsRefused) {
  Container c;
  c.settings = ReservoirSettings::tolerance(-3);
  c.records = {text("k", "value"), blob("b", 40, 4)};
  const BitWriter w = serialize(c);
  const uint64_t header_bits = 16 + 4 + 8 + prefixed_bits(c.records.size(), 3) + 16;
  for (uint64_t bits = 0; bits < w.bit_count(); ++bits) {
    std::vector<uint8_t> prefix(w.bytes().begin(), w.bytes().begin() + static_cast<ptrdiff_t>((bits + 7) / 8));
    Result<Container> r = parse(prefix, bits);
    ASSERT_FALSE(r.ok()) << bits;
    if (bits < header_bits) {
      ASSERT_EQ(r.status(), Status::kNoPayload) << bits;
    } else {
      ASSERT_EQ(r.status(), Status::kTruncated) << bits << " " << r.error().message;
    }
  }
}

// Flipping any single bit is detected: never decoded into different records.
TEST(Container, EverySingleBitFlipIsDetected) {
  Container c;
  c.settings = ReservoirSettings::fixed(12);
  c.records = {text("author", "meshbits"), blob("id", 16, 5)};
  const BitWriter w = serialize(c);
  for (uint64_t i = 0; i < w.bit_count(); ++i) {
    std::vector<uint8_t> bytes = w.bytes();
    bytes[i / 8] = static_cast<uint8_t>(bytes[i / 8] ^ (1u << (i % 8)));
    Result<Container> r = parse(bytes, w.bit_count());
    ASSERT_FALSE(r.ok()) << "bit " << i;
    const Status s = r.status();
    ASSERT_TRUE(s == Status::kNoPayload || s == Status::kChecksumMismatch || s == Status::kTruncated ||
                s == Status::kUnsupportedVersion || s == Status::kMalformedRecord)
        << "bit " << i << ": " << status_name(s);
    if (i >= 47 + 4 + 3 + 48 + 5 + 0) {  // past the first record's name: only record checks apply
      ASSERT_NE(s, Status::kNoPayload) << i;
    }
  }
}

TEST(Container, NewerVersionIsReportedAsSuch) {
  BitWriter w;
  const uint8_t settings = ReservoirSettings::fixed(3).to_byte();
  w.write(kMagic, 16);
  w.write(2, 4);
  w.write(settings, 8);
  w.write_prefixed(1, 3);
  w.write(detail::header_crc(2, settings, 1), 16);
  BitReader in(w.bytes(), w.bit_count());
  EXPECT_EQ(read_header(in).status(), Status::kUnsupportedVersion);
}

TEST(Container, PutReplacesTheRecordOfTheSameNameAndKeepsOthers) {
  Container c;
  c.put(text("a", "1"));
  c.put(text("b", "2"));
  c.put(blob("a", 3, 1));
  ASSERT_EQ(c.records.size(), 2u);
  EXPECT_EQ(c.records[0].name, "a");
  EXPECT_EQ(c.records[0].type, RecordType::kBlob);
  EXPECT_TRUE(c.remove("b"));
  EXPECT_FALSE(c.remove("b"));
}

// ---- containers inside positions (payload.hpp) ----

TEST(Payload, EmbedThenReadRoundTripsForEveryCandidateSetting) {
  const auto base = testing::seamed_sphere(24, 40, 0.8f, 0.1f, 0.2f, -0.3f);
  const Reservoir r0(base);
  size_t tried = 0;
  for (const auto s : candidate_settings()) {
    if (r0.capacity_bits(s) < 400) continue;
    ++tried;
    auto p = base;
    EmbedOptions opt;
    opt.settings = s;
    Result<WriteReport> w = embed_records(p, {text("t", "round trip"), blob("b", 20, 7)}, opt);
    ASSERT_TRUE(w.ok()) << s.describe(r0.stats().e_ref) << ": " << w.error().message;
    const Reservoir r(p);
    Result<LocatedPayload> back = read_payload(r);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->container.settings, s);
    ASSERT_EQ(back->container.records.size(), 2u);
    EXPECT_EQ(back->container.records[1], blob("b", 20, 7));
    EXPECT_EQ(back->bits, w->bits);
    for (size_t a = 0; a < 3; ++a) EXPECT_LE(w->measured_displacement[a], w->bound.axis[a]);
  }
  EXPECT_GT(tried, 30u);
}

TEST(Payload, DecodesAfterVertexShuffleAndAfterMergingDuplicates) {
  const auto base = testing::seamed_sphere(30, 50);
  auto p = base;
  ASSERT_TRUE(embed_records(p, {blob("payload", 300, 9)}).ok());
  const auto perm = testing::random_permutation(p.size() / 3, 4);
  const auto shuffled = testing::permuted(p, perm);
  const auto merged = testing::welded(p);
  ASSERT_LT(merged.size(), p.size());
  for (const auto* q : {&shuffled, &merged}) {
    Result<LocatedPayload> back = read_payload(Reservoir(*q));
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->container.records[0], blob("payload", 300, 9));
  }
}

TEST(Payload, EmbedAddsToAndReplacesInTheExistingContainer) {
  auto p = testing::random_points(3000, 5);
  ASSERT_TRUE(embed_records(p, {text("a", "first")}).ok());
  ASSERT_TRUE(embed_records(p, {text("b", "second")}).ok());
  ASSERT_TRUE(embed_records(p, {text("a", "replaced")}).ok());
  Result<LocatedPayload> back = read_payload(Reservoir(p));
  ASSERT_TRUE(back.ok());
  ASSERT_EQ(back->container.records.size(), 2u);
  EXPECT_EQ(back->container.records[0], text("a", "replaced"));
  EXPECT_EQ(back->container.records[1], text("b", "second"));
}

TEST(Payload, ChangingSettingsLeavesExactlyOneValidContainer) {
  auto p = testing::random_points(3000, 6);
  EmbedOptions big;
  big.settings = ReservoirSettings::fixed(12);
  ASSERT_TRUE(embed_records(p, {blob("x", 200, 1)}, big).ok());
  EmbedOptions small;
  small.settings = ReservoirSettings::fixed(2);
  Result<WriteReport> w = embed_records(p, {text("y", "new")}, small);
  ASSERT_TRUE(w.ok()) << w.error().message;
  EXPECT_TRUE(w->replaced_settings);
  const Reservoir r(p);
  Result<LocatedPayload> back = read_payload(r);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->container.settings, small.settings);
  EXPECT_EQ(back->container.records.size(), 2u);  // the old record was carried over
  int valid = 0;
  for (const auto s : candidate_settings()) {
    const Layout head = r.layout(s, kHeaderMaxBits);
    const uint64_t n = std::min<uint64_t>(head.capacity_bits, kHeaderMaxBits);
    const auto bytes = read_slots(r.bits(), head, n);
    BitReader in(bytes, n);
    valid += read_header(in, s).ok();
  }
  EXPECT_EQ(valid, 1);
}

TEST(Payload, TooLargeIsRefusedAndChangesNothing) {
  auto p = testing::box24();
  const auto before = p;
  Result<WriteReport> w = embed_records(p, {blob("big", 100, 2)});
  ASSERT_EQ(w.status(), Status::kDoesNotFit);
  EXPECT_NE(w.error().message.find("needs"), std::string::npos);
  EXPECT_EQ(std::memcmp(p.data(), before.data(), p.size() * 4), 0);
  // A few bytes do fit into the 24-vertex box at 2^-14 (240 bits; the default since meshbits 0.3,
  // 2^-21, holds only 72).
  EmbedOptions dense;
  dense.settings = testing::previous_default_settings(p);
  Result<WriteReport> ok = embed_records(p, {text("id", "box-42")}, dense);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_LE(ok->bits, 240u);
}

TEST(Payload, CorruptedPayloadBitIsReportedAsChecksumMismatch) {
  auto p = testing::random_points(2000, 8);
  ASSERT_TRUE(embed_records(p, {blob("data", 64, 3)}).ok());
  const Reservoir r(p);
  Result<LocatedPayload> ok = read_payload(r);
  ASSERT_TRUE(ok.ok());
  const Layout lay = r.layout(ok->container.settings, ok->bits);
  // Flip one bit in the middle of the body: bit 0 of the x slot of a group near the middle.
  const size_t g = lay.group_count() / 2;
  for (uint32_t j = lay.group_start[g]; j < lay.group_start[g + 1]; ++j) {
    float& f = p[3 * size_t{lay.members[j]}];
    f = bits_float(float_bits(f) ^ 1u);
  }
  Result<LocatedPayload> bad = read_payload(Reservoir(p));
  EXPECT_EQ(bad.status(), Status::kChecksumMismatch) << status_name(bad.status());
  // Embedding into it refuses unless told to discard the damaged payload.
  auto q = p;
  EXPECT_EQ(embed_records(q, {text("n", "v")}).status(), Status::kChecksumMismatch);
  EmbedOptions discard;
  discard.discard_damaged = true;
  EXPECT_TRUE(embed_records(q, {text("n", "v")}, discard).ok());
}

TEST(Payload, MeshesWithoutPayloadAreReportedAsSuch) {
  for (uint32_t seed = 0; seed < 30; ++seed) {
    const auto p = testing::random_points(500 + 50 * seed, seed);
    EXPECT_EQ(read_payload(Reservoir(p)).status(), Status::kNoPayload) << seed;
  }
  EXPECT_EQ(read_payload(Reservoir(std::vector<float>{})).status(), Status::kNoPayload);
  EXPECT_EQ(read_payload(Reservoir(std::vector<float>(30, 0.0f))).status(), Status::kNoPayload);
}

TEST(Payload, ZeroCapacityMeshIsRefused) {
  std::vector<float> p(30, 0.0f);
  EXPECT_EQ(embed_records(p, {text("a", "b")}).status(), Status::kDoesNotFit);
}

}  // namespace
}  // namespace meshbits

namespace meshbits {
namespace {

TEST(Payload, LayoutBoundRecordsRefuseASettingsChange) {
  auto p = testing::random_points(3000, 10);
  ASSERT_TRUE(embed_records(p, {Record{RecordType::kAo, "ao", {1, 2, 3}}}).ok());
  EmbedOptions other;
  other.settings = ReservoirSettings::fixed(3);
  const auto before = p;
  Result<WriteReport> w = embed_records(p, {text("n", "v")}, other);
  EXPECT_EQ(w.status(), Status::kInvalidArgument);
  EXPECT_NE(w.error().message.find("ao record"), std::string::npos) << w.error().message;
  EXPECT_EQ(std::memcmp(p.data(), before.data(), p.size() * 4), 0);
  EXPECT_TRUE(embed_records(p, {text("n", "v")}).ok());  // same settings: fine
}

TEST(Reservoir, MaskedBoundsAreIdenticalBeforeAndAfterEmbedding) {
  const auto base = testing::seamed_sphere(20, 30, 2.0f, 1.0f, 0.0f, -3.0f);
  for (const auto s : {ReservoirSettings::tolerance(-14), ReservoirSettings::fixed(12), ReservoirSettings::fixed(23)}) {
    auto p = base;
    const Reservoir r0(p);
    const Layout lay = r0.layout(s);
    std::vector<uint8_t> ones(static_cast<size_t>((lay.capacity_bits + 7) / 8), 0xFF);
    write_slots(p, lay, ones, lay.capacity_bits);  // move every coordinate as far as it can go
    EXPECT_EQ(Reservoir(p).masked_bounds(s), r0.masked_bounds(s));
    EXPECT_NE(Reservoir(p).stats().max, r0.stats().max);  // while the plain bounds did move
  }
}

}  // namespace
}  // namespace meshbits
