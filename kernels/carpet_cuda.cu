// The CUDA carpet: the quadtree levels resident on the device, one thread per particle for the binning
// (atomicMax on order-preserving bits, as the CPU's atomic_max_ordered), one per leaf for the settling
// (physics/carpet_cell.hpp, shared with carpet::CpuCarpet), one launch per level for the bottom-up
// maxima. The surface for the rain is computed on the device after every update. Wet cells are listed
// by a flag pass and stream compaction (row-major), which the GPU does better than a tree walk.
#include <cub/device/device_select.cuh>

#include <cmath>
#include <limits>

#include "cuda_backend.hpp"
#include "cuda_check.cuh"
#include "grid_stride.cuh"
#include "device_buffer.cuh"
#include "device_resident.cuh"
#include "physics/carpet_cell.hpp"
#include "physics/ordered_float.hpp"

namespace rainflood::cuda {
namespace {


__global__ void fill_bits_kernel(std::uint32_t* a, std::int64_t n, std::uint32_t v) {
  RAINFLOOD_GRID_STRIDE(i, n) a[i] = v;
}

__global__ void bin_kernel(const float* x, const float* y, const float* z, std::int64_t n, physics::CarpetGrid g, float datum,
                           float half, std::uint32_t* top_bits) {
  RAINFLOOD_GRID_STRIDE(i, n) {
    const std::uint32_t mine = physics::ordered_bits(z[i] + datum + half);
    physics::for_each_footprint_leaf(g, x[i], y[i], [&](std::int64_t c) { atomicMax(top_bits + c, mine); });
  }
}

__global__ void settle_kernel(const float* ground, const std::uint32_t* top_bits, float* h, float* v, int nx, int ny, int side,
                              float g, float dt) {
  RAINFLOOD_GRID_STRIDE(k, static_cast<std::int64_t>(nx) * ny) {
    const std::int64_t c = (k / nx) * side + k % nx;
    if (!isfinite(ground[c])) continue;
    physics::settle_leaf(ground[c], physics::from_ordered_bits(top_bits[c]), g, dt, h[c], v[c]);
  }
}

/// Level l from level l-1: the highest carpet of the four children.
__global__ void propagate_kernel(const float* child, float* parent, int side) {
  RAINFLOOD_GRID_STRIDE(k, static_cast<std::int64_t>(side) * side) {
    const std::int64_t y = k / side, x = k % side;
    const std::int64_t a = 2 * y * (2 * side) + 2 * x;
    const std::int64_t b = a + 2 * side;
    float m = child[a];
    m = m < child[a + 1] ? child[a + 1] : m;
    m = m < child[b] ? child[b] : m;
    m = m < child[b + 1] ? child[b + 1] : m;
    parent[k] = m;
  }
}

/// Per DEM cell: mean depth of its k x k leaves, or the highest carpet (terrain where dry). NaN at nodata.
__global__ void dem_cells_kernel(const float* h, const float* ground, const std::uint8_t* valid, const float* elevation, int dem_nx,
                                 int dem_ny, int k, int side, bool depth, float* out) {
  RAINFLOOD_GRID_STRIDE(c, static_cast<std::int64_t>(dem_nx) * dem_ny) {
    const int cx = static_cast<int>(c % dem_nx), cy = static_cast<int>(c / dem_nx);
    if (!valid[c]) {
      out[c] = nanf("");
      continue;
    }
    if (depth) {
      float sum = 0;
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
          const std::int64_t l = static_cast<std::int64_t>(cy * k + j) * side + cx * k + i;
          const float d = h[l] - ground[l];
          sum += 0.0f < d ? d : 0.0f;
        }
      out[c] = sum * (1.0f / static_cast<float>(k * k));
    } else {
      float top = elevation[c];
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
          const float v = h[static_cast<std::int64_t>(cy * k + j) * side + cx * k + i];
          top = top < v ? v : top;
        }
      out[c] = top;
    }
  }
}

__global__ void wet_flags_kernel(const float* h, const float* ground, int nx, int ny, int side, float eps, std::uint8_t* flag,
                                 std::uint32_t* index) {
  RAINFLOOD_GRID_STRIDE(k, static_cast<std::int64_t>(nx) * ny) {
    const std::int64_t c = (k / nx) * side + k % nx;
    flag[k] = h[c] > ground[c] + eps;
    index[k] = static_cast<std::uint32_t>(k);
  }
}

__global__ void wet_cells_kernel(const std::uint32_t* index, const int* count, const float* h, const float* ground, int nx, int side,
                                 carpet::WetCell* out) {
  RAINFLOOD_GRID_STRIDE(w, static_cast<std::int64_t>(*count)) {
    const int ix = static_cast<int>(index[w] % nx), iy = static_cast<int>(index[w] / nx);
    const std::int64_t c = static_cast<std::int64_t>(iy) * side + ix;
    out[w] = {ix, iy, h[c], h[c] - ground[c]};
  }
}

