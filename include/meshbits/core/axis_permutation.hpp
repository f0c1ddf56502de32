// meshbits: signed axis permutations — the exact relabellings of a mesh's axes that tools apply
// (Blender's Y-up/Z-up conversion writes (x, z, -y), bit-exact) — and the shared work that lets
// locate() try all 48 of them cheaply (docs/format.md section 6, "Axis relabelling").
//
// A permutation changes no bit of a coordinate but its sign bit: it is a pure float relabelling
// (no rounding; NaN payloads, -0 and denormals are kept). Header-only, standard library only.
// No shared state.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <climits>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "meshbits/core/bitstream.hpp"
#include "meshbits/core/container.hpp"
#include "meshbits/core/reservoir.hpp"

namespace meshbits {

// What a file holds relative to the mesh as it was encoded: the file's coordinate i of every
// vertex is the encoded coordinate source[i], negated when bit i of `negated` is set.
// The default value is the identity.
struct AxisPermutation {
  static constexpr unsigned kCount = 48;

  std::array<uint8_t, 3> source{0, 1, 2};
  uint8_t negated = 0;  // bit i: file axis i is negated

  // The 48 permutations in the order locate() tries them (docs/format.md section 6): axis orders
  // (x,y,z), (x,z,y), (y,x,z), (y,z,x), (z,x,y), (z,y,x), each with negated = 0..7. Index 0 is
  // the identity. O(1).
  static constexpr AxisPermutation from_index(unsigned index) {
    assert(index < kCount);
    constexpr uint8_t kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                       {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    AxisPermutation p;
    for (size_t i = 0; i < 3; ++i) p.source[i] = kOrders[index / 8][i];
    p.negated = static_cast<uint8_t>(index % 8);
    return p;
  }
  // Inverse of from_index(). O(1).
  constexpr unsigned index() const {
    const unsigned order = source[0] * 2u + (source[1] > source[2] ? 1u : 0u);
    return order * 8u + negated;
  }
  constexpr bool is_identity() const { return index() == 0; }
  // A reflection (determinant -1): triangles mapped by it must reverse their winding to keep
  // facing outwards. O(1).
  constexpr bool is_reflection() const {
    const unsigned order = index() / 8;  // orders 1, 2 and 5 swap two axes
    const bool odd_order = order == 1 || order == 2 || order == 5;
    return odd_order != (std::popcount(unsigned{negated}) % 2 == 1);
  }
  // The permutation that undoes this one: inverse().map(map(p)) == p. O(1).
  constexpr AxisPermutation inverse() const {
    AxisPermutation q;
    q.negated = 0;
    for (uint8_t i = 0; i < 3; ++i) {
      q.source[source[i]] = i;
      if (negated & (1u << i)) q.negated = static_cast<uint8_t>(q.negated | (1u << source[i]));
    }
    return q;
  }
  // "(x, z, -y)": the file's axes in terms of the encoded ones. O(1).
  std::string describe() const {
    std::string s = "(";
    for (size_t i = 0; i < 3; ++i) {
      if (i) s += ", ";
      if (negated & (1u << i)) s += '-';
      s += static_cast<char>('x' + source[i]);
    }
    s += ")";
    return s;
  }

  // out[3v + i] = +-in[3v + source[i]] (sign bit flipped where negated): encoded -> file. `in`
  // and `out` have the same size (a multiple of 3) and do not overlap. O(n).
  void map(std::span<const float> in, std::span<float> out) const {
    assert(in.size() == out.size() && in.size() % 3 == 0);
    std::array<uint32_t, 3> flip{};
    for (size_t i = 0; i < 3; ++i) flip[i] = (negated & (1u << i)) ? 0x80000000u : 0u;
    for (size_t v = 0; v < in.size(); v += 3) {
      for (size_t i = 0; i < 3; ++i)
        out[v + i] = bits_float(float_bits(in[v + source[i]]) ^ flip[i]);
    }
  }
  // The positions of the mesh as it was encoded, from the file's: inverse().map(). O(n), one
  // allocation.
  std::vector<float> unmap(std::span<const float> file) const {
    std::vector<float> out(file.size());
    inverse().map(file, out);
    return out;
  }

  friend constexpr bool operator==(const AxisPermutation&, const AxisPermutation&) = default;
};

namespace axis_detail {

// The first 16 stream bits (the magic's place) that every candidate setting would read from the
// file's positions relabelled by every permutation's inverse: bits[t][c] for permutation
// from_index(t) and candidate_settings()[c], or -1 when that layout holds fewer than 16 bits.
// Exactly what read_slots(Reservoir(T.unmap(xyz)).layout(s, 16), 16) gives, without relabelling or
// grouping the whole mesh 48 times: the vertices are sorted once per source axis (a sign flip
// rotates that order), and the 8 permutations sharing a first axis and sign share each block of
// equal masked first coordinate; a large block is scanned for its smallest groups instead of
// being sorted. Identity (t = 0) included. Cost: 3 sorts, O(n) per candidate and first axis in
// the worst case (blocks that cover the mesh).
using FirstBits = std::array<std::array<int32_t, 46>, AxisPermutation::kCount>;

// Sorts a[0..n) (keys: 32-bit value << 32 | vertex, vertices ascending) into ascending order,
// using tmp[0..n) as scratch: a stable LSD radix sort of the value, 2 passes of 16 bits (the
// vertex halves are already in order), std::sort below 16384 keys.
inline void sort_keys(uint64_t* a, uint64_t* tmp, size_t n) {
  if (n < 16384) {
    std::sort(a, a + n);
    return;
  }
  std::vector<size_t> lo(65537, 0), hi(65537, 0);
  for (size_t i = 0; i < n; ++i) {
    ++lo[((a[i] >> 32) & 0xFFFFu) + 1];
    ++hi[(a[i] >> 48) + 1];
  }
  for (size_t d = 1; d < 65537; ++d) {
    lo[d] += lo[d - 1];
    hi[d] += hi[d - 1];
  }
  for (size_t i = 0; i < n; ++i) tmp[lo[(a[i] >> 32) & 0xFFFFu]++] = a[i];
  for (size_t i = 0; i < n; ++i) a[hi[tmp[i] >> 48]++] = tmp[i];
}

inline FirstBits first_stream_bits(std::span<const float> xyz) {
  FirstBits out;
  for (auto& row : out) row.fill(-1);
  const size_t n = xyz.size() / 3;
  int e_ref = INT_MIN;  // as analyse_positions() finds it; it does not depend on the axes
  for (const float f : xyz) {
    const uint32_t u = float_bits(f);
    if (carries_data(u)) e_ref = std::max(e_ref, static_cast<int>(exponent_field(u)) - 127);
  }
  if (e_ref == INT_MIN || n == 0) return out;
  std::vector<uint32_t> bits(xyz.size());  // (a copy: reading floats as uint32_t is not allowed)
  std::memcpy(bits.data(), xyz.data(), xyz.size() * sizeof(float));
  const std::vector<ReservoirSettings> cands = candidate_settings();
  assert(cands.size() == 46);

  // The 8 relabellings Q (candidate axis b = +-file[q_src[b]]) sharing a first axis and sign.
  struct Variant {
    uint8_t a1, a2;   // file axes read as the candidate's y and z
    uint32_t s1, s2;  // their sign flips
    unsigned t;       // index of T = Q^-1
    std::vector<uint32_t> words;
    std::vector<uint8_t> widths;
    uint64_t cap = 0;
  };
  struct Entry {
    uint32_t m1, m2;  // masked bits of the two other file axes
    uint32_t vertex;
  };
  std::vector<Entry> block;
  struct Keyed {
    uint64_t key;
    uint32_t vertex;
  };
  std::vector<Keyed> keyed;
  // The order of one (first axis, sign): the keys ((sign-flipped) coordinate bits << 32 | vertex)
  // ascending. Only a prefix is usually needed: the keys whose top 16 bits are in the first
  // histogram buckets that hold kPrefix keys (all keys <= `limit`); the whole order only when some
  // candidate's first groups reach past it.
  constexpr size_t kPrefix = 4096;
  std::vector<uint64_t> order, tmp;
  std::vector<uint32_t> hist(65536);
  for (uint8_t c = 0; c < 3; ++c) {
    std::fill(hist.begin(), hist.end(), 0u);
    for (size_t v = 0; v < n; ++v) ++hist[bits[3 * v + c] >> 16];
    const uint8_t o1 = c == 0 ? 1 : 0, o2 = c == 2 ? 1 : 2;
    for (uint32_t s0 : {0u, 0x80000000u}) {
      const unsigned flip = s0 ? 0x8000u : 0u;  // flipping the sign permutes the buckets
      unsigned last = 0;
      for (size_t cum = 0; last < 65536; ++last) {
        cum += hist[last ^ flip];
        if (cum >= kPrefix) break;
      }
      last = std::min(last, 65535u);
      const uint64_t limit = last == 65535u ? UINT64_MAX : (uint64_t{last + 1} << 48) - 1;
      auto build_order = [&](bool whole) {
        order.clear();
        for (size_t v = 0; v < n; ++v) {
          const uint32_t u = bits[3 * v + c] ^ s0;
          if (whole || (u >> 16) <= last) order.push_back((uint64_t{u} << 32) | v);
        }
        tmp.resize(order.size());
        sort_keys(order.data(), tmp.data(), order.size());
      };
      build_order(false);
      std::array<Variant, 8> vars;
      for (unsigned k = 0; k < 8; ++k) {
        Variant& va = vars[k];
        va.a1 = (k & 4) ? o2 : o1;
        va.a2 = (k & 4) ? o1 : o2;
        va.s1 = (k & 1) ? 0x80000000u : 0u;
        va.s2 = (k & 2) ? 0x80000000u : 0u;
        AxisPermutation q;
        q.source = {c, va.a1, va.a2};
        q.negated = static_cast<uint8_t>((s0 ? 1u : 0u) | (va.s1 ? 2u : 0u) | (va.s2 ? 4u : 0u));
        va.t = q.inverse().index();
      }
      // Fills out[t][*] for the 8 variants; false when the prefix of the order was too short.
      auto run = [&]() -> bool {
        const size_t m = order.size();
        const bool partial = m < n;
        for (size_t ci = 0; ci < cands.size(); ++ci) {
          const WidthTable table = width_table(cands[ci], e_ref);
          auto masked = [&](uint32_t u) { return u & ~low_mask(table[exponent_field(u)]); };
          for (Variant& va : vars) {
            va.words.clear();
            va.widths.clear();
            va.cap = 0;
          }
          // Adds the group whose first member (smallest vertex of its key) is r.
          auto add_group = [&](Variant& va, uint32_t r) {
            for (uint8_t a : {c, va.a1, va.a2}) {
              const uint32_t u = bits[3 * size_t{r} + a];
              va.words.push_back(u);
              va.widths.push_back(table[exponent_field(u)]);
              va.cap += table[exponent_field(u)];
            }
          };
          size_t i = 0;
          unsigned pending = 8;
          while (i < m && pending > 0) {
            const uint32_t x0 = static_cast<uint32_t>(order[i] >> 32);
            const uint32_t hi = masked(x0) | low_mask(table[exponent_field(x0)]);
            const uint64_t hi_key = (uint64_t{hi} << 32) | 0xFFFFFFFFu;
            if (partial && hi_key > limit) return false;  // the block may go on past the prefix
            const size_t j = static_cast<size_t>(
                std::upper_bound(order.begin() + static_cast<ptrdiff_t>(i), order.end(), hi_key) -
                order.begin());
            block.clear();
            for (size_t q = i; q < j; ++q) {
              const uint32_t v = static_cast<uint32_t>(order[q]);
              block.push_back(
                  {masked(bits[3 * size_t{v} + o1]), masked(bits[3 * size_t{v} + o2]), v});
            }
            for (Variant& va : vars) {
              if (va.cap >= 16) continue;
              const bool swap = va.a1 != o1;
              auto key_of = [&](const Entry& e) {
                const uint32_t y = (swap ? e.m2 : e.m1) ^ va.s1, z = (swap ? e.m1 : e.m2) ^ va.s2;
                return (uint64_t{y} << 32) | z;
              };
              // Large block: the first groups by repeated minimum scans (a header rarely needs
              // more than one or two); else, or when that is not enough, sort the block.
              bool done = false;
              if (block.size() > 64) {
                const size_t words0 = va.words.size();
                const uint64_t cap0 = va.cap;
                uint64_t prev = 0;
                bool first = true;
                for (int g = 0; g < 4 && va.cap < 16; ++g) {
                  uint64_t best = UINT64_MAX;
                  uint32_t rep = UINT32_MAX;
                  bool any = false;
                  for (const Entry& e : block) {
                    const uint64_t k = key_of(e);
                    if (!first && k <= prev) continue;
                    if (!any || k < best || (k == best && e.vertex < rep)) {
                      best = k;
                      rep = e.vertex;
                      any = true;
                    }
                  }
                  if (!any) break;  // block exhausted
                  add_group(va, rep);
                  prev = best;
                  first = false;
                }
                if (va.cap >= 16 || va.words.size() - words0 < 12) {
                  done = true;  // enough bits, or the block ran out of groups
                } else {
                  va.words.resize(words0);
                  va.widths.resize(words0);
                  va.cap = cap0;
                }
              }
              if (!done) {
                keyed.clear();
                for (const Entry& e : block) keyed.push_back({key_of(e), e.vertex});
                std::sort(keyed.begin(), keyed.end(), [](const Keyed& a, const Keyed& b) {
                  return a.key != b.key ? a.key < b.key : a.vertex < b.vertex;
                });
                for (size_t q = 0; q < keyed.size() && va.cap < 16; ++q) {
                  if (q == 0 || keyed[q].key != keyed[q - 1].key) add_group(va, keyed[q].vertex);
                }
              }
              if (va.cap >= 16) --pending;
            }
            i = j;
          }
          if (partial && pending > 0) return false;  // more groups may follow past the prefix
          for (Variant& va : vars) {
            if (va.cap < 16) continue;
            // The first 16 bits, each group's widths cut to what is left (as read_slots does).
            uint64_t left = 16;
            for (uint8_t& w : va.widths) {
              const uint8_t k = static_cast<uint8_t>(std::min<uint64_t>(w, left));
              left -= k;
              w = k;
            }
            std::vector<uint8_t> two(8);  // room for the kernels' word stores
            unpack_slots(va.words, va.widths, two);
            BitReader in(two, 16);
            out[va.t][ci] = static_cast<int32_t>(in.read(16));
          }
        }
        return true;
      };
      if (!run()) {
        build_order(true);
        run();
      }
    }
  }
  return out;
}

// Indices (ascending, identity excluded) of the permutations under which some candidate's first
// 16 stream bits are the magic: the only ones whose full search can find a header. Cost: as
// first_stream_bits().
inline std::vector<unsigned> magic_permutations(std::span<const float> xyz) {
  const FirstBits fb = first_stream_bits(xyz);
  std::vector<unsigned> out;
  for (unsigned t = 1; t < AxisPermutation::kCount; ++t) {
    for (int32_t b : fb[t]) {
      if (b == kMagic) {
        out.push_back(t);
        break;
      }
    }
  }
  return out;
}

}  // namespace axis_detail
}  // namespace meshbits
