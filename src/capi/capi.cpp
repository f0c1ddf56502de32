// meshbits C API (include/meshbits/meshbits.h): errors, versions, locating and reading records,
// AO, embedding. Binds the header-only core (core/records.hpp, core/inspect.hpp,
// ao/encode_ao.hpp); no exception leaves a function (capi_internal.hpp: guarded()).
#include <algorithm>
#include <climits>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "capi_internal.hpp"
#include "meshbits/ao/encode_ao.hpp"
#include "meshbits/core/container.hpp"
#include "meshbits/core/inspect.hpp"
#include "meshbits/core/payload.hpp"
#include "meshbits/core/records.hpp"
#include "meshbits/core/reservoir.hpp"
#include "meshbits/meshbits.h"

#define MESHBITS_CAPI_STR2(x) #x
#define MESHBITS_CAPI_STR(x) MESHBITS_CAPI_STR2(x)

namespace meshbits::capi {
namespace {

// The C enum mirrors meshbits::Status value for value.
static_assert(MB_STATUS_OK == static_cast<int>(Status::kOk));
static_assert(MB_STATUS_INVALID_ARGUMENT == static_cast<int>(Status::kInvalidArgument));
static_assert(MB_STATUS_IO_ERROR == static_cast<int>(Status::kIoError));
static_assert(MB_STATUS_PARSE_ERROR == static_cast<int>(Status::kParseError));
static_assert(MB_STATUS_UNSUPPORTED == static_cast<int>(Status::kUnsupported));
static_assert(MB_STATUS_INVALID_MESH == static_cast<int>(Status::kInvalidMesh));
static_assert(MB_STATUS_NO_PAYLOAD == static_cast<int>(Status::kNoPayload));
static_assert(MB_STATUS_UNSUPPORTED_VERSION == static_cast<int>(Status::kUnsupportedVersion));
static_assert(MB_STATUS_CHECKSUM_MISMATCH == static_cast<int>(Status::kChecksumMismatch));
static_assert(MB_STATUS_TRUNCATED == static_cast<int>(Status::kTruncated));
static_assert(MB_STATUS_TRAILING_DATA == static_cast<int>(Status::kTrailingData));
static_assert(MB_STATUS_MALFORMED_RECORD == static_cast<int>(Status::kMalformedRecord));
static_assert(MB_STATUS_DOES_NOT_FIT == static_cast<int>(Status::kDoesNotFit));
static_assert(MB_STATUS_NOT_FOUND == static_cast<int>(Status::kNotFound));
static_assert(MB_STATUS_CANCELLED == static_cast<int>(Status::kCancelled));
static_assert(static_cast<int>(Status::kCancelled) < MB_STATUS_OUT_OF_MEMORY,
              "a new meshbits::Status needs its MB_STATUS_ value in meshbits.h");
static_assert(MB_RECORD_BLOB == static_cast<int>(RecordType::kBlob) &&
              MB_RECORD_TEXT == static_cast<int>(RecordType::kText) &&
              MB_RECORD_AO == static_cast<int>(RecordType::kAo) &&
              MB_RECORD_FRACTURE == static_cast<int>(RecordType::kFracture));
// cmake/capi.cmake passes the project version; other builds (WebAssembly) need not.
#ifdef MESHBITS_PROJECT_VERSION_MAJOR
static_assert(MB_VERSION_MAJOR == MESHBITS_PROJECT_VERSION_MAJOR &&
                  MB_VERSION_MINOR == MESHBITS_PROJECT_VERSION_MINOR &&
                  MB_VERSION_PATCH == MESHBITS_PROJECT_VERSION_PATCH,
              "meshbits.h's MB_VERSION_* must match the CMake project version");
#endif

thread_local std::string t_message;
thread_local const char* t_static_message = nullptr;  // set instead when storing failed
thread_local bool t_failed = false;

mb_settings to_c(ReservoirSettings s) {
  return {s.mode == ReservoirSettings::Mode::kFixed ? MB_SETTINGS_FIXED : MB_SETTINGS_TOLERANCE,
          s.value};
}

// options->settings as the core's (nullopt: auto); MB_STATUS_OK or an invalid-argument status.
mb_status settings_arg(const char* function, const mb_embed_options* options,
                       std::optional<ReservoirSettings>& out) {
  out.reset();
  if (!options || options->settings.mode == MB_SETTINGS_AUTO) return MB_STATUS_OK;
  ReservoirSettings s;
  if (options->settings.mode == MB_SETTINGS_FIXED) {
    s = ReservoirSettings::fixed(options->settings.value);
  } else if (options->settings.mode == MB_SETTINGS_TOLERANCE) {
    s = ReservoirSettings::tolerance(options->settings.value);
  } else {
    return invalid(function, "options->settings.mode is not an mb_settings_mode");
  }
  if (!s.valid()) {
    return invalid(function,
                   "options->settings out of range (fixed: 1..23 bits; tolerance: offset -22..0)");
  }
  out = s;
  return MB_STATUS_OK;
}

// ReservoirSettings::describe() into a fixed buffer, without allocating (the same text; the C
// test compares it with mb_payload_info's, which comes from describe()).
void describe_settings(char* out, size_t size, ReservoirSettings s, int e_ref) noexcept {
  if (s.mode == ReservoirSettings::Mode::kFixed)
    std::snprintf(out, size, "fixed %d bits", s.value);
  else
    std::snprintf(out, size, "tolerance 2^%d (offset %d)", e_ref + s.value, s.value);
}

}  // namespace

mb_status fail(mb_status status, std::string_view message) noexcept {
  t_failed = true;
  try {
    t_message.assign(message);
    t_static_message = nullptr;
  } catch (...) {
    t_static_message = "out of memory (while storing an error message)";
  }
  return status;
}

mb_status fail(const Error& error) noexcept { return fail(to_c(error.status), error.message); }

mb_status invalid(const char* function, std::string_view what) noexcept {
  try {
    std::string m = function;
    m += ": ";
    m += what;
    return fail(MB_STATUS_INVALID_ARGUMENT, m);
  } catch (...) {
    return fail(MB_STATUS_INVALID_ARGUMENT, what);
  }
}

mb_status check_positions(const char* function, const float* positions, size_t vertex_count) {
  if (!positions) return invalid(function, "positions is NULL");
  // The core numbers vertices with uint32_t (Reservoir), and 3 * n floats must be addressable.
  if (vertex_count > UINT32_MAX || vertex_count > SIZE_MAX / (3 * sizeof(float)))
    return invalid(function, "vertex_count is larger than 2^32 - 1");
  return MB_STATUS_OK;
}

mb_status check_triangles(const char* function, const uint32_t* triangles, size_t triangle_count) {
  if (!triangles) return invalid(function, "triangles is NULL");
  if (triangle_count > SIZE_MAX / (3 * sizeof(uint32_t)))
    return invalid(function, "triangle_count is too large");
  return MB_STATUS_OK;
}

void copy_string(char* out, size_t size, std::string_view text) noexcept {
  if (size == 0) return;
  const size_t n = std::min(size - 1, text.size());
  std::memcpy(out, text.data(), n);
  out[n] = '\0';
}

}  // namespace meshbits::capi

