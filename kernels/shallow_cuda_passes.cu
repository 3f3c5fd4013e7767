// The CPU solver's per-particle passes on a GPU (shallow/particle_passes.hpp): one rank per GPU over MPI
// (issue 22, docs/parallel.md). The host keeps the particles, the sort, the halo and the merge; each
// step its sorted particles (its own and the halo) cross to the device once, before the depth pass,
// and each pass brings back only the fields it wrote. The terrain's grids cross once, at bind().
//
// The kernels call the functions the CPU's loops call (physics/shallow_passes.hpp), on the same
// particles in the same order, compiled without fused multiply-adds: a particle's sums are the CPU's
// but for the last bits of cbrtf in the friction. On any number of ranks the passes see the same
// particles in the same order, so a run over GPU ranks equals itself on one GPU rank, bit for bit.
#include <cuda_runtime.h>

#include <cstdint>
#include <string>

#include "cuda_backend.hpp"
#include "cuda_check.cuh"
#include "device_buffer.cuh"
#include "grid_stride.cuh"
#include "physics/shallow_passes.hpp"

namespace rainflood::cuda {

namespace {

using physics::VolumeCount;

__global__ void passes_depth_kernel(physics::ShallowParticlesView p, physics::ShallowNeighbours nb, physics::ShallowTerrainView t,
                                    physics::ShallowParams prm, physics::ShallowPassParams pp) {
  RAINFLOOD_GRID_STRIDE(i, p.n) physics::shallow_depth(p, nb, t, prm, pp, i);
}

__global__ void passes_force_kernel(physics::ShallowParticlesView p, physics::ShallowNeighbours nb, physics::ShallowTerrainView t,
                                    physics::ShallowParams prm, physics::ShallowPassParams pp) {
  RAINFLOOD_GRID_STRIDE(i, p.n) physics::shallow_force(p, nb, t, prm, pp, i);
}

__global__ void passes_kick_drift_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, physics::ShallowParams prm,
                                         float dt, std::uint8_t* leaving, std::uint8_t* not_finite) {
  RAINFLOOD_GRID_STRIDE(i, p.n) physics::shallow_kick_drift_flags(p, t, prm, dt, i, leaving, not_finite);
}

/// n elements from a host array into b (grown to at least n; its contents beyond n are left).
template <class T>
void to_device(DeviceBuffer<T>& b, const T* host, std::size_t n, cudaStream_t s) {
  if (b.size() < n) b.resize(n + n / 2 + 1024);
  if (n) RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(b.get(), host, n * sizeof(T), cudaMemcpyHostToDevice, s));
}
template <class T>
void to_host(T* host, const DeviceBuffer<T>& b, std::size_t n, cudaStream_t s) {
  if (n) RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(host, b.get(), n * sizeof(T), cudaMemcpyDeviceToHost, s));
}

class CudaParticlePasses final : public shallow::ParticlePasses {
public:
  explicit CudaParticlePasses(const DeviceInfo& device) : m_device(device) {
    RAINFLOOD_CUDA_CHECK(cudaStreamCreateWithFlags(&m_stream, cudaStreamNonBlocking));
  }
  ~CudaParticlePasses() override {
    if (m_stream) cudaStreamDestroy(m_stream);
  }
  CudaParticlePasses(const CudaParticlePasses&) = delete;
  CudaParticlePasses& operator=(const CudaParticlePasses&) = delete;

  [[nodiscard]] std::string name() const override {
    return "cuda passes (" + m_device.name + ", device " + std::to_string(m_device.index) + " of " + std::to_string(m_device.count) + ")";
  }

  void bind(const physics::ShallowTerrainView& t, const physics::ShallowParams& prm) override {
    const auto cells = static_cast<std::size_t>(t.nx) * static_cast<std::size_t>(t.ny);
    to_device(m_bed, t.bed, cells, m_stream);
    to_device(m_valid, t.valid, cells, m_stream);
    to_device(m_near_wall, t.near_nodata_wall, cells, m_stream);
    if (t.manning) to_device(m_manning, t.manning, cells, m_stream);
    m_terrain = t;
    m_terrain.bed = m_bed.get();
    m_terrain.valid = m_valid.get();
    m_terrain.near_nodata_wall = m_near_wall.get();
    m_terrain.manning = t.manning ? m_manning.get() : nullptr;
    m_params = prm;
    sync();
  }

