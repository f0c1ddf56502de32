// meshbits: the bit reservoir — which low mantissa bits of which coordinates carry data, and in
// what order (docs/format.md, "Slots", "Groups", "Slot order").
//
// A *slot* is the low k mantissa bits of one float32 coordinate. k comes from the settings:
//   fixed      k bits for every usable coordinate (k = 1..23);
//   tolerance  k = clamp(t - e + 23, 0, 23) for a coordinate of unbiased exponent e, where
//              t = e_ref + offset (offset -22..0) and e_ref is the largest exponent of any usable
//              coordinate of the mesh, so every coordinate moves by less than 2^t and carries
//              at least 1 bit.
// Changing mantissa bits never changes the exponent, so k and e_ref are recomputed exactly from
// an encoded mesh. Zeros, denormals, Inf and NaN (exponent field 0 or 255) never carry data.
//
// *Groups*: vertices whose positions are equal after clearing their slot bits form one group and
// always receive identical bits (weld-safe). Groups are ordered by their masked (x, y, z) bit
// patterns compared as unsigned 32-bit integers, lexicographically, so the order does not depend
// on vertex or triangle order in the file. The slot order is: groups in that order, and within a
// group the x, y, z slots; a stream bit fills the slot's bits LSB first.
//
// Thread safety: const member functions may be called concurrently. Cost: construction O(n)
// plus one radix sort (O(n)); a layout of the first groups needed for B bits is O(n + g log g)
// for the g vertices it visits, a full layout O(n log n) in the worst case.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "meshbits/core/bit_cast.hpp"
#include "meshbits/core/slot_kernels.hpp"
#include "meshbits/core/status.hpp"

namespace meshbits {

inline constexpr int kMantissaBits = 23;
// Tolerance offsets are -22..0: at -22 the largest coordinates keep 1 bit, so every usable
// coordinate carries data under every candidate setting (smaller tolerances: use fixed bits).
inline constexpr int kMaxToleranceOffset = 22;
// Default tolerance: t = floor(log2(bounding-box diagonal)) + kDefaultToleranceShift, i.e. at most
// 2^-21 of the diagonal (about 3 bits on the largest coordinates of an origin-centred mesh). Set by
// the default-tolerance promise (issue 12, docs/render.md): a full payload changes no pixel by
// more than 1/255 in an antialiased 1024 x 1024 render; -20 is the largest shift that meets it on
// every generated mesh, -21 keeps one step of margin. Up to meshbits 0.2 it was -14 (10 bits, 2^-14,
// ~0.06 px at 1024): such files still read (the header stores the settings); that denser setting
// stays available explicitly (embed --tolerance / --bits, ReservoirSettings).
inline constexpr int kDefaultToleranceShift = -21;

struct ReservoirSettings {
  enum class Mode : uint8_t { kFixed = 0, kTolerance = 1 };
  Mode mode = Mode::kTolerance;
  // kFixed: bits per coordinate, 1..23. kTolerance: exponent offset, -22..0 (see above).
  int value = 0;

  static constexpr ReservoirSettings fixed(int bits) { return {Mode::kFixed, bits}; }
  static constexpr ReservoirSettings tolerance(int offset) { return {Mode::kTolerance, offset}; }

  constexpr bool valid() const {
    return mode == Mode::kFixed ? (value >= 1 && value <= kMantissaBits)
                                : (value <= 0 && value >= -kMaxToleranceOffset);
  }
  // Header byte: bit 7 = mode, bits 0..6 = bits (fixed) or -offset (tolerance).
  constexpr uint8_t to_byte() const {
    assert(valid());
    const int v = mode == Mode::kFixed ? value : -value;
    return static_cast<uint8_t>((mode == Mode::kTolerance ? 0x80 : 0x00) | v);
  }
  static constexpr std::optional<ReservoirSettings> from_byte(uint8_t b) {
    // Bytes outside the two ranges are invalid (reserved for future modes).
    const int v = b & 0x7F;
    const ReservoirSettings s = (b & 0x80) ? tolerance(-v) : fixed(v);
    if (!s.valid()) return std::nullopt;
    return s;
  }
  friend constexpr bool operator==(const ReservoirSettings&, const ReservoirSettings&) = default;

