// The CUDA backend of the rain model: drop state resident on the device as structure of arrays,
// one thread per drop, the shared per-drop physics of physics/rain_drop.hpp (built with
// --fmad=false so that it rounds exactly as the CPU backend does), integer atomics on the matrix.
#include <cub/device/device_reduce.cuh>

#include <mutex>

#include "cuda_backend.hpp"
#include "cuda_check.cuh"
#include "device_buffer.cuh"
#include "device_resident.cuh"
#include "physics/rain_drop.hpp"

namespace rainflood::cuda {
namespace {

using physics::VolumeCount;
static_assert(sizeof(VolumeCount) == sizeof(unsigned long long), "atomicAdd needs 64-bit counts");

__global__ void initial_fill_kernel(physics::DropView d, physics::RainStepParams p, float low_z) {
  const std::int64_t i = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i < d.n) physics::respawn_drop(d, i, p, low_z);
}

__global__ void rain_step_kernel(physics::DropView d, physics::RainStepParams p, physics::HeightFieldView h,
                                 physics::PrecipitationView m, unsigned long long* outside) {
  const std::int64_t i = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i >= d.n) return;
  const VolumeCount carried = d.carried[i] + physics::step_gain(d, i, p);
  float hx = 0.0f;
  float hy = 0.0f;
  const physics::DropFate fate = physics::advance_drop(d, i, p, h, hx, hy);
  if (fate == physics::DropFate::Flying) {
    d.carried[i] = carried;
    return;
  }
  std::int64_t cell = 0;
  if (fate == physics::DropFate::Hit && physics::matrix_cell(m, hx, hy, cell)) {
    atomicAdd(m.hits + cell, 1u);
    atomicAdd(reinterpret_cast<unsigned long long*>(m.volume) + cell, static_cast<unsigned long long>(carried));
  } else if (carried > 0) {
    atomicAdd(outside, static_cast<unsigned long long>(carried));
  }
  d.carried[i] = 0;
  physics::respawn_drop(d, i, p, 0.0f);
}

/// Eq. 22 on the device: whole particles out of each cell, the remainder stays (one thread per cell).
__global__ void drain_particles_kernel(VolumeCount* volume, std::uint32_t* births, std::int64_t cells,
                                       VolumeCount particle_volume, unsigned long long* drained) {
  const std::int64_t c = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (c >= cells) return;
  const VolumeCount n = volume[c] / particle_volume;
  births[c] = static_cast<std::uint32_t>(n);
  if (n == 0) return;
  volume[c] -= n * particle_volume;
  atomicAdd(drained, static_cast<unsigned long long>(n * particle_volume));
}

/// Rain as mass (the shallow-water engine): a cell's whole volume where take[c] (it holds water), or
/// once it reaches min_volume (a birth).
__global__ void drain_volume_kernel(VolumeCount* volume, const std::uint8_t* take, VolumeCount* taken, std::int64_t cells,
                                    VolumeCount min_volume, unsigned long long* drained) {
  const std::int64_t c = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (c >= cells) return;
  const VolumeCount v = volume[c];
  const bool out = v > 0 && (take[c] != 0 || v >= min_volume);
  taken[c] = out ? v : 0;
  if (!out) return;
  volume[c] = 0;
  atomicAdd(drained, static_cast<unsigned long long>(v));
}

/// Infiltration: up to limit[c] of a cell's waiting volume.
__global__ void take_volume_kernel(VolumeCount* volume, const VolumeCount* limit, VolumeCount* taken, std::int64_t cells,
                                   unsigned long long* sum) {
  const std::int64_t c = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (c >= cells) return;
  const VolumeCount v = volume[c];
  const VolumeCount t = v < limit[c] ? v : limit[c];
  taken[c] = t;
  if (t == 0) return;
  volume[c] = v - t;
  atomicAdd(sum, static_cast<unsigned long long>(t));
}

constexpr int k_block = 256;

unsigned grid_for(std::int64_t n) { return static_cast<unsigned>((n + k_block - 1) / k_block); }

