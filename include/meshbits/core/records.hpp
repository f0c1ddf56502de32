// meshbits: the records of a mesh, as a library user sees them — locate the container in the
// positions a program already holds, list its records, find one by the rules every command uses,
// extract it, and embed new ones (docs/api.md, "Records").
//
// Everything here works on in-memory positions (float x,y,z per vertex), needs no file and only
// the standard library (meshbits::core, header-only). Every function returns Result<T> or a plain
// value and never throws for bad data; a damaged or hostile payload is an error status, never a
// crash or an out-of-bounds read (see payload.hpp and container.hpp). Names read from a mesh are
// escaped (escape_name()) wherever they appear in a message. Thread safety: no shared state; a
// function that writes positions must be the only user of them while it runs.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "meshbits/core/container.hpp"
#include "meshbits/core/mesh.hpp"
#include "meshbits/core/payload.hpp"
#include "meshbits/core/reservoir.hpp"
#include "meshbits/core/status.hpp"

namespace meshbits {

// A mesh the API reads or writes without owning it: what a game, an engine or a MeshFile
// (MeshFile::ref()) already holds. Encoders change only the slot bits of `positions` (the low
// mantissa bits the container's settings allow; never a triangle, never an instance).
struct MeshRef {
  std::span<float> positions;                // x,y,z per vertex (size a multiple of 3)
  std::span<const uint32_t> triangles = {};  // optional: 3 vertex numbers per triangle
  std::span<const Instance> instances = {};  // optional: placements (AO traces the scene as placed)

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return triangles.size() / 3; }
};

// One record as list_records() reports it.
struct RecordInfo {
  RecordType type = RecordType::kBlob;  // values 5..15 are types this version keeps opaque
  std::string name;                     // as stored (not escaped: escape_name() before printing)
  uint64_t bytes = 0;                   // body size
  friend bool operator==(const RecordInfo&, const RecordInfo&) = default;
};

// Finds and reads the container the positions carry, with no parameter: every candidate setting
// (payload.hpp) under the identity first, then under the 47 other signed axis permutations
// (docs/format.md section 6): `axes` of the result says how the file's axes were relabelled since
// the encode (identity for a file read as it was written). Errors: kNoPayload (none),
// kUnsupportedVersion, kTruncated, kChecksumMismatch, kMalformedRecord (when no permutation reads
// a valid container: the error of the first with a valid header; a relabelled one says so in the
// message). Never writes.
// Cost: a file that carries a payload as written: a Reservoir of the positions (one sort,
// O(n log n), 8 bytes per coordinate) plus the reads, as before permutations were tried. No
// payload (the worst case): that plus axis_detail::first_stream_bits() (3 more sorts, O(n) per
// candidate), plus one relabelled copy and Reservoir per permutation whose magic matches.
inline Result<LocatedPayload> locate_relabelled(std::span<const float> positions);
inline Result<LocatedPayload> locate(std::span<const float> positions) {
  Result<LocatedPayload> identity = read_payload(Reservoir(positions));
  if (identity.ok()) return identity;
  // A damaged reading may be a symmetric mesh read under the wrong permutation: try the others.
  Result<LocatedPayload> other = locate_relabelled(positions);
  if (other.ok() || identity.status() == Status::kNoPayload) return other;
  return identity;
}

// The second half of locate(): the 47 permutations other than the identity, for a caller that
// read nothing valid under the identity (with its own Reservoir). The first permutation that
// reads a valid container, else the error of the first one with a valid header, else kNoPayload.
// Cost: as locate()'s second half.
inline Result<LocatedPayload> locate_relabelled(std::span<const float> positions) {
  std::optional<Result<LocatedPayload>> first_error;
  for (const unsigned t : axis_detail::magic_permutations(positions)) {
    const AxisPermutation axes = AxisPermutation::from_index(t);
    const std::vector<float> encoded = axes.unmap(positions);
    Result<LocatedPayload> p = read_payload(Reservoir(encoded));
    if (p.status() == Status::kNoPayload) continue;
    if (!p.ok()) {
      if (!first_error) {
        std::string m = p.error().message;
        m += " (read with the file's axes relabelled ";
        m += axes.describe();
        m += ")";
        first_error.emplace(p.status(), m);
      }
      continue;
    }
    p->axes = axes;
    return p;
  }
  if (first_error) return *first_error;
  return Result<LocatedPayload>(Status::kNoPayload,
                                "no meshbits payload under any axis relabelling");
}