class CudaCarpet final : public carpet::Carpet, public DeviceCarpetAccess {
public:
  CudaCarpet(const terrain::Terrain& t, const carpet::CarpetConfig& config, double spacing) : Carpet(t, config, spacing) {
    m_device = query_device();
    RAINFLOOD_CUDA_CHECK(cudaStreamCreateWithFlags(&m_stream, cudaStreamNonBlocking));
    m_ground.resize(static_cast<std::size_t>(m_levels));
    m_height.resize(static_cast<std::size_t>(m_levels));
    for (int l = 0; l < m_levels; ++l) {
      m_ground[static_cast<std::size_t>(l)].upload(m_terrain[static_cast<std::size_t>(l)], m_stream);
      m_height[static_cast<std::size_t>(l)].resize(m_terrain[static_cast<std::size_t>(l)].size());
    }
    // Dry: the carpet lies on the terrain (leaves); padding and nodata at -inf.
    std::vector<float> leaves(m_terrain[0].size(), -std::numeric_limits<float>::infinity());
    for (std::size_t c = 0; c < leaves.size(); ++c)
      if (std::isfinite(m_terrain[0][c])) leaves[c] = m_terrain[0][c];
    m_height[0].upload(leaves, m_stream);
    m_velocity.resize(leaves.size());
    m_velocity.zero(m_stream);
    m_top_bits.resize(leaves.size());
    m_valid.upload(t.valid.data, m_stream);
    m_elevation.upload(t.elevation.data, m_stream);
    m_surface.resize(t.elevation.size());
    m_depth.resize(t.elevation.size());
    propagate();
    compute_surface();
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));
  }
  ~CudaCarpet() override {
    if (m_stream) cudaStreamDestroy(m_stream);
  }

  [[nodiscard]] std::string backend_name() const override { return "cuda (" + m_device.name + ")"; }

  void update(const sph::ParticleBatch& p, double datum, double dt) override {
    m_px.upload(p.x, m_stream);
    m_py.upload(p.y, m_stream);
    m_pz.upload(p.z, m_stream);
    update_on_device({m_px.get(), m_py.get(), m_pz.get(), static_cast<std::int64_t>(p.size())}, datum, dt, m_stream);
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));  // the host batch may go away
  }

  void update_on_device(const DeviceParticles& p, double datum, double dt, cudaStream_t producer) override {
    if (producer != m_stream) order_streams(producer, m_stream);
    const std::int64_t leaves = static_cast<std::int64_t>(m_top_bits.size());
    fill_bits_kernel<<<blocks_for(leaves), k_block, 0, m_stream>>>(m_top_bits.get(), leaves,
                                                                    physics::ordered_bits(-std::numeric_limits<float>::infinity()));
    RAINFLOOD_CUDA_CHECK_LAUNCH("carpet fill_bits_kernel");
    if (p.n > 0) {
      bin_kernel<<<blocks_for(p.n), k_block, 0, m_stream>>>(p.x, p.y, p.z, p.n, m_grid, static_cast<float>(datum),
                                                             static_cast<float>(0.5 * m_spacing), m_top_bits.get());
      RAINFLOOD_CUDA_CHECK_LAUNCH("carpet bin_kernel");
    }
    settle_kernel<<<blocks_for(static_cast<std::int64_t>(m_grid.nx) * m_grid.ny), k_block, 0, m_stream>>>(
        m_ground[0].get(), m_top_bits.get(), m_height[0].get(), m_velocity.get(), m_grid.nx, m_grid.ny, m_grid.side,
        static_cast<float>(m_config.gravity_m_s2), static_cast<float>(dt));
    RAINFLOOD_CUDA_CHECK_LAUNCH("carpet settle_kernel");
    propagate();
    compute_surface();
  }

  [[nodiscard]] const float* surface_on_device() override { return m_surface.get(); }
  [[nodiscard]] cudaStream_t device_stream() const override { return m_stream; }

  [[nodiscard]] std::vector<carpet::WetCell> wet_cells() const override {
    const std::int64_t cells = static_cast<std::int64_t>(m_grid.nx) * m_grid.ny;
    m_flag.resize(static_cast<std::size_t>(cells));
    m_index.resize(static_cast<std::size_t>(cells));
    m_selected.resize(static_cast<std::size_t>(cells));
    m_count.resize(1);
    wet_flags_kernel<<<blocks_for(cells), k_block, 0, m_stream>>>(m_height[0].get(), m_ground[0].get(), m_grid.nx, m_grid.ny, m_grid.side,
                                                                   static_cast<float>(m_config.wet_threshold_m), m_flag.get(),
                                                                   m_index.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("carpet wet_flags_kernel");
    std::size_t bytes = 0;
    RAINFLOOD_CUDA_CHECK(cub::DeviceSelect::Flagged(nullptr, bytes, m_index.get(), m_flag.get(), m_selected.get(), m_count.get(), cells, m_stream));
    if (m_temp.size() < bytes) m_temp.resize(bytes);
    RAINFLOOD_CUDA_CHECK(cub::DeviceSelect::Flagged(m_temp.get(), bytes, m_index.get(), m_flag.get(), m_selected.get(), m_count.get(), cells, m_stream));
    std::vector<int> count;
    m_count.download(count, m_stream);
    std::vector<carpet::WetCell> out(static_cast<std::size_t>(count[0]));
    if (out.empty()) return out;
    m_wet.resize(out.size());
    wet_cells_kernel<<<blocks_for(count[0]), k_block, 0, m_stream>>>(m_selected.get(), m_count.get(), m_height[0].get(), m_ground[0].get(),
                                                                      m_grid.nx, m_grid.side, m_wet.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("carpet wet_cells_kernel");
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(out.data(), m_wet.get(), out.size() * sizeof(carpet::WetCell), cudaMemcpyDeviceToHost, m_stream));
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));
    return out;
  }

  [[nodiscard]] core::Grid<float> depth_on_dem() const override {
    dem_cells(true, m_depth);
    core::Grid<float> out(m_t.nx(), m_t.ny());
    m_depth.download(out.data, m_stream);
    return out;
  }

  [[nodiscard]] core::Grid<float> surface_on_dem() const override {
    core::Grid<float> out(m_t.nx(), m_t.ny());
    m_surface.download(out.data, m_stream);
    return out;
  }

  [[nodiscard]] std::vector<float> save_state() const override {
    std::vector<float> h, v;
    m_height[0].download(h, m_stream);
    m_velocity.download(v, m_stream);
    h.insert(h.end(), v.begin(), v.end());
    return h;
  }

  void restore_state(const std::vector<float>& s) override {
    const std::size_t n = m_top_bits.size();
    if (s.size() != 2 * n) throw Error("carpet: checkpoint does not match this carpet's size");
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(m_height[0].get(), s.data(), n * sizeof(float), cudaMemcpyHostToDevice, m_stream));
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(m_velocity.get(), s.data() + n, n * sizeof(float), cudaMemcpyHostToDevice, m_stream));
    propagate();
    compute_surface();
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));
  }