  // "fixed 10 bits" or "tolerance 2^-14 (offset -13)"; needs e_ref for the absolute exponent.
  std::string describe(int e_ref) const {
    if (mode == Mode::kFixed) return "fixed " + std::to_string(value) + " bits";
    return "tolerance 2^" + std::to_string(e_ref + value) + " (offset " + std::to_string(value) +
           ")";
  }
};

// Every candidate setting, in the order a decoder tries them (docs/format.md, "Locating").
inline std::vector<ReservoirSettings> candidate_settings() {
  std::vector<ReservoirSettings> out;
  for (int d = 0; d >= -kMaxToleranceOffset; --d) out.push_back(ReservoirSettings::tolerance(d));
  for (int k = 1; k <= kMantissaBits; ++k) out.push_back(ReservoirSettings::fixed(k));
  return out;
}

constexpr uint32_t float_bits(float f) { return meshbits::bit_cast<uint32_t>(f); }
constexpr float bits_float(uint32_t u) { return meshbits::bit_cast<float>(u); }
constexpr unsigned exponent_field(uint32_t bits) { return (bits >> 23) & 0xFFu; }
// A coordinate carries data iff it is a normal number (not zero, denormal, Inf or NaN).
constexpr bool carries_data(uint32_t bits) {
  const unsigned e = exponent_field(bits);
  return e != 0 && e != 0xFF;
}

// Slot width for every exponent field value (index 0..255) under `s` for a mesh with `e_ref`.
using WidthTable = std::array<uint8_t, 256>;
inline WidthTable width_table(ReservoirSettings s, int e_ref) {
  assert(s.valid());
  WidthTable t{};
  for (int ef = 1; ef < 255; ++ef) {
    int k = s.value;
    if (s.mode == ReservoirSettings::Mode::kTolerance) {
      const int e = ef - 127;
      k = std::clamp(e_ref + s.value - e + kMantissaBits, 0, kMantissaBits);
    }
    t[static_cast<size_t>(ef)] = static_cast<uint8_t>(k);
  }
  return t;
}

// What the coordinates of a mesh are made of.
struct PositionStats {
  size_t vertices = 0;
  size_t usable = 0;     // normal numbers: carry data
  size_t zeros = 0;      // +0 and -0
  size_t denormals = 0;  // too small to carry data safely
  size_t nonfinite = 0;  // Inf and NaN
  int e_ref = INT_MIN;   // largest unbiased exponent of a usable coordinate (INT_MIN: none)
  std::array<float, 3> min{}, max{};  // bounding box of the finite coordinates
  double diagonal = 0;                // of that box
  // exponent fields present among usable coordinates, per axis (for displacement bounds)
  std::array<std::array<bool, 256>, 3> exponents{};
};

// The groups of a mesh under one setting, in slot order. `complete` is false when the layout was
// cut short after the first groups that hold `min_bits` (see Reservoir::layout).
struct Layout {
  ReservoirSettings settings;
  std::vector<uint32_t> group_start{0};  // group g's members are members[group_start[g] .. [g+1])
  std::vector<uint32_t> members;         // vertex numbers, ascending within a group
  std::vector<uint8_t> widths;           // 3 per group: slot widths of x, y, z
  uint64_t capacity_bits = 0;            // bits in the groups of this layout
  bool complete = false;

