// meshbits: the redundant layout of a container (docs/format.md section 12) — the container's
// bytes Reed-Solomon encoded into symbols, and every group of the mesh carrying 8-bit cells whose
// symbol follows from a hash of the group's masked key (never from its rank in the slot order).
// Deleting vertices then erases the symbols of the vanished groups instead of shifting every later
// bit, and a flipped bit costs one cell, outvoted or corrected.
//
// The first groups in slot order (at least 1024 bits and 16 groups: the *preamble area*) carry
// copies of a 12-byte preamble (magic, settings, e_ref, code shape, CRC-16), each group a window
// that starts at an offset given by its key hash; a decoder votes bit by bit. Everything else
// carries cells: cell j of a group of key hash h holds symbol mix(h + (j + 1) G) mod N.
//
// read_redundant() is what read_payload() (payload.hpp) tries after every candidate of the plain
// layout failed; it rejects a candidate from its preamble area alone (a prefix layout), so a mesh
// without payload costs 46 small prefix layouts more. Never returns data whose container CRCs did
// not verify. Thread safety: pure functions of their inputs.
#pragma once

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "meshbits/core/bitstream.hpp"
#include "meshbits/core/checksum.hpp"
#include "meshbits/core/container.hpp"
#include "meshbits/core/reed_solomon.hpp"
#include "meshbits/core/reservoir.hpp"
#include "meshbits/core/status.hpp"

namespace meshbits {

// Parity fraction `--redundancy` uses when given without a value: codes of rate 1/2.
inline constexpr double kDefaultRedundancy = 0.5;
inline constexpr double kMinRedundancy = 0.05;
inline constexpr double kMaxRedundancy = 0.9;
inline constexpr uint16_t kRedundantMagic = 0x526D;  // preamble bytes 0x6D 0x52: "mR"
inline constexpr unsigned kRedundantVersion = 1;
inline constexpr unsigned kPreambleBytes = 12;
inline constexpr unsigned kPreambleBits = 8 * kPreambleBytes;
inline constexpr uint64_t kPreambleAreaBits = 1024;
inline constexpr size_t kPreambleAreaGroups = 16;
inline constexpr unsigned kCellBits = 8;

// What a redundant payload is made of (LocatedPayload::redundancy, WriteReport::redundancy).
struct RedundancyInfo {
  unsigned codewords = 0;          // I
  unsigned length = 0;             // n, symbols per codeword
  unsigned parity = 0;             // p, parity symbols per codeword
  uint64_t symbols = 0;            // N = I n
  uint64_t cells = 0;              // cells of the data groups (M)
  uint64_t area_bits = 0;          // bits of the preamble area
  uint64_t layout_bits = 0;        // bits the layout occupies: area + 8 M (the capacity it costs)
  uint64_t container_bits = 0;     // the container's own size (what the plain layout would use)
  uint64_t capacity_bits = 0;      // every slot bit of the mesh: the plain layout's capacity
  uint64_t unheld_symbols = 0;     // symbols no cell holds (erased from the start, or by damage)
  uint64_t erased_symbols = 0;     // read: symbols with no cell or a tied vote
  uint64_t corrected_symbols = 0;  // read: symbols the Reed-Solomon decoding changed
  ReservoirSettings layout_settings;  // the layout's slot widths as settings of the mesh as it is

  double parity_fraction() const { return length ? double(parity) / length : 0.0; }
  // Largest container, in bytes, this mesh holds in this layout at this parity fraction, an
  // estimate: cells / (1.2 ln(2 / R)) symbols (so that about R/2 of them are held by no cell,
  // meshbits' limit), (1 - R) of them data. write_redundant() decides exactly.
  uint64_t capacity_bytes_estimate() const {
    const double r = parity_fraction();
    if (!(r > 0 && r < 1)) return 0;
    return static_cast<uint64_t>(double(cells) / (1.2 * std::log(2 / r)) * (1 - r));
  }
  // Capacity cost: the plain layout's capacity over the redundant one's (estimated), e.g. 3.5.
  double cost_ratio() const {
    const uint64_t b = capacity_bytes_estimate();
    return b ? double(capacity_bits) / 8 / double(b) : 0.0;
  }
  // "R 0.50: RS(255,127) x 2, 510 symbols in 4,000 cells (7.8 per symbol)"
  std::string describe() const {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "R %.2f: RS(%u,%u) x %u, %llu symbols in %llu cells (%.1f per symbol)",
                  parity_fraction(), length, length - parity, codewords,
                  static_cast<unsigned long long>(symbols), static_cast<unsigned long long>(cells),
                  symbols ? double(cells) / double(symbols) : 0.0);
    return buf;
  }
};

