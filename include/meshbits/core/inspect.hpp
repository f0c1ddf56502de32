// meshbits: what a mesh carries, in one call — locate the container in the positions, list its
// records and decode every record the core knows (AO: ao/ao_record.hpp), each record on its own:
// one that does not decode is reported beside the others, never instead of them. Also what the
// mesh can carry under a few settings (capacity, groups, displacement bound). What `meshbits
// info`, `decode`, `extract` and `verify` print (docs/api.md, "Records").
//
// Fracture records need meshbits::fracture: decode them from an inspection with
// decode_fracture_record() (fracture/encode_fracture.hpp), which uses the frame found here.
//
// Header-only, standard library only (meshbits::core). Every function returns Result<T> or a
// plain value and never throws for bad data: a damaged payload is an error status, a record that
// does not decode is that record's error. Never writes. No shared state (thread-safe on distinct
// or unchanging positions).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "meshbits/ao/ao_record.hpp"
#include "meshbits/core/container.hpp"
#include "meshbits/core/payload.hpp"
#include "meshbits/core/records.hpp"
#include "meshbits/core/reservoir.hpp"
#include "meshbits/core/status.hpp"

namespace meshbits {

// One record of an inspected payload, in container order.
struct RecordInspection {
  RecordInfo info;  // type, name (raw: escape_name() it to print), body size
  // AO records (type kAo) only: the record decoded against the mesh's groups, or why it does not
  // decode (read_ao_record()'s errors; kInvalidMesh when the mesh was edited since the encode).
  std::optional<Result<AoRecord>> ao;
};

// The container a mesh carries, located and decoded.
struct PayloadInspection {
  Container container;         // settings and records (with their bodies), as read
  uint64_t bits = 0;           // bits the container occupies
  size_t groups_used = 0;      // groups holding them (the last one possibly in part)
  uint64_t capacity_bits = 0;  // bits the mesh holds under container.settings
  int e_ref = 0;               // the mesh's reference exponent: container.settings.describe(e_ref)
  size_t vertices = 0;
  // The mesh's bounding box with the slot bits under container.settings cleared
  // (Reservoir::masked_bounds()): the frame fracture records are quantized in (fracture_frame()).
  std::array<std::array<float, 3>, 2> frame{};
  Layout layout;  // complete, under container.settings: the groups
  // How the file's axes were relabelled since the encode (locate(), docs/format.md section 6):
  // when not the identity, layout and frame are those of axes.unmap(positions) (the encode's
  // frame; AO values are per vertex and need no mapping back).
  AxisPermutation axes;
  // Set when the container was read from the redundant layout (docs/format.md section 12).
  std::optional<RedundancyInfo> redundancy;
  std::vector<RecordInspection> records;  // one per container.records[i], same order

  const Record& record(size_t i) const { return container.records[i]; }