using namespace meshbits;
using namespace meshbits::capi;

extern "C" {

uint32_t mb_version(void) { return MB_VERSION; }
const char* mb_version_string(void) {
  return MESHBITS_CAPI_STR(MB_VERSION_MAJOR) "." MESHBITS_CAPI_STR(
      MB_VERSION_MINOR) "." MESHBITS_CAPI_STR(MB_VERSION_PATCH);
}
uint32_t mb_format_version(void) { return kFormatVersion; }

const char* mb_status_string(mb_status status) {
  switch (status) {
    case MB_STATUS_OUT_OF_MEMORY:
      return "out-of-memory";
    case MB_STATUS_INTERNAL:
      return "internal";
    default:
      break;
  }
  const int s = static_cast<int>(status);
  if (s < 0 || s > static_cast<int>(Status::kCancelled)) return "unknown";
  return status_name(static_cast<Status>(s));
}

const char* mb_last_error(void) {
  if (!t_failed) return "";
  return t_static_message ? t_static_message : t_message.c_str();
}

const char* mb_record_type_name(uint32_t type) {
  if (type < 1 || type > 255) return "unknown";
  return record_type_name(static_cast<RecordType>(type));
}

// --- locate and read ----------------------------------------------------------------------------

mb_status mb_locate(const float* positions, size_t vertex_count, mb_payload** out_payload) {
  return guarded("mb_locate", [&]() -> mb_status {
    if (mb_status s = check_positions("mb_locate", positions, vertex_count)) return s;
    if (!out_payload) return invalid("mb_locate", "out_payload is NULL");
    Result<PayloadInspection> r = inspect_payload(position_span(positions, vertex_count));
    if (!r) return fail(r.error());
    auto* p = new mb_payload{std::move(*r)};
    *out_payload = p;
    return MB_STATUS_OK;
  });
}

void mb_payload_free(mb_payload* payload) { delete payload; }

mb_status mb_payload_get_info(const mb_payload* payload, mb_payload_info* out) {
  return guarded("mb_payload_get_info", [&]() -> mb_status {
    if (!payload) return invalid("mb_payload_get_info", "payload is NULL");
    if (!out) return invalid("mb_payload_get_info", "out is NULL");
    const PayloadInspection& p = payload->inspection;
    mb_payload_info info{};
    info.settings = to_c(p.container.settings);
    info.e_ref = p.e_ref;
    info.format_version = kFormatVersion;
    info.bits = p.bits;
    info.capacity_bits = p.capacity_bits;
    info.groups_used = p.groups_used;
    info.vertex_count = p.vertices;
    info.record_count = p.container.records.size();
    for (size_t a = 0; a < 3; ++a) {
      info.frame_min[a] = p.frame[0][a];
      info.frame_max[a] = p.frame[1][a];
    }
    copy_string(info.settings_string, sizeof info.settings_string,
                p.container.settings.describe(p.e_ref));
    *out = info;
    return MB_STATUS_OK;
  });
}

size_t mb_payload_record_count(const mb_payload* payload) {
  return payload ? payload->inspection.container.records.size() : 0;
}

mb_status mb_payload_record_info(const mb_payload* payload, size_t index, mb_record_info* out) {
  return guarded("mb_payload_record_info", [&]() -> mb_status {
    if (!payload) return invalid("mb_payload_record_info", "payload is NULL");
    if (!out) return invalid("mb_payload_record_info", "out is NULL");
    const std::vector<Record>& records = payload->inspection.container.records;
    if (index >= records.size()) return invalid("mb_payload_record_info", "index out of range");
    const Record& r = records[index];
    out->type = static_cast<uint32_t>(r.type);
    out->type_name = record_type_name(r.type);
    out->name = r.name.c_str();
    out->name_size = r.name.size();
    out->size = r.body.size();
    return MB_STATUS_OK;
  });
}

mb_status mb_payload_record_body(const mb_payload* payload, size_t index, const uint8_t** out_data,
                                 size_t* out_size) {
  return guarded("mb_payload_record_body", [&]() -> mb_status {
    static const uint8_t kEmpty = 0;
    if (!payload) return invalid("mb_payload_record_body", "payload is NULL");
    if (!out_data || !out_size)
      return invalid("mb_payload_record_body", "out_data or out_size is NULL");
    const std::vector<Record>& records = payload->inspection.container.records;
    if (index >= records.size()) return invalid("mb_payload_record_body", "index out of range");
    const std::vector<uint8_t>& body = records[index].body;
    *out_data = body.empty() ? &kEmpty : body.data();
    *out_size = body.size();
    return MB_STATUS_OK;
  });
}

mb_status mb_payload_find(const mb_payload* payload, uint32_t type, const char* name,
                          size_t* out_index) {
  return guarded("mb_payload_find", [&]() -> mb_status {
    if (!payload) return invalid("mb_payload_find", "payload is NULL");
    if (!out_index) return invalid("mb_payload_find", "out_index is NULL");
    if (type > 15) return invalid("mb_payload_find", "type is not a record type (0..15)");
    const Container& c = payload->inspection.container;
    Result<const Record*> r = type != MB_RECORD_ANY
                                  ? find_record(c, static_cast<RecordType>(type), name_arg(name))
                              : name ? find_named_record(c, name)
                                     : find_data_record(c);
    if (!r) return fail(r.error());
    *out_index = static_cast<size_t>(*r - c.records.data());
    return MB_STATUS_OK;
  });
}

// --- AO -----------------------------------------------------------------------------------------

mb_status mb_decode_ao(const float* positions, size_t vertex_count, const char* name, float* out_ao,
                       size_t out_count) {
  return guarded("mb_decode_ao", [&]() -> mb_status {
    if (mb_status s = check_positions("mb_decode_ao", positions, vertex_count)) return s;
    if (!out_ao) return invalid("mb_decode_ao", "out_ao is NULL");
    if (out_count < vertex_count) return invalid("mb_decode_ao", "out_count is below vertex_count");
    Result<std::vector<float>> ao =
        decode_ao(position_span(positions, vertex_count), name_arg(name));
    if (!ao) return fail(ao.error());
    if (ao->size() != vertex_count)
      return fail(MB_STATUS_INTERNAL, "mb_decode_ao: wrong value count");
    std::copy(ao->begin(), ao->end(), out_ao);
    return MB_STATUS_OK;
  });
}

mb_status mb_payload_ao(const mb_payload* payload, const char* name, float* out_ao,
                        size_t out_count) {
  return guarded("mb_payload_ao", [&]() -> mb_status {
    if (!payload) return invalid("mb_payload_ao", "payload is NULL");
    if (!out_ao) return invalid("mb_payload_ao", "out_ao is NULL");
    const PayloadInspection& p = payload->inspection;
    if (out_count < p.vertices)
      return invalid("mb_payload_ao", "out_count is below the vertex count");
    Result<const Record*> r = find_record(p.container, RecordType::kAo, name_arg(name));
    if (!r) return fail(r.error());
    Result<std::vector<float>> ao =
        p.vertex_ao(static_cast<size_t>(*r - p.container.records.data()));
    if (!ao) return fail(ao.error());
    if (ao->size() != p.vertices)
      return fail(MB_STATUS_INTERNAL, "mb_payload_ao: wrong value count");
    std::copy(ao->begin(), ao->end(), out_ao);
    return MB_STATUS_OK;
  });
}

// --- embed --------------------------------------------------------------------------------------

mb_status mb_embed(float* positions, size_t vertex_count, const mb_record_input* records,
                   size_t record_count, const mb_embed_options* options, mb_embed_report* report) {
  return guarded("mb_embed", [&]() -> mb_status {
    if (mb_status s = check_positions("mb_embed", positions, vertex_count)) return s;
    if (!records && record_count > 0) return invalid("mb_embed", "records is NULL");
    if (record_count > kMaxRecords) return invalid("mb_embed", "more than 127 records");
    std::optional<ReservoirSettings> settings;
    if (mb_status s = settings_arg("mb_embed", options, settings)) return s;
    std::vector<Record> in;
    in.reserve(record_count);
    for (size_t i = 0; i < record_count; ++i) {
      const mb_record_input& r = records[i];
      const std::string at = "records[" + std::to_string(i) + "]";
      if (r.type != MB_RECORD_BLOB && r.type != MB_RECORD_TEXT)
        return invalid("mb_embed", at + ".type: only blob and text records are embedded here");
      if (!r.name) return invalid("mb_embed", at + ".name is NULL");
      if (!r.data && r.size > 0) return invalid("mb_embed", at + ".data is NULL");
      if (r.size > kMaxBodyBytes) return invalid("mb_embed", at + ".size is above 2^31 - 1 bytes");
      std::vector<uint8_t> body(r.data, r.data + r.size);
      in.push_back(r.type == MB_RECORD_BLOB
                       ? make_blob_record(r.name, std::move(body))
                       : make_text_record(
                             r.name, std::string_view(reinterpret_cast<const char*>(body.data()),
                                                      body.size())));
    }
    EmbedOptions o;
    o.settings = settings;
    o.replace_all = options && options->replace_all != 0;
    o.discard_damaged = options && options->discard_damaged != 0;
    const std::span<float> xyz(positions, vertex_count * 3);
    Result<WriteReport> w = embed(xyz, std::move(in), o);
    if (!w) return fail(w.error());
    // The positions are written: nothing below may fail (no allocation), so that an error status
    // always means unchanged positions.
    if (report) {
      mb_embed_report rep{};
      rep.settings = to_c(w->settings);
      rep.e_ref = analyse_positions(xyz).e_ref;
      rep.bits = w->bits;
      rep.groups_used = w->groups_used;
      rep.coordinates_changed = w->coordinates_changed;
      for (size_t a = 0; a < 3; ++a) {
        rep.measured_displacement[a] = w->measured_displacement[a];
        rep.bound[a] = w->bound.axis[a];
      }
      rep.replaced_settings = w->replaced_settings ? 1 : 0;
      describe_settings(rep.settings_string, sizeof rep.settings_string, w->settings, rep.e_ref);
      *report = rep;
    }
    return MB_STATUS_OK;
  });
}

mb_status mb_embed_capacity(const float* positions, size_t vertex_count,
                            const mb_embed_options* options, mb_capacity* out) {
  return guarded("mb_embed_capacity", [&]() -> mb_status {
    if (mb_status s = check_positions("mb_embed_capacity", positions, vertex_count)) return s;
    if (!out) return invalid("mb_embed_capacity", "out is NULL");
    std::optional<ReservoirSettings> settings;
    if (mb_status s = settings_arg("mb_embed_capacity", options, settings)) return s;
    EmbedOptions o;
    o.settings = settings;
    const EmbedCapacity c = embed_capacity(position_span(positions, vertex_count), o);
    mb_capacity cap{};
    cap.settings = to_c(c.settings);
    cap.e_ref = c.e_ref;
    cap.capacity_bits = c.capacity_bits;
    cap.max_body_bytes = max_record_body_bytes(c.capacity_bits);
    copy_string(cap.settings_string, sizeof cap.settings_string, c.settings.describe(c.e_ref));
    *out = cap;
    return MB_STATUS_OK;
  });
}

uint64_t mb_max_record_body_bytes(uint64_t capacity_bits, size_t name_bytes) {
  return max_record_body_bytes(capacity_bits, name_bytes);
}

}  // extern "C"
