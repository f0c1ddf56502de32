// meshbits: the compact fracture record (include/meshbits/fracture/fracture_record.hpp, layout in
// docs/format.md section 11).
//
// One set of scalar codecs (value -> code -> value) serves quantize(), encode() and decode(), so
// decode(encode(r)) == quantize(r) holds by construction of the codecs; the bit I/O (flags,
// default values, uniform scales) is what the round-trip tests check.
#include "meshbits/fracture/fracture_record.hpp"
#include "meshbits/core/bit_cast.hpp"

#include "meshbits/core/bitstream.hpp"
#include "meshbits/core/checksum.hpp"
#include "noise_ops.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>

namespace meshbits {

namespace {

// Bit I/O: meshbits/core/bitstream.hpp (LSB first; counts and back references in Exp-Golomb).

void put_flag(BitWriter& w, bool b) { w.write(b ? 1 : 0, 1); }

unsigned bits_for(size_t n) {  // bits of an index in [0, n)
  return n <= 1 ? 0u : static_cast<unsigned>(std::bit_width(n - 1));
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// ---------------------------------------------------------------------------------------------
// Scalar codecs.

// Coordinates: 16-bit fixed point over [c - S, c + S] per axis, S = largest extent of the frame.
struct Frame {
  double lo[3];
  double span;     // S
  double step;     // 2S / 65535
  uint16_t check;  // fracture_frame_check() of the box
};

Result<Frame> make_frame(const BoundingBox& box) {
  Frame f{};
  double s = 0;
  for (size_t k = 0; k < 3; ++k) {
    if (!std::isfinite(box.min[k]) || !std::isfinite(box.max[k]) || box.max[k] < box.min[k])
      return Result<Frame>(Status::kInvalidArgument,
                           "frame: the bounding box is empty or not finite");
    s = std::max(s, double(box.max[k]) - double(box.min[k]));
  }
  if (!(s > 0))
    return Result<Frame>(Status::kInvalidArgument, "frame: the bounding box has zero size");
  for (size_t k = 0; k < 3; ++k) f.lo[k] = 0.5 * (double(box.min[k]) + double(box.max[k])) - s;
  f.span = s;
  f.step = 2.0 * s / 65535.0;
  f.check = fracture_frame_check(box);
  return f;
}

constexpr uint32_t kCoordMax = 65535;

float coord_value(const Frame& f, size_t axis, uint32_t q) {
  return static_cast<float>(f.lo[axis] + q * f.step);
}
// Code of v, or kCoordMax + 1 when v lies outside the record's range. A value that a boundary
// code decodes to is that code, even where float32 rounding put it just outside the range (a frame
// far from the origin, whose float spacing is coarser than the code step): so every decoded value
// quantizes back to itself.
uint32_t coord_code(const Frame& f, size_t axis, float v) {
  const double q = std::nearbyint((double(v) - f.lo[axis]) / f.step);
  if (q >= 0 && q <= kCoordMax) return static_cast<uint32_t>(q);
  if (!std::isfinite(q)) return kCoordMax + 1;
  const uint32_t edge = q < 0 ? 0 : kCoordMax;
  return coord_value(f, axis, edge) == v ? edge : kCoordMax + 1;
}

float length_value(const Frame& f, uint32_t q) { return static_cast<float>(q * f.step); }
uint32_t length_code(const Frame& f, float v) {
  const double q = std::nearbyint(double(v) / f.step);
  if (q >= 0 && q <= kCoordMax) return static_cast<uint32_t>(q);
  if (!std::isfinite(q)) return kCoordMax + 1;
  const uint32_t edge = q < 0 ? 0 : kCoordMax;
  return length_value(f, edge) == v ? edge : kCoordMax + 1;
}

// Strength: q in [-2047, 2047] stored as q + 2047 in 12 bits; value q * S / 2047.
constexpr int32_t kStrengthMax = 2047;
float strength_value(const Frame& f, int32_t q) {
  return static_cast<float>(q * f.span / kStrengthMax);
}
int32_t strength_code(const Frame& f, float v, bool* ok) {
  const double q = std::nearbyint(double(v) / f.span * kStrengthMax);
  *ok = q >= -kStrengthMax && q <= kStrengthMax;
  return *ok ? static_cast<int32_t>(q) : 0;
}

// Minifloat: 4-bit exponent, 7-bit mantissa (+ sign bit when signed). Exponent 0 is subnormal
// (m/128 * 2^-7, includes zero), exponent e >= 1 is (1 + m/128) * 2^(e-8). |v| <= 255.
constexpr unsigned kMfBits = 11;
float mf_value(uint32_t code, bool is_signed) {
  const uint32_t e = (code >> 7) & 15, m = code & 127;
  const double mag = e == 0 ? std::ldexp(double(m), -14) : std::ldexp(1.0 + m / 128.0, int(e) - 8);
  const bool neg = is_signed && ((code >> kMfBits) & 1) && mag != 0;
  return static_cast<float>(neg ? -mag : mag);
}
uint32_t mf_code(float v, bool is_signed) {
  const double a = std::fabs(double(v));
  uint32_t code;
  if (a >= 255.0) {
    code = (15u << 7) | 127u;
  } else if (a < std::ldexp(1.0, -7)) {
    const double m = std::nearbyint(std::ldexp(a, 14));  // 0..128; 128 is the first normal
    code = static_cast<uint32_t>(m);
  } else {
    int ex = 0;
    std::frexp(a, &ex);  // a in [2^(ex-1), 2^ex)
    uint32_t e = static_cast<uint32_t>(ex - 1 + 8);
    double m = std::nearbyint((std::ldexp(a, -(ex - 1)) - 1.0) * 128.0);
    if (m >= 128) {
      m = 0;
      ++e;
    }
    code = e > 15 ? (15u << 7) | 127u : (e << 7) | static_cast<uint32_t>(m);
  }
  if (is_signed && v < 0 && code != 0) code |= 1u << kMfBits;
  return code;
}
unsigned mf_bits(bool is_signed) { return kMfBits + (is_signed ? 1 : 0); }
// The signed code with the sign bit and a zero magnitude: mf_code() never writes it (zero is +0),
// so a decoder refuses it (a record has one encoding).
constexpr uint32_t kMfNegativeZero = 1u << kMfBits;

// Angles: B-bit code q -> q * 360 / 2^B - 180, i.e. [-180, 180).
float deg_value(uint32_t q, unsigned bits) {
  return static_cast<float>(double(q) * 360.0 / double(1u << bits) - 180.0);
}
uint32_t deg_code(float v, unsigned bits) {
  const double n = double(1u << bits);
  double q = std::nearbyint((double(v) + 180.0) / 360.0 * n);
  q = std::fmod(q, n);
  if (q < 0) q += n;
  return static_cast<uint32_t>(q);
}
constexpr unsigned kNoiseDegBits = 10;
constexpr unsigned kVolumeDegBits = 12;

float lac_value(uint32_t q) { return static_cast<float>(1.0 + q / 64.0); }
uint32_t lac_code(float v) {
  return static_cast<uint32_t>(std::clamp(std::nearbyint((double(v) - 1.0) * 64.0), 0.0, 192.0));
}
float gain_value(uint32_t q) { return static_cast<float>(q / 128.0); }
uint32_t gain_code(float v) {
  return static_cast<uint32_t>(std::clamp(std::nearbyint(double(v) * 128.0), 0.0, 128.0));
}

// ---------------------------------------------------------------------------------------------
// Quantization (the recipe as the record stores it).

// The value the record gives back for `v` stored with `code`.
float quantize_param(NoiseCode code, float v) {
  switch (code) {
    case NoiseCode::kLacunarity:
      return lac_value(lac_code(v));
    case NoiseCode::kGain:
      return gain_value(gain_code(v));
    case NoiseCode::kScale:
      return mf_value(mf_code(v, false), false);
    case NoiseCode::kSigned:
      return mf_value(mf_code(v, true), true);
    case NoiseCode::kDegrees:
      return deg_value(deg_code(v, kNoiseDegBits), kNoiseDegBits);
  }
  return v;
}

NoiseNode quantize_node(const NoiseNode& n) {
  NoiseNode q = n;
  const NoiseOpInfo* info = noise_op_info(n.op);
  if (!info) return q;
  for (size_t f = 0; f < info->field_count; ++f) {
    const NoiseField& field = info->fields[f];
    for (size_t k = field.first; k < size_t{field.first} + field.count; ++k)
      q.p[k] = quantize_param(field.code, n.p[k]);
  }
  return q;
}

Result<void> range_error(const std::string& path, double v, const Frame& f, double lo, double hi) {
  return Result<void>(Status::kInvalidArgument,
                      path + ": " + fmt(v) + " is outside the record's range [" + fmt(lo) + ", " +
                          fmt(hi) + "] for this mesh (cutters may reach one bounding-box size (" +
                          fmt(f.span) + ") beyond the mesh's centre box; bring it closer)");
}

Result<void> quantize_point(const Frame& f, Vec3f& p, const std::string& path) {
  float out[3];
  for (size_t k = 0; k < 3; ++k) {
    const uint32_t q = coord_code(f, k, p[k]);
    if (q > kCoordMax)
      return range_error(path + "[" + std::to_string(k) + "]", p[k], f, f.lo[k],
                         f.lo[k] + 2 * f.span);
    out[k] = coord_value(f, k, q);
  }
  p = {out[0], out[1], out[2]};
  return {};
}

Result<void> quantize_strength(const Frame& f, float& s, const std::string& path) {
  bool ok = true;
  const int32_t q = strength_code(f, s, &ok);
  if (!ok) return range_error(path, s, f, -f.span, f.span);
  s = strength_value(f, q);
  return {};
}

Result<Recipe> quantize_impl(const Recipe& recipe, const Frame& f) {
  if (auto r = validate_recipe(recipe); !r) return r.error();
  Recipe q;
  q.noises.reserve(recipe.noises.size());
  for (const NoiseGraph& g : recipe.noises) {
    NoiseGraph qg;
    qg.nodes.reserve(g.nodes.size());
    for (const NoiseNode& n : g.nodes) qg.nodes.push_back(quantize_node(n));
    q.noises.push_back(std::move(qg));
  }
  q.planes = recipe.planes;
  q.cylinders = recipe.cylinders;
  q.volumes = recipe.volumes;
  for (size_t i = 0; i < q.planes.size(); ++i) {
    PlaneCutter& p = q.planes[i];
    const std::string path = "planes[" + std::to_string(i) + "]";
    for (size_t c = 0; c < 4; ++c)
      if (auto r = quantize_point(f, p.corners[c], path + ".corners[" + std::to_string(c) + "]");
          !r)
        return r.error();
    if (p.noise >= 0)
      if (auto r = quantize_strength(f, p.strength, path + ".strength"); !r) return r.error();
  }
  for (size_t i = 0; i < q.cylinders.size(); ++i) {
    CylinderCutter& c = q.cylinders[i];
    const std::string path = "cylinders[" + std::to_string(i) + "]";
    for (size_t k = 0; k < 2; ++k)
      if (auto r = quantize_point(f, c.centers[k], path + ".centers[" + std::to_string(k) + "]");
          !r)
        return r.error();
    for (size_t k = 0; k < 2; ++k) {
      const uint32_t code = length_code(f, c.radii[k]);
      if (code > kCoordMax)
        return range_error(path + ".radii[" + std::to_string(k) + "]", c.radii[k], f, 0, 2 * f.span)
            .error();
      c.radii[k] = length_value(f, code);
    }
    if (c.noise >= 0)
      if (auto r = quantize_strength(f, c.strength, path + ".strength"); !r) return r.error();
  }
  for (size_t i = 0; i < q.volumes.size(); ++i) {
    VolumeCutter& v = q.volumes[i];
    const std::string path = "volumes[" + std::to_string(i) + "]";
    v.threshold = mf_value(mf_code(v.threshold, true), true);
    if (auto r = quantize_point(f, v.position, path + ".position"); !r) return r.error();
    uint32_t code = length_code(f, v.scale);
    if (code > kCoordMax) return range_error(path + ".scale", v.scale, f, 0, 2 * f.span).error();
    v.scale = length_value(f, std::max<uint32_t>(code, 1));
    float rot[3];
    for (size_t k = 0; k < 3; ++k)
      rot[k] = deg_value(deg_code(v.rotation[k], kVolumeDegBits), kVolumeDegBits);
    v.rotation = {rot[0], rot[1], rot[2]};
  }
  // Rounding can make a valid recipe degenerate (caps closer than one step, remap range empty).
  if (auto r = validate_recipe(q); !r)
    return Error{Status::kInvalidArgument,
                 r.error().message + " after quantization to the record's precision"};
  return q;
}

// ---------------------------------------------------------------------------------------------
// Encoding. `marks` (optional) receives the stream position after each element.

struct Marks {
  std::vector<uint64_t> noise_end, plane_end, cylinder_end, volume_end;
  uint64_t header_end = 0, start_cutters = 0;
};

void put_noise_ref(BitWriter& w, const Frame& f, size_t noise_count, int32_t noise,
                   float strength) {
  if (noise_count == 0) return;
  put_flag(w, noise >= 0);
  if (noise < 0) return;
  w.write(static_cast<uint32_t>(noise), bits_for(noise_count));
  bool ok = true;
  w.write(static_cast<uint32_t>(strength_code(f, strength, &ok) + kStrengthMax), 12);
}

void put_point(BitWriter& w, const Frame& f, const Vec3f& p) {
  for (size_t k = 0; k < 3; ++k) w.write(coord_code(f, k, p[k]), 16);
}

// One parameter group of a node, as NoiseField::code says (docs/format.md).
void put_field(BitWriter& w, const NoiseField& field, const NoiseNode& n) {
  const float* p = &n.p[field.first];
  switch (field.code) {
    case NoiseCode::kLacunarity:
    case NoiseCode::kGain: {
      const uint32_t c = field.code == NoiseCode::kLacunarity ? lac_code(p[0]) : gain_code(p[0]);
      put_flag(w, c == 64);
      if (c != 64) w.write(c, 8);
      break;
    }
    case NoiseCode::kScale: {
      uint32_t c[3] = {};
      for (size_t k = 0; k < field.count; ++k) c[k] = mf_code(p[k], false);
      const bool uniform = c[0] == c[1] && c[1] == c[2];
      put_flag(w, uniform);
      for (size_t k = 0; k < (uniform ? 1 : field.count); ++k) w.write(c[k], mf_bits(false));
      break;
    }
    case NoiseCode::kSigned:
      for (size_t k = 0; k < field.count; ++k) {
        const uint32_t c = mf_code(p[k], true);
        if (field.record_default) {
          const bool is_def = c == mf_code(field.defaults[k], true);
          put_flag(w, is_def);
          if (is_def) continue;
        }
        w.write(c, mf_bits(true));
      }
      break;
    case NoiseCode::kDegrees:
      for (size_t k = 0; k < field.count; ++k) {
        const uint32_t c = deg_code(p[k], kNoiseDegBits);
        put_flag(w, c == 512);
        if (c != 512) w.write(c, kNoiseDegBits);
      }
      break;
  }
}

void put_node(BitWriter& w, const NoiseNode& n, size_t i) {
  w.write(static_cast<uint32_t>(n.op), 5);
  const NoiseOpInfo* info = noise_op_info(n.op);
  if (!info) return;
  if (info->arity >= 1) w.write_exp_golomb(i - 1 - n.a);
  if (info->arity >= 2) w.write_exp_golomb(i - 1 - n.b);
  if (info->seeded) w.write_exp_golomb(n.seed);
  if (info->octaves) {
    put_flag(w, n.octaves == 4);
    if (n.octaves != 4) w.write(n.octaves - 1, 4);
  }
  for (size_t f = 0; f < info->field_count; ++f) put_field(w, info->fields[f], n);
}

// `q` must be quantized (quantize_impl output).
std::vector<uint8_t> encode_impl(const Recipe& q, const Frame& f, Marks* marks) {
  BitWriter w;
  w.write(kFractureRecordVersion, 4);
  w.write(f.check, 16);
  w.write_exp_golomb(q.noises.size());
  w.write_exp_golomb(q.planes.size());
  w.write_exp_golomb(q.cylinders.size());
  w.write_exp_golomb(q.volumes.size());
  if (marks) marks->header_end = w.bit_count();
  const size_t nn = q.noises.size();
  for (const NoiseGraph& g : q.noises) {
    w.write_exp_golomb(g.nodes.size() - 1);
    for (size_t i = 0; i < g.nodes.size(); ++i) put_node(w, g.nodes[i], i);
    if (marks) marks->noise_end.push_back(w.bit_count());
  }
  for (const PlaneCutter& p : q.planes) {
    for (const Vec3f& c : p.corners) put_point(w, f, c);
    w.write_exp_golomb(p.quality - 1);
    put_noise_ref(w, f, nn, p.noise, p.strength);
    if (marks) marks->plane_end.push_back(w.bit_count());
  }
  for (const CylinderCutter& c : q.cylinders) {
    put_point(w, f, c.centers[0]);
    put_point(w, f, c.centers[1]);
    w.write(length_code(f, c.radii[0]), 16);
    w.write(length_code(f, c.radii[1]), 16);
    w.write_exp_golomb(c.quality - 3);
    put_noise_ref(w, f, nn, c.noise, c.strength);
    if (marks) marks->cylinder_end.push_back(w.bit_count());
  }
  for (const VolumeCutter& v : q.volumes) {
    w.write(static_cast<uint32_t>(v.noise), bits_for(nn));
    w.write_exp_golomb(v.quality - 2);
    w.write(mf_code(v.threshold, true), mf_bits(true));
    put_point(w, f, v.position);
    w.write(length_code(f, v.scale), 16);
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t c = deg_code(v.rotation[k], kVolumeDegBits);
      put_flag(w, c == 2048);
      if (c != 2048) w.write(c, kVolumeDegBits);
    }
    if (marks) marks->volume_end.push_back(w.bit_count());
  }
  return w.take_bytes();  // the last byte's unused high bits are 0
}

// ---------------------------------------------------------------------------------------------
// Decoding.

class Decoder {
 public:
  Decoder(std::span<const uint8_t> bytes, const Frame& f) : r_(bytes), f_(f) {}