  size_t group_count() const { return group_start.size() - 1; }
  // Group number of every vertex (complete layouts only).
  std::vector<uint32_t> group_of_vertex(size_t vertex_count) const {
    assert(complete);
    std::vector<uint32_t> g(vertex_count, 0);
    for (uint32_t i = 0; i + 1 < group_start.size(); ++i) {
      for (uint32_t j = group_start[i]; j < group_start[i + 1]; ++j) g[members[j]] = i;
    }
    return g;
  }
};

// Counts and bounds of the coordinates of `xyz` (3 floats per vertex). O(n), no allocation.
inline PositionStats analyse_positions(std::span<const float> xyz) {
  PositionStats st;
  st.vertices = xyz.size() / 3;
  std::array<float, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  int emax = INT_MIN;
  for (size_t c = 0; c < xyz.size(); ++c) {
    const uint32_t u = float_bits(xyz[c]);
    const unsigned ef = exponent_field(u);
    const size_t a = c % 3;
    if (ef == 0xFF) {
      ++st.nonfinite;
      continue;
    }
    const float f = xyz[c];
    lo[a] = std::min(lo[a], f);
    hi[a] = std::max(hi[a], f);
    if (ef == 0) {
      if ((u & 0x7FFFFFFFu) == 0)
        ++st.zeros;
      else
        ++st.denormals;
      continue;
    }
    ++st.usable;
    st.exponents[a][ef] = true;
    emax = std::max(emax, static_cast<int>(ef) - 127);
  }
  st.e_ref = emax;
  double d2 = 0;
  for (size_t a = 0; a < 3; ++a) {
    if (lo[a] <= hi[a]) {
      st.min[a] = lo[a];
      st.max[a] = hi[a];
      const double e = double{hi[a]} - double{lo[a]};
      d2 += e * e;
    }
  }
  st.diagonal = std::sqrt(d2);
  return st;
}

// Default: tolerance of 2^(floor(log2(diagonal)) - 21), at most 4.8e-7 of the diagonal. A mesh
// far from the origin (largest coordinate > 2^22 x that tolerance) gets offset -22: one unit in
// the last place of its largest coordinates. Degenerate meshes (no usable coordinate or no
// extent) get offset 0.
inline ReservoirSettings default_settings(const PositionStats& st) {
  if (st.e_ref == INT_MIN || !(st.diagonal > 0)) return ReservoirSettings::tolerance(0);
  const int t = std::ilogb(st.diagonal) + kDefaultToleranceShift;
  return ReservoirSettings::tolerance(std::clamp(t - st.e_ref, -kMaxToleranceOffset, 0));
}

// Tolerance setting whose bound 2^t is the largest power of two <= eps (absolute units).
inline Result<ReservoirSettings> tolerance_settings(const PositionStats& st, double eps) {
  if (!(eps > 0) || !std::isfinite(eps)) {
    return Result<ReservoirSettings>(Status::kInvalidArgument,
                                     "tolerance must be a positive number");
  }
  if (st.e_ref == INT_MIN) {
    return Result<ReservoirSettings>(Status::kInvalidMesh,
                                     "the mesh has no coordinate that can carry data");
  }
  const int d = std::ilogb(eps) - st.e_ref;
  if (d < -kMaxToleranceOffset) {
    return Result<ReservoirSettings>(
        Status::kInvalidArgument, "tolerance " + std::to_string(eps) +
                                      " is below one unit in the last place of the mesh's largest "
                                      "coordinates (smallest tolerance: 2^" +
                                      std::to_string(st.e_ref - kMaxToleranceOffset) +
                                      "); use fixed bits per coordinate instead");
  }
  return ReservoirSettings::tolerance(std::min(d, 0));
}

// Largest change per axis that writing any bits under a setting can cause.
struct DisplacementBound {
  std::array<double, 3> axis{};  // absolute, in the mesh's units
  double max() const { return std::max({axis[0], axis[1], axis[2]}); }
};

class Reservoir {
 public:
  // Analyses `xyz` (3 floats per vertex) and keeps a copy of its bits. O(n). The reservoir does not
  // see later changes of `xyz`: build a new one after writing.
  explicit Reservoir(std::span<const float> xyz) {
    assert(xyz.size() % 3 == 0);
    assert(xyz.size() / 3 <= UINT32_MAX);
    bits_.resize(xyz.size());
    if (!xyz.empty()) std::memcpy(bits_.data(), xyz.data(), xyz.size() * sizeof(float));
    stats_ = analyse_positions(xyz);
    sort_by_x();
  }

  const PositionStats& stats() const { return stats_; }
  size_t vertex_count() const { return stats_.vertices; }
  std::span<const uint32_t> bits() const { return bits_; }

  ReservoirSettings default_settings() const { return meshbits::default_settings(stats_); }
  Result<ReservoirSettings> settings_for_tolerance(double eps) const {
    return tolerance_settings(stats_, eps);
  }

  // Absolute tolerance exponent t of a tolerance setting (bound 2^t).
  int tolerance_exponent(ReservoirSettings s) const { return stats_.e_ref + s.value; }

  DisplacementBound max_displacement(ReservoirSettings s) const {
    DisplacementBound b;
    if (stats_.e_ref == INT_MIN) return b;
    const WidthTable t = width_table(s, stats_.e_ref);
    for (size_t a = 0; a < 3; ++a) {
      for (int ef = 1; ef < 255; ++ef) {
        if (!stats_.exponents[a][static_cast<size_t>(ef)]) continue;
        const int k = t[static_cast<size_t>(ef)];
        const double d = std::ldexp(std::ldexp(1.0, k) - 1.0, ef - 127 - kMantissaBits);
        b.axis[a] = std::max(b.axis[a], d);
      }
    }
    return b;
  }

