// meshbits: a container inside a mesh — finding it without parameters, reading it, and
// embedding records (docs/format.md, "Locating", "Embedding").
//
// Locating: the decoder tries every candidate setting (candidate_settings(): tolerance offsets
// 0..-63, then fixed 1..23 bits) in that order. For each it groups only the first vertices needed
// for a header (a prefix layout, O(n) at worst, usually far less) and accepts the first candidate
// whose header has the magic, a matching CRC-16 and a settings byte equal to the candidate. Then
// it reads records from growing prefix layouts until they parse. Total O(n log n).
// An embed keeps at most one valid header: when it changes the settings of a file that already
// carries a container, it first destroys the old header. (A random mesh passes a header check
// with probability about 46 x 2^-32.)
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "meshbits/core/axis_permutation.hpp"
#include "meshbits/core/container.hpp"
#include "meshbits/core/redundancy.hpp"
#include "meshbits/core/reservoir.hpp"
#include "meshbits/core/status.hpp"

namespace meshbits {

struct LocatedPayload {
  Container container;
  uint64_t bits = 0;        // bits the container occupies
  size_t groups_used = 0;   // groups that hold its bits (the last one possibly in part)
  int e_ref = 0;            // the mesh's reference exponent: settings.describe(e_ref)
  // Set when the container was read from the redundant layout (docs/format.md section 12); then
  // bits and groups_used are those of the whole layout and e_ref is the one stored with it.
  std::optional<RedundancyInfo> redundancy;
  // How the file's axes were relabelled since the encode (locate(), docs/format.md section 6):
  // the container was read from axes.unmap(positions). Identity for read_payload().
  AxisPermutation axes;
};

// Finds and reads the container. Errors: kNoPayload (no candidate holds a valid header),
// kUnsupportedVersion, kTruncated, kChecksumMismatch, kMalformedRecord (see container.hpp).
// When no candidate of the plain layout holds a valid header and `try_redundant` (default), it
// tries the redundant layout (read_redundant(), redundancy.hpp): a file with a plain container
// reads exactly as without it.
inline Result<LocatedPayload> read_payload(const Reservoir& res, bool try_redundant = true) {
  using R = Result<LocatedPayload>;
  if (res.stats().e_ref == INT_MIN) return R(Status::kNoPayload, "no coordinate of this mesh can carry data");
  for (const ReservoirSettings s : candidate_settings()) {
    const Layout head = res.layout(s, kHeaderMaxBits);
    const uint64_t n = std::min<uint64_t>(head.capacity_bits, kHeaderMaxBits);
    const std::vector<uint8_t> bytes = read_slots(res.bits(), head, n);
    BitReader in(bytes, n);
    Result<ContainerHeader> h = read_header(in, s);
    if (h.status() == Status::kNoPayload) continue;
    if (!h.ok()) return R(h.error());
    // Read records from growing prefixes; a record that runs past a prefix that is not the whole
    // mesh only means the prefix was too short.
    for (uint64_t want = 4096;; want *= 4) {
      const Layout lay = res.layout(s, want);
      const std::vector<uint8_t> all = read_slots(res.bits(), lay, lay.capacity_bits);
      BitReader rin(all, lay.capacity_bits);
      Result<ContainerHeader> h2 = read_header(rin, s);
      if (!h2.ok()) return R(h2.error());
      Result<Container> c = read_records(rin, *h2);
      if (c.status() == Status::kTruncated && !lay.complete) continue;
      if (!c.ok()) return R(c.error());
      LocatedPayload out;
      out.container = std::move(*c);
      out.e_ref = res.stats().e_ref;
      out.bits = rin.position();
      uint64_t acc = 0;
      for (size_t g = 0; g < lay.group_count() && acc < out.bits; ++g, ++out.groups_used) {
        acc += uint64_t{lay.widths[3 * g]} + lay.widths[3 * g + 1] + lay.widths[3 * g + 2];
      }
      return out;
    }
  }
  if (try_redundant) {
    Result<RedundantPayload> red = read_redundant(res);
    if (red.ok()) {
      LocatedPayload out;
      out.container = std::move(red->container);
      out.bits = red->bits;
      out.groups_used = red->groups;
      out.e_ref = red->e_ref;
      out.redundancy = red->info;
      return out;
    }
    if (red.status() != Status::kNoPayload) return R(red.error());
  }
  return R(Status::kNoPayload, "no meshbits payload found (no candidate layout holds a valid header)");
}

struct WriteReport {
  ReservoirSettings settings;
  uint64_t bits = 0;             // container size
  size_t groups_used = 0;
  size_t coordinates_changed = 0;
  std::array<double, 3> measured_displacement{};  // max |new - old| per axis
  DisplacementBound bound;                        // guaranteed bound for the settings
  bool replaced_settings = false;                 // an older container of other settings was destroyed
  std::optional<RedundancyInfo> redundancy;       // set when written in the redundant layout
};

// Writes `c` into the positions, which must be the ones `res` was built from (3 floats per
// vertex). Fails with kDoesNotFit (and changes nothing) if the mesh has fewer than
// serialized_bits(c) bits under c.settings; kInvalidArgument if validate(c) fails. Bits beyond the
// container are left as they were. Measured displacement is relative to res.bits().
inline Result<WriteReport> write_payload(std::span<float> xyz, const Reservoir& res, const Container& c) {
  using R = Result<WriteReport>;
  assert(xyz.size() == res.bits().size());
  if (Result<void> v = validate(c); !v.ok()) return R(v.error());
  if (res.stats().e_ref == INT_MIN) {
    return R(Status::kDoesNotFit, "no coordinate can carry data (all are zero, denormal, Inf or NaN)");
  }
  const BitWriter w = serialize(c);
  const uint64_t bits = w.bit_count();
  const Layout lay = res.layout(c.settings, bits);
  if (lay.capacity_bits < bits) {
    return R(Status::kDoesNotFit, "the payload needs " + std::to_string(bits) + " bits but the mesh holds only " +
                                      std::to_string(lay.capacity_bits) + " at " +
                                      c.settings.describe(res.stats().e_ref));
  }
  write_slots(xyz, lay, w.bytes(), bits);
  WriteReport rep;
  rep.settings = c.settings;
  rep.bits = bits;
  rep.bound = res.max_displacement(c.settings);
  uint64_t acc = 0;
  for (size_t g = 0; g < lay.group_count() && acc < bits; ++g, ++rep.groups_used) {
    acc += uint64_t{lay.widths[3 * g]} + lay.widths[3 * g + 1] + lay.widths[3 * g + 2];
  }
  // Check what was written by reading it back through the same layout.
  const std::vector<uint8_t> back = read_slots(xyz, lay, bits);
  if (!std::equal(back.begin(), back.end(), w.bytes().begin())) {
    return R(Status::kInvalidMesh, "internal check failed: the written payload does not read back");
  }
  return rep;
}

// Same, building the reservoir from `xyz` first.
inline Result<WriteReport> write_payload(std::span<float> xyz, const Container& c) {
  const Reservoir res(xyz);
  return write_payload(xyz, res, c);
}

// Max |new - old| per axis and the number of changed coordinates.
inline void measure_change(std::span<const float> xyz, std::span<const uint32_t> before, WriteReport& rep) {
  rep.measured_displacement = {};
  rep.coordinates_changed = 0;
  for (size_t i = 0; i < xyz.size(); ++i) {
    if (float_bits(xyz[i]) != before[i]) {
      ++rep.coordinates_changed;
      const double d = std::fabs(double{xyz[i]} - double{bits_float(before[i])});
      rep.measured_displacement[i % 3] = std::max(rep.measured_displacement[i % 3], d);
    }
  }
}

struct EmbedOptions {
  // Settings to write with. Default: those of the container already in the mesh, else the
  // reservoir's default tolerance.
  std::optional<ReservoirSettings> settings;
  // Drop the records already in the mesh instead of keeping them.
  bool replace_all = false;
  // Overwrite a payload that is present but damaged (checksum/truncation) instead of failing.
  bool discard_damaged = false;
  // Parity fraction of the redundant layout (docs/format.md section 12), kMinRedundancy..
  // kMaxRedundancy (kDefaultRedundancy = 0.5 is a sensible choice); 0 writes the plain layout.
  // Unset: the layout of the container already in the mesh (a redundant one keeps its parity
  // fraction), else plain.
  std::optional<double> redundancy;
};

// Adds `records` to the container in the mesh (replacing records of the same name), or creates
// one, and writes it. On any error the positions are unchanged. The result is verified by
// locating and reading it back before returning.

// AO values are per group and fracture geometry is quantized in the masked bounding box: both
// depend on the reservoir settings, so neither can be carried over to other settings. The error
// for changing the settings from `current` while `records` keeps such a record that is not being
// written anew (its name not in `being_written`): the first one, in record order; none: nullopt.
// The one rule behind embed_records() and encode_ao(). O(records x being_written).
inline std::optional<Error> record_tied_to_settings(std::span<const Record> records,
                                                    std::span<const std::string> being_written,
                                                    const ReservoirSettings& current,
                                                    int32_t e_ref) {
  for (const Record& r : records) {
    if (r.type != RecordType::kAo && r.type != RecordType::kFracture) continue;
    if (std::find(being_written.begin(), being_written.end(), r.name) != being_written.end()) continue;
    return Error{Status::kInvalidArgument,
                 std::string("the mesh's ")
                     .append(record_type_name(r.type))
                     .append(" record '")
                     .append(escape_name(r.name))
                     .append("' is tied to its current settings (")
                     .append(current.describe(e_ref))
                     .append("); keep those settings, or re-create that record after changing them")};
  }
  return std::nullopt;
}
inline Result<WriteReport> embed_records(std::span<float> xyz, std::vector<Record> records,
                                         const EmbedOptions& options = {}) {
  using R = Result<WriteReport>;
  const Reservoir res(xyz);  // keeps the original bits: used to restore on failure
  auto restore = [&] {
    for (size_t i = 0; i < xyz.size(); ++i) xyz[i] = bits_float(res.bits()[i]);
  };
  std::optional<LocatedPayload> existing;
  Result<LocatedPayload> found = read_payload(res);
  if (found.ok()) {
    existing = std::move(*found);
  } else if (found.status() != Status::kNoPayload && !options.discard_damaged) {
    return R(found.status(), "the file already carries a meshbits payload that cannot be read (" +
                                 found.error().message +
                                 "); to overwrite it, embed with the option to discard a damaged payload");
  }
  // A redundant container found with another e_ref (its largest coordinates were deleted) keeps
  // its slot widths: the settings that give them on the mesh as it is.
  std::optional<ReservoirSettings> existing_settings;
  if (existing) {
    existing_settings = existing->redundancy ? existing->redundancy->layout_settings
                                             : existing->container.settings;
  }
  const double redundancy =
      options.redundancy ? *options.redundancy
                         : (existing && existing->redundancy ? existing->redundancy->parity_fraction() : 0.0);
  if (redundancy != 0 && !(redundancy >= kMinRedundancy && redundancy <= kMaxRedundancy)) {
    return R(Status::kInvalidArgument, "redundancy must be 0 (none) or a parity fraction from 0.05 to 0.9");
  }
  Container c;
  c.settings = options.settings ? *options.settings
                                : (existing_settings ? *existing_settings : res.default_settings());
  if (!c.settings.valid()) return R(Status::kInvalidArgument, "invalid reservoir settings");
  if (existing && !options.replace_all) c.records = existing->container.records;
  std::vector<std::string> new_names;  // records the caller made for c.settings
  for (const Record& r : records) new_names.push_back(r.name);
  for (Record& r : records) c.put(std::move(r));
  if (Result<void> v = validate(c); !v.ok()) return R(v.error());

  const bool replace = existing && !(*existing_settings == c.settings);
  // A redundant container is destroyed before anything else is written over it (section 12).
  const bool destroy_redundant = existing && existing->redundancy && (replace || redundancy == 0);
  if (replace)
    if (std::optional<Error> tied =
            record_tied_to_settings(c.records, new_names, *existing_settings, res.stats().e_ref))
      return R(*tied);
  Result<WriteReport> rep = Result<WriteReport>(Status::kInvalidArgument, "unset");
  auto write = [&](const Reservoir& target) -> Result<WriteReport> {
    if (redundancy == 0) return write_payload(xyz, target, c);
    Result<RedundancyInfo> info = write_redundant(xyz, target, c, redundancy);
    if (!info) return R(info.error());
    WriteReport out;
    out.settings = c.settings;
    out.bits = info->layout_bits;
    out.groups_used = target.layout(c.settings).group_count();
    out.bound = target.max_displacement(c.settings);
    out.redundancy = *info;
    // Check what was written by locating and reading it back.
    Result<LocatedPayload> back = read_payload(Reservoir(xyz));
    if (!back || !back->redundancy || !(back->container.settings == c.settings) ||
        back->container.records != c.records) {
      return R(Status::kInvalidMesh, "internal check failed: the written redundant payload does not read back");
    }
    return out;
  };
  if (destroy_redundant) {
    destroy_redundant_preamble(xyz, res, *existing_settings);
  } else if (replace && !existing->redundancy) {
    // Destroy the old header (invert its magic) so that only the new container validates; the
    // grouping under the new settings must then be computed from the changed positions.
    const Layout old = res.layout(existing->container.settings, 16);
    std::vector<uint8_t> magic = read_slots(res.bits(), old, 16);
    for (uint8_t& b : magic) b = static_cast<uint8_t>(~b);
    write_slots(xyz, old, magic, 16);
  }
  if (destroy_redundant || replace) {
    const Reservoir changed(xyz);
    rep = write(changed);
  } else {
    rep = write(res);
  }
  if (!rep.ok()) {
    restore();
    return rep;
  }
  rep->replaced_settings = replace;
  if (replace) {  // the destroyed header moved bits of the old settings too
    const DisplacementBound old_bound = res.max_displacement(*existing_settings);
    for (size_t a = 0; a < 3; ++a) rep->bound.axis[a] = std::max(rep->bound.axis[a], old_bound.axis[a]);
  }
  measure_change(xyz, res.bits(), *rep);
  return rep;
}

}  // namespace meshbits