  Result<Recipe> run() {
    Recipe out;
    const uint64_t version = r_.read(4);
    if (r_.overrun()) return truncated("the version field");
    if (version != kFractureRecordVersion && version != kFractureRecordVersionUnchecked)
      return Error{Status::kUnsupportedVersion,
                   "fracture record: version " + std::to_string(version) +
                       " (this build reads versions " +
                       std::to_string(kFractureRecordVersionUnchecked) + " and " +
                       std::to_string(kFractureRecordVersion) + "; upgrade meshbits)"};
    if (version == kFractureRecordVersion) {
      const uint64_t check = r_.read(16);
      if (r_.overrun()) return truncated("the frame check");
      if (check != f_.check) {
        char buf[160];
        std::snprintf(buf, sizeof buf, " (record 0x%04X, mesh 0x%04X)",
                      static_cast<unsigned>(check), static_cast<unsigned>(f_.check));
        return Error{Status::kInvalidMesh,
                     std::string("fracture record: the mesh's frame (its bounding box with the "
                                 "payload bits cleared) "
                                 "changed since the fracture was encoded") +
                         buf +
                         ", so its cuts would land in the wrong places (re-encode the fracture)"};
      }
    }
    uint64_t counts[4];
    static constexpr const char* kWhat[4] = {"noises", "planes", "cylinders", "volumes"};
    for (int k = 0; k < 4; ++k) {
      counts[k] = eg();
      if (!ok()) return err(std::string("the ") + kWhat[k] + " count");
      const uint64_t limit = k == 0 ? kMaxRecordNoises : kMaxRecordCutters;
      if (counts[k] > limit)
        return malformed(std::string(kWhat[k]) + ": count " + std::to_string(counts[k]) +
                         " exceeds the limit of " + std::to_string(limit));
    }
    const size_t nn = static_cast<size_t>(counts[0]);
    if (counts[3] > 0 && nn == 0) return malformed("volumes: a volume cut without any noise");
    out.noises.resize(nn);
    for (size_t g = 0; g < nn; ++g) {
      const std::string path = "noises[" + std::to_string(g) + "]";
      const uint64_t count = eg() + 1;
      if (!ok()) return err(path + " node count");
      if (count > kMaxNoiseNodes)
        return malformed(path + ": " + std::to_string(count) + " nodes, more than " +
                         std::to_string(kMaxNoiseNodes));
      NoiseGraph& graph = out.noises[g];
      graph.nodes.resize(static_cast<size_t>(count));
      for (size_t i = 0; i < graph.nodes.size(); ++i)
        if (auto r = node(graph.nodes[i], i, path + " node " + std::to_string(i)); !r)
          return r.error();
      if (auto r = validate_noise_graph(graph, path); !r) return malformed(r.error().message);
    }
    out.planes.resize(static_cast<size_t>(counts[1]));
    for (size_t i = 0; i < out.planes.size(); ++i) {
      PlaneCutter& p = out.planes[i];
      const std::string path = "planes[" + std::to_string(i) + "]";
      for (Vec3f& c : p.corners) point(c);
      const uint64_t quality = eg() + 1;
      if (!ok()) return err(path);
      if (quality > 1024)
        return malformed(path + ".quality: " + std::to_string(quality) + " exceeds 1024");
      p.quality = static_cast<uint32_t>(quality);
      if (auto r = noise_ref(nn, p.noise, p.strength, path); !r) return r.error();
    }
    out.cylinders.resize(static_cast<size_t>(counts[2]));
    for (size_t i = 0; i < out.cylinders.size(); ++i) {
      CylinderCutter& c = out.cylinders[i];
      const std::string path = "cylinders[" + std::to_string(i) + "]";
      point(c.centers[0]);
      point(c.centers[1]);
      c.radii[0] = length_value(f_, static_cast<uint32_t>(r_.read(16)));
      c.radii[1] = length_value(f_, static_cast<uint32_t>(r_.read(16)));
      const uint64_t quality = eg() + 3;
      if (!ok()) return err(path);
      if (quality > 4096)
        return malformed(path + ".quality: " + std::to_string(quality) + " exceeds 4096");
      c.quality = static_cast<uint32_t>(quality);
      if (auto r = noise_ref(nn, c.noise, c.strength, path); !r) return r.error();
    }
    out.volumes.resize(static_cast<size_t>(counts[3]));
    for (size_t i = 0; i < out.volumes.size(); ++i) {
      VolumeCutter& v = out.volumes[i];
      const std::string path = "volumes[" + std::to_string(i) + "]";
      const uint64_t noise = r_.read(bits_for(nn));
      const uint64_t quality = eg() + 2;
      const uint32_t threshold = static_cast<uint32_t>(r_.read(mf_bits(true)));
      if (ok() && threshold == kMfNegativeZero) return malformed(path + ".threshold: -0");
      v.threshold = mf_value(threshold, true);
      point(v.position);
      const uint32_t scale = static_cast<uint32_t>(r_.read(16));
      float rot[3];
      for (size_t k = 0; k < 3; ++k)
        rot[k] = deg_value(flag() ? 2048u : static_cast<uint32_t>(r_.read(kVolumeDegBits)),
                           kVolumeDegBits);
      if (!ok()) return err(path);
      if (noise >= nn)
        return malformed(path + ".noise: index " + std::to_string(noise) + " out of range");
      if (quality > 256)
        return malformed(path + ".quality: " + std::to_string(quality) + " exceeds 256");
      if (scale == 0) return malformed(path + ".scale: 0");
      v.noise = static_cast<int32_t>(noise);
      v.quality = static_cast<uint32_t>(quality);
      v.scale = length_value(f_, scale);
      v.rotation = {rot[0], rot[1], rot[2]};
    }
    // Every bit up to the end of the last byte was either read or must be zero padding.
    const uint64_t used_bytes = (r_.position() + 7) / 8;
    if (total_bits() / 8 > used_bytes)
      return Error{Status::kTrailingData,
                   "fracture record: " + std::to_string(total_bits() / 8 - used_bytes) +
                       " bytes after the last field (the record length is wrong)"};
    const unsigned pad = static_cast<unsigned>(used_bytes * 8 - r_.position());
    if (r_.read(pad) != 0)
      return Error{Status::kTrailingData,
                   "fracture record: non-zero padding bits after the last field"};
    if (auto r = validate_recipe(out); !r) return malformed(r.error().message);
    return out;
  }