  // The groups under `s` in slot order. With `min_bits`, stops after the first groups whose
  // capacity reaches min_bits (a prefix: enough to read a header or write a small payload without
  // grouping the whole mesh); otherwise (default) returns every group, complete = true.
  Layout layout(ReservoirSettings s, uint64_t min_bits = UINT64_MAX) const {
    Layout out;
    out.settings = s;
    const size_t n = stats_.vertices;
    out.members.reserve(min_bits == UINT64_MAX ? n : 0);
    out.group_start.reserve(min_bits == UINT64_MAX ? n + 1 : 1);
    const WidthTable table = stats_.e_ref == INT_MIN ? WidthTable{} : width_table(s, stats_.e_ref);
    auto masked = [&](uint32_t u) { return u & ~low_mask(table[exponent_field(u)]); };
    struct Entry {
      uint64_t yz;
      uint32_t vertex;
    };
    std::vector<Entry> block;
    size_t i = 0;
    while (i < n && out.capacity_bits < min_bits) {
      const uint32_t x0 = x_of(by_x_[i]);
      const uint32_t mx = masked(x0);
      // Equal masked x <=> raw x in [mx, mx | mask] (the mask never reaches the exponent).
      const uint32_t hi = mx | low_mask(table[exponent_field(x0)]);
      const uint64_t hi_key = (uint64_t{hi} << 32) | 0xFFFFFFFFu;
      const size_t j = static_cast<size_t>(
          std::upper_bound(by_x_.begin() + static_cast<ptrdiff_t>(i), by_x_.end(), hi_key) -
          by_x_.begin());
      block.clear();
      for (size_t q = i; q < j; ++q) {
        const uint32_t v = vertex_of(by_x_[q]);
        const uint64_t my = masked(bits_[3 * size_t{v} + 1]), mz = masked(bits_[3 * size_t{v} + 2]);
        block.push_back({(my << 32) | mz, v});
      }
      if (block.size() > 1) {
        std::sort(block.begin(), block.end(), [](const Entry& a, const Entry& b) {
          return a.yz != b.yz ? a.yz < b.yz : a.vertex < b.vertex;
        });
      }
      for (size_t q = 0; q < block.size(); ++q) {
        out.members.push_back(block[q].vertex);
        if (q + 1 == block.size() || block[q + 1].yz != block[q].yz) {
          const size_t v = block[q].vertex;
          const uint8_t wx = table[exponent_field(bits_[3 * v])];
          const uint8_t wy = table[exponent_field(bits_[3 * v + 1])];
          const uint8_t wz = table[exponent_field(bits_[3 * v + 2])];
          out.widths.insert(out.widths.end(), {wx, wy, wz});
          out.capacity_bits += uint64_t{wx} + wy + wz;
          out.group_start.push_back(static_cast<uint32_t>(out.members.size()));
        }
      }
      i = j;
    }
    out.complete = i == n;
    return out;
  }

  uint64_t capacity_bits(ReservoirSettings s) const { return layout(s).capacity_bits; }

  // Bounding box of the finite coordinates with their slot bits under `s` cleared: identical
  // before and after any embed with `s` (a frame records can quantize against). O(n).
  std::array<std::array<float, 3>, 2> masked_bounds(ReservoirSettings s) const {
    std::array<float, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    const WidthTable t = stats_.e_ref == INT_MIN ? WidthTable{} : width_table(s, stats_.e_ref);
    for (size_t c = 0; c < bits_.size(); ++c) {
      const uint32_t u = bits_[c];
      if (exponent_field(u) == 0xFF) continue;
      const float f = bits_float(u & ~low_mask(t[exponent_field(u)]));
      lo[c % 3] = std::min(lo[c % 3], f);
      hi[c % 3] = std::max(hi[c % 3], f);
    }
    for (size_t a = 0; a < 3; ++a) {
      if (!(lo[a] <= hi[a])) lo[a] = hi[a] = 0;
    }
    return {lo, hi};
  }

