// The CUDA backend of the SPH solver (issue 6, first part): particle state resident on the device as
// structure of arrays; per step a stable radix sort by neighbour bucket (CUB), bucket offsets by count
// and scan, a gather, then the shared per-particle passes of physics/sph_particle.hpp
// (below), outflow removal by stream compaction, and one host synchronisation
// at the end of the step for its statistics. The sort is stable and keyed as on the CPU, so neighbours
// are visited in the CPU's order.
#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>
#include <cub/device/device_select.cuh>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <limits>
#include <sstream>

#include "cuda_backend.hpp"
#include "cuda_check.cuh"
#include "device_buffer.cuh"
#include "device_resident.cuh"
#include "physics/birth_place.hpp"
#include "physics/ordered_float.hpp"
#include "physics/sph_particle.hpp"
#include "sph/neighbour_grid.hpp"

namespace rainflood::cuda {

namespace {

// The three passes over the shared per-particle physics, one thread per particle (grid-stride).
__global__ void sph_density_kernel(physics::ParticleView v, physics::NeighbourGridView g, physics::BedView b,
                                   physics::SphParams p) {
  for (std::int64_t i = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x; i < v.n;
       i += static_cast<std::int64_t>(gridDim.x) * blockDim.x)
    physics::density_and_pressure(v, g, b, p, i);
}

__global__ void sph_acceleration_kernel(physics::ParticleView v, physics::NeighbourGridView g, physics::BedView b,
                                        physics::SphParams p) {
  for (std::int64_t i = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x; i < v.n;
       i += static_cast<std::int64_t>(gridDim.x) * blockDim.x)
    physics::acceleration(v, g, b, p, i);
}

__global__ void sph_integrate_kernel(physics::ParticleView v, physics::BedView b, physics::SphParams p, float dt,
                                     std::uint8_t* fate) {
  for (std::int64_t i = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x; i < v.n;
       i += static_cast<std::int64_t>(gridDim.x) * blockDim.x)
    fate[i] = static_cast<std::uint8_t>(physics::integrate_particle(v, b, p, i, dt));
}

constexpr int k_block = 256;
unsigned blocks_for(std::int64_t n) { return static_cast<unsigned>(std::min<std::int64_t>((n + k_block - 1) / k_block, 65535 * 8)); }

__global__ void bucket_keys_kernel(const float* x, const float* y, const float* z, std::int64_t n, float inv, std::uint32_t mask,
                                   std::uint32_t* key, std::uint32_t* index, std::uint32_t* counts) {
  for (std::int64_t i = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x; i < n; i += gridDim.x * static_cast<std::int64_t>(blockDim.x)) {
    const std::uint32_t k = physics::hash_cell(physics::grid_coord(x[i], inv), physics::grid_coord(y[i], inv), physics::grid_coord(z[i], inv), mask);
    key[i] = k;
    index[i] = static_cast<std::uint32_t>(i);
    atomicAdd(counts + k + 1, 1u);
  }
}

__global__ void gather_kernel(const float* in, float* out, const std::uint32_t* order, std::int64_t n) {
  for (std::int64_t i = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x; i < n; i += gridDim.x * static_cast<std::int64_t>(blockDim.x))
    out[i] = in[order[i]];
}

__global__ void fill_kernel(unsigned* a, std::int64_t n, unsigned v) {
  for (std::int64_t i = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x; i < n; i += gridDim.x * static_cast<std::int64_t>(blockDim.x))
    a[i] = v;
}

__global__ void column_top_kernel(const float* x, const float* y, const float* z, std::int64_t n, float half, int nx, int ny, float dx,
                                  float dy, unsigned* top, unsigned* count) {
  for (std::int64_t i = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x; i < n; i += gridDim.x * static_cast<std::int64_t>(blockDim.x)) {
    int cx = static_cast<int>(floorf(x[i] / dx));
    int cy = static_cast<int>(floorf(y[i] / dy));
    cx = cx < 0 ? 0 : (cx >= nx ? nx - 1 : cx);
    cy = cy < 0 ? 0 : (cy >= ny ? ny - 1 : cy);
    const std::int64_t c = static_cast<std::int64_t>(cy) * nx + cx;
    atomicMax(top + c, physics::ordered_bits(z[i] + half));
    atomicAdd(count + c, 1u);  // integers: the same sum in any order
  }
}

__global__ void top_to_float_kernel(const unsigned* bits, float* top, std::int64_t n) {
  for (std::int64_t i = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x; i < n; i += gridDim.x * static_cast<std::int64_t>(blockDim.x))
    top[i] = physics::from_ordered_bits(bits[i]);
}

/// Step statistics: [0] max |a|^2, [1] max |v|^2 (ordered bits), [2] particles that left, [3] failed index + 1.
__global__ void stats_kernel(const physics::ParticleView v, const std::uint8_t* fate, std::uint8_t* keep, unsigned* stats) {
  for (std::int64_t i = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x; i < v.n; i += gridDim.x * static_cast<std::int64_t>(blockDim.x)) {
    const float a2 = v.ax[i] * v.ax[i] + v.ay[i] * v.ay[i] + v.az[i] * v.az[i];
    atomicMax(stats + 0, physics::ordered_bits(physics::is_finite(a2) ? a2 : 3.0e38f));
    const auto f = static_cast<physics::ParticleFate>(fate[i]);
    keep[i] = f != physics::ParticleFate::Left;
    if (f == physics::ParticleFate::Alive) atomicMax(stats + 1, physics::ordered_bits(v.vx[i] * v.vx[i] + v.vy[i] * v.vy[i] + v.vz[i] * v.vz[i]));
    if (f == physics::ParticleFate::Left) atomicAdd(stats + 2, 1u);
    if (f == physics::ParticleFate::Failed) atomicMax(stats + 3, static_cast<unsigned>(i) + 1u);
  }
}

/// Births of one step, one thread per terrain cell: births[c] particles at offset[c] (exclusive scan),
/// placed exactly as sph::place_births places them on the host, at rest.
__global__ void place_births_kernel(const std::uint32_t* births, const std::uint32_t* offset, physics::BedView b,
                                    physics::BirthPattern pattern, std::int64_t first, float* x, float* y, float* z, float* vx,
                                    float* vy, float* vz) {
  const std::int64_t cells = static_cast<std::int64_t>(b.nx) * b.ny;
  for (std::int64_t c = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x; c < cells; c += gridDim.x * static_cast<std::int64_t>(blockDim.x)) {
    const std::uint32_t count = births[c];
    if (count == 0) continue;
    const int cx = static_cast<int>(c % b.nx), cy = static_cast<int>(c / b.nx);
    const float top = b.column_top[c];  // above datum, -inf where dry
    for (std::uint32_t k = 0; k < count; ++k) {
      const std::int64_t i = first + offset[c] + k;
      physics::birth_position(pattern, b, top, cx, cy, static_cast<std::uint32_t>(c), k, x[i], y[i], z[i]);
      vx[i] = vy[i] = vz[i] = 0.0f;
    }
  }
}

/// Optional per-phase timing (RAINFLOOD_SPH_PROFILE=1): CUDA events between the phases of every
/// step, summed and printed to stderr when the solver goes. Off, it costs nothing.
class PhaseProfile {
public:
  enum Phase { Sort, Save, Tops, Density, Acceleration, Integrate, Stats, Count };
  explicit PhaseProfile(cudaStream_t s) : m_stream(s) {
    const char* env = std::getenv("RAINFLOOD_SPH_PROFILE");
    m_on = env && env[0] == '1';
    if (m_on)
      for (auto& e : m_events) RAINFLOOD_CUDA_CHECK(cudaEventCreate(&e));
  }
  ~PhaseProfile() {
    if (!m_on) return;
    double total = 0;
    for (double t : m_ms) total += t;
    static const char* names[] = {"sort+gather", "save", "column tops", "density", "acceleration", "integrate", "stats+sync"};
    std::fprintf(stderr, "sph cuda profile: %lld steps, %.3f ms per step:", static_cast<long long>(m_steps), m_steps ? total / m_steps : 0.0);
    for (int k = 0; k < Count; ++k) std::fprintf(stderr, " %s %.1f%%", names[k], total > 0 ? 100 * m_ms[k] / total : 0.0);
    std::fprintf(stderr, "\n");
    for (auto& e : m_events) cudaEventDestroy(e);
  }
  /// Marks the start of `phase` (and the end of the one before); mark(Count) ends the step.
  void mark(int phase) {
    if (m_on) RAINFLOOD_CUDA_CHECK(cudaEventRecord(m_events[phase], m_stream));
  }
  /// After the step's synchronisation: adds the phases marked in it.
  void add_step(int first, int last) {
    if (!m_on) return;
    for (int k = first; k < last; ++k) {
      float ms = 0;
      RAINFLOOD_CUDA_CHECK(cudaEventElapsedTime(&ms, m_events[k], m_events[k + 1]));
      m_ms[k] += ms;
    }
    ++m_steps;
  }

private:
  cudaStream_t m_stream;
  bool m_on = false;
  cudaEvent_t m_events[Count + 1] = {};
  double m_ms[Count] = {};
  std::int64_t m_steps = 0;
};

class CudaSolver final : public sph::Solver, public DeviceSphAccess {
public:
  CudaSolver(const terrain::Terrain& t, const sph::SphRun& run, double datum) : Solver(run, datum) {
    m_device = query_device();
    RAINFLOOD_CUDA_CHECK(cudaStreamCreateWithFlags(&m_stream, cudaStreamNonBlocking));
    const core::Grid<float> bed = sph::bed_elevations(t, datum);
    m_nx = bed.nx;
    m_ny = bed.ny;
    m_cell_dx = t.dx;
    m_cell_dy = t.dy;
    m_dx = static_cast<float>(t.dx);
    m_dy = static_cast<float>(t.dy);
    m_bed.upload(bed.data, m_stream);
    m_valid.upload(t.valid.data, m_stream);
    const std::vector<float> manning = sph::manning_per_cell(t);
    if (!manning.empty()) m_manning.upload(manning, m_stream);
    m_profile = std::make_unique<PhaseProfile>(m_stream);
    m_top_bits.resize(bed.size());
    m_top.resize(bed.size());
    m_column_count.resize(bed.size());
    m_stats.resize(4);
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));
  }
  ~CudaSolver() override {
    if (m_stream) cudaStreamDestroy(m_stream);
  }