// Type, name and size of every record, in container order. O(records).
inline std::vector<RecordInfo> list_records(const Container& c) {
  std::vector<RecordInfo> out;
  out.reserve(c.records.size());
  for (const Record& r : c.records) out.push_back({r.type, r.name, r.body.size()});
  return out;
}

// The records for a message: "'ao' (ao), 'note' (text)" (with_types) or "'ao', 'note'", names
// escaped (escape_name()); empty for an empty container. O(total name size).
inline std::string describe_records(const Container& c, bool with_types = true) {
  std::string s;
  for (const Record& r : c.records) {
    s += s.empty() ? "'" : ", '";
    s += escape_name(r.name);
    s += "'";
    if (with_types) {
      s += " (";
      s += record_type_name(r.type);
      s += ")";
    }
  }
  return s;
}

namespace records_detail {
// "AO" for kAo (how the docs write it), else the type's name: "fracture", "text", ...
inline std::string type_label(RecordType t) {
  return t == RecordType::kAo ? std::string("AO") : std::string(record_type_name(t));
}
// "an AO record", "a fracture record".
inline std::string a_record_of(RecordType t) {
  const std::string label = type_label(t);
  std::string s = label[0] == 'A' || label[0] == 'u' ? "an " : "a ";
  s += label;
  s += " record";
  return s;
}
inline std::string records_suffix(const Container& c, bool with_types) {
  std::string s = " (records: ";
  s += describe_records(c, with_types);
  s += ")";
  return s;
}
}  // namespace records_detail

// The default record name of a type: "ao" for kAo, "fracture" for kFracture, empty otherwise.
constexpr std::string_view default_record_name(RecordType type) {
  return type == RecordType::kAo         ? std::string_view("ao")
         : type == RecordType::kFracture ? std::string_view("fracture")
                                         : std::string_view();
}

// The record of type `type` a command means, by the one rule every meshbits command follows:
//   1. `name` given (non-empty): the record of that name, which must be of `type`;
//   2. else the record of `type` named default_record_name(type) ("ao", "fracture");
//   3. else the only record of `type`.
// Errors, each message listing the records as describe_records(c) does (names escaped):
//   kNotFound  "no record named 'x' (records: ...)", "record 'x' is a text record, not an AO
//              record (records: ...)", "no AO record (records: ...)";
//   kInvalidArgument  "several AO records ('a' (ao), 'b' (ao)): name one" (rule 3 is ambiguous).
// The pointer points into `c` (valid while `c` is unchanged). O(records).
inline Result<const Record*> find_record(const Container& c, RecordType type,
                                         std::string_view name = {}) {
  using R = Result<const Record*>;
  using namespace records_detail;
  if (!name.empty()) {
    const Record* r = c.find(name);
    if (!r) {
      std::string m = "no record named '";
      m += escape_name(name);
      m += "'";
      return R(Status::kNotFound, m + records_suffix(c, true));
    }
    if (r->type != type) {
      std::string m = "record '";
      m += escape_name(name);
      m += "' is ";
      m += a_record_of(r->type);
      m += ", not ";
      m += a_record_of(type);
      return R(Status::kNotFound, m + records_suffix(c, true));
    }
    return r;
  }
  if (const std::string_view def = default_record_name(type); !def.empty()) {
    if (const Record* r = c.find(def); r && r->type == type) return r;
  }
  const Record* only = nullptr;
  size_t count = 0;
  for (const Record& r : c.records) {
    if (r.type != type) continue;
    if (++count == 1) only = &r;
  }
  if (count == 1) return only;
  std::string m = count == 0 ? "no " : "several ";
  m += type_label(type);
  m += count == 0 ? " record" : " records";
  if (count == 0) return R(Status::kNotFound, m + records_suffix(c, true));
  m += " (";
  m += describe_records(c, true);
  m += "): name one";
  return R(Status::kInvalidArgument, m);
}

// The record named exactly `name` (an empty name is a valid name), of any type. kNotFound "no
// record named 'x' (records: 'a', 'b')" otherwise. O(records).
inline Result<const Record*> find_named_record(const Container& c, std::string_view name) {
  if (const Record* r = c.find(name)) return r;
  std::string m = "no record named '";
  m += escape_name(name);
  m += "'";
  return Result<const Record*>(Status::kNotFound, m + records_detail::records_suffix(c, false));
}

