// meshbits (private): the OBJ / MTL line tokenizer and number parsing shared by obj.cpp (load,
// save) and obj_surface.cpp (vt, vn, usemtl, MTL files).
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string_view>
#include <vector>

namespace meshbits::detail {

inline bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

// Length of a line continuation ("\\\n" or "\\\r\n") at p, or 0.
inline size_t continuation_at(const char* d, size_t n, size_t p) {
  if (d[p] != '\\') return 0;
  if (p + 1 < n && d[p + 1] == '\n') return 2;
  if (p + 2 < n && d[p + 1] == '\r' && d[p + 2] == '\n') return 3;
  return 0;
}

struct Token {
  size_t begin, end;
};

// Split the logical line starting at `p` (joined across backslash continuations) into tokens;
// a token starting with '#' begins a comment. Returns the offset after the line's '\n' and counts
// the physical lines consumed.
inline size_t read_line(const char* d, size_t n, size_t p, std::vector<Token>& tokens,
                        size_t& lines) {
  tokens.clear();
  bool comment = false;
  while (p < n) {
    const char c = d[p];
    if (c == '\n') {
      ++lines;
      return p + 1;
    }
    if (const size_t k = continuation_at(d, n, p); k != 0 && !comment) {
      p += k;
      ++lines;
      continue;
    }
    if (comment || is_space(c)) {
      ++p;
      continue;
    }
    if (c == '#') {
      comment = true;
      continue;
    }
    const size_t b = p;
    while (p < n && d[p] != '\n' && !is_space(d[p]) && continuation_at(d, n, p) == 0) ++p;
    tokens.push_back({b, p});
  }
  ++lines;  // last line without '\n'
  return p;
}

// Correctly rounded float32 of a decimal token (from_chars; '+' sign, exponents, inf, nan
// accepted). Values beyond the float range round to +-inf, values below it to +-0, like any IEEE
// conversion.
inline bool parse_float(std::string_view s, float& out) {
  if (!s.empty() && s[0] == '+') {
    s.remove_prefix(1);
    if (!s.empty() && (s[0] == '+' || s[0] == '-')) return false;
  }
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  auto r = std::from_chars(b, e, out);
  if (r.ptr != e) return false;
  if (r.ec == std::errc()) return true;
  if (r.ec != std::errc::result_out_of_range) return false;
  // Out of float range: overflow or underflow. Decide which from the decimal exponent.
  const bool negative = s[0] == '-';
  double d = 0;
  auto rd = std::from_chars(b, e, d);
  bool large;
  if (rd.ec == std::errc() && rd.ptr == e) {
    large = std::fabs(d) >= 1.0;
  } else {
    const size_t epos = s.find_first_of("eE");
    large = !(epos != std::string_view::npos && epos + 1 < s.size() && s[epos + 1] == '-');
  }
  out = large ? (negative ? -std::numeric_limits<float>::infinity()
                          : std::numeric_limits<float>::infinity())
              : (negative ? -0.0f : 0.0f);
  return true;
}

inline bool parse_int(std::string_view s, int64_t& out) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (s.empty() || s[0] == '+') return false;
  auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

}  // namespace meshbits::detail