 private:
  bool ok() const { return !r_.overrun() && !bad_; }
  bool flag() { return r_.read(1) != 0; }
  // Exp-Golomb with at most 32 leading zeros; a longer one is malformed (sets bad_).
  uint64_t eg() {
    const std::optional<uint64_t> v = r_.read_exp_golomb(32);
    if (!v && !r_.overrun()) bad_ = true;
    return v.value_or(0);
  }
  uint64_t total_bits() const { return r_.position() + r_.remaining(); }
  Error truncated(const std::string& where) {
    return {Status::kTruncated,
            "fracture record: truncated in " + where + " (the record is incomplete)"};
  }
  Error malformed(const std::string& what) {
    if (r_.overrun()) return truncated(what);
    return {Status::kMalformedRecord, "fracture record: " + what};
  }
  Error err(const std::string& where) {
    if (r_.overrun()) return truncated(where);
    return malformed(where + ": a variable-length number is too long");
  }

  void point(Vec3f& p) {
    float v[3];
    for (size_t k = 0; k < 3; ++k) v[k] = coord_value(f_, k, static_cast<uint32_t>(r_.read(16)));
    p = {v[0], v[1], v[2]};
  }

  Result<void> noise_ref(size_t nn, int32_t& noise, float& strength, const std::string& path) {
    noise = -1;
    strength = 0;
    if (nn == 0) return {};
    if (!flag()) return ok() ? Result<void>() : Result<void>(err(path));
    const uint64_t index = r_.read(bits_for(nn));
    const uint64_t s = r_.read(12);
    if (!ok()) return err(path);
    if (index >= nn)
      return malformed(path + ".noise: index " + std::to_string(index) + " out of range");
    if (s > 2 * kStrengthMax)
      return malformed(path + ".strength: code " + std::to_string(s) + " out of range");
    noise = static_cast<int32_t>(index);
    strength = strength_value(f_, static_cast<int32_t>(s) - kStrengthMax);
    return {};
  }

