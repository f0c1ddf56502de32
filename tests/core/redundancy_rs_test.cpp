// Reed-Solomon over GF(2^8) (core/reed_solomon.hpp): known codewords and random damage up to the
// bound f + 2v <= p.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "meshbits/core/reed_solomon.hpp"

namespace meshbits {
namespace {

std::vector<uint8_t> encode(const std::vector<uint8_t>& data, unsigned p) {
  std::vector<uint8_t> word = data;
  word.resize(data.size() + p);
  rs_encode(data, std::span(word).subspan(data.size()), rs_generator(p));
  return word;
}

TEST(ReedSolomon, GeneratorOfTwoParitySymbols) {
  // (x - 1)(x - 2) = x^2 + 3x + 2 in GF(2^8).
  EXPECT_EQ(rs_generator(2), (std::vector<uint8_t>{1, 3, 2}));
}

TEST(ReedSolomon, EncodesTheQrCodeHelloWorldExample) {
  // QR code version 1-M "HELLO WORLD": 16 data codewords, 10 error-correction codewords (the same
  // field 0x11D and generator roots 2^0..2^9).
  const std::vector<uint8_t> data = {32, 91, 11,  120, 209, 114, 220, 77,
                                     67, 64, 236, 17,  236, 17,  236, 17};
  const std::vector<uint8_t> word = encode(data, 10);
  EXPECT_EQ(std::vector<uint8_t>(word.begin() + 16, word.end()),
            (std::vector<uint8_t>{196, 35, 39, 119, 235, 215, 231, 226, 93, 23}));
}

TEST(ReedSolomon, EncodesTheWikiversityExample) {
  const std::vector<uint8_t> data = {0x40, 0xd2, 0x75, 0x47, 0x76, 0x17, 0x32, 0x06,
                                     0x27, 0x26, 0x96, 0xc6, 0xc6, 0x96, 0x70, 0xec};
  const std::vector<uint8_t> word = encode(data, 10);
  EXPECT_EQ(std::vector<uint8_t>(word.begin() + 16, word.end()),
            (std::vector<uint8_t>{0xbc, 0x2a, 0x90, 0x13, 0x6b, 0xaf, 0xef, 0xfd, 0x4b, 0xe0}));
}

TEST(ReedSolomon, CleanWordDecodesUnchanged) {
  const std::vector<uint8_t> word = encode({1, 2, 3, 4, 5}, 4);
  std::vector<uint8_t> w = word;
  RsDecodeReport rep;
  ASSERT_TRUE(rs_decode(w, 4, {}, &rep));
  EXPECT_EQ(w, word);
  EXPECT_EQ(rep.errors, 0u);
  EXPECT_EQ(rep.changed, 0u);
}

// Random words, random erasures and errors with f + 2v <= p: always corrected, bit-exact.
TEST(ReedSolomon, CorrectsEveryPatternWithinTheBound) {
  std::mt19937 rng(7);
  auto r = [&](unsigned m) { return static_cast<unsigned>(rng() % m); };
  for (int trial = 0; trial < 1000; ++trial) {
    const unsigned n = 2 + r(254);
    const unsigned p = 1 + r(n - 1);
    std::vector<uint8_t> data(n - p);
    for (uint8_t& b : data) b = static_cast<uint8_t>(rng());
    const std::vector<uint8_t> word = encode(data, p);
    const unsigned f = r(p + 1);
    const unsigned v = (p - f) / 2 == 0 ? 0 : r((p - f) / 2 + 1);
    std::vector<unsigned> pos(n);
    for (unsigned i = 0; i < n; ++i) pos[i] = i;
    std::shuffle(pos.begin(), pos.end(), rng);
    std::vector<uint8_t> damaged = word;
    std::vector<unsigned> erased(pos.begin(), pos.begin() + f);
    for (unsigned e : erased) damaged[e] = static_cast<uint8_t>(rng());
    for (unsigned i = f; i < f + v; ++i) damaged[pos[i]] ^= static_cast<uint8_t>(1 + rng() % 255);
    RsDecodeReport rep;
    ASSERT_TRUE(rs_decode(damaged, p, erased, &rep))
        << "n " << n << " p " << p << " f " << f << " v " << v;
    ASSERT_EQ(damaged, word) << "n " << n << " p " << p << " f " << f << " v " << v;
    EXPECT_EQ(rep.errors, v);
    EXPECT_EQ(rep.erasures, f);
  }
}

// Beyond the bound the decoder fails (word unchanged) or returns a codeword; never a non-codeword.
TEST(ReedSolomon, BeyondTheBoundFailsOrGivesACodeword) {
  std::mt19937 rng(11);
  int failed = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const unsigned n = 40, p = 8;
    std::vector<uint8_t> data(n - p);
    for (uint8_t& b : data) b = static_cast<uint8_t>(rng());
    std::vector<uint8_t> damaged = encode(data, p);
    for (unsigned i = 0; i < 5; ++i) damaged[rng() % n] ^= static_cast<uint8_t>(1 + rng() % 255);
    const std::vector<uint8_t> before = damaged;
    if (!rs_decode(damaged, p, {})) {
      ++failed;
      EXPECT_EQ(damaged, before);
    } else {
      std::vector<uint8_t> check(damaged.begin(), damaged.begin() + (n - p));
      EXPECT_EQ(encode(check, p), damaged);
    }
  }
  EXPECT_GT(failed, 400);  // 5 errors > 4 correctable: almost always detected
}

TEST(ReedSolomon, RefusesMoreErasuresThanParity) {
  std::vector<uint8_t> w = encode({9, 8, 7}, 2);
  const std::vector<unsigned> erased = {0, 1, 2};
  EXPECT_FALSE(rs_decode(w, 2, erased));
}

}  // namespace
}  // namespace meshbits
