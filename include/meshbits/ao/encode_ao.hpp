// meshbits: ambient occlusion carried by the mesh itself — read it back at runtime (decode_ao),
// store given values (encode_ao), or bake and store in one call (bake_and_encode_ao)
// (docs/api.md "AO", docs/ao.md; the record format is ao_record.hpp).
//
// Which library provides what:
//   decode_ao, decode_ao_groups, plan_ao, encode_ao   inline here: meshbits::core (standard
//                                                     library only, no Embree): a game decodes,
//                                                     and a pipeline with its own baker encodes,
//                                                     linking nothing but the header-only core;
//   bake_and_encode_ao                                src/ao/encode_ao.cpp: meshbits::ao (Embree,
//                                                     TBB), through bake_ao (bake_ao.hpp).
// AO convention everywhere: one float per vertex, in vertex order, 0..1, 1 = unoccluded.
// The record stores one value per position group (vertices whose positions agree outside the
// slot bits, reservoir.hpp), quantized to `bits` bits: a decoded value is q / (2^bits - 1).
// Every function returns Result<T> and never throws for bad data; no shared state (thread-safe
// on distinct meshes).
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "meshbits/ao/ao_record.hpp"
#include "meshbits/ao/bake_ao.hpp"
#include "meshbits/core/container.hpp"
#include "meshbits/core/payload.hpp"
#include "meshbits/core/records.hpp"
#include "meshbits/core/reservoir.hpp"
#include "meshbits/core/status.hpp"

