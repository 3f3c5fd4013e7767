// The device's measured copy bandwidth and arithmetic rate: the floors that the benchmarks set their
// kernels against.
#include "cuda_backend.hpp"
#include "cuda_check.cuh"
#include "device_buffer.cuh"

namespace rainflood::cuda {
namespace {

constexpr int k_chains = 8;      // independent FMA chains per thread (hides the FMA latency)
constexpr int k_iterations = 4096;

__global__ void fma_kernel(float* out, float a, float b) {
  float v[k_chains];
  for (int c = 0; c < k_chains; ++c) v[c] = static_cast<float>(threadIdx.x + c);
  for (int it = 0; it < k_iterations; ++it)
#pragma unroll
    for (int c = 0; c < k_chains; ++c) v[c] = __fmaf_rn(v[c], a, b);
  float sum = 0;
  for (int c = 0; c < k_chains; ++c) sum += v[c];
  if (sum == 1.2345f) out[0] = sum;  // keeps the work alive
}

/// Milliseconds that `work` takes on the default stream, by CUDA events.
template <class Work>
float time_ms(Work&& work) {
  cudaEvent_t start, stop;
  RAINFLOOD_CUDA_CHECK(cudaEventCreate(&start));
  RAINFLOOD_CUDA_CHECK(cudaEventCreate(&stop));
  RAINFLOOD_CUDA_CHECK(cudaEventRecord(start));
  work();
  RAINFLOOD_CUDA_CHECK(cudaEventRecord(stop));
  RAINFLOOD_CUDA_CHECK(cudaEventSynchronize(stop));
  float ms = 0;
  RAINFLOOD_CUDA_CHECK(cudaEventElapsedTime(&ms, start, stop));
  cudaEventDestroy(start);
  cudaEventDestroy(stop);
  return ms;
}

}  // namespace

double measure_copy_bandwidth(std::size_t bytes, int repeats) {
  DeviceBuffer<unsigned char> a(bytes);
  DeviceBuffer<unsigned char> b(bytes);
  RAINFLOOD_CUDA_CHECK(cudaMemset(a.get(), 1, bytes));
  RAINFLOOD_CUDA_CHECK(cudaMemcpy(b.get(), a.get(), bytes, cudaMemcpyDeviceToDevice));  // warm-up
  const float ms = time_ms([&] {
    for (int r = 0; r < repeats; ++r) RAINFLOOD_CUDA_CHECK(cudaMemcpy(b.get(), a.get(), bytes, cudaMemcpyDeviceToDevice));
  });
  return 2.0 * static_cast<double>(bytes) * repeats / (ms * 1e-3);  // bytes read + written per second
}

double measure_fp32_rate() {
  const DeviceInfo d = query_device();
  DeviceBuffer<float> out(1);
  const int blocks = d.multiprocessors * 8, threads = 256;
  fma_kernel<<<blocks, threads>>>(out.get(), 0.999f, 0.001f);  // warm-up
  RAINFLOOD_CUDA_CHECK_LAUNCH("fma_kernel");
  const int repeats = 10;
  const float ms = time_ms([&] {
    for (int r = 0; r < repeats; ++r) fma_kernel<<<blocks, threads>>>(out.get(), 0.999f, 0.001f);
    RAINFLOOD_CUDA_CHECK_LAUNCH("fma_kernel");
  });
  const double flops = 2.0 * k_chains * k_iterations * static_cast<double>(blocks) * threads * repeats;  // an FMA is 2
  return flops / (ms * 1e-3);
}

}  // namespace rainflood::cuda
