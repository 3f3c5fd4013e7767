#pragma once
// Launch shapes shared by the kernels: blocks of k_block threads, at most 65535 x 8 blocks, each thread
// striding over the rest.
#include <algorithm>
#include <cstdint>

namespace rainflood::cuda {

inline constexpr int k_block = 256;
inline unsigned blocks_for(std::int64_t n) {
  return static_cast<unsigned>(std::max<std::int64_t>(1, std::min<std::int64_t>((n + k_block - 1) / k_block, 65535 * 8)));
}

}  // namespace rainflood::cuda

#define RAINFLOOD_GRID_STRIDE(i, n) \
  for (std::int64_t i = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x; i < (n); i += static_cast<std::int64_t>(gridDim.x) * blockDim.x)