  Result<void> node(NoiseNode& n, size_t i, const std::string& path) {
    const uint32_t op = static_cast<uint32_t>(r_.read(5));
    if (!ok()) return err(path);
    if (op >= static_cast<uint32_t>(kNoiseOpCount))
      return malformed(path + ": bad opcode " + std::to_string(op) + " (valid 0.." +
                       std::to_string(kNoiseOpCount - 1) + ")");
    n = NoiseNode{};
    n.op = static_cast<NoiseOp>(op);
    const int arity = noise_op_arity(n.op);
    for (int k = 0; k < arity; ++k) {
      const uint64_t back = eg();
      if (!ok()) return err(path);
      if (back >= i) return malformed(path + ": input refers to a node before the first one");
      (k == 0 ? n.a : n.b) = static_cast<uint32_t>(i - 1 - back);
    }
    const NoiseOpInfo& info = *noise_op_info(n.op);
    if (info.seeded) {
      const uint64_t seed = eg();
      if (!ok()) return err(path);
      if (seed > 0xffffffffu) return malformed(path + ": seed above 2^32-1");
      n.seed = static_cast<uint32_t>(seed);
    }
    if (info.octaves) n.octaves = flag() ? 4u : static_cast<uint32_t>(r_.read(4)) + 1;
    // Lacunarity and gain codes are range-checked once every bit of the node is read.
    std::array<std::pair<const NoiseField*, uint32_t>, 2> ranged{};
    size_t ranged_count = 0;
    for (size_t f = 0; f < info.field_count; ++f) {
      const NoiseField& field = info.fields[f];
      if (field.code == NoiseCode::kLacunarity || field.code == NoiseCode::kGain)
        ranged[ranged_count++] = {&field, flag() ? 64u : static_cast<uint32_t>(r_.read(8))};
      else if (auto r = read_field(field, n, path); !r)
        return r.error();
    }
    if (!ok()) return err(path);
    for (size_t k = 0; k < ranged_count; ++k) {
      const auto [field, code] = ranged[k];
      const bool lacunarity = field->code == NoiseCode::kLacunarity;
      if (code > (lacunarity ? 192u : 128u))
        return malformed(path + (lacunarity ? ": lacunarity code " : ": gain code ") +
                         std::to_string(code) + " out of range");
      n.p[field->first] = lacunarity ? lac_value(code) : gain_value(code);
    }
    return {};
  }