class CudaRainModel final : public rain::RainModel, public DeviceRainAccess {
public:
  CudaRainModel(rain::RainSetup setup, rain::Storm storm, const core::Grid<float>& heights, float cell_dx,
                float cell_dy)
      : RainModel(std::move(setup), std::move(storm), cell_dx, cell_dy), m_nx(heights.nx), m_ny(heights.ny) {
    m_device = query_device();
    RAINFLOOD_CUDA_CHECK(cudaStreamCreateWithFlags(&m_stream, cudaStreamNonBlocking));
    const auto n = static_cast<std::size_t>(m_setup.drop_count());
    for (auto* b : {&m_x, &m_y, &m_z, &m_vx, &m_vy, &m_vz}) b->resize(n);
    m_carried.resize(n);
    m_carried.zero(m_stream);
    m_site.upload(m_setup.drop_site, m_stream);
    const std::size_t cells = static_cast<std::size_t>(m_nx) * static_cast<std::size_t>(m_ny);
    m_hits.resize(cells);
    m_hits.zero(m_stream);
    m_volume.resize(cells);
    m_volume.zero(m_stream);
    m_outside.resize(1);
    m_outside.zero(m_stream);
    set_height_field(heights);
    const physics::DropView d = view();
    if (d.n > 0) {
      initial_fill_kernel<<<grid_for(d.n), k_block, 0, m_stream>>>(d, initial_params(),
                                                                    static_cast<float>(m_setup.fill_low_z));
      RAINFLOOD_CUDA_CHECK_LAUNCH("initial_fill_kernel");
    }
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));
  }

  ~CudaRainModel() override {
    if (m_stream) cudaStreamDestroy(m_stream);
  }

  [[nodiscard]] std::string backend_name() const override { return "cuda (" + m_device.name + ")"; }

  void set_height_field(const core::Grid<float>& heights) override {
    if (heights.nx != m_nx || heights.ny != m_ny) throw Error("cuda rain: height field size changed");
    m_heights.upload(heights.data, m_stream);
  }

  rain::PrecipitationMatrix read_matrix() override {
    rain::PrecipitationMatrix out;
    out.hits = core::Grid<std::uint32_t>(m_nx, m_ny);
    out.volume = core::Grid<VolumeCount>(m_nx, m_ny);
    m_hits.download(out.hits.data, m_stream);
    m_volume.download(out.volume.data, m_stream);
    return out;
  }

  void write_matrix(const rain::PrecipitationMatrix& matrix) override {
    if (matrix.volume.size() != m_volume.size() || matrix.hits.size() != m_hits.size())
      throw Error("cuda rain: write_matrix: the matrix is not on this run's grid");
    m_hits.upload(matrix.hits.data, m_stream);
    m_volume.upload(matrix.volume.data, m_stream);
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));
  }

  core::Grid<std::uint32_t> drain_particles(VolumeCount particle_volume) override {
    (void)drain_particles_on_device(particle_volume);
    core::Grid<std::uint32_t> out(m_nx, m_ny);
    m_births.download(out.data, m_stream);
    return out;
  }

  core::Grid<VolumeCount> drain_volume(const core::Grid<std::uint8_t>& take, VolumeCount min_volume) override {
    const std::int64_t cells = static_cast<std::int64_t>(m_nx) * m_ny;
    m_take.upload(take.data, m_stream);
    m_taken.resize(static_cast<std::size_t>(cells));
    m_drained_step.resize(1);
    m_drained_step.zero(m_stream);
    drain_volume_kernel<<<grid_for(cells), k_block, 0, m_stream>>>(m_volume.get(), m_take.get(), m_taken.get(), cells, min_volume,
                                                                   m_drained_step.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("drain_volume_kernel");
    return taken_to_host();
  }

  core::Grid<VolumeCount> take_volume(const core::Grid<VolumeCount>& limit) override {
    const std::int64_t cells = static_cast<std::int64_t>(m_nx) * m_ny;
    m_limit.upload(limit.data, m_stream);
    m_taken.resize(static_cast<std::size_t>(cells));
    m_drained_step.resize(1);
    m_drained_step.zero(m_stream);
    take_volume_kernel<<<grid_for(cells), k_block, 0, m_stream>>>(m_volume.get(), m_limit.get(), m_taken.get(), cells,
                                                                  m_drained_step.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("take_volume_kernel");
    return taken_to_host();
  }

  /// The volume a drain or take kernel moved per cell (m_taken), with its sum booked in drained().
  core::Grid<VolumeCount> taken_to_host() {
    core::Grid<VolumeCount> out(m_nx, m_ny);
    m_taken.download(out.data, m_stream);
    std::vector<unsigned long long> sum;
    m_drained_step.download(sum, m_stream);
    m_drained += sum[0];
    return out;
  }

  [[nodiscard]] cudaStream_t device_stream() const override { return m_stream; }

  [[nodiscard]] const std::uint32_t* drain_particles_on_device(VolumeCount particle_volume) override {
    const std::int64_t cells = static_cast<std::int64_t>(m_nx) * m_ny;
    m_births.resize(static_cast<std::size_t>(cells));
    m_drained_step.resize(1);
    m_drained_step.zero(m_stream);
    drain_particles_kernel<<<grid_for(cells), k_block, 0, m_stream>>>(m_volume.get(), m_births.get(), cells,
                                                                      particle_volume, m_drained_step.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("drain_particles_kernel");
    std::vector<unsigned long long> drained;
    m_drained_step.download(drained, m_stream);  // 8 bytes, for the host's exact balance
    m_drained += drained[0];
    return m_births.get();
  }

  void set_height_field_on_device(const float* heights, cudaStream_t producer) override {
    order_streams(producer, m_stream);
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(m_heights.get(), heights, m_heights.size() * sizeof(float), cudaMemcpyDeviceToDevice, m_stream));
  }

  rain::DropSnapshot read_drops() override {
    rain::DropSnapshot s;
    m_x.download(s.x, m_stream);
    m_y.download(s.y, m_stream);
    m_z.download(s.z, m_stream);
    m_vx.download(s.vx, m_stream);
    m_vy.download(s.vy, m_stream);
    m_vz.download(s.vz, m_stream);
    m_carried.download(s.carried, m_stream);
    return s;
  }

  void synchronize() override { RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream)); }

  rain::RainTotals totals() override {
    rain::RainTotals t;
    const rain::PrecipitationMatrix matrix = read_matrix();
    for (auto v : matrix.volume.data) t.delivered += v;
    t.delivered += m_drained;
    t.drained = m_drained;
    for (auto v : matrix.hits.data) t.hits += v;
    t.in_flight = device_sum(m_carried);
    std::vector<unsigned long long> outside;
    m_outside.download(outside, m_stream);
    t.outside = outside[0];
    return t;
  }

