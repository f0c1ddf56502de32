// meshbits: the AO record — baked ambient occlusion stored as one fixed-point value per reservoir
// group (docs/format.md, "Record bodies: ao"; container record type 3, default name "ao").
//
// Body, version 1 (bit order and prefixed integers P(w) as in docs/format.md section 4):
//   version:4 = 1 | bits:5 (1..8 or 16) | rays:P(5) (1..2^20) | seed:P(7) |
//   bias_flag:1 [bias:32] | max_distance_flag:1 [max_distance:32] | groups:P(6) (0..2^32-1) |
//   values: groups x bits, LSB first | zero padding to the next byte
// bias_flag 0 means the default bias 1e-4 (float32 0x38D1B717); max_distance_flag 0 means 0
// (infinite). A flagged value is the float32 bit pattern and differs from the unflagged meaning
// (one encoding per record). Value q of group g is
// round((2^bits - 1) * AO_g): AO = q / (2^bits - 1), 1 = unoccluded.
//
// Groups are those of the container's settings: Reservoir(positions).layout(settings), complete,
// in slot order, including groups whose slots are 0 bits wide. Embedding never changes a masked
// key, so the encoded mesh has the same groups in the same order and a decoder needs nothing but
// the mesh. A group's AO is the mean of its members' per-vertex AO (members of one group can
// differ in their slot bits), so vertices that are welded or duplicated get one value.
//
// Size: a header of 29..207 bits (50 for 256 rays, seed 0, default bias and distance and 10^4
// groups) + bits x groups, rounded up to bytes (ao_record_body_bits() is the exact size query);
// the container adds 4 + P(3) + 8 x name bytes + P(5) + 32 bits for the record (64 for the name
// "ao" and a body of 8..15 bytes) and its 47-bit header.
//
// Decoding treats the body as hostile: it never reads outside it and never allocates more than
// the body can describe. Distinct errors: kTruncated (body shorter than its fields say),
// kTrailingData (bytes after the last value), kUnsupportedVersion, kMalformedRecord (bit width,
// ray count, bias or distance out of range, nonzero padding, a group count above 2^32-1, a
// non-canonical encoding),
// kInvalidMesh (the value count differs from the mesh's group count: the mesh was edited since
// the record was written). Header-only, standard library only; every function is thread-safe
// (no shared state).
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "meshbits/core/bit_cast.hpp"
#include "meshbits/core/bitstream.hpp"
#include "meshbits/core/container.hpp"
#include "meshbits/core/reservoir.hpp"
#include "meshbits/core/status.hpp"

namespace meshbits {

inline constexpr unsigned kAoRecordVersion = 1;
inline constexpr std::string_view kAoRecordDefaultName = "ao";
inline constexpr float kAoRecordDefaultBias = 1e-4f;    // equals AoOptions{}.bias (ao.hpp)
inline constexpr uint32_t kAoRecordMaxRays = 1u << 20;  // equals kAoMaxRays (ao.hpp)
inline constexpr uint64_t kAoRecordMaxGroups = 0xFFFFFFFFull;

// Bit widths a record may use: 1..8, or 16 (for tests and exact comparisons).
constexpr bool ao_record_bits_valid(unsigned bits) {
  return (bits >= 1 && bits <= 8) || bits == 16;
}

struct AoRecord {
  unsigned bits = 6;    // bits per value
  uint32_t rays = 256;  // rays per group the values were baked with (provenance)
  uint64_t seed = 0;    // sampling seed (provenance: re-baking with it gives the same values)
  float bias = kAoRecordDefaultBias;  // ray origin offset, x bbox diagonal (provenance)
  float max_distance = 0;  // occluder distance limit, x bbox diagonal; 0 = infinite (provenance)
  std::vector<uint16_t> values;  // one per group in slot order, each <= 2^bits - 1