// The only record that holds caller data (type kBlob or kText): what `meshbits extract` writes
// when no name is given. kNotFound "no blob or text record (records: ...)"; kInvalidArgument
// "several records ('a', 'b'): name one". O(records).
inline Result<const Record*> find_data_record(const Container& c) {
  using R = Result<const Record*>;
  const Record* only = nullptr;
  size_t count = 0;
  for (const Record& r : c.records) {
    if (r.type != RecordType::kBlob && r.type != RecordType::kText) continue;
    if (++count == 1) only = &r;
  }
  if (count == 1) return only;
  if (count == 0) {
    return R(Status::kNotFound,
             "no blob or text record" + records_detail::records_suffix(c, false));
  }
  std::string m = "several records (";
  m += describe_records(c, false);
  m += "): name one";
  return R(Status::kInvalidArgument, m);
}

// Locates the container in `positions` and returns a copy of the record named `name` (any type).
// Errors: those of locate(), then kNotFound (find_named_record). Never writes. Cost: locate()
// plus one copy of the body.
inline Result<Record> extract_record(std::span<const float> positions, std::string_view name) {
  Result<LocatedPayload> p = locate(positions);
  if (!p) return Result<Record>(p.error());
  Result<const Record*> r = find_named_record(p->container, name);
  if (!r) return Result<Record>(r.error());
  return **r;
}

// A blob record: named bytes (a file, an id, anything). Names: printable UTF-8 of at most 127
// bytes, unique in a container (embed() checks). O(1), moves the arguments.
inline Record make_blob_record(std::string name, std::vector<uint8_t> bytes) {
  Record r;
  r.type = RecordType::kBlob;
  r.name = std::move(name);
  r.body = std::move(bytes);
  return r;
}

// A text record: key = the record name, value = UTF-8 text (embed() refuses invalid UTF-8).
// O(value size).
inline Record make_text_record(std::string key, std::string_view value) {
  Record r;
  r.type = RecordType::kText;
  r.name = std::move(key);
  r.body.assign(value.begin(), value.end());
  return r;
}

// Adds `records` to the container in `positions` (a record of the same name is replaced in
// place; the others are kept, unless options.replace_all) or creates one, and writes it into the
// slot bits: embed_records() (payload.hpp). Settings: options.settings, else those of the
// container already there, else the reservoir's default tolerance.
// Guarantee: on any error the positions are bit-identical to what they were; on success every
// coordinate moves by at most report.bound.axis[a] on axis a, report.measured_displacement is the
// largest change measured per axis, and the container was read back through the same layout.
// AO and fracture records cannot move to other settings (kInvalidArgument). Errors: kDoesNotFit
// (the mesh holds fewer bits than the container needs), kInvalidArgument (a name that is not
// printable UTF-8 or repeated, text that is not UTF-8, more than 127 records, invalid settings),
// the damaged-payload statuses of locate() unless options.discard_damaged.
// Cost: O(n log n) (a reservoir, a locate, the layout) plus O(container bits).
inline Result<WriteReport> embed(std::span<float> positions, std::vector<Record> records,
                                 const EmbedOptions& options = {}) {
  return embed_records(positions, std::move(records), options);
}

// What embed() would write into: the settings it would use and the mesh's capacity under them
// (the size query, to refuse a payload that cannot fit before reading it). Settings as embed()
// chooses them (a damaged container counts as none). Never writes. Cost: as locate() plus one
// layout, O(n log n).
struct EmbedCapacity {
  ReservoirSettings settings;
  uint64_t capacity_bits = 0;  // bits of the whole container (header + records)
  int e_ref = 0;               // for settings.describe(e_ref)
};
inline EmbedCapacity embed_capacity(std::span<const float> positions,
                                    const EmbedOptions& options = {}) {
  const Reservoir res(positions);
  EmbedCapacity out;
  if (options.settings) {
    out.settings = *options.settings;
  } else {
    Result<LocatedPayload> present = read_payload(res);
    out.settings = present ? present->container.settings : res.default_settings();
  }
  out.capacity_bits = res.layout(out.settings).capacity_bits;
  out.e_ref = res.stats().e_ref;
  return out;
}

// Largest body, in bytes, of one record named with `name_bytes` bytes that fits alone in a
// container of `capacity_bits` (0 if not even an empty body fits). O(log capacity).
inline uint64_t max_record_body_bytes(uint64_t capacity_bits, size_t name_bytes = 0) {
  auto fits = [&](uint64_t b) {
    return 16 + 4 + 8 + prefixed_bits(1, 3) + 16 + 4 + prefixed_bits(name_bytes, 3) +
               8 * uint64_t{name_bytes} + prefixed_bits(b, 5) + 8 * b + 32 <=
           capacity_bits;
  };
  if (!fits(0)) return 0;
  uint64_t lo = 0, hi = capacity_bits / 8 + 1;
  while (lo + 1 < hi) {
    const uint64_t mid = (lo + hi) / 2;
    (fits(mid) ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace meshbits
