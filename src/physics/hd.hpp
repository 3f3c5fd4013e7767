#pragma once
// Marks functions compiled for both the CPU and the GPU. Physics is written once, in such functions.
#if defined(__CUDACC__)
#define RAINFLOOD_HD __host__ __device__
#else
#define RAINFLOOD_HD
#endif

/// Unrolls the loop that follows on the GPU (registers instead of local memory); nothing on the CPU.
#if defined(__CUDA_ARCH__)
#define RAINFLOOD_UNROLL _Pragma("unroll")
#else
#define RAINFLOOD_UNROLL
#endif
