#pragma once
// Marks functions compiled for both the CPU and the GPU. Physics is written once, in such functions.
#if defined(__CUDACC__)
#define RAINFLOOD_HD __host__ __device__
#else
#define RAINFLOOD_HD
#endif

/// Keeps the loop that follows rolled on the GPU: a neighbour loop unrolled around a large body
/// multiplies the code (the unrolled loop of 2750b77 was 3-5x slower on an H100, docs/PERFORMANCE.md).
#if defined(__CUDA_ARCH__)
#define RAINFLOOD_NO_UNROLL _Pragma("unroll 1")
#else
#define RAINFLOOD_NO_UNROLL
#endif

namespace rainflood::physics {

/// A load of data that no thread writes during the kernel (the read-only data cache on the GPU).
template <class T>
RAINFLOOD_HD inline T read_only(const T* p) {
#if defined(__CUDA_ARCH__)
  return __ldg(p);
#else
  return *p;
#endif
}

}  // namespace rainflood::physics