  // One parameter group other than lacunarity and gain, as NoiseField::code says.
  Result<void> read_field(const NoiseField& field, NoiseNode& n, const std::string& path) {
    float* p = &n.p[field.first];
    switch (field.code) {
      case NoiseCode::kScale: {
        const bool uniform = flag();
        for (size_t k = 0; k < field.count; ++k) {
          if (k == 0 || !uniform) {
            const uint32_t c = static_cast<uint32_t>(r_.read(mf_bits(false)));
            if (ok() && (c >> 7) == 0) return malformed(path + ": scale below 1/128");
            p[k] = mf_value(c, false);
          } else {
            p[k] = p[0];
          }
        }
        break;
      }
      case NoiseCode::kSigned:
        for (size_t k = 0; k < field.count; ++k) {
          if (field.record_default && flag()) {
            p[k] = field.defaults[k];
            continue;
          }
          const uint32_t c = static_cast<uint32_t>(r_.read(mf_bits(true)));
          if (ok() && c == kMfNegativeZero) return malformed(path + ": a parameter coded as -0");
          p[k] = mf_value(c, true);
        }
        break;
      case NoiseCode::kDegrees:
        for (size_t k = 0; k < field.count; ++k)
          p[k] = deg_value(flag() ? 512u : static_cast<uint32_t>(r_.read(kNoiseDegBits)),
                           kNoiseDegBits);
        break;
      default:
        break;
    }
    return {};
  }