namespace meshbits {

// ---------------------------------------------------------------------------------------------
// Decoding: the runtime path.

// An AO record decoded against the mesh it is in.
struct DecodedAo {
  std::string name;              // the record's name (as stored; escape_name() before printing)
  AoRecord record;               // per-group values (record.ao(g)) and the bake's provenance
  ReservoirSettings settings;    // the container's settings (the groups depend on them)
  Layout layout;                 // complete layout under `settings`: the members of each group
  std::vector<float> vertex_ao;  // per vertex: record.ao(group of the vertex)
};

// Decodes the AO record of the container `c` found in the positions `res` was built from, chosen
// by find_record(c, RecordType::kAo, name) ("by name, else 'ao', else the only AO record"). For
// callers that already hold the Reservoir and the located container (no second locate).
// Errors: those of find_record (kNotFound, kInvalidArgument), of the record body (kTruncated,
// kTrailingData, kUnsupportedVersion, kMalformedRecord) and kInvalidMesh when the record's value
// count differs from the mesh's group count (the mesh was edited after the AO was encoded).
// Cost: one complete layout, O(n), plus O(groups) for the body; allocates the layout and the
// per-vertex values (about 20 bytes per vertex).
inline Result<DecodedAo> decode_ao_groups(const Reservoir& res, const Container& c,
                                          std::string_view name = {}) {
  using R = Result<DecodedAo>;
  Result<const Record*> rec = find_record(c, RecordType::kAo, name);
  if (!rec) return R(rec.error());
  DecodedAo out;
  out.name = (*rec)->name;
  out.settings = c.settings;
  out.layout = res.layout(c.settings);
  Result<AoRecord> ao = read_ao_record(**rec, out.layout);
  if (!ao) return R(ao.error());
  out.record = std::move(*ao);
  out.vertex_ao = ao_record_vertex_values(out.record, out.layout, res.vertex_count());
  return out;
}

// Same from the positions alone: locate(), then the above. A file whose axes were relabelled
// since the encode (locate(), docs/format.md section 6) is decoded in the encode's frame: the
// groups are those of the relabelling undone, and the values are per vertex (same vertex order),
// so vertex_ao needs no mapping back. Errors: also those of locate() (kNoPayload,
// kChecksumMismatch, ...). Cost: O(n log n) (a reservoir, a locate, a layout; a relabelled file
// also a relabelled copy and its reservoir).
inline Result<DecodedAo> decode_ao_groups(std::span<const float> positions,
                                          std::string_view name = {}) {
  const Reservoir res(positions);
  Result<LocatedPayload> p = read_payload(res);
  if (!p) {
    Result<LocatedPayload> q = locate_relabelled(positions);  // as locate() decides
    if (!q && (q.status() == Status::kNoPayload || p.status() != Status::kNoPayload))
      return Result<DecodedAo>(p.error());
    if (!q) return Result<DecodedAo>(q.error());
    const std::vector<float> encoded = q->axes.unmap(positions);
    return decode_ao_groups(Reservoir(encoded), q->container, name);
  }
  if (!p) return Result<DecodedAo>(p.error());
  return decode_ao_groups(res, p->container, name);
}

// The runtime path a game uses: per-vertex AO (1 = unoccluded, dequantized: q / (2^bits - 1))
// for every vertex of `positions` (x,y,z floats, the mesh as encoded: any vertex order, any
// triangle order, other attributes changed freely), from the AO record chosen as find_record
// does. No Embree, no file, no parameter but the positions: the settings are found by locating
// the container. Errors: as decode_ao_groups. Never writes. Cost: O(n log n); about 40 bytes
// per vertex of temporary memory.
inline Result<std::vector<float>> decode_ao(std::span<const float> positions,
                                            std::string_view name = {}) {
  Result<DecodedAo> d = decode_ao_groups(positions, name);
  if (!d) return Result<std::vector<float>>(d.error());
  return std::move(d->vertex_ao);
}

// ---------------------------------------------------------------------------------------------
// Encoding.

struct EncodeAoOptions {
  unsigned bits = 6;  // bits per stored value: 1..8, or 16 (a step is 1 / (2^bits - 1))
  // The bake (bake_and_encode_ao): rays, seed, bias, max_distance, threads, progress/cancel.
  // encode_ao stores rays, seed, bias and max_distance in the record as provenance (the values
  // you baked with); threads and progress are not looked at there.
  AoOptions bake;
  // Record name (printable UTF-8, at most 127 bytes). An AO record of that name is replaced; a
  // record of another type with that name is refused (kInvalidArgument) unless replace_all.
  std::string name = std::string(kAoRecordDefaultName);
  bool replace_all = false;      // drop every record already in the mesh
  bool discard_damaged = false;  // overwrite a payload that is present but cannot be read
  // Reservoir settings to write with (e.g. tolerance_settings(): a larger tolerance holds more
  // bits, the default holds ~9 per vertex). Unset: the container's, else the default tolerance.
  // Settings other than the container's are refused (kInvalidArgument) while it keeps another AO
  // or fracture record, which is tied to its settings (replace_all drops them).
  std::optional<ReservoirSettings> settings;
};

// What plan_ao() found: the fit check, made before any bake with the container exactly as it
// will be written (the records kept, the new AO record at its final size).
struct AoPlan {
  ReservoirSettings settings;  // those of the container already there, else the default tolerance
  int e_ref = 0;               // for settings.describe(e_ref)
  size_t vertices = 0;
  size_t groups = 0;             // position groups under `settings` = values in the record
  uint64_t record_bits = 0;      // the AO record body, before byte padding
  uint64_t container_bits = 0;   // the whole container as it will be written
  uint64_t capacity_bits = 0;    // what the mesh holds under `settings`
  bool replaces_record = false;  // an AO record named options.name is there and is replaced
  bool new_container = false;    // the mesh carried no (readable) container
};

struct EncodeAoReport {
  AoPlan plan;
  AoRecord record;          // exactly what a decoder reads back (checked before returning)
  WriteReport write;        // settings, container bits, coordinates changed, displacement
  size_t record_bytes = 0;  // the AO record body
  double bake_ms = 0;       // bake_and_encode_ao only
  double embed_ms = 0;      // quantize + embed + read-back
};

namespace encode_ao_detail {
struct Planned {
  AoPlan plan;
  Layout layout;
  AoRecord record;  // provenance fields set, values not yet
};

inline Result<Planned> plan(MeshRef mesh, const EncodeAoOptions& o) {
  using R = Result<Planned>;
  if (!ao_record_bits_valid(o.bits)) {
    return R(Status::kInvalidArgument,
             "AO bits per value must be 1..8 or 16, not " + std::to_string(o.bits));
  }
  if (o.bake.rays < 1 || o.bake.rays > kAoMaxRays) {
    return R(Status::kInvalidArgument,
             "AO rays must be 1..2^20, not " + std::to_string(o.bake.rays));
  }
  if (!std::isfinite(o.bake.bias) || o.bake.bias < 0 || o.bake.bias > kAoMaxBias) {
    return R(Status::kInvalidArgument, "AO bias must be a number in 0..1 (x bbox diagonal)");
  }
  if (!std::isfinite(o.bake.max_distance) || o.bake.max_distance < 0 ||
      o.bake.max_distance > kAoMaxDistance) {
    return R(Status::kInvalidArgument,
             "AO max distance must be a number in 0..1e6 (x bbox diagonal)");
  }
  if (mesh.positions.size() % 3 != 0) {
    return R(Status::kInvalidMesh, "positions are not a multiple of 3 floats");
  }
  const Reservoir res(mesh.positions);
  if (const size_t bad = res.stats().nonfinite; bad > 0) {
    return R(Status::kInvalidMesh, std::to_string(bad) + " position coordinate" +
                                       (bad == 1 ? " is" : "s are") + " NaN or infinite");
  }
  Result<LocatedPayload> existing = read_payload(res);
  if (!existing && existing.status() != Status::kNoPayload && !o.discard_damaged) {
    return R(existing.error());
  }
  Planned p;
  p.plan.settings = o.settings ? *o.settings
                  : existing ? existing->container.settings
                             : res.default_settings();
  if (!p.plan.settings.valid()) return R(Status::kInvalidArgument, "invalid reservoir settings");
  if (existing && !o.replace_all && !(existing->container.settings == p.plan.settings)) {
    const std::string written[] = {o.name};
    if (std::optional<Error> tied = record_tied_to_settings(
            existing->container.records, written, existing->container.settings, res.stats().e_ref))
      return R(*tied);
  }
  p.plan.e_ref = res.stats().e_ref;
  p.plan.vertices = res.vertex_count();
  p.plan.new_container = !existing;
  if (existing && !o.replace_all) {
    if (const Record* old = existing->container.find(o.name)) {
      if (old->type != RecordType::kAo) {
        std::string m = "already carries a ";
        m += record_type_name(old->type);
        m += " record named '";
        m += escape_name(o.name);
        m += "'";
        return R(Status::kInvalidArgument, m);
      }
      p.plan.replaces_record = true;
    }
  }
  p.layout = res.layout(p.plan.settings);
  p.plan.groups = p.layout.group_count();
  p.plan.capacity_bits = p.layout.capacity_bits;

  p.record.bits = o.bits;
  p.record.rays = o.bake.rays;
  p.record.seed = o.bake.seed;
  p.record.bias = o.bake.bias;
  p.record.max_distance = o.bake.max_distance;
  p.plan.record_bits = ao_record_body_bits(p.record, p.plan.groups);

  Container c;  // the container as it will be written, values still zero
  c.settings = p.plan.settings;
  if (existing && !o.replace_all) c.records = existing->container.records;
  AoRecord probe = p.record;
  probe.values.assign(p.plan.groups, 0);
  Result<Record> rec = make_ao_record(probe, o.name);
  if (!rec) return R(rec.error());
  c.put(std::move(*rec));
  if (Result<void> v = validate(c); !v) return R(v.error());
  p.plan.container_bits = serialized_bits(c);
  if (p.plan.container_bits > p.plan.capacity_bits) {
    std::ostringstream m;
    m << "the AO record needs " << p.plan.record_bits << " bits (" << o.bits << " bits x "
      << p.plan.groups << " position groups + "
      << p.plan.record_bits - uint64_t{o.bits} * p.plan.groups
      << " header bits) and the whole container " << p.plan.container_bits
      << " bits, but the mesh holds only " << p.plan.capacity_bits << " bits at "
      << p.plan.settings.describe(p.plan.e_ref);
    return R(Status::kDoesNotFit, m.str());
  }
  return p;
}

inline double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

inline Result<EncodeAoReport> encode(MeshRef mesh, Planned p, std::span<const float> vertex_ao,
                                     const EncodeAoOptions& o) {
  using R = Result<EncodeAoReport>;
  if (vertex_ao.size() != p.plan.vertices) {
    return R(Status::kInvalidArgument, "AO values: " + std::to_string(vertex_ao.size()) +
                                           " given for " + std::to_string(p.plan.vertices) +
                                           " vertices (one per vertex)");
  }
  const auto t0 = std::chrono::steady_clock::now();
  EncodeAoReport out;
  out.plan = p.plan;
  out.record = std::move(p.record);
  set_ao_record_values(out.record, p.layout, vertex_ao);
  Result<Record> rec = make_ao_record(out.record, o.name);
  if (!rec) return R(rec.error());
  out.record_bytes = rec->body.size();
  EmbedOptions eo;
  eo.settings = p.plan.settings;
  eo.replace_all = o.replace_all;
  eo.discard_damaged = o.discard_damaged;
  const std::vector<float> before(mesh.positions.begin(), mesh.positions.end());
  Result<WriteReport> w = embed_records(mesh.positions, {std::move(*rec)}, eo);
  if (!w) return R(w.error());  // embed_records left the positions unchanged
  out.write = std::move(*w);
  // Read back what a decoder will see: the same groups and the same values.
  const Reservoir after(mesh.positions);
  Result<LocatedPayload> back = read_payload(after);
  const Record* stored = back ? back->container.find(o.name) : nullptr;
  Result<AoRecord> decoded = stored ? read_ao_record(*stored, after.layout(p.plan.settings))
                                    : Result<AoRecord>(Status::kNotFound, "missing");
  if (!decoded || !(*decoded == out.record)) {
    std::copy(before.begin(), before.end(), mesh.positions.begin());
    return R(Status::kInvalidMesh, "internal check failed: the AO record does not read back");
  }
  out.embed_ms = ms_since(t0);
  return out;
}
}  // namespace encode_ao_detail

// The fit check, before any bake: where the AO record would go and whether it fits, with the
// container exactly as encode_ao would write it. Never writes, never bakes.
// Errors: kInvalidArgument (bits not 1..8 or 16, rays not 1..2^20, bias not in 0..kAoMaxBias,
// max_distance not in 0..kAoMaxDistance, options.name already used by a record of another type
// — "already carries a text record named 'x'" — or not a valid record name, more than 127
// records), kInvalidMesh (positions not a multiple of 3, a NaN or infinite coordinate), the
// statuses of a damaged payload (kChecksumMismatch, kTruncated, kMalformedRecord,
// kUnsupportedVersion, with locate()'s message) unless options.discard_damaged, kDoesNotFit
// ("the AO record needs B bits (b bits x G position groups + H header bits) and the whole
// container C bits, but the mesh holds only N bits at <settings>").
// Cost: O(n log n): a reservoir (8 bytes per coordinate), a locate and a complete layout.
inline Result<AoPlan> plan_ao(MeshRef mesh, const EncodeAoOptions& options = {}) {
  Result<encode_ao_detail::Planned> p = encode_ao_detail::plan(mesh, options);
  if (!p) return Result<AoPlan>(p.error());
  return p->plan;
}

// Stores given per-vertex AO (one float per vertex of mesh.positions, 1 = unoccluded; values
// outside 0..1 are clamped, NaN counts as 0) as an AO record: plan_ao, then each position
// group's mean is quantized (round((2^bits - 1) * mean), ao_record.hpp), the record embedded
// (embed(): other records kept, an AO record of the same name replaced, the container's settings
// kept) and read back through a fresh locate to check that a decoder sees exactly
// report.record. For values baked elsewhere (your own baker): no Embree needed.
// Guarantee: on any error the positions are bit-identical to what they were; on success only
// slot bits changed (report.write has the measured displacement and its bound), and
// decode_ao(mesh.positions, options.name) returns report.record's value of each vertex's group:
// within half a step (0.5 / (2^bits - 1)) of the group's mean input AO.
// Errors: those of plan_ao, kInvalidArgument (vertex_ao.size() != vertices), kInvalidMesh
// (internal read-back check failed). Cost: O(n log n) (three reservoirs: plan, embed, read-back)
// plus one copy of the positions, kept to restore them if the read-back check fails.
inline Result<EncodeAoReport> encode_ao(MeshRef mesh, std::span<const float> vertex_ao,
                                        const EncodeAoOptions& options = {}) {
  Result<encode_ao_detail::Planned> p = encode_ao_detail::plan(mesh, options);
  if (!p) return Result<EncodeAoReport>(p.error());
  return encode_ao_detail::encode(mesh, std::move(*p), vertex_ao, options);
}

// Bakes and stores AO in one call (meshbits::ao, Embree): refuses a mesh without triangles
// (kInvalidMesh "has no triangles (...)"), then plan_ao — so a record that cannot fit is refused
// before any ray is traced — then bake_ao(mesh, options.bake) on the scene as placed by
// mesh.instances (all triangles once if empty), then encode_ao with the baked values.
// Progress and cancellation: options.bake.progress is called during the bake (bake_ao.hpp);
// returning false cancels: kCancelled, and the positions are bit-identical to what they were.
// Guarantee, errors: as plan_ao, bake_ao and encode_ao. Deterministic: same mesh, same options
// (threads aside) -> same output bits. Cost: the bake (rays x groups x placements, bake_ao.hpp)
// plus encode_ao's, plus one copy of the mesh for the baker (12 bytes per vertex and triangle).
Result<EncodeAoReport> bake_and_encode_ao(MeshRef mesh, const EncodeAoOptions& options = {});

}  // namespace meshbits
