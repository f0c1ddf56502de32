// std::to_chars(char*, char*, float) for standard libraries that lack the floating-point
// overloads (libc++ 14, Emscripten 3.1.6). Same result as C++17's shortest form: the fewest
// significant digits that read back (strtof) to the same float, written in fixed or scientific
// notation, whichever is shorter (fixed on a tie), scientific as "1e+10" / "1.5e-07" (at least two
// exponent digits, like printf); an integer in fixed notation has its exact digits
// (240823472, not 240823470). Force-included by scripts/build_wasm.sh only. See README.md.
#pragma once

#include <charconv>

#if !defined(__cpp_lib_to_chars)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <system_error>

namespace std {
inline to_chars_result to_chars(char* first, char* last, float value) {
  char out[64];
  size_t len = 0;
  if (std::isnan(value)) {
    len = static_cast<size_t>(
        std::snprintf(out, sizeof out, "%s", std::signbit(value) ? "-nan" : "nan"));
  } else if (std::isinf(value)) {
    len = static_cast<size_t>(std::snprintf(out, sizeof out, "%s", value < 0 ? "-inf" : "inf"));
  } else if (value == 0) {
    len =
        static_cast<size_t>(std::snprintf(out, sizeof out, "%s", std::signbit(value) ? "-0" : "0"));
  } else {
    // Shortest digits: "%.*e" with 1..9 significant digits until it reads back exactly.
    char sci[32];
    int digits = 1;
    for (; digits <= 9; ++digits) {
      std::snprintf(sci, sizeof sci, "%.*e", digits - 1, static_cast<double>(value));
      if (std::strtof(sci, nullptr) == value) break;
    }
    // sci = [-]d[.ddd]e(+|-)XX: split into sign, digit string and decimal exponent.
    const bool negative = sci[0] == '-';
    const char* p = sci + (negative ? 1 : 0);
    char mant[16];
    size_t m = 0;
    for (; *p != 'e'; ++p)
      if (*p != '.') mant[m++] = *p;
    while (m > 1 && mant[m - 1] == '0') --m;  // %.*e may pad when fewer digits round-trip
    const int exp10 = std::atoi(p + 1);
    // Scientific: d[.ddd]e±XX.
    char s[40];
    size_t sl = 0;
    if (negative) s[sl++] = '-';
    s[sl++] = mant[0];
    if (m > 1) {
      s[sl++] = '.';
      for (size_t i = 1; i < m; ++i) s[sl++] = mant[i];
    }
    sl += static_cast<size_t>(std::snprintf(s + sl, sizeof s - sl, "e%c%02d", exp10 < 0 ? '-' : '+',
                                            exp10 < 0 ? -exp10 : exp10));
    // Fixed: the digits with the decimal point placed by exp10 (zeros added as needed).
    char f[64];
    size_t fl = 0;
    if (negative) f[fl++] = '-';
    const int n = static_cast<int>(m);
    if (exp10 < 0) {
      f[fl++] = '0';
      f[fl++] = '.';
      for (int i = 0; i < -exp10 - 1; ++i) f[fl++] = '0';
      for (int i = 0; i < n; ++i) f[fl++] = mant[i];
    } else if (exp10 + 1 >= n) {
      // An integer (a float whose shortest spelling has no fraction is one): its exact digits,
      // not the shortest ones padded with zeros, as the standard's fixed form prints it.
      fl = static_cast<size_t>(std::snprintf(f, sizeof f, "%.0f", static_cast<double>(value)));
    } else {
      for (int i = 0; i <= exp10; ++i) f[fl++] = mant[i];
      f[fl++] = '.';
      for (int i = exp10 + 1; i < n; ++i) f[fl++] = mant[i];
    }
    const bool use_fixed = fl <= sl;
    len = use_fixed ? fl : sl;
    std::memcpy(out, use_fixed ? f : s, len);
  }
  if (static_cast<size_t>(last - first) < len) return {last, errc::value_too_large};
  std::memcpy(first, out, len);
  return {first + len, errc{}};
}
}  // namespace std
#endif