  BitReader r_;
  const Frame& f_;
  bool bad_ = false;
};

// ---------------------------------------------------------------------------------------------
// The paper-style textual expression.

std::string num(float v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, res.ptr);
  if (s.rfind("0.", 0) == 0) s.erase(0, 1);
  if (s.rfind("-0.", 0) == 0) s.erase(1, 1);
  return s;
}

// Arguments with trailing defaults dropped.
std::string args(const std::vector<float>& values, const std::vector<float>& defaults) {
  size_t n = values.size();
  while (n > 0 && values[n - 1] == defaults[n - 1]) --n;
  std::string s;
  for (size_t i = 0; i < n; ++i) s.append(",").append(num(values[i]));  // append: GCC 12 -Wrestrict
  return s;
}

std::string vec3(const std::array<float, 4>& p) {
  if (p[0] == p[1] && p[1] == p[2]) return num(p[0]);
  return "vec3(" + num(p[0]) + "," + num(p[1]) + "," + num(p[2]) + ")";
}

std::string text(const std::vector<NoiseNode>& nodes, size_t i, const std::string& d) {
  const NoiseNode& n = nodes[i];
  const std::string seed = n.seed ? "," + std::to_string(n.seed) : "";
  auto a = [&](const std::string& dom) { return text(nodes, n.a, dom); };
  auto b = [&](const std::string& dom) { return text(nodes, n.b, dom); };
  switch (n.op) {
    case NoiseOp::kPerlin:
      return "perlin(" + d + seed + ")";
    case NoiseOp::kSimplex:
      return "simplex(" + d + seed + ")";
    case NoiseOp::kValue:
      return "value(" + d + seed + ")";
    case NoiseOp::kWorleyF1:
      return "worley(" + d + seed + ")";
    case NoiseOp::kWorleyF2F1:
      return "worley2(" + d + seed + ")";
    case NoiseOp::kLength:
      return "length(" + d + ")";
    case NoiseOp::kFbm:
    case NoiseOp::kRidged:
    case NoiseOp::kBillow: {
      const char* f = n.op == NoiseOp::kFbm      ? "fbm("
                      : n.op == NoiseOp::kRidged ? "ridged("
                                                 : "billow(";
      return f + a(d) + args({float(n.octaves), n.p[0], n.p[1]}, {4, 2, 0.5f}) + ")";
    }
    case NoiseOp::kScale:
      return a(d + "*" + vec3(n.p));
    case NoiseOp::kOffset:
      return a("(" + d + "+vec3(" + num(n.p[0]) + "," + num(n.p[1]) + "," + num(n.p[2]) + "))");
    case NoiseOp::kRotate:
      return a("rot(" + d + "," + num(n.p[0]) + args({n.p[1], n.p[2]}, {0, 0}) + ")");
    case NoiseOp::kWarp:
      return a("warp(" + d + "," + b(d) + "," + num(n.p[0]) + ")");
    case NoiseOp::kAdd:
      return "(" + a(d) + "+" + b(d) + ")";
    case NoiseOp::kMultiply:
      return "(" + a(d) + "*" + b(d) + ")";
    case NoiseOp::kMin:
      return "min(" + a(d) + "," + b(d) + ")";
    case NoiseOp::kMax:
      return "max(" + a(d) + "," + b(d) + ")";
    case NoiseOp::kAbs:
      return "abs(" + a(d) + ")";
    case NoiseOp::kClamp:
      return "clamp(" + a(d) + args({n.p[0], n.p[1]}, {-1, 1}) + ")";
    case NoiseOp::kRemap:
      return "remap(" + a(d) + args({n.p[0], n.p[1], n.p[2], n.p[3]}, {-1, 1, 0, 1}) + ")";
    case NoiseOp::kConstant:
      return num(n.p[0]);
  }
  return "";
}

// Nodes of the graph once expanded into a tree (what the text spells out), saturating.
double expanded_size(const NoiseGraph& g) {
  std::vector<double> s(g.nodes.size(), 1.0);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const NoiseNode& n = g.nodes[i];
    const int arity = noise_op_arity(n.op);
    const double mult = n.op == NoiseOp::kWarp ? 1.0 : 1.0;
    double v = 1.0;
    if (arity >= 1 && n.a < i) v += s[n.a];
    if (arity >= 2 && n.b < i) v += mult * s[n.b];
    s[i] = std::min(v, 1e300);
  }
  return s.empty() ? 0 : s.back();
}

}  // namespace

