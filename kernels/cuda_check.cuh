#pragma once
// One CUDA check macro: every runtime call and every launch goes through it.
#include <cuda_runtime.h>

#include <string>

#include "core/error.hpp"

namespace rainflood::cuda {

[[noreturn]] inline void throw_cuda_error(cudaError_t status, const char* what, const char* file, int line) {
  throw CudaError(std::string("cuda: ") + what + " failed at " + file + ":" + std::to_string(line) + ": " +
                  cudaGetErrorName(status) + " (" + cudaGetErrorString(status) + ")");
}

}  // namespace rainflood::cuda

#define RAINFLOOD_CUDA_CHECK(expr)                                                        \
  do {                                                                                    \
    const cudaError_t rainflood_status_ = (expr);                                         \
    if (rainflood_status_ != cudaSuccess)                                                 \
      ::rainflood::cuda::throw_cuda_error(rainflood_status_, #expr, __FILE__, __LINE__); \
  } while (0)

/// After a launch: names the kernel in the error.
#define RAINFLOOD_CUDA_CHECK_LAUNCH(kernel_name)                                          \
  do {                                                                                    \
    const cudaError_t rainflood_status_ = cudaGetLastError();                             \
    if (rainflood_status_ != cudaSuccess)                                                 \
      ::rainflood::cuda::throw_cuda_error(rainflood_status_, "launch of " kernel_name,   \
                                          __FILE__, __LINE__);                            \
  } while (0)
