#pragma once
// Floats as order-preserving unsigned integers, for lock-free maxima (column tops, carpet binning),
// on the CPU (atomic_max_ordered) and the GPU (atomicMax on the same bits).
#include <cstdint>
#include <cstring>

#include "physics/hd.hpp"

#if !defined(__CUDACC__)
#include <atomic>
#endif

namespace rainflood::physics {

/// a < b  <=>  ordered_bits(a) < ordered_bits(b), for every non-NaN float (-inf included).
RAINFLOOD_HD inline std::uint32_t ordered_bits(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, 4);
  return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
}

RAINFLOOD_HD inline float from_ordered_bits(std::uint32_t o) {
  const std::uint32_t b = (o & 0x80000000u) ? (o & 0x7FFFFFFFu) : ~o;
  float v;
  std::memcpy(&v, &b, 4);
  return v;
}

#if !defined(__CUDACC__)
/// slot = max(slot, value), atomically (order-independent, so the result does not depend on threads).
inline void atomic_max_ordered(std::uint32_t& slot, std::uint32_t value) {
  std::atomic_ref<std::uint32_t> ref(slot);
  std::uint32_t seen = ref.load(std::memory_order_relaxed);
  while (value > seen && !ref.compare_exchange_weak(seen, value, std::memory_order_relaxed)) {
  }
}
#endif

}  // namespace rainflood::physics