namespace redundancy_detail {
inline constexpr uint64_t kGolden = 0x9E3779B97F4A7C15ull;
constexpr uint64_t mix(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
constexpr uint64_t key_hash(uint32_t x, uint32_t y, uint32_t z) {
  return mix(uint64_t{z} + mix(uint64_t{y} + mix(uint64_t{x} + kGolden)));
}
constexpr uint64_t cell_symbol(uint64_t h, uint64_t cell, uint64_t symbols) {
  return mix(h + (cell + 1) * kGolden) % symbols;
}

inline uint64_t group_bits(const Layout& lay, size_t g) {
  return uint64_t{lay.widths[3 * g]} + lay.widths[3 * g + 1] + lay.widths[3 * g + 2];
}
inline uint64_t group_hash(std::span<const uint32_t> bits, const Layout& lay, size_t g) {
  const size_t v = lay.members[lay.group_start[g]];
  std::array<uint32_t, 3> k{};
  for (size_t a = 0; a < 3; ++a) k[a] = bits[3 * v + a] & ~low_mask(lay.widths[3 * g + a]);
  return key_hash(k[0], k[1], k[2]);
}

struct Area {
  size_t groups = 0;
  uint64_t bits = 0;
  bool complete = false;  // the area conditions are met within the layout
};
inline Area area_of(const Layout& lay) {
  Area a;
  while (a.groups < lay.group_count() &&
         (a.bits < kPreambleAreaBits || a.groups < kPreambleAreaGroups)) {
    a.bits += group_bits(lay, a.groups++);
  }
  a.complete = a.bits >= kPreambleAreaBits && a.groups >= kPreambleAreaGroups;
  return a;
}

inline bool get_bit(std::span<const uint8_t> s, uint64_t i) { return (s[i >> 3] >> (i & 7)) & 1u; }
inline void set_bit(std::span<uint8_t> s, uint64_t i, bool b) {
  const auto m = static_cast<uint8_t>(1u << (i & 7));
  s[i >> 3] = static_cast<uint8_t>(b ? (s[i >> 3] | m) : (s[i >> 3] & ~m));
}
inline uint8_t get_byte(std::span<const uint8_t> s, uint64_t i) {
  unsigned v = 0;
  for (unsigned b = 0; b < 8; ++b) v |= unsigned{get_bit(s, i + b)} << b;
  return static_cast<uint8_t>(v);
}

struct Preamble {
  uint8_t settings = 0;
  int e_ref = 0;
  unsigned version = 0, length = 0, parity = 0, codewords = 0;
};
inline std::array<uint8_t, kPreambleBytes> preamble_bytes(const Preamble& p) {
  std::array<uint8_t, kPreambleBytes> b{};
  b[0] = kRedundantMagic & 0xFF;
  b[1] = kRedundantMagic >> 8;
  b[2] = static_cast<uint8_t>(p.version);
  b[3] = p.settings;
  b[4] = static_cast<uint8_t>(p.e_ref + 127);
  b[5] = static_cast<uint8_t>(p.length);
  b[6] = static_cast<uint8_t>(p.parity);
  b[7] = static_cast<uint8_t>(p.codewords & 0xFF);
  b[8] = static_cast<uint8_t>(p.codewords >> 8);
  b[9] = 0;
  const uint16_t crc = crc16(std::span<const uint8_t>(b.data(), 10));
  b[10] = static_cast<uint8_t>(crc & 0xFF);
  b[11] = static_cast<uint8_t>(crc >> 8);
  return b;
}

// The preamble area of the candidate `s` (slot widths of the mesh as it is): a prefix layout
// grown until the area is complete (or the mesh ends).
inline Layout area_layout(const Reservoir& res, ReservoirSettings s) {
  for (uint64_t want = kPreambleAreaBits;; want *= 4) {
    Layout lay = res.layout(s, want);
    if (lay.complete || area_of(lay).complete) return lay;
  }
}

// Votes the preamble from the area of `lay`. nullopt: no valid magic and CRC.
inline std::optional<std::array<uint8_t, kPreambleBytes>> vote_preamble(const Reservoir& res,
                                                                        const Layout& lay) {
  const Area area = area_of(lay);
  if (!area.complete) return std::nullopt;
  const std::vector<uint8_t> bits = read_slots(res.bits(), lay, area.bits);
  std::array<int, kPreambleBits> votes{};
  uint64_t pos = 0;
  for (size_t g = 0; g < area.groups; ++g) {
    const uint64_t w = group_bits(lay, g);
    const auto o = static_cast<unsigned>(group_hash(res.bits(), lay, g) % kPreambleBits);
    for (uint64_t j = 0; j < w; ++j) {
      votes[(o + j) % kPreambleBits] += get_bit(bits, pos + j) ? 1 : -1;
    }
    pos += w;
  }
  std::array<uint8_t, kPreambleBytes> b{};
  for (unsigned i = 0; i < kPreambleBits; ++i) {
    if (votes[i] > 0) b[i / 8] = static_cast<uint8_t>(b[i / 8] | (1u << (i % 8)));
  }
  if ((b[0] | (b[1] << 8)) != kRedundantMagic) return std::nullopt;
  if ((b[10] | (b[11] << 8)) != crc16(std::span<const uint8_t>(b.data(), 10))) return std::nullopt;
  return b;
}

// The code shape meshbits writes for a container of `bytes` bytes at parity fraction r.
struct CodeShape {
  unsigned codewords = 0, length = 0, parity = 0;
};
inline std::optional<CodeShape> code_shape(uint64_t bytes, double r) {
  const auto kmax = static_cast<uint64_t>(255 - static_cast<int>(std::ceil(255 * r)));
  if (kmax < 1) return std::nullopt;
  const uint64_t words = std::max<uint64_t>(1, (bytes + kmax - 1) / kmax);
  if (words > 65535) return std::nullopt;
  const uint64_t k = std::max<uint64_t>(1, (bytes + words - 1) / words);
  const auto want = static_cast<uint64_t>(std::ceil(double(k) * r / (1 - r)));
  const uint64_t p = std::min<uint64_t>(255 - k, std::max<uint64_t>(2, want));
  if (p < 1) return std::nullopt;
  return CodeShape{static_cast<unsigned>(words), static_cast<unsigned>(k + p),
                   static_cast<unsigned>(p)};
}
}  // namespace redundancy_detail

struct RedundantPayload {
  Container container;
  RedundancyInfo info;
  int e_ref = 0;      // the stored e_ref (settings.describe(e_ref))
  uint64_t bits = 0;  // bits the layout occupies
  size_t groups = 0;  // groups of the layout (all of the mesh)
};

// Finds and reads a redundant container (docs/format.md section 12, "Decoding"): candidates
// tolerance t = e_ref .. e_ref - 22, then fixed 1..23; each rejected from its preamble area alone.
// Errors: kNoPayload (no valid preamble), kUnsupportedVersion, kChecksumMismatch (a codeword beyond
// repair, a bad preamble field, or a container CRC that fails after repair), kTruncated,
// kMalformedRecord. Cost: 46 prefix layouts of about 1024 bits; when a preamble is found one full
// layout, a sort of the M cells and O(I n p) decoding.
inline Result<RedundantPayload> read_redundant(const Reservoir& res) {
  using R = Result<RedundantPayload>;
  using namespace redundancy_detail;
  const int e_ref = res.stats().e_ref;
  if (e_ref == INT_MIN) return R(Status::kNoPayload, "no coordinate of this mesh can carry data");
  for (const ReservoirSettings cand : candidate_settings()) {
    const Layout head = area_layout(res, cand);
    const auto pre = vote_preamble(res, head);
    if (!pre) continue;
    const std::array<uint8_t, kPreambleBytes>& b = *pre;
    const auto stored = ReservoirSettings::from_byte(b[3]);
    const int stored_e_ref = int{b[4]} - 127;
    if (!stored || stored->mode != cand.mode) continue;
    if (cand.mode == ReservoirSettings::Mode::kFixed) {
      if (!(*stored == cand)) continue;
    } else if (stored_e_ref + stored->value != e_ref + cand.value ||
               std::abs(stored_e_ref - e_ref) > 2) {
      continue;
    }
    if (b[2] != kRedundantVersion) {
      return R(Status::kUnsupportedVersion,
               "redundant payload layout version " + std::to_string(b[2]) +
                   " is newer than this meshbits understands (version 1): update meshbits");
    }
    const unsigned n = b[5], p = b[6], words = unsigned{b[7]} | (unsigned{b[8]} << 8);
    if (n < 2 || p < 1 || p >= n || words < 1 || b[9] != 0) {
      return R(Status::kChecksumMismatch, "the redundant payload's preamble has invalid fields");
    }
    const unsigned k = n - p;
    // Every group: cells of the data groups, voted per symbol.
    const Layout lay = res.layout(cand);
    const Area area = area_of(lay);
    const std::vector<uint8_t> stream = read_slots(res.bits(), lay, lay.capacity_bits);
    const uint64_t symbols = uint64_t{words} * n;
    // The cells' votes: a table of counts per (symbol, value) for up to kVoteTableSymbols symbols
    // (one pass, no sort), else (symbol, value) pairs sorted. Same result: per symbol, the value
    // most cells hold; none or a tie erases it.
    std::vector<uint8_t> value(symbols, 0);
    std::vector<bool> held(symbols, false);
    uint64_t unheld = 0, cell_count = 0;
    constexpr uint64_t kVoteTableSymbols = 8192;
    if (symbols <= kVoteTableSymbols) {
      std::vector<uint32_t> votes(symbols * 256, 0);
      uint64_t pos = area.bits;
      for (size_t g = area.groups; g < lay.group_count(); ++g) {
        const uint64_t w = group_bits(lay, g);
        const uint64_t h = group_hash(res.bits(), lay, g);
        for (uint64_t j = 0; j < w / kCellBits; ++j, ++cell_count) {
          ++votes[cell_symbol(h, j, symbols) * 256 + get_byte(stream, pos + kCellBits * j)];
        }
        pos += w;
      }
      for (uint64_t sy = 0; sy < symbols; ++sy) {
        const uint32_t* v = &votes[sy * 256];
        uint32_t best = 0;
        unsigned at = 0;
        bool tie = false;
        for (unsigned x = 0; x < 256; ++x) {
          if (v[x] > best) {
            best = v[x];
            at = x;
            tie = false;
          } else if (v[x] == best && best > 0) {
            tie = true;
          }
        }
        if (best == 0) ++unheld;
        if (best > 0 && !tie) {
          held[sy] = true;
          value[sy] = static_cast<uint8_t>(at);
        }
      }
    } else {
      std::vector<uint64_t> cells;  // symbol << 8 | value
      uint64_t pos = area.bits;
      for (size_t g = area.groups; g < lay.group_count(); ++g) {
        const uint64_t w = group_bits(lay, g);
        const uint64_t h = group_hash(res.bits(), lay, g);
        for (uint64_t j = 0; j < w / kCellBits; ++j) {
          cells.push_back((cell_symbol(h, j, symbols) << 8) |
                          get_byte(stream, pos + kCellBits * j));
        }
        pos += w;
      }
      cell_count = cells.size();
      std::sort(cells.begin(), cells.end());
      unheld = symbols;
      for (size_t i = 0; i < cells.size();) {
        const uint64_t sy = cells[i] >> 8;
        size_t best = 0, best_count = 0;
        bool tie = false;
        size_t j = i;
        while (j < cells.size() && (cells[j] >> 8) == sy) {
          size_t e = j;
          while (e < cells.size() && cells[e] == cells[j]) ++e;
          if (e - j > best_count) {
            best_count = e - j;
            best = j;
            tie = false;
          } else if (e - j == best_count) {
            tie = true;
          }
          j = e;
        }
        --unheld;
        if (!tie) {
          held[sy] = true;
          value[sy] = static_cast<uint8_t>(cells[best] & 0xFF);
        }
        i = j;
      }
    }
    RedundancyInfo info;
    info.codewords = words;
    info.length = n;
    info.parity = p;
    info.symbols = symbols;
    info.cells = cell_count;
    info.area_bits = area.bits;
    info.layout_bits = area.bits + kCellBits * info.cells;
    info.capacity_bits = lay.capacity_bits;
    info.unheld_symbols = unheld;
    info.layout_settings = cand;
    std::vector<uint8_t> data(uint64_t{words} * k);
    std::vector<uint8_t> word(n);
    std::vector<unsigned> erased;
    for (unsigned c = 0; c < words; ++c) {
      erased.clear();
      for (unsigned i = 0; i < n; ++i) {
        const uint64_t s = uint64_t{i} * words + c;
        word[i] = value[s];
        if (!held[s]) erased.push_back(i);
      }
      info.erased_symbols += erased.size();
      RsDecodeReport rep;
      if (!rs_decode(word, p, erased, &rep)) {
        return R(Status::kChecksumMismatch,
                 "the redundant payload is damaged beyond repair (codeword " +
                     std::to_string(c + 1) + " of " + std::to_string(words) + ": " +
                     std::to_string(erased.size()) + " of " + std::to_string(n) +
                     " symbols lost, " + std::to_string(p) + " parity)");
      }
      info.corrected_symbols += rep.changed;
      for (unsigned i = 0; i < k; ++i) data[uint64_t{i} * words + c] = word[i];
    }
    BitReader in(data);
    Result<ContainerHeader> h = read_header(in, *stored);
    if (h.status() == Status::kNoPayload) {
      return R(Status::kChecksumMismatch,
               "the redundant payload's container header does not verify after repair");
    }
    if (!h.ok()) return R(h.error());
    Result<Container> c = read_records(in, *h);
    if (!c.ok()) return R(c.error());
    info.container_bits = in.position();
    RedundantPayload out;
    out.container = std::move(*c);
    out.info = info;
    out.e_ref = stored_e_ref;
    out.bits = info.layout_bits;
    out.groups = lay.group_count();
    return out;
  }
  return R(Status::kNoPayload, "no redundant meshbits payload found");
}

// Writes `c` in the redundant layout at parity fraction `r` (kMinRedundancy..kMaxRedundancy)
// into the positions `res` was built from: the preamble into the preamble area, a cell into every
// 8 bits of every data group, all members of a group identically (every slot bit of the mesh may
// change, within the settings' bound). Errors, positions unchanged: kInvalidArgument (validate(c),
// r out of range), kDoesNotFit (the mesh is too small for the area, or in some codeword more than
// half the parity symbols would be held by no cell). Cost: one full layout, O(n log n) + O(I n p).
inline Result<RedundancyInfo> write_redundant(std::span<float> xyz, const Reservoir& res,
                                              const Container& c, double r) {
  using R = Result<RedundancyInfo>;
  using namespace redundancy_detail;
  if (Result<void> v = validate(c); !v.ok()) return R(v.error());
  if (!(r >= kMinRedundancy && r <= kMaxRedundancy)) {
    return R(Status::kInvalidArgument, "redundancy must be a parity fraction from 0.05 to 0.9");
  }
  if (res.stats().e_ref == INT_MIN) {
    return R(Status::kDoesNotFit,
             "no coordinate can carry data (all are zero, denormal, Inf or NaN)");
  }
  const BitWriter w = serialize(c);
  const std::vector<uint8_t>& bytes = w.bytes();
  const std::optional<CodeShape> shape = code_shape(bytes.size(), r);
  if (!shape) return R(Status::kDoesNotFit, "the container is too large for the redundant layout");
  const unsigned n = shape->length, p = shape->parity, words = shape->codewords, k = n - p;
  const Layout lay = res.layout(c.settings);
  const Area area = area_of(lay);
  const std::string at = " at " + c.settings.describe(res.stats().e_ref);
  if (!area.complete || area.groups == lay.group_count()) {
    return R(Status::kDoesNotFit,
             "the mesh is too small for a redundant payload (it needs more than " +
                 std::to_string(kPreambleAreaBits) + " bits in " +
                 std::to_string(kPreambleAreaGroups) + " groups" + at + ")");
  }
  const uint64_t symbols = uint64_t{words} * n;
  std::vector<uint32_t> holders(symbols, 0);
  uint64_t cells = 0;
  std::vector<uint64_t> hashes(lay.group_count(), 0);
  for (size_t g = 0; g < lay.group_count(); ++g) {
    hashes[g] = group_hash(res.bits(), lay, g);
    if (g < area.groups) continue;
    for (uint64_t j = 0; j < group_bits(lay, g) / kCellBits; ++j, ++cells) {
      ++holders[cell_symbol(hashes[g], j, symbols)];
    }
  }
  uint64_t unheld = 0;
  for (unsigned cw = 0; cw < words; ++cw) {
    unsigned missing = 0;
    for (unsigned i = 0; i < n; ++i) missing += holders[uint64_t{i} * words + cw] == 0 ? 1u : 0u;
    unheld += missing;
    if (missing > p / 2) {
      return R(Status::kDoesNotFit,
               "the container (" + std::to_string(bytes.size()) +
                   " bytes) needs more cells than the mesh has" + at + " at redundancy " +
                   std::to_string(r).substr(0, 4) + " (" + std::to_string(cells) + " cells for " +
                   std::to_string(symbols) + " symbols: " + std::to_string(missing) +
                   " of codeword " + std::to_string(cw + 1) +
                   " would be held by no cell, at most " + std::to_string(p / 2) + " allowed)");
    }
  }
  // Symbols: data (zero-padded) round-robin over the codewords, then each codeword's parity.
  std::vector<uint8_t> sym(symbols, 0);
  for (size_t b = 0; b < bytes.size(); ++b) sym[b] = bytes[b];
  const std::vector<uint8_t> gen = rs_generator(p);
  std::vector<uint8_t> data(k), parity(p);
  for (unsigned cw = 0; cw < words; ++cw) {
    for (unsigned i = 0; i < k; ++i) data[i] = sym[uint64_t{i} * words + cw];
    rs_encode(data, parity, gen);
    for (unsigned i = 0; i < p; ++i) sym[uint64_t{k + i} * words + cw] = parity[i];
  }
  Preamble pre;
  pre.version = kRedundantVersion;
  pre.settings = c.settings.to_byte();
  pre.e_ref = res.stats().e_ref;
  pre.length = n;
  pre.parity = p;
  pre.codewords = words;
  const std::array<uint8_t, kPreambleBytes> pb = preamble_bytes(pre);
  std::vector<uint8_t> stream = read_slots(res.bits(), lay, lay.capacity_bits);
  uint64_t pos = 0;
  for (size_t g = 0; g < lay.group_count(); ++g) {
    const uint64_t gw = group_bits(lay, g);
    if (g < area.groups) {
      const auto o = static_cast<unsigned>(hashes[g] % kPreambleBits);
      for (uint64_t j = 0; j < gw; ++j) {
        set_bit(stream, pos + j, get_bit(pb, (o + j) % kPreambleBits));
      }
    } else {
      for (uint64_t j = 0; j < gw / kCellBits; ++j) {
        const uint8_t v = sym[cell_symbol(hashes[g], j, symbols)];
        for (unsigned b = 0; b < kCellBits; ++b)
          set_bit(stream, pos + kCellBits * j + b, (v >> b) & 1u);
      }
    }
    pos += gw;
  }
  write_slots(xyz, lay, stream, lay.capacity_bits);
  RedundancyInfo info;
  info.codewords = words;
  info.length = n;
  info.parity = p;
  info.symbols = symbols;
  info.cells = cells;
  info.area_bits = area.bits;
  info.layout_bits = area.bits + kCellBits * cells;
  info.container_bits = w.bit_count();
  info.capacity_bits = lay.capacity_bits;
  info.unheld_symbols = unheld;
  info.layout_settings = c.settings;
  return info;
}

// Inverts every bit of the preamble area of the layout `layout_settings` (slot widths of the mesh
// as it is, RedundancyInfo::layout_settings), so that the preamble no longer validates: what an
// embedder does before writing another layout or other settings. O(area) after a prefix layout.
inline void destroy_redundant_preamble(std::span<float> xyz, const Reservoir& res,
                                       ReservoirSettings layout_settings) {
  using namespace redundancy_detail;
  const Layout lay = area_layout(res, layout_settings);
  const Area area = area_of(lay);
  std::vector<uint8_t> bits = read_slots(res.bits(), lay, area.bits);
  for (uint8_t& b : bits) b = static_cast<uint8_t>(~b);
  write_slots(xyz, lay, bits, area.bits);
}

}  // namespace meshbits
