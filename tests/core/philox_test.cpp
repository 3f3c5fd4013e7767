// Philox4x32-10 against the known-answer vectors published with Random123 (kat_vectors).
#include <gtest/gtest.h>

#include "physics/philox.hpp"

using rainflood::physics::Philox4;
using rainflood::physics::philox4x32;

namespace {
void expect_kat(Philox4 counter, std::uint32_t k0, std::uint32_t k1, Philox4 expected) {
  const Philox4 got = philox4x32(counter, k0, k1);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(got.v[i], expected.v[i]) << "word " << i;
}
}  // namespace

TEST(Philox, KnownAnswerZeros) {
  expect_kat({{0, 0, 0, 0}}, 0, 0, {{0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u}});
}

TEST(Philox, KnownAnswerOnes) {
  expect_kat({{0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu}}, 0xffffffffu, 0xffffffffu,
             {{0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu}});
}

TEST(Philox, KnownAnswerPi) {
  expect_kat({{0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u}}, 0xa4093822u, 0x299f31d0u,
             {{0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u}});
}

TEST(Philox, UniformInUnitInterval) {
  using rainflood::physics::uniform01;
  EXPECT_EQ(uniform01(0u), 0.0f);
  EXPECT_LT(uniform01(0xffffffffu), 1.0f);
  double sum = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) sum += uniform01(philox4x32({{static_cast<std::uint32_t>(i), 0, 0, 0}}, 7, 9).v[0]);
  EXPECT_NEAR(sum / n, 0.5, 0.005);  // 5 sigma of the mean is 0.0046
}
