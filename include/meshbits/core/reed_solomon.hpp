// meshbits: Reed-Solomon codes over GF(2^8) for the redundant layout (docs/format.md section 12).
//
// Field: GF(2^8) with the primitive polynomial x^8 + x^4 + x^3 + x^2 + 1 (0x11D) and primitive
// element 2 (the field of QR codes). A codeword of length n <= 255 with p parity symbols is
// systematic: position i is the coefficient of x^(n-1-i), positions 0..k-1 (k = n - p) are the
// data and k..n-1 the remainder of data(x) x^p modulo g(x) = (x - 2^0)(x - 2^1)...(x - 2^(p-1)).
//
// rs_decode() corrects any f erasures (known positions) and v errors (unknown positions) with
// f + 2v <= p: syndromes, erasure locator, Forney syndromes, Berlekamp-Massey for the error
// locator, Chien search, Forney's formula. It accepts a correction only when the corrected word
// has every syndrome zero and every root of the locator is a position of the word; otherwise it
// fails and leaves the word unchanged. Beyond f + 2v <= p it may fail or (rarely) miscorrect into
// another codeword: callers that need certainty check the data afterwards (the container's CRCs).
//
// Cost: encode O(k p), decode O(n p) time and O(p) memory per word. Thread safe: constant tables
// only. No allocation beyond small vectors of p + 1 entries.
#pragma once

#include <algorithm>
#include <array>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace meshbits {

namespace rs_detail {
struct GfTables {
  std::array<uint8_t, 512> exp{};  // exp[i] = 2^i, doubled so that exp[log a + log b] needs no mod
  std::array<uint8_t, 256> log{};  // log[0] unused
};
constexpr GfTables make_gf_tables() {
  GfTables t;
  unsigned x = 1;
  for (unsigned i = 0; i < 255; ++i) {
    t.exp[i] = static_cast<uint8_t>(x);
    t.log[x] = static_cast<uint8_t>(i);
    x <<= 1;
    if (x & 0x100u) x ^= 0x11Du;
  }
  for (unsigned i = 255; i < 512; ++i) t.exp[i] = t.exp[i - 255];
  return t;
}
inline constexpr GfTables kGf = make_gf_tables();

constexpr uint8_t mul(uint8_t a, uint8_t b) {
  if (a == 0 || b == 0) return 0;
  return kGf.exp[size_t{kGf.log[a]} + kGf.log[b]];
}
constexpr uint8_t div(uint8_t a, uint8_t b) {
  assert(b != 0);
  if (a == 0) return 0;
  return kGf.exp[size_t{kGf.log[a]} + 255u - kGf.log[b]];
}
// 2^e for any e >= 0.
constexpr uint8_t pow2(unsigned e) { return kGf.exp[e % 255u]; }
// Inverse of 2^e: 2^(255 - e mod 255).
constexpr uint8_t pow2_inv(unsigned e) { return kGf.exp[(255u - e % 255u) % 255u]; }

// Polynomials below are low degree first: c[i] is the coefficient of x^i.
inline uint8_t eval_low(std::span<const uint8_t> c, uint8_t x) {
  uint8_t v = 0;
  for (size_t i = c.size(); i-- > 0;) v = static_cast<uint8_t>(mul(v, x) ^ c[i]);
  return v;
}
inline std::vector<uint8_t> mul_poly(std::span<const uint8_t> a, std::span<const uint8_t> b) {
  std::vector<uint8_t> r(a.size() + b.size() - 1, 0);
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i] == 0) continue;
    for (size_t j = 0; j < b.size(); ++j) r[i + j] ^= mul(a[i], b[j]);
  }
  return r;
}
// Syndromes S_j = word(2^j), j = 0..p-1, of a word whose position i is the coefficient of
// x^(n-1-i).
inline std::vector<uint8_t> syndromes(std::span<const uint8_t> word, unsigned p) {
  std::vector<uint8_t> s(p, 0);
  for (unsigned j = 0; j < p; ++j) {
    const uint8_t x = pow2(j);
    uint8_t v = 0;
    for (uint8_t c : word) v = static_cast<uint8_t>(mul(v, x) ^ c);
    s[j] = v;
  }
  return s;
}
}  // namespace rs_detail

// g(x) = prod_{i<p} (x - 2^i), highest degree first: g[0] = 1, g[p] the constant term. O(p^2).
inline std::vector<uint8_t> rs_generator(unsigned p) {
  std::vector<uint8_t> g{1};
  for (unsigned i = 0; i < p; ++i) {
    std::vector<uint8_t> next(g.size() + 1, 0);
    const uint8_t root = rs_detail::pow2(i);
    for (size_t j = 0; j < g.size(); ++j) {
      next[j] ^= g[j];
      next[j + 1] ^= rs_detail::mul(g[j], root);
    }
    g = std::move(next);
  }
  return g;
}

// Writes the p = parity.size() parity symbols of `data` (k symbols, k + p <= 255) into `parity`.
// `generator` must be rs_generator(p) (pass it to share it between codewords). O(k p).
inline void rs_encode(std::span<const uint8_t> data, std::span<uint8_t> parity,
                      std::span<const uint8_t> generator) {
  const size_t p = parity.size();
  assert(generator.size() == p + 1 && data.size() + p <= 255);
  for (uint8_t& b : parity) b = 0;
  for (uint8_t d : data) {
    const uint8_t fb = static_cast<uint8_t>(d ^ (p ? parity[0] : 0));
    for (size_t j = 0; j + 1 < p; ++j) {
      parity[j] = static_cast<uint8_t>(parity[j + 1] ^ rs_detail::mul(fb, generator[j + 1]));
    }
    if (p) parity[p - 1] = rs_detail::mul(fb, generator[p]);
  }
}