uint16_t fracture_frame_check(const BoundingBox& frame) {
  uint8_t bytes[24];
  for (size_t k = 0; k < 6; ++k) {
    const uint32_t u = meshbits::bit_cast<uint32_t>(k < 3 ? frame.min[k] : frame.max[k - 3]);
    for (size_t b = 0; b < 4; ++b) bytes[4 * k + b] = static_cast<uint8_t>(u >> (8 * b));
  }
  return static_cast<uint16_t>(crc32(bytes) & 0xFFFFu);
}

bool fracture_record_has_frame_check(std::span<const uint8_t> bytes) {
  return !bytes.empty() && (bytes[0] & 0x0F) == kFractureRecordVersion;
}

Result<Recipe> quantize(const Recipe& recipe, const BoundingBox& frame) {
  auto f = make_frame(frame);
  if (!f) return f.error();
  return quantize_impl(recipe, *f);
}

Result<std::vector<uint8_t>> encode(const Recipe& recipe, const BoundingBox& frame) {
  auto f = make_frame(frame);
  if (!f) return f.error();
  auto q = quantize_impl(recipe, *f);
  if (!q) return q.error();
  return encode_impl(*q, *f, nullptr);
}

Result<Recipe> decode(std::span<const uint8_t> bytes, const BoundingBox& frame) {
  auto f = make_frame(frame);
  if (!f) return f.error();
  Decoder d(bytes, *f);
  return d.run();
}