protected:
  void save_arrays(rain::RainState& st) override {
    st.drops = read_drops();
    st.matrix = read_matrix();
    std::vector<unsigned long long> outside;
    m_outside.download(outside, m_stream);
    st.outside = outside[0];
    for (auto v : st.matrix.hits.data) st.hits += v;
  }

  void restore_arrays(const rain::RainState& st) override {
    if (st.drops.x.size() != m_x.size() || st.matrix.volume.size() != m_volume.size())
      throw Error("cuda rain: checkpoint does not match this run's drops or grid");
    m_x.upload(st.drops.x, m_stream);
    m_y.upload(st.drops.y, m_stream);
    m_z.upload(st.drops.z, m_stream);
    m_vx.upload(st.drops.vx, m_stream);
    m_vy.upload(st.drops.vy, m_stream);
    m_vz.upload(st.drops.vz, m_stream);
    m_carried.upload(st.drops.carried, m_stream);
    m_hits.upload(st.matrix.hits.data, m_stream);
    m_volume.upload(st.matrix.volume.data, m_stream);
    const std::vector<unsigned long long> outside{static_cast<unsigned long long>(st.outside)};
    m_outside.upload(outside, m_stream);
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));
  }

  void upload_site_rates(const std::vector<double>& rates) override { m_rates.upload(rates, m_stream); }

  void advance(const physics::RainStepParams& params) override {
    physics::RainStepParams p = params;
    if (m_storm.gridded()) p.site_gain_rate = m_rates.get();
    const physics::DropView d = view();
    if (d.n == 0) return;
    const physics::HeightFieldView h{m_heights.get(), m_nx, m_ny, m_cell_dx, m_cell_dy};
    const physics::PrecipitationView m{m_hits.get(), m_volume.get(), m_nx, m_ny, m_cell_dx, m_cell_dy};
    rain_step_kernel<<<grid_for(d.n), k_block, 0, m_stream>>>(d, p, h, m, m_outside.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("rain_step_kernel");
#ifndef NDEBUG
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));
#endif
  }