  // Per-vertex AO (1 = unoccluded, q / (2^bits - 1)) of AO record `i`, as decode_ao() gives it.
  // Errors: kInvalidArgument (i out of range or not an AO record), the record's own error
  // (records[i].ao). O(vertices), allocates 4 bytes per vertex.
  Result<std::vector<float>> vertex_ao(size_t i) const {
    using R = Result<std::vector<float>>;
    if (i >= records.size() || !records[i].ao)
      return R(Status::kInvalidArgument, "not an AO record of this payload");
    const Result<AoRecord>& ao = *records[i].ao;
    if (!ao) return R(ao.error());
    return ao_record_vertex_values(*ao, layout, vertices);
  }
};

// Locates the container in the positions `res` was built from (read_payload(), no parameter
// needed) and decodes every AO record against the mesh's groups. For callers that already hold
// the Reservoir. Errors: those of locate(): kNoPayload, kUnsupportedVersion, kTruncated,
// kChecksumMismatch, kMalformedRecord (the container cannot be trusted as a whole); a record that
// does not decode is not an error here (RecordInspection::ao). Cost: the locate, one complete
// layout (O(n), about 4 bytes per vertex kept in `layout`), the bounding box, O(groups) per AO
// record.
inline Result<PayloadInspection> inspect_payload(const Reservoir& res) {
  Result<LocatedPayload> located = read_payload(res);
  if (!located) return Result<PayloadInspection>(located.error());
  PayloadInspection out;
  out.container = std::move(located->container);
  out.bits = located->bits;
  out.groups_used = located->groups_used;
  out.e_ref = res.stats().e_ref;
  out.vertices = res.vertex_count();
  // A redundant container keeps the slot widths it was written with even when the mesh's e_ref
  // changed since (its largest coordinates deleted): its layout settings give them.
  ReservoirSettings widths = out.container.settings;
  if (located->redundancy) {
    out.redundancy = located->redundancy;
    out.e_ref = located->e_ref;
    widths = located->redundancy->layout_settings;
  }
  out.frame = res.masked_bounds(widths);
  out.layout = res.layout(widths);
  out.capacity_bits = out.layout.capacity_bits;
  out.records.reserve(out.container.records.size());
  for (const Record& r : out.container.records) {
    RecordInspection ri{{r.type, r.name, r.body.size()}, std::nullopt};
    if (r.type == RecordType::kAo) ri.ao = read_ao_record(r, out.layout);
    out.records.push_back(std::move(ri));
  }
  return out;
}

namespace inspect_detail {
// inspect_payload(res) of the positions `res` was built from, then, when they carry no payload as
// they are, under the other axis permutations (locate_relabelled()).
inline Result<PayloadInspection> inspect_any_axes(const Reservoir& res,
                                                  std::span<const float> positions) {
  Result<PayloadInspection> as_is = inspect_payload(res);
  if (as_is.ok()) return as_is;
  Result<LocatedPayload> q = locate_relabelled(positions);  // as locate() decides
  if (!q && (q.status() == Status::kNoPayload || as_is.status() != Status::kNoPayload))
    return as_is;
  if (!q) return Result<PayloadInspection>(q.error());
  const std::vector<float> encoded = q->axes.unmap(positions);
  Result<PayloadInspection> out = inspect_payload(Reservoir(encoded));
  if (out) out->axes = q->axes;
  return out;
}
}  // namespace inspect_detail

// Same from the positions alone, under every axis permutation as locate() tries them (the
// reservoir overload reads the positions as they are). Cost: plus a Reservoir of the positions
// (one sort, O(n log n), 8 bytes per coordinate, freed on return); a relabelled file also a
// relabelled copy and its reservoir.
inline Result<PayloadInspection> inspect_payload(std::span<const float> positions) {
  return inspect_detail::inspect_any_axes(Reservoir(positions), positions);
}

// What a mesh can carry under one setting.
struct SettingsCapacity {
  ReservoirSettings settings;
  uint64_t bits = 0;           // bits of the whole container (header + records)
  uint64_t payload_bytes = 0;  // largest body of one unnamed record: max_record_body_bytes(bits)
  size_t groups = 0;           // position groups (complete layout)
  DisplacementBound bound;     // largest change per axis writing every slot can cause
  double tolerance = 0;        // tolerance settings: the bound 2^(e_ref + offset); fixed: 0
};

// Capacity of the mesh `res` was built from under `settings`. O(n): one complete layout.
inline SettingsCapacity capacity_at(const Reservoir& res, ReservoirSettings settings) {
  SettingsCapacity out;
  out.settings = settings;
  const Layout lay = res.layout(settings);
  out.bits = lay.capacity_bits;
  out.payload_bytes = max_record_body_bytes(out.bits);
  out.groups = lay.group_count();
  out.bound = res.max_displacement(settings);
  if (settings.mode == ReservoirSettings::Mode::kTolerance)
    out.tolerance = std::ldexp(1.0, res.tolerance_exponent(settings));
  return out;
}

// Everything `meshbits info` reports about a mesh.
struct MeshInspection {
  PositionStats stats;                     // vertices, usable coordinates, bounding box, e_ref
  std::vector<SettingsCapacity> capacity;  // [0]: the default settings, then each of `settings`
  Result<PayloadInspection> payload;       // inspect_payload() (kNoPayload: carries none)
};

// The positions' statistics, their capacity at the default settings (Reservoir::
// default_settings()) and at each of `settings`, and the payload they carry, from one Reservoir.
// Cost: O(n log n) (the Reservoir) + one layout per setting + inspect_payload()'s.
inline MeshInspection inspect_mesh(std::span<const float> positions,
                                   std::span<const ReservoirSettings> settings = {}) {
  const Reservoir res(positions);
  std::vector<SettingsCapacity> capacity;
  capacity.reserve(settings.size() + 1);
  capacity.push_back(capacity_at(res, res.default_settings()));
  for (const ReservoirSettings s : settings) capacity.push_back(capacity_at(res, s));
  return {res.stats(), std::move(capacity), inspect_detail::inspect_any_axes(res, positions)};
}

}  // namespace meshbits
