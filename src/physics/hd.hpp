#pragma once
// Marks functions compiled for both the CPU and the GPU. Physics is written once, in such functions.
#if defined(__CUDACC__)
#define RAINFLOOD_HD __host__ __device__
#else
#define RAINFLOOD_HD
#endif