  void depth(const physics::ShallowParticlesView& p, const physics::ShallowNeighbours& nb, const physics::ShallowPassParams& pp) override {
    m_n = p.n;
    const auto n = static_cast<std::size_t>(p.n);
    for (auto [dev, host] : {std::pair{&m_x, p.x}, {&m_y, p.y}, {&m_u, p.u}, {&m_v, p.v}, {&m_d, p.d}, {&m_h, p.h}, {&m_area, p.area},
                             {&m_ax, p.ax}, {&m_ay, p.ay}})
      to_device(*dev, host, n, m_stream);
    to_device(m_volume, p.volume, n, m_stream);
    const std::size_t nb_cells = static_cast<std::size_t>(nb.nbx) * static_cast<std::size_t>(nb.nby);
    to_device(m_start, nb.start, nb_cells + 1, m_stream);
    m_nb = nb;
    m_nb.start = m_start.get();
    m_nb.cell_h = nullptr;  // the depth pass does not prune
    if (n) {
      passes_depth_kernel<<<blocks_for(p.n), k_block, 0, m_stream>>>(view(), m_nb, m_terrain, m_params, pp);
      RAINFLOOD_CUDA_CHECK_LAUNCH("passes_depth_kernel");
    }
    to_host(p.d, m_d, n, m_stream);
    to_host(p.h, m_h, n, m_stream);
    to_host(p.area, m_area, n, m_stream);
    sync();
  }

  void force(const physics::ShallowParticlesView& p, const physics::ShallowNeighbours& nb, const physics::ShallowPassParams& pp) override {
    check_same(p);
    const auto n = static_cast<std::size_t>(p.n);
    const std::size_t nb_cells = static_cast<std::size_t>(nb.nbx) * static_cast<std::size_t>(nb.nby);
    if (!nb.cell_h) throw Error("internal: cuda passes: the force pass needs the neighbour cells' largest h");
    to_device(m_cell_h, nb.cell_h, nb_cells, m_stream);
    m_nb.cell_h = m_cell_h.get();
    if (n) {
      passes_force_kernel<<<blocks_for(p.n), k_block, 0, m_stream>>>(view(), m_nb, m_terrain, m_params, pp);
      RAINFLOOD_CUDA_CHECK_LAUNCH("passes_force_kernel");
    }
    to_host(p.ax, m_ax, n, m_stream);
    to_host(p.ay, m_ay, n, m_stream);
    sync();
  }

  void kick_drift(const physics::ShallowParticlesView& p, float dt, std::uint8_t* leaving, std::uint8_t* not_finite) override {
    check_same(p);
    const auto n = static_cast<std::size_t>(p.n);
    if (m_leaving.size() < n) m_leaving.resize(n + n / 2 + 1024);
    if (m_not_finite.size() < n) m_not_finite.resize(n + n / 2 + 1024);
    if (n) {
      passes_kick_drift_kernel<<<blocks_for(p.n), k_block, 0, m_stream>>>(view(), m_terrain, m_params, dt, m_leaving.get(),
                                                                           m_not_finite.get());
      RAINFLOOD_CUDA_CHECK_LAUNCH("passes_kick_drift_kernel");
    }
    for (auto [host, dev] : {std::pair{p.u, &m_u}, {p.v, &m_v}, {p.x, &m_x}, {p.y, &m_y}}) to_host(host, *dev, n, m_stream);
    to_host(leaving, m_leaving, n, m_stream);
    to_host(not_finite, m_not_finite, n, m_stream);
    sync();
  }

private:
  void sync() { RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream)); }
  [[nodiscard]] physics::ShallowParticlesView view() const {
    return {m_x.get(), m_y.get(), m_u.get(), m_v.get(), m_d.get(), m_h.get(), m_area.get(), m_ax.get(), m_ay.get(), m_volume.get(), m_n};
  }
  /// force() and kick_drift() work on the particles of the last depth().
  void check_same(const physics::ShallowParticlesView& p) const {
    if (p.n != m_n) throw Error("internal: cuda passes: a pass on " + std::to_string(p.n) + " particles after a depth pass on " + std::to_string(m_n));
  }

  DeviceInfo m_device;
  cudaStream_t m_stream = nullptr;
  DeviceBuffer<float> m_bed, m_manning;
  DeviceBuffer<std::uint8_t> m_valid, m_near_wall;
  physics::ShallowTerrainView m_terrain{};
  physics::ShallowParams m_params{};
  DeviceBuffer<float> m_x, m_y, m_u, m_v, m_d, m_h, m_area, m_ax, m_ay;
  DeviceBuffer<VolumeCount> m_volume;
  DeviceBuffer<std::uint32_t> m_start;
  DeviceBuffer<float> m_cell_h;
  DeviceBuffer<std::uint8_t> m_leaving, m_not_finite;
  physics::ShallowNeighbours m_nb{};
  std::int64_t m_n = 0;
};

}  // namespace

std::unique_ptr<shallow::ParticlePasses> make_cuda_particle_passes() {
  const DeviceInfo device = query_device();
  if (!device.available) throw BackendUnavailable("cuda shallow-water passes: " + device.why_unavailable);
  return std::make_unique<CudaParticlePasses>(device);
}

}  // namespace rainflood::cuda
