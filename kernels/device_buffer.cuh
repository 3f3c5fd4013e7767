#pragma once
// Owning device memory (cudaMalloc, never managed memory).
#include <cuda_runtime.h>

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

#include "cuda_check.cuh"

namespace rainflood::cuda {

template <class T>
class DeviceBuffer {
public:
  DeviceBuffer() = default;
  explicit DeviceBuffer(std::size_t n) { resize(n); }
  ~DeviceBuffer() { release(); }
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  DeviceBuffer(DeviceBuffer&& o) noexcept : m_ptr(o.m_ptr), m_n(o.m_n) { o.m_ptr = nullptr; o.m_n = 0; }
  DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
    if (this != &o) {
      release();
      m_ptr = o.m_ptr;
      m_n = o.m_n;
      o.m_ptr = nullptr;
      o.m_n = 0;
    }
    return *this;
  }

  void resize(std::size_t n) {
    if (n == m_n) return;
    release();
    if (n > 0) RAINFLOOD_CUDA_CHECK(cudaMalloc(reinterpret_cast<void**>(&m_ptr), n * sizeof(T)));
    m_n = n;
  }
  void upload(const std::vector<T>& host, cudaStream_t stream = nullptr) {
    resize(host.size());
    if (m_n) RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(m_ptr, host.data(), m_n * sizeof(T), cudaMemcpyHostToDevice, stream));
  }
  void download(std::vector<T>& host, cudaStream_t stream = nullptr) const {
    host.resize(m_n);
    if (m_n) RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(host.data(), m_ptr, m_n * sizeof(T), cudaMemcpyDeviceToHost, stream));
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(stream));
  }
  void zero(cudaStream_t stream = nullptr) {
    if (m_n) RAINFLOOD_CUDA_CHECK(cudaMemsetAsync(m_ptr, 0, m_n * sizeof(T), stream));
  }
  [[nodiscard]] T* get() const { return m_ptr; }
  [[nodiscard]] std::size_t size() const { return m_n; }

private:
  void release() {
    if (m_ptr) cudaFree(m_ptr);
    m_ptr = nullptr;
    m_n = 0;
  }
  T* m_ptr = nullptr;
  std::size_t m_n = 0;
};

/// Grows b to at least n elements (by half again, at least), keeping its first `keep` elements.
template <class T>
void grow_keeping(DeviceBuffer<T>& b, std::size_t n, std::size_t keep, cudaStream_t s) {
  if (b.size() >= n) return;
  DeviceBuffer<T> bigger(std::max(n, b.size() * 3 / 2 + 1024));
  if (keep) RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(bigger.get(), b.get(), keep * sizeof(T), cudaMemcpyDeviceToDevice, s));
  std::swap(b, bigger);
}

}  // namespace rainflood::cuda