private:
  physics::DropView view() {
    return {m_x.get(), m_y.get(), m_z.get(), m_vx.get(), m_vy.get(), m_vz.get(),
            m_carried.get(), m_site.get(), m_setup.drop_count()};
  }

  physics::VolumeTotal device_sum(const DeviceBuffer<VolumeCount>& values) {
    if (values.size() == 0) return 0;
    DeviceBuffer<unsigned long long> result(1);
    std::size_t temp_bytes = 0;
    auto* in = reinterpret_cast<const unsigned long long*>(values.get());
    RAINFLOOD_CUDA_CHECK(cub::DeviceReduce::Sum(nullptr, temp_bytes, in, result.get(),
                                                static_cast<int64_t>(values.size()), m_stream));
    DeviceBuffer<unsigned char> temp(temp_bytes);
    RAINFLOOD_CUDA_CHECK(cub::DeviceReduce::Sum(temp.get(), temp_bytes, in, result.get(),
                                                static_cast<int64_t>(values.size()), m_stream));
    std::vector<unsigned long long> host;
    result.download(host, m_stream);
    return host[0];
  }

  DeviceInfo m_device;
  cudaStream_t m_stream = nullptr;
  int m_nx, m_ny;
  DeviceBuffer<float> m_x, m_y, m_z, m_vx, m_vy, m_vz;
  DeviceBuffer<VolumeCount> m_carried;
  DeviceBuffer<std::uint32_t> m_site;
  DeviceBuffer<float> m_heights;
  DeviceBuffer<std::uint32_t> m_hits;
  DeviceBuffer<VolumeCount> m_volume;
  DeviceBuffer<unsigned long long> m_outside;
  DeviceBuffer<double> m_rates;
  DeviceBuffer<std::uint32_t> m_births;
  DeviceBuffer<std::uint8_t> m_take;
  DeviceBuffer<VolumeCount> m_taken;
  DeviceBuffer<VolumeCount> m_limit;
  DeviceBuffer<unsigned long long> m_drained_step;
};

}  // namespace

DeviceInfo query_device() {
  static std::once_flag once;
  static DeviceInfo info;
  std::call_once(once, [] {
    int count = 0;
    const cudaError_t status = cudaGetDeviceCount(&count);
    if (status != cudaSuccess || count == 0) {
      info.why_unavailable = status == cudaErrorInsufficientDriver || status == cudaErrorNoDevice
                                 ? std::string("no NVIDIA GPU or driver on this machine")
                                 : std::string("CUDA: ") + cudaGetErrorString(status);
      cudaGetLastError();  // clear the sticky error state
      return;
    }
    int device = 0;
    if (cudaGetDevice(&device) != cudaSuccess) device = 0;
    cudaDeviceProp prop{};
    if (cudaGetDeviceProperties(&prop, device) != cudaSuccess) {
      info.why_unavailable = "cannot read the properties of device " + std::to_string(device);
      return;
    }
    info.available = true;
    info.index = device;
    info.count = count;
    info.name = prop.name;
    info.compute_major = prop.major;
    info.compute_minor = prop.minor;
    info.multiprocessors = prop.multiProcessorCount;
    info.memory_bytes = prop.totalGlobalMem;
    std::size_t free_bytes = 0;
    std::size_t total = 0;
    if (cudaMemGetInfo(&free_bytes, &total) == cudaSuccess) info.free_bytes = free_bytes;
  });
  return info;
}

int use_device_for_rank(int local_rank) {
  int count = 0;
  if (cudaGetDeviceCount(&count) != cudaSuccess || count == 0) {
    cudaGetLastError();
    return -1;
  }
  const int device = (local_rank < 0 ? 0 : local_rank) % count;
  if (cudaSetDevice(device) != cudaSuccess) {
    cudaGetLastError();
    return -1;
  }
  return device;
}

std::unique_ptr<rain::RainModel> make_cuda_rain_model(rain::RainSetup setup, rain::Storm storm,
                                                      const core::Grid<float>& heights, float cell_dx, float cell_dy) {
  const DeviceInfo device = query_device();
  if (!device.available) throw BackendUnavailable("cuda: no usable GPU (" + device.why_unavailable + ")");
  const double need = static_cast<double>(setup.drop_count()) * (6 * sizeof(float) + sizeof(VolumeCount) + 4) +
                      static_cast<double>(heights.size()) * (4 + 4 + 8);
  if (need > static_cast<double>(device.free_bytes))
    throw BackendUnavailable("cuda: the rain model needs " + std::to_string(need / 1073741824.0) + " GiB but " +
                             device.name + " has " + std::to_string(device.free_bytes / 1073741824.0) + " GiB free");
  return std::make_unique<CudaRainModel>(std::move(setup), std::move(storm), heights, cell_dx, cell_dy);
}

}  // namespace rainflood::cuda