struct RsDecodeReport {
  unsigned erasures = 0;  // erased positions given
  unsigned errors = 0;    // wrong symbols found at positions not given as erased
  unsigned changed = 0;   // symbols the correction changed (erased ones whose value was wrong too)
};

// Corrects `word` (n = word.size() <= 255 symbols, the last p parity) in place, given the
// positions in `erased` (distinct, < n; their current values are ignored). Returns false, and
// leaves `word` unchanged, when the word cannot be corrected (more damage than f + 2v <= p, or a
// correction that does not give a codeword). O(n p).
inline bool rs_decode(std::span<uint8_t> word, unsigned p, std::span<const unsigned> erased,
                      RsDecodeReport* report = nullptr) {
  using namespace rs_detail;
  const size_t n = word.size();
  assert(n <= 255 && p < n);
  if (erased.size() > p) return false;
  const auto f = static_cast<unsigned>(erased.size());
  std::vector<uint8_t> w(word.begin(), word.end());
  for (unsigned e : erased) {
    if (e >= n) return false;
    w[e] = 0;
  }
  const std::vector<uint8_t> s = syndromes(w, p);
  bool clean = true;
  for (uint8_t v : s) clean = clean && v == 0;
  RsDecodeReport rep;
  rep.erasures = f;
  if (!clean) {
    // Erasure locator Gamma(x) = prod (1 - X x), X = 2^(n-1-position).
    std::vector<uint8_t> gamma{1};
    for (unsigned e : erased) {
      const uint8_t term[2] = {1, pow2(static_cast<unsigned>(n - 1 - e))};
      gamma = mul_poly(gamma, term);
    }
    // Forney syndromes: coefficients f..p-1 of S(x) Gamma(x) mod x^p.
    std::vector<uint8_t> t(p, 0);
    for (unsigned j = 0; j < p; ++j) {
      uint8_t v = 0;
      for (unsigned i = 0; i <= j && i < gamma.size(); ++i) v ^= mul(gamma[i], s[j - i]);
      t[j] = v;
    }
    // Berlekamp-Massey on t[f..p-1]: error locator sigma (low first, sigma[0] = 1).
    std::vector<uint8_t> c{1}, b{1};
    unsigned l = 0, shift = 1;
    uint8_t bd = 1;
    for (unsigned r = 0; r + f < p; ++r) {
      uint8_t d = t[f + r];
      for (unsigned i = 1; i <= l && i < c.size(); ++i) d ^= mul(c[i], t[f + r - i]);
      if (d == 0) {
        ++shift;
        continue;
      }
      const uint8_t coef = div(d, bd);
      std::vector<uint8_t> next = c;
      if (next.size() < b.size() + shift) next.resize(b.size() + shift, 0);
      for (size_t i = 0; i < b.size(); ++i) next[i + shift] ^= mul(coef, b[i]);
      if (2 * l <= r) {
        b = c;
        l = r + 1 - l;
        bd = d;
        shift = 1;
      } else {
        ++shift;
      }
      c = std::move(next);
    }
    while (c.size() > 1 && c.back() == 0) c.pop_back();
    if (c.size() - 1 != l || 2 * l + f > p) return false;
    // Errors and erasures locator Lambda = sigma Gamma; evaluator Omega = S Lambda mod x^p.
    std::vector<uint8_t> lambda = mul_poly(c, gamma);
    while (lambda.size() > 1 && lambda.back() == 0) lambda.pop_back();
    std::vector<uint8_t> omega(p, 0);
    for (unsigned j = 0; j < p; ++j) {
      uint8_t v = 0;
      for (unsigned i = 0; i <= j && i < lambda.size(); ++i) v ^= mul(lambda[i], s[j - i]);
      omega[j] = v;
    }
    // Formal derivative: odd coefficients shifted down (characteristic 2).
    std::vector<uint8_t> deriv(lambda.size() > 1 ? lambda.size() - 1 : 1, 0);
    for (size_t i = 1; i < lambda.size(); i += 2) deriv[i - 1] = lambda[i];
    const size_t degree = lambda.size() - 1;
    size_t roots = 0;
    for (size_t i = 0; i < n; ++i) {
      const auto e = static_cast<unsigned>(n - 1 - i);
      const uint8_t xinv = pow2_inv(e);
      if (eval_low(lambda, xinv) != 0) continue;
      ++roots;
      const uint8_t den = eval_low(deriv, xinv);
      if (den == 0) return false;
      const uint8_t mag = mul(pow2(e), div(eval_low(omega, xinv), den));
      w[i] ^= mag;
      bool was_erased = false;
      for (unsigned er : erased) was_erased = was_erased || er == i;
      if (!was_erased && mag != 0) ++rep.errors;
    }
    if (roots != degree) return false;
    for (uint8_t v : syndromes(w, p)) {
      if (v != 0) return false;
    }
  }
  for (size_t i = 0; i < n; ++i) rep.changed += w[i] != word[i] ? 1u : 0u;
  std::copy(w.begin(), w.end(), word.begin());
  if (report) *report = rep;
  return true;
}

}  // namespace meshbits