 private:
  // Vertices by raw x bits (then vertex number): a stable LSD radix sort of (x << 32 | vertex),
  // 2 passes of 16 bits. Masking is monotone, so under any setting the vertices of equal masked x
  // stay contiguous, and a block of equal masked x is a range of raw values found by bisection.
  void sort_by_x() {
    const size_t n = stats_.vertices;
    std::vector<uint64_t> a(n), b(n);
    for (size_t v = 0; v < n; ++v) a[v] = (uint64_t{bits_[3 * v]} << 32) | v;
    if (n < 16384) {  // the radix sort's tables cost more than sorting
      std::sort(a.begin(), a.end());
      by_x_ = std::move(a);
      return;
    }
    for (unsigned shift = 32; shift < 64; shift += 16) {
      std::vector<size_t> count(65537, 0);
      for (uint64_t e : a) ++count[((e >> shift) & 0xFFFFu) + 1];
      for (size_t d = 1; d < count.size(); ++d) count[d] += count[d - 1];
      for (uint64_t e : a) b[count[(e >> shift) & 0xFFFFu]++] = e;
      a.swap(b);
    }
    by_x_ = std::move(a);
  }
  static uint32_t vertex_of(uint64_t e) { return static_cast<uint32_t>(e); }
  static uint32_t x_of(uint64_t e) { return static_cast<uint32_t>(e >> 32); }

  std::vector<uint32_t> bits_;
  PositionStats stats_;
  std::vector<uint64_t> by_x_;  // (raw x bits << 32 | vertex), ascending
};

// Writes the first `bit_count` bits of `src` into the slots of `layout` (which must come from a
// Reservoir of these same positions and hold >= bit_count bits): every member of a group gets the
// same bits; bits beyond bit_count are left exactly as they were. O(groups used + members).
inline void write_slots(std::span<float> xyz, const Layout& layout, std::span<const uint8_t> src,
                        uint64_t bit_count) {
  assert(bit_count <= layout.capacity_bits && bit_count <= uint64_t{src.size()} * 8u);
  std::vector<uint32_t> words;
  std::vector<uint8_t> widths;
  uint64_t left = bit_count;
  size_t groups = 0;
  for (; groups < layout.group_count() && left > 0; ++groups) {
    const uint32_t rep = layout.members[layout.group_start[groups]];
    for (size_t a = 0; a < 3; ++a) {
      const uint8_t k =
          static_cast<uint8_t>(std::min<uint64_t>(layout.widths[3 * groups + a], left));
      left -= k;
      words.push_back(float_bits(xyz[3 * size_t{rep} + a]));
      widths.push_back(k);
    }
  }
  pack_slots(words, widths, src);
  for (size_t g = 0; g < groups; ++g) {
    for (uint32_t j = layout.group_start[g]; j < layout.group_start[g + 1]; ++j) {
      const size_t v = layout.members[j];
      for (size_t a = 0; a < 3; ++a) {
        const uint32_t m = low_mask(widths[3 * g + a]);
        if (m == 0) continue;
        const uint32_t old = float_bits(xyz[3 * v + a]);
        xyz[3 * v + a] = bits_float((old & ~m) | (words[3 * g + a] & m));
      }
    }
  }
}

namespace detail {
template <class WordOf>
std::vector<uint8_t> read_slots_impl(WordOf word_of, const Layout& layout, uint64_t bit_count) {
  assert(bit_count <= layout.capacity_bits);
  std::vector<uint32_t> words;
  std::vector<uint8_t> widths;
  uint64_t left = bit_count;
  for (size_t g = 0; g < layout.group_count() && left > 0; ++g) {
    const uint32_t rep = layout.members[layout.group_start[g]];
    for (size_t a = 0; a < 3; ++a) {
      const uint8_t k = static_cast<uint8_t>(std::min<uint64_t>(layout.widths[3 * g + a], left));
      left -= k;
      words.push_back(word_of(3 * size_t{rep} + a));
      widths.push_back(k);
    }
  }
  std::vector<uint8_t> out(static_cast<size_t>((bit_count + 7) / 8));
  unpack_slots(words, widths, out);
  return out;
}
}  // namespace detail

// Reads the first `bit_count` bits (<= layout capacity) from the slots of `layout`, taking each
// group's bits from its first member. `bits` are the positions' float bit patterns (3 per vertex,
// e.g. Reservoir::bits()). Returns ceil(bit_count / 8) bytes, unused bits zero.
inline std::vector<uint8_t> read_slots(std::span<const uint32_t> bits, const Layout& layout,
                                       uint64_t bit_count) {
  return detail::read_slots_impl([&](size_t i) { return bits[i]; }, layout, bit_count);
}
// Same, from float positions.
inline std::vector<uint8_t> read_slots(std::span<const float> xyz, const Layout& layout,
                                       uint64_t bit_count) {
  return detail::read_slots_impl([&](size_t i) { return float_bits(xyz[i]); }, layout, bit_count);
}

}  // namespace meshbits