std::string paper_noise_expression(const NoiseGraph& graph) {
  if (graph.nodes.empty() || expanded_size(graph) > 1e5) return "";
  std::string s = text(graph.nodes, graph.nodes.size() - 1, "p");
  // Drop one pair of outer parentheses when they enclose the whole expression.
  if (s.size() >= 2 && s.front() == '(' && s.back() == ')') {
    int depth = 0;
    bool encloses = true;
    for (size_t i = 0; i + 1 < s.size(); ++i) {
      depth += s[i] == '(' ? 1 : s[i] == ')' ? -1 : 0;
      if (depth == 0) {
        encloses = false;
        break;
      }
    }
    if (encloses) s = s.substr(1, s.size() - 2);
  }
  return s;
}

Result<BitReport> bit_report(const Recipe& recipe, const BoundingBox& frame) {
  auto f = make_frame(frame);
  if (!f) return f.error();
  auto q = quantize_impl(recipe, *f);
  if (!q) return q.error();
  Marks m;
  const std::vector<uint8_t> bytes = encode_impl(*q, *f, &m);
  BitReport rep;
  rep.bytes = bytes.size();
  rep.bits = 8 * rep.bytes;
  std::vector<std::string> expr(recipe.noises.size());
  for (size_t i = 0; i < recipe.noises.size(); ++i) {
    expr[i] = paper_noise_expression(recipe.noises[i]);
    if (expr[i].empty())
      return Error{Status::kInvalidArgument,
                   "noises[" + std::to_string(i) + "]: too many shared nodes to spell out"};
  }
  constexpr uint64_t kPaperHeader = 20, kPaperPlane = 225, kPaperCylinder = 161, kPaperNoise = 10,
                     kPaperVolume = 329, kPaperPerChar = 6;
  uint64_t pos = m.header_end, used = 0;
  BitReportEntry header{"header", 0, kPaperHeader, ""};
  rep.entries.push_back(header);
  auto add = [&](std::string name, uint64_t end, uint64_t paper, std::string ex) {
    rep.entries.push_back({std::move(name), end - pos, paper, std::move(ex)});
    used += end - pos;
    pos = end;
  };
  auto noise_paper = [&](int32_t noise, uint64_t extra) -> uint64_t {
    if (noise < 0) return 0;
    return kPaperPerChar * expr[static_cast<size_t>(noise)].size() + extra;
  };
  for (size_t i = 0; i < m.noise_end.size(); ++i)
    add("noises[" + std::to_string(i) + "]", m.noise_end[i], 0, "");
  for (size_t i = 0; i < m.plane_end.size(); ++i) {
    const int32_t n = recipe.planes[i].noise;
    add("planes[" + std::to_string(i) + "]", m.plane_end[i],
        kPaperPlane + noise_paper(n, kPaperNoise), n >= 0 ? expr[static_cast<size_t>(n)] : "");
  }
  for (size_t i = 0; i < m.cylinder_end.size(); ++i) {
    const int32_t n = recipe.cylinders[i].noise;
    add("cylinders[" + std::to_string(i) + "]", m.cylinder_end[i],
        kPaperCylinder + noise_paper(n, kPaperNoise), n >= 0 ? expr[static_cast<size_t>(n)] : "");
  }
  for (size_t i = 0; i < m.volume_end.size(); ++i) {
    const int32_t n = recipe.volumes[i].noise;
    add("volumes[" + std::to_string(i) + "]", m.volume_end[i], noise_paper(n, kPaperVolume),
        expr[static_cast<size_t>(n)]);
  }
  rep.entries[0].bits = rep.bits - used;  // version, counts and the zero padding
  for (const BitReportEntry& e : rep.entries) rep.paper_bits += e.paper_bits;
  return rep;
}

}  // namespace meshbits