private:
  void propagate() {
    for (int l = 1, side = m_grid.side / 2; l < m_levels; ++l, side /= 2) {
      propagate_kernel<<<blocks_for(static_cast<std::int64_t>(side) * side), k_block, 0, m_stream>>>(
          m_height[static_cast<std::size_t>(l - 1)].get(), m_height[static_cast<std::size_t>(l)].get(), side);
      RAINFLOOD_CUDA_CHECK_LAUNCH("carpet propagate_kernel");
    }
  }
  void dem_cells(bool depth, const DeviceBuffer<float>& out) const {
    dem_cells_kernel<<<blocks_for(static_cast<std::int64_t>(m_t.nx()) * m_t.ny()), k_block, 0, m_stream>>>(
        m_height[0].get(), m_ground[0].get(), m_valid.get(), m_elevation.get(), m_t.nx(), m_t.ny(), m_k, m_grid.side, depth, out.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("carpet dem_cells_kernel");
  }
  void compute_surface() { dem_cells(false, m_surface); }

  DeviceInfo m_device;
  cudaStream_t m_stream = nullptr;
  std::vector<DeviceBuffer<float>> m_ground, m_height;  ///< per level
  DeviceBuffer<float> m_velocity;
  DeviceBuffer<std::uint32_t> m_top_bits;
  DeviceBuffer<std::uint8_t> m_valid;
  DeviceBuffer<float> m_elevation, m_surface, m_depth;
  DeviceBuffer<float> m_px, m_py, m_pz;
  mutable DeviceBuffer<std::uint8_t> m_flag;
  mutable DeviceBuffer<std::uint32_t> m_index, m_selected;
  mutable DeviceBuffer<int> m_count;
  mutable DeviceBuffer<unsigned char> m_temp;
  mutable DeviceBuffer<carpet::WetCell> m_wet;
};

}  // namespace

void order_streams(cudaStream_t producer, cudaStream_t consumer) {
  cudaEvent_t done;
  RAINFLOOD_CUDA_CHECK(cudaEventCreateWithFlags(&done, cudaEventDisableTiming));
  RAINFLOOD_CUDA_CHECK(cudaEventRecord(done, producer));
  RAINFLOOD_CUDA_CHECK(cudaStreamWaitEvent(consumer, done, 0));
  RAINFLOOD_CUDA_CHECK(cudaEventDestroy(done));  // released once the wait is satisfied
}

std::unique_ptr<carpet::Carpet> make_cuda_carpet(const terrain::Terrain& terrain, const carpet::CarpetConfig& config,
                                                 double particle_spacing) {
  if (!query_device().available) throw BackendUnavailable("cuda carpet: " + query_device().why_unavailable);
  return std::make_unique<CudaCarpet>(terrain, config, particle_spacing);
}

}  // namespace rainflood::cuda