  [[nodiscard]] std::string backend_name() const override { return "cuda (" + m_device.name + ")"; }

  [[nodiscard]] cudaStream_t device_stream() const override { return m_stream; }
  [[nodiscard]] DeviceParticles device_particles() override { return {m_x.get(), m_y.get(), m_z.get(), m_n}; }

  std::int64_t add_births_on_device(const std::uint32_t* births, std::uint64_t seed, std::uint32_t step) override {
    const std::int64_t cells = static_cast<std::int64_t>(m_nx) * m_ny;
    update_column_top();  // births start on the water there now, as on the host
    // Exclusive offsets by an inclusive scan into [1, cells]; the last entry is the total.
    m_birth_offset.resize(static_cast<std::size_t>(cells) + 1);
    m_birth_offset.zero(m_stream);
    std::size_t bytes = 0;
    RAINFLOOD_CUDA_CHECK(cub::DeviceScan::InclusiveSum(nullptr, bytes, births, m_birth_offset.get() + 1, cells, m_stream));
    grow_keeping(m_temp, bytes, 0, m_stream);
    RAINFLOOD_CUDA_CHECK(cub::DeviceScan::InclusiveSum(m_temp.get(), bytes, births, m_birth_offset.get() + 1, cells, m_stream));
    std::uint32_t total = 0;
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(&total, m_birth_offset.get() + cells, sizeof(total), cudaMemcpyDeviceToHost, m_stream));
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));  // the one host read: how much to grow
    if (total == 0) return 0;
    const std::size_t n = static_cast<std::size_t>(m_n) + total;
    for (int k = 0; k < 6; ++k) grow_keeping(*m_state[k], n, static_cast<std::size_t>(m_n), m_stream);
    const physics::BirthPattern pattern = physics::birth_pattern(m_cell_dx, m_cell_dy, m_run.spacing_m, seed, step);
    place_births_kernel<<<blocks_for(cells), k_block, 0, m_stream>>>(births, m_birth_offset.get(), bed_view(), pattern, m_n, m_x.get(),
                                                                      m_y.get(), m_z.get(), m_vx.get(), m_vy.get(), m_vz.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("place_births_kernel");
    m_n = static_cast<std::int64_t>(n);
    return total;
  }

  void add_particles(const sph::ParticleBatch& b) override {
    const std::size_t add = b.size();
    if (add == 0) return;
    const std::size_t n = static_cast<std::size_t>(m_n) + add;
    const std::vector<float>* host[6] = {&b.x, &b.y, &b.z, &b.vx, &b.vy, &b.vz};
    for (int k = 0; k < 6; ++k) {
      grow_keeping(*m_state[k], n, static_cast<std::size_t>(m_n), m_stream);
      RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(m_state[k]->get() + m_n, host[k]->data(), add * sizeof(float), cudaMemcpyHostToDevice, m_stream));
    }
    // Density and pressure of the new particles read 0 until the next step, as on the CPU: a snapshot
    // taken before it (read_particles) must find them allocated.
    for (auto* d : {&m_rho, &m_p}) {
      grow_keeping(*d, n, static_cast<std::size_t>(m_n), m_stream);
      RAINFLOOD_CUDA_CHECK(cudaMemsetAsync(d->get() + m_n, 0, add * sizeof(float), m_stream));
    }
    m_n = static_cast<std::int64_t>(n);
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));
  }

  sph::StepReport step(double dt) override {
    sph::StepReport r;
    r.dt = dt;
    if (m_n == 0) {
      m_time += dt;
      return r;
    }
    m_profile->mark(PhaseProfile::Sort);
    sort_by_bucket();
    m_profile->mark(PhaseProfile::Save);
    save();
    unsigned failed = 0;
    if (!substep(static_cast<float>(dt), r, true, failed)) {
      const unsigned first = failed;
      restore();
      r = sph::StepReport{};
      r.dt = dt;
      r.retries = 1;
      const float half = static_cast<float>(0.5 * dt);
      if (!substep(half, r, false, failed) || !substep(half, r, false, failed)) {
        restore();
        float fx = 0, fy = 0;
        RAINFLOOD_CUDA_CHECK(cudaMemcpy(&fx, m_saved[0].get() + (first - 1), sizeof(float), cudaMemcpyDeviceToHost));
        RAINFLOOD_CUDA_CHECK(cudaMemcpy(&fy, m_saved[1].get() + (first - 1), sizeof(float), cudaMemcpyDeviceToHost));
        std::ostringstream msg;
        msg << "sph (cuda): particle state became non-finite or a runaway speed at t = " << m_time + dt << " s near x = " << fx
            << " m, y = " << fy << " m (terrain cell " << static_cast<int>(std::floor(fx / m_dx)) << ", "
            << static_cast<int>(std::floor(fy / m_dy)) << "); retrying at dt = " << half
            << " s did not help. Use a smaller sph.cfl or a larger sph.sound_speed_m_s";
        throw sph::NumericalError(msg.str());
      }
    }
    m_time += dt;
    m_outflow += r.outflow;
    return r;
  }

  sph::ParticleSnapshot read_particles() override {
    sph::ParticleSnapshot s;
    std::vector<float>* host[6] = {&s.particles.x, &s.particles.y, &s.particles.z, &s.particles.vx, &s.particles.vy, &s.particles.vz};
    for (int k = 0; k < 6; ++k) download_n(*m_state[k], *host[k]);
    download_n(m_rho, s.density);
    download_n(m_p, s.pressure);
    return s;
  }

  [[nodiscard]] sph::SolverState save_state() const override {
    sph::SolverState st;
    std::vector<float>* host[6] = {&st.particles.x, &st.particles.y, &st.particles.z, &st.particles.vx, &st.particles.vy, &st.particles.vz};
    for (int k = 0; k < 6; ++k) download_n(*m_state[k], *host[k]);
    st.outflow = m_outflow;
    st.time = m_time;
    st.max_speed = m_max_speed;
    st.max_acceleration = m_max_accel;
    return st;
  }

  void restore_state(const sph::SolverState& st) override {
    m_n = 0;
    add_particles(st.particles);
    m_outflow = st.outflow;
    m_time = st.time;
    m_max_speed = st.max_speed;
    m_max_accel = st.max_acceleration;
  }

  void scale_velocities(float keep) override {
    // Rare (relaxation of an initial fill): through the host.
    sph::SolverState st = save_state();
    for (auto* a : {&st.particles.vx, &st.particles.vy, &st.particles.vz})
      for (float& v : *a) v *= keep;
    restore_state(st);
  }

  [[nodiscard]] std::int64_t particle_count() const override { return m_n; }
  [[nodiscard]] std::int64_t outflow_count() const override { return m_outflow; }

  core::Grid<float> column_top() override {
    update_column_top();
    core::Grid<float> out(m_nx, m_ny);
    m_top.download(out.data, m_stream);
    for (auto& v : out.data) v = std::isfinite(v) ? static_cast<float>(v + m_datum) : std::numeric_limits<float>::quiet_NaN();
    return out;
  }

  [[nodiscard]] double stable_dt() const override { return stable_dt_for(m_max_speed, m_max_accel); }

