#pragma once
// Philox4x32-10 counter-based random numbers (Salmon, Moraes, Dror & Shaw 2011, "Parallel random
// numbers: as easy as 1, 2, 3", SC11, doi:10.1145/2063384.2063405). Integer arithmetic only, so the
// CPU and the GPU draw bit-identical numbers for the same key and counter.
#include <cstdint>

#include "physics/hd.hpp"

namespace rainflood::physics {

struct Philox4 {
  std::uint32_t v[4];
};

RAINFLOOD_HD inline void philox_mulhilo(std::uint32_t a, std::uint32_t b, std::uint32_t& hi, std::uint32_t& lo) {
  const std::uint64_t product = static_cast<std::uint64_t>(a) * static_cast<std::uint64_t>(b);
  hi = static_cast<std::uint32_t>(product >> 32);
  lo = static_cast<std::uint32_t>(product);
}

/// Ten rounds of Philox4x32 on `counter` with the 64-bit `key`.
RAINFLOOD_HD inline Philox4 philox4x32(Philox4 counter, std::uint32_t key0, std::uint32_t key1) {
  constexpr std::uint32_t k_m0 = 0xD2511F53u;
  constexpr std::uint32_t k_m1 = 0xCD9E8D57u;
  constexpr std::uint32_t k_w0 = 0x9E3779B9u;
  constexpr std::uint32_t k_w1 = 0xBB67AE85u;
  for (int round = 0; round < 10; ++round) {
    std::uint32_t hi0, lo0, hi1, lo1;
    philox_mulhilo(k_m0, counter.v[0], hi0, lo0);
    philox_mulhilo(k_m1, counter.v[2], hi1, lo1);
    counter = Philox4{{hi1 ^ counter.v[1] ^ key0, lo1, hi0 ^ counter.v[3] ^ key1, lo0}};
    key0 += k_w0;
    key1 += k_w1;
  }
  return counter;
}

/// A float uniform in [0, 1) from the top 24 bits: exact in single precision.
RAINFLOOD_HD inline float uniform01(std::uint32_t bits) { return static_cast<float>(bits >> 8) * (1.0f / 16777216.0f); }

/// A float uniform in [0, 1) from 16 bits (the low 16 bits of `bits`).
RAINFLOOD_HD inline float uniform01_16(std::uint32_t bits) {
  return static_cast<float>(bits & 0xFFFFu) * (1.0f / 65536.0f);
}

}  // namespace rainflood::physics