  uint32_t max_value() const { return (1u << bits) - 1u; }
  // AO of group g: values[g] / (2^bits - 1) as float (bit-identical to dequantize_ao in ao.hpp).
  float ao(size_t g) const {
    return static_cast<float>(static_cast<double>(values[g]) / static_cast<double>(max_value()));
  }
  friend bool operator==(const AoRecord&, const AoRecord&) = default;
};

// round((2^bits - 1) * ao) with the formula of quantize_ao (ao.hpp), for a double: values outside
// [0, 1] are clamped, NaN gives 0. For a float argument both agree bit for bit.
inline uint32_t quantize_ao_value(double ao, unsigned bits) {
  assert(bits >= 1 && bits <= 16);
  const uint32_t max = (1u << bits) - 1u;
  if (!(ao > 0)) return 0;  // also NaN
  if (ao >= 1) return max;
  return static_cast<uint32_t>(std::floor(static_cast<double>(max) * ao + 0.5));
}

// Mean per-vertex AO of every group of `layout` (which must be complete and built from the
// positions `vertex_ao` belongs to: one value per vertex). Each group's values are summed in
// double in ascending order, so the result depends only on the multiset of its members' values,
// never on vertex order. O(vertices + groups), plus a sort of each group that has members with
// different values.
inline std::vector<double> ao_group_means(const Layout& layout, std::span<const float> vertex_ao) {
  assert(layout.complete);
  std::vector<double> out(layout.group_count());
  std::vector<float> scratch;
  for (size_t g = 0; g < out.size(); ++g) {
    const uint32_t b = layout.group_start[g], e = layout.group_start[g + 1];
    assert(e > b);
    const float first = vertex_ao[layout.members[b]];
    bool same = true;
    for (uint32_t j = b + 1; j < e && same; ++j)
      same = meshbits::bit_cast<uint32_t>(vertex_ao[layout.members[j]]) ==
             meshbits::bit_cast<uint32_t>(first);
    if (same) {  // the usual case: welded or seam-duplicated vertices share one baked value
      out[g] = static_cast<double>(first);
      continue;
    }
    scratch.clear();
    for (uint32_t j = b; j < e; ++j) scratch.push_back(vertex_ao[layout.members[j]]);
    std::sort(scratch.begin(), scratch.end());
    double sum = 0;
    for (float v : scratch) sum += static_cast<double>(v);
    out[g] = sum / static_cast<double>(e - b);
  }
  return out;
}

// Fills r.values (r.bits must be valid) from per-vertex AO: group g gets
// quantize_ao_value(ao_group_means(layout, vertex_ao)[g], r.bits). O(vertices + groups).
inline void set_ao_record_values(AoRecord& r, const Layout& layout,
                                 std::span<const float> vertex_ao) {
  assert(ao_record_bits_valid(r.bits));
  const std::vector<double> mean = ao_group_means(layout, vertex_ao);
  r.values.resize(mean.size());
  for (size_t g = 0; g < mean.size(); ++g)
    r.values[g] = static_cast<uint16_t>(quantize_ao_value(mean[g], r.bits));
}

// Per-vertex AO from a record whose values match `layout` (complete, values.size() ==
// group_count()): every member of group g gets r.ao(g). O(vertices).
inline std::vector<float> ao_record_vertex_values(const AoRecord& r, const Layout& layout,
                                                  size_t vertex_count) {
  assert(layout.complete && r.values.size() == layout.group_count());
  std::vector<float> out(vertex_count, 1.0f);
  for (size_t g = 0; g < layout.group_count(); ++g) {
    const float a = r.ao(g);
    for (uint32_t j = layout.group_start[g]; j < layout.group_start[g + 1]; ++j)
      out[layout.members[j]] = a;
  }
  return out;
}

namespace ao_record_detail {
inline bool is_default_bias(float b) {
  return meshbits::bit_cast<uint32_t>(b) == meshbits::bit_cast<uint32_t>(kAoRecordDefaultBias);
}
inline bool is_zero_distance(float d) { return meshbits::bit_cast<uint32_t>(d) == 0u; }
// A prefixed value whose length field may hold up to max_len; larger lengths are malformed
// (BitReader::read_prefixed would shift past 64 bits).
inline std::optional<uint64_t> read_prefixed_checked(BitReader& in, unsigned w, unsigned max_len) {
  const auto len = static_cast<unsigned>(in.read(w));
  if (len > max_len) return std::nullopt;
  if (len <= 1) return len;
  return (uint64_t{1} << (len - 1)) | in.read(len - 1);
}
}  // namespace ao_record_detail

// Checks the fields encode needs: bits valid, rays 1..2^20, bias and max_distance finite and
// >= +0 (a negative zero is refused: it would be a second encoding of 0), at most 2^32 - 1
// values, each <= 2^bits - 1.
inline Result<void> validate(const AoRecord& r) {
  if (!ao_record_bits_valid(r.bits)) {
    return {Status::kInvalidArgument,
            "AO bits per value must be 1..8 or 16, not " + std::to_string(r.bits)};
  }
  if (r.rays < 1 || r.rays > kAoRecordMaxRays) {
    return {Status::kInvalidArgument, "AO rays must be 1..2^20, not " + std::to_string(r.rays)};
  }
  if (!std::isfinite(r.bias) || std::signbit(r.bias))
    return {Status::kInvalidArgument, "AO bias must be finite and >= 0 (not -0)"};
  if (!std::isfinite(r.max_distance) || std::signbit(r.max_distance)) {
    return {Status::kInvalidArgument, "AO max distance must be finite and >= 0 (not -0)"};
  }
  if (r.values.size() > kAoRecordMaxGroups)
    return {Status::kInvalidArgument, "more than 2^32 - 1 AO values"};
  const uint32_t max = r.max_value();
  for (uint16_t v : r.values) {
    if (v > max) {
      return {Status::kInvalidArgument, "AO value " + std::to_string(v) + " does not fit in " +
                                            std::to_string(r.bits) + " bits"};
    }
  }
  return {};
}

// Exact size in bits, before padding, of the body of `r` with `groups` values (the size query:
// the body has ceil(bits / 8) bytes; r.values is not looked at, so it can be asked before the
// bake). O(1).
inline uint64_t ao_record_body_bits(const AoRecord& r, uint64_t groups) {
  uint64_t bits = 4 + 5 + prefixed_bits(r.rays, 5) + prefixed_bits(r.seed, 7) + 1 + 1 +
                  prefixed_bits(groups, 6);
  if (!ao_record_detail::is_default_bias(r.bias)) bits += 32;
  if (!ao_record_detail::is_zero_distance(r.max_distance)) bits += 32;
  return bits + uint64_t{r.bits} * groups;
}
inline uint64_t ao_record_body_bits(const AoRecord& r) {
  return ao_record_body_bits(r, r.values.size());
}

// Encodes a record body (validate() it first: kInvalidArgument with the reason otherwise).
// O(groups); one allocation of the body size.
inline Result<std::vector<uint8_t>> encode_ao_record_body(const AoRecord& r) {
  using R = Result<std::vector<uint8_t>>;
  if (Result<void> v = validate(r); !v) return R(v.error());
  if ((ao_record_body_bits(r) + 7) / 8 > kMaxBodyBytes) {
    return R(Status::kInvalidArgument, "the AO record would be 2 GiB or more");
  }
  BitWriter w;
  w.write(kAoRecordVersion, 4);
  w.write(r.bits, 5);
  w.write_prefixed(r.rays, 5);
  w.write_prefixed(r.seed, 7);
  const bool has_bias = !ao_record_detail::is_default_bias(r.bias);
  w.write(has_bias ? 1u : 0u, 1);
  if (has_bias) w.write(meshbits::bit_cast<uint32_t>(r.bias), 32);
  const bool has_distance = !ao_record_detail::is_zero_distance(r.max_distance);
  w.write(has_distance ? 1u : 0u, 1);
  if (has_distance) w.write(meshbits::bit_cast<uint32_t>(r.max_distance), 32);
  w.write_prefixed(r.values.size(), 6);
  for (uint16_t v : r.values) w.write(v, r.bits);
  return w.take_bytes();  // the writer's last byte is already zero-padded
}

// A container record of type kAo holding `r`. Errors as encode_ao_record_body.
inline Result<Record> make_ao_record(const AoRecord& r,
                                     std::string name = std::string(kAoRecordDefaultName)) {
  Result<std::vector<uint8_t>> body = encode_ao_record_body(r);
  if (!body) return Result<Record>(body.error());
  Record rec;
  rec.type = RecordType::kAo;
  rec.name = std::move(name);
  rec.body = std::move(*body);
  return rec;
}

// Decodes a body. With `expected_groups` (the mesh's group count under the container's
// settings), a different value count is kInvalidMesh. Errors: see the top of this file; the
// message says what is wrong and what to do. O(body size); allocates only after checking that
// the body holds every declared value (2 bytes per value, at most 16 per body byte).
inline Result<AoRecord> decode_ao_record_body(std::span<const uint8_t> body,
                                              std::optional<uint64_t> expected_groups = {}) {
  using R = Result<AoRecord>;
  BitReader in(body);
  AoRecord r;
  const auto version = static_cast<unsigned>(in.read(4));
  if (in.overrun()) return R(Status::kTruncated, "AO record body is empty (truncated)");
  if (version != kAoRecordVersion) {
    return R(Status::kUnsupportedVersion, "AO record version " + std::to_string(version) +
                                              " is not one this meshbits understands (version " +
                                              std::to_string(kAoRecordVersion) +
                                              "): update meshbits");
  }
  r.bits = static_cast<unsigned>(in.read(5));
  const std::optional<uint64_t> rays = ao_record_detail::read_prefixed_checked(in, 5, 31);
  const std::optional<uint64_t> seed = ao_record_detail::read_prefixed_checked(in, 7, 64);
  if (in.overrun()) return R(Status::kTruncated, "AO record header is cut short (truncated)");
  if (!ao_record_bits_valid(r.bits)) {
    return R(Status::kMalformedRecord,
             "AO record has " + std::to_string(r.bits) +
                 " bits per value (valid: 1..8 or 16): the record is corrupted");
  }
  if (!seed)
    return R(Status::kMalformedRecord,
             "AO record seed is longer than 64 bits: the record is corrupted");
  if (!rays || *rays < 1 || *rays > kAoRecordMaxRays) {
    return R(Status::kMalformedRecord,
             "AO record ray count is outside 1..2^20: the record is corrupted");
  }
  r.rays = static_cast<uint32_t>(*rays);
  r.seed = *seed;
  // A flagged value equal to what the flag's absence means is refused, so that every record has
  // exactly one encoding (encode(decode(body)) == body).
  bool canonical = true;
  if (in.read(1)) {
    r.bias = meshbits::bit_cast<float>(static_cast<uint32_t>(in.read(32)));
    canonical = !ao_record_detail::is_default_bias(r.bias);
  }
  if (in.read(1)) {
    r.max_distance = meshbits::bit_cast<float>(static_cast<uint32_t>(in.read(32)));
    canonical = canonical && !ao_record_detail::is_zero_distance(r.max_distance);
  }
  const std::optional<uint64_t> groups = ao_record_detail::read_prefixed_checked(in, 6, 32);
  if (in.overrun()) return R(Status::kTruncated, "AO record header is cut short (truncated)");
  if (!groups)
    return R(Status::kMalformedRecord,
             "AO record group count is 2^32 or more: the record is corrupted");
  if (!std::isfinite(r.bias) || std::signbit(r.bias) || !std::isfinite(r.max_distance) ||
      std::signbit(r.max_distance)) {
    return R(Status::kMalformedRecord,
             "AO record bias or max distance is negative (or -0) or not finite: corrupted");
  }
  if (!canonical) {
    return R(Status::kMalformedRecord,
             "AO record stores a default bias or distance explicitly: corrupted");
  }
  const uint64_t need = in.position() + uint64_t{r.bits} * *groups;
  const uint64_t have = uint64_t{body.size()} * 8u;
  if (need > have) {
    return R(Status::kTruncated, "AO record declares " + std::to_string(*groups) + " values of " +
                                     std::to_string(r.bits) + " bits but its body has only " +
                                     std::to_string(body.size()) + " bytes (truncated)");
  }
  if ((need + 7) / 8 < body.size()) {
    return R(Status::kTrailingData, "AO record body has " +
                                        std::to_string(body.size() - (need + 7) / 8) +
                                        " bytes after its last value");
  }
  if (expected_groups && *expected_groups != *groups) {
    return R(Status::kInvalidMesh, "AO record holds " + std::to_string(*groups) +
                                       " values but the mesh has " +
                                       std::to_string(*expected_groups) +
                                       " position groups: the mesh was edited after the AO was "
                                       "encoded (re-run meshbits encode-ao)");
  }
  r.values.resize(static_cast<size_t>(*groups));
  for (uint16_t& v : r.values) v = static_cast<uint16_t>(in.read(r.bits));
  if (in.read(static_cast<unsigned>(have - need)) != 0) {
    return R(Status::kMalformedRecord,
             "AO record padding bits are not zero: the record is corrupted");
  }
  return r;
}

// Decodes an AO record of the container of the mesh `layout` was built from (complete layout
// under the container's settings): checks the record type, then decode_ao_record_body with the
// layout's group count.
inline Result<AoRecord> read_ao_record(const Record& rec, const Layout& layout) {
  if (rec.type != RecordType::kAo) {
    return Result<AoRecord>(Status::kInvalidArgument, "record '" + rec.name + "' is a " +
                                                          record_type_name(rec.type) +
                                                          " record, not an AO record");
  }
  assert(layout.complete);
  return decode_ao_record_body(rec.body, layout.group_count());
}

}  // namespace meshbits