private:
  template <class T>
  void download_n(const DeviceBuffer<T>& b, std::vector<T>& host) const {
    host.resize(static_cast<std::size_t>(m_n));
    if (m_n) RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(host.data(), b.get(), host.size() * sizeof(T), cudaMemcpyDeviceToHost, m_stream));
    RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream));
  }

  void ensure_scratch() {
    const auto n = static_cast<std::size_t>(m_n);
    for (auto* b : {&m_rho, &m_p, &m_inv_rho, &m_p_rho2, &m_ax, &m_ay, &m_az, &m_scratch}) grow_keeping(*b, n, 0, m_stream);
    grow_keeping(m_l, 6 * n, 0, m_stream);
    grow_keeping(m_key, n, 0, m_stream);
    grow_keeping(m_key_sorted, n, 0, m_stream);
    grow_keeping(m_index, n, 0, m_stream);
    grow_keeping(m_order, n, 0, m_stream);
    grow_keeping(m_fate, n, 0, m_stream);
    grow_keeping(m_keep, n, 0, m_stream);
    grow_keeping(m_count, 1, 0, m_stream);
  }

  physics::ParticleView view() {
    return {m_x.get(), m_y.get(), m_z.get(), m_vx.get(), m_vy.get(), m_vz.get(), m_rho.get(), m_p.get(),
            m_ax.get(), m_ay.get(), m_az.get(), m_l.get(), m_inv_rho.get(), m_p_rho2.get(), m_n};
  }
  physics::BedView bed_view() {
    return {m_bed.get(), m_valid.get(), m_top.get(), m_nx, m_ny, m_dx, m_dy, m_column_count.get(),
            m_manning.size() ? m_manning.get() : nullptr};
  }

  void save() {
    for (int k = 0; k < 6; ++k) {
      grow_keeping(m_saved[k], static_cast<std::size_t>(m_n), 0, m_stream);
      RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(m_saved[k].get(), m_state[k]->get(), static_cast<std::size_t>(m_n) * sizeof(float),
                                           cudaMemcpyDeviceToDevice, m_stream));
    }
    m_saved_n = m_n;
  }
  void restore() {
    m_n = m_saved_n;
    for (int k = 0; k < 6; ++k)
      RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(m_state[k]->get(), m_saved[k].get(), static_cast<std::size_t>(m_n) * sizeof(float),
                                           cudaMemcpyDeviceToDevice, m_stream));
  }

  void sort_by_bucket() {
    ensure_scratch();
    const std::uint32_t table = sph::neighbour_table_size(m_n);
    m_mask = table - 1;
    m_offset.resize(table + 2);
    m_offset.zero(m_stream);
    const float inv = static_cast<float>(m_run.neighbour_cells_per_h) / m_run.params.kernel.h;
    bucket_keys_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(m_x.get(), m_y.get(), m_z.get(), m_n, inv, m_mask, m_key.get(),
                                                                   m_index.get(), m_offset.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("bucket_keys_kernel");
    // Offsets: inclusive scan of the counts (offset[b + 1] held bucket b's count).
    std::size_t bytes = 0;
    RAINFLOOD_CUDA_CHECK(cub::DeviceScan::InclusiveSum(nullptr, bytes, m_offset.get(), m_offset.get(), static_cast<int>(table + 2), m_stream));
    grow_keeping(m_temp, bytes, 0, m_stream);
    RAINFLOOD_CUDA_CHECK(cub::DeviceScan::InclusiveSum(m_temp.get(), bytes, m_offset.get(), m_offset.get(), static_cast<int>(table + 2), m_stream));
    // Stable sort of (key, index): ties keep the original order, as the CPU's counting sort does.
    int bits = 1;
    while ((1u << bits) < table && bits < 32) ++bits;
    bytes = 0;
    RAINFLOOD_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, bytes, m_key.get(), m_key_sorted.get(), m_index.get(), m_order.get(),
                                                         m_n, 0, bits, m_stream));
    grow_keeping(m_temp, bytes, 0, m_stream);
    RAINFLOOD_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(m_temp.get(), bytes, m_key.get(), m_key_sorted.get(), m_index.get(),
                                                         m_order.get(), m_n, 0, bits, m_stream));
    for (int k = 0; k < 6; ++k) {
      gather_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(m_state[k]->get(), m_scratch.get(), m_order.get(), m_n);
      RAINFLOOD_CUDA_CHECK_LAUNCH("gather_kernel");
      std::swap(*m_state[k], m_scratch);
    }
  }

  void update_column_top() {
    const std::int64_t cells = static_cast<std::int64_t>(m_nx) * m_ny;
    const unsigned empty = physics::ordered_bits(-std::numeric_limits<float>::infinity());
    fill_kernel<<<blocks_for(cells), k_block, 0, m_stream>>>(m_top_bits.get(), cells, empty);
    RAINFLOOD_CUDA_CHECK_LAUNCH("fill_kernel");
    fill_kernel<<<blocks_for(cells), k_block, 0, m_stream>>>(m_column_count.get(), cells, 0u);
    RAINFLOOD_CUDA_CHECK_LAUNCH("fill_kernel");
    if (m_n)
      column_top_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(m_x.get(), m_y.get(), m_z.get(), m_n, 0.5f * m_run.params.spacing, m_nx,
                                                                    m_ny, m_dx, m_dy, m_top_bits.get(), m_column_count.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("column_top_kernel");
    top_to_float_kernel<<<blocks_for(cells), k_block, 0, m_stream>>>(m_top_bits.get(), m_top.get(), cells);
    RAINFLOOD_CUDA_CHECK_LAUNCH("top_to_float_kernel");
  }

  bool substep(float dt, sph::StepReport& report, bool sorted, unsigned& failed) {
    if (m_n == 0) return true;
    if (!sorted) sort_by_bucket();
    m_profile->mark(PhaseProfile::Tops);
    update_column_top();
    m_profile->mark(PhaseProfile::Density);
    const physics::ParticleView v = view();
    const physics::NeighbourGridView g{m_offset.get(), m_mask, static_cast<float>(m_run.neighbour_cells_per_h) / m_run.params.kernel.h,
                                       m_run.neighbour_cells_per_h};
    const physics::BedView b = bed_view();
    const physics::SphParams p = m_run.params;
    sph_density_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(v, g, b, p);
    RAINFLOOD_CUDA_CHECK_LAUNCH("sph_density_kernel");
    m_profile->mark(PhaseProfile::Acceleration);
    sph_acceleration_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(v, g, b, p);
    RAINFLOOD_CUDA_CHECK_LAUNCH("sph_acceleration_kernel");
    m_profile->mark(PhaseProfile::Integrate);
    sph_integrate_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(v, b, p, dt, m_fate.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("sph_integrate_kernel");
    m_profile->mark(PhaseProfile::Stats);
    m_stats.zero(m_stream);
    stats_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(v, m_fate.get(), m_keep.get(), m_stats.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("stats_kernel");
    std::vector<unsigned> stats;
    m_profile->mark(PhaseProfile::Count);
    m_stats.download(stats, m_stream);  // the step's one synchronisation
    m_profile->add_step(sorted ? PhaseProfile::Sort : PhaseProfile::Tops, PhaseProfile::Count);
    const float a2 = stats[0] ? physics::from_ordered_bits(stats[0]) : 0.0f;
    const float v2 = stats[1] ? physics::from_ordered_bits(stats[1]) : 0.0f;
    if (stats[3] != 0 || !(a2 < 1.0e38f)) {
      failed = stats[3] ? stats[3] : 1u;
      return false;
    }
    if (stats[2] > 0) compact();
    report.outflow += stats[2];
    // Single-precision roots, as the CPU backend takes them: the stable step must round the same.
    m_max_speed = std::sqrt(v2);
    m_max_accel = std::sqrt(a2);
    report.max_speed = static_cast<float>(m_max_speed);
    report.max_acceleration = std::max(report.max_acceleration, static_cast<float>(m_max_accel));
    return true;
  }

  /// Stream compaction of the particles still inside (stable, as on the CPU).
  void compact() {
    std::size_t bytes = 0;
    RAINFLOOD_CUDA_CHECK(cub::DeviceSelect::Flagged(nullptr, bytes, m_x.get(), m_keep.get(), m_scratch.get(), m_count.get(), m_n, m_stream));
    grow_keeping(m_temp, bytes, 0, m_stream);
    for (int k = 0; k < 6; ++k) {
      RAINFLOOD_CUDA_CHECK(cub::DeviceSelect::Flagged(m_temp.get(), bytes, m_state[k]->get(), m_keep.get(), m_scratch.get(), m_count.get(),
                                                      m_n, m_stream));
      std::swap(*m_state[k], m_scratch);
    }
    std::vector<int> count;
    m_count.download(count, m_stream);
    m_n = count[0];
  }

  DeviceInfo m_device;
  cudaStream_t m_stream = nullptr;
  std::unique_ptr<PhaseProfile> m_profile;
  int m_nx = 0, m_ny = 0;
  float m_dx = 1, m_dy = 1;
  double m_cell_dx = 1, m_cell_dy = 1;  ///< [m], as the host births take them
  std::int64_t m_n = 0, m_saved_n = 0;
  DeviceBuffer<float> m_x, m_y, m_z, m_vx, m_vy, m_vz;
  DeviceBuffer<float>* m_state[6] = {&m_x, &m_y, &m_z, &m_vx, &m_vy, &m_vz};
  DeviceBuffer<float> m_saved[6];
  DeviceBuffer<float> m_rho, m_p, m_inv_rho, m_p_rho2, m_ax, m_ay, m_az, m_l, m_scratch;
  DeviceBuffer<std::uint32_t> m_key, m_key_sorted, m_index, m_order, m_offset, m_birth_offset;
  DeviceBuffer<std::uint8_t> m_fate, m_keep;
  DeviceBuffer<int> m_count;
  DeviceBuffer<unsigned char> m_temp;
  DeviceBuffer<float> m_bed, m_top;
  DeviceBuffer<std::uint8_t> m_valid;
  DeviceBuffer<unsigned> m_top_bits, m_stats;
  DeviceBuffer<std::uint32_t> m_column_count;  ///< particles per terrain cell (the friction's depth)
  DeviceBuffer<float> m_manning;                ///< Manning's n per terrain cell, or empty: the config's
  std::uint32_t m_mask = 0;
  std::int64_t m_outflow = 0;
  double m_max_speed = 0, m_max_accel = 0;
};

}  // namespace

std::unique_ptr<sph::Solver> make_cuda_sph_solver(const terrain::Terrain& terrain, const sph::SphConfig& config) {
  if (!query_device().available) throw BackendUnavailable("cuda sph: " + query_device().why_unavailable);
  return std::make_unique<CudaSolver>(terrain, sph::make_sph_run(config), sph::terrain_datum(terrain));
}

}  // namespace rainflood::cuda
