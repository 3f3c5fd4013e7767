// The CUDA backend of the shallow-water SPH engine (issue 18). The particles, the neighbour grid, the
// rain as mass, the splitting and merging, the footprints and the depth map stay on the device; the
// per-particle physics is physics/shallow_passes.hpp, the same functions the CPU backend calls.
//
// One step: a stable radix sort by neighbour cell (CUB, keyed as the CPU's counting sort, so the
// neighbours are visited in the CPU's order), depth, cell maxima of h, forces, kick and drift, merge,
// compaction (CUB scan), split; one host synchronisation at the end for the step's statistics.
//
// Where it differs from the CPU backend, and why:
// - Merging is the CPU's parallel matching: a crowded particle claims its nearest neighbour (atomicMin,
//   so the lowest index wins), and merges when nobody claims it in turn (or the claim is mutual and it
//   has the lower index). The CPU sorts within a neighbour cell in a canonical order (so that MPI ranks
//   sum in one order), this backend in its own stable order: the sums round apart, and depths agree to a
//   tolerance.
// - A particle that takes rain from its own cell and from cells under its footprint in one call is
//   scaled once by its total (the CPU scales per share): the same volume, velocities equal to rounding.
// Results are deterministic: integer atomics and minima only, gathers in sorted order.
#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cuda_backend.hpp"
#include "cuda_check.cuh"
#include "grid_stride.cuh"
#include "device_buffer.cuh"
#include "physics/ordered_float.hpp"
#include "physics/shallow_passes.hpp"
#include "shallow/shallow_solver.hpp"

namespace rainflood::cuda {

namespace {

using physics::VolumeCount;
using physics::VolumeTotal;
using ull = unsigned long long;
static_assert(sizeof(ull) == sizeof(VolumeCount));


/// The step's statistics, on the device; the host reads them once per step.
struct StepStats {
  ull outflow;           ///< counts that left through open boundaries this step
  unsigned left;         ///< particles that left
  unsigned merges;
  unsigned kept;         ///< particles after the merge and the outflow
  unsigned splits;
  unsigned bad;          ///< 1 if a velocity or position became non-finite
  unsigned vmax_bits, dmax_bits;  ///< ordered bits of the largest speed and depth
  unsigned h_bits;       ///< ordered bits of the largest h after the split (the next sort's cell size)
  unsigned h_top_bits;   ///< ordered bits of the largest h of the depth pass (the force pass's reach)
  unsigned dt_bits;      ///< ordered bits of the smallest stable step
  unsigned too_full;     ///< rain would push a particle past the volume cap
  unsigned births;       ///< cells that give birth this call
  unsigned splat_top_bits;  ///< ordered bits of the depth map's largest splat smoothing length
};

// --- sort ------------------------------------------------------------------------------------------
__global__ void keys_kernel(const float* x, const float* y, std::int64_t n, physics::ShallowNeighbours nb, std::uint32_t* key,
                            std::uint32_t* index, std::uint32_t* counts) {
  RAINFLOOD_GRID_STRIDE(i, n) {
    const std::uint32_t k = nb.cell_of(x[i], y[i]);
    key[i] = k;
    index[i] = static_cast<std::uint32_t>(i);
    atomicAdd(counts + k, 1u);
  }
}

// --- passes ----------------------------------------------------------------------------------------
__global__ void depth_kernel(physics::ShallowParticlesView p, physics::ShallowNeighbours nb, physics::ShallowTerrainView t,
                             physics::ShallowParams prm, physics::ShallowPassParams pp) {
  RAINFLOOD_GRID_STRIDE(i, p.n) physics::shallow_depth(p, nb, t, prm, pp, i);
}

/// The largest h per neighbour cell, and over all (the force pass's reach).
__global__ void cell_h_kernel(const float* h, const std::uint32_t* start, std::int64_t cells, float* cell_h, StepStats* stats) {
  RAINFLOOD_GRID_STRIDE(c, cells) {
    float m = 0;
    for (std::uint32_t j = start[c]; j < start[c + 1]; ++j) m = fmaxf(m, h[j]);
    cell_h[c] = m;
    if (m > 0) atomicMax(&stats->h_top_bits, physics::ordered_bits(m));
  }
}

__global__ void force_kernel(physics::ShallowParticlesView p, physics::ShallowNeighbours nb, physics::ShallowTerrainView t,
                             physics::ShallowParams prm, physics::ShallowPassParams pp, const StepStats* stats) {
  pp.h_top = physics::from_ordered_bits(stats->h_top_bits);
  RAINFLOOD_GRID_STRIDE(i, p.n) physics::shallow_force(p, nb, t, prm, pp, i);
}

__global__ void integrate_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, physics::ShallowParams prm, float dt,
                                 std::uint8_t* gone, StepStats* stats) {
  RAINFLOOD_GRID_STRIDE(i, p.n) {
    const physics::ShallowMove m = physics::shallow_kick_drift(p, t, prm, dt, i);
    gone[i] = m.leaving ? 1 : 0;
    if (!m.finite) stats->bad = 1;
    if (m.leaving) {
      atomicAdd(&stats->outflow, static_cast<ull>(p.volume[i]));
      atomicAdd(&stats->left, 1u);
    }
    atomicMax(&stats->vmax_bits, physics::ordered_bits(sqrtf(p.u[i] * p.u[i] + p.v[i] * p.v[i])));
    atomicMax(&stats->dmax_bits, physics::ordered_bits(p.d[i]));
  }
}

// --- merge: a parallel matching ---------------------------------------------------------------------
__global__ void merge_claim_kernel(physics::ShallowParticlesView p, physics::ShallowNeighbours nb, const std::uint8_t* gone, float a_min,
                                   float resolution, std::uint32_t* partner, std::uint32_t* claim) {
  RAINFLOOD_GRID_STRIDE(i, p.n) {
    std::uint32_t j = physics::k_no_shallow_particle;
    if (!gone[i] && p.area[i] < a_min) j = physics::shallow_merge_partner(p, nb, gone, resolution, i);
    partner[i] = j;
    if (j != physics::k_no_shallow_particle) atomicMin(claim + j, static_cast<std::uint32_t>(i));
  }
}

/// i absorbs its partner j when i is j's lowest claimant and nobody claims i (or only j does, and i is
/// the lower index). j's state is read, never written, in this kernel: j absorbs nobody, as it is claimed.
__global__ void merge_apply_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, const std::uint32_t* partner,
                                   const std::uint32_t* claim, std::uint8_t* merged, StepStats* stats) {
  RAINFLOOD_GRID_STRIDE(i, p.n) {
    const std::uint32_t j = partner[i];
    if (j == physics::k_no_shallow_particle || claim[j] != static_cast<std::uint32_t>(i)) continue;
    const std::uint32_t mine = claim[i];
    if (mine != physics::k_no_shallow_particle && !(mine == j && static_cast<std::uint32_t>(i) < j)) continue;
    if (!physics::shallow_merge_into(p, t, i, j)) continue;
    merged[j] = 1;
    atomicAdd(&stats->merges, 1u);
  }
}

__global__ void keep_flags_kernel(const std::uint8_t* gone, const std::uint8_t* merged, std::int64_t n, std::uint32_t* keep) {
  RAINFLOOD_GRID_STRIDE(i, n) keep[i] = (gone[i] || merged[i]) ? 0u : 1u;
}

/// Particle arrays: the live set and its double.
struct ParticleArrays {
  DeviceBuffer<float> x, y, u, v, d, h, area, ax, ay;
  DeviceBuffer<VolumeCount> volume;
  physics::ShallowParticlesView view(std::int64_t n) {
    return {x.get(), y.get(), u.get(), v.get(), d.get(), h.get(), area.get(), ax.get(), ay.get(), volume.get(), n};
  }
  /// Every array to at least n elements, keeping the first `keep`.
  void grow(std::size_t n, std::size_t keep, cudaStream_t s) {
    for (auto* b : {&x, &y, &u, &v, &d, &h, &area, &ax, &ay}) grow_keeping(*b, n, keep, s);
    grow_keeping(volume, n, keep, s);
  }
};

__global__ void compact_kernel(physics::ShallowParticlesView in, physics::ShallowParticlesView out, const std::uint32_t* keep,
                               const std::uint32_t* offset) {
  RAINFLOOD_GRID_STRIDE(i, in.n) if (keep[i]) physics::shallow_copy_particle(in, i, out, offset[i]);
}

__global__ void gather_all_kernel(physics::ShallowParticlesView in, physics::ShallowParticlesView out, const std::uint32_t* order) {
  RAINFLOOD_GRID_STRIDE(k, in.n) physics::shallow_copy_particle(in, order[k], out, k);
}

/// Split flags over the kept particles (their count in stats->kept), and the largest h after the split.
__global__ void split_flags_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, float a_max, VolumeCount min_volume,
                                   std::int64_t bound, std::uint32_t* flag, StepStats* stats) {
  const std::int64_t n = stats->kept;
  RAINFLOOD_GRID_STRIDE(i, bound) {
    if (i >= n) {
      flag[i] = 0;
      continue;
    }
    const bool s = physics::shallow_wants_split(p, t, a_max, min_volume, i);
    flag[i] = s ? 1u : 0u;
    atomicMax(&stats->h_bits, physics::ordered_bits(s ? physics::k_split_h_ratio * p.h[i] : p.h[i]));
  }
}

__global__ void split_kernel(physics::ShallowParticlesView p, const std::uint32_t* flag, const std::uint32_t* offset) {
  RAINFLOOD_GRID_STRIDE(i, p.n) {
    if (flag[i]) physics::shallow_split(p, i, p.n + 6 * static_cast<std::int64_t>(offset[i]));
  }
}

__global__ void stable_dt_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, physics::ShallowParams prm, float cfl,
                                 StepStats* stats) {
  RAINFLOOD_GRID_STRIDE(i, p.n) atomicMin(&stats->dt_bits, physics::ordered_bits(physics::shallow_particle_dt(p, t, prm, cfl, i)));
}

// --- surfaces, footprints, rain ---------------------------------------------------------------------
__global__ void surface_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, float* eta) {
  RAINFLOOD_GRID_STRIDE(i, p.n) eta[i] = p.d[i] + t.bed_at(p.x[i], p.y[i]);
}

/// The nearest footprint per DEM cell: the minimum of (r2 bits << 32 | index), so ties go to the lower
/// index, as on the CPU.
__global__ void cover_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, const float* eta, ull* cover) {
  RAINFLOOD_GRID_STRIDE(i, p.n) {
    physics::for_footprint_cells(p, t, eta[i], i, [&](std::int64_t c, float r2) {
      const unsigned bits = __float_as_uint(r2);
      atomicMin(cover + c, (static_cast<ull>(bits) << 32) | static_cast<ull>(i));
    });
  }
}

__global__ void wet_from_particles_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, std::uint8_t* wet) {
  RAINFLOOD_GRID_STRIDE(i, p.n) wet[t.cell_of(p.x[i], p.y[i])] = 1;
}

__global__ void wet_from_cover_kernel(const ull* cover, std::int64_t cells, std::uint8_t* wet) {
  RAINFLOOD_GRID_STRIDE(c, cells) if (cover[c] != ~0ull) wet[c] = 1;
}

__global__ void rain_count_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, const VolumeCount* add,
                                  std::uint32_t* count, std::uint32_t* first) {
  RAINFLOOD_GRID_STRIDE(i, p.n) {
    const std::int64_t c = t.cell_of(p.x[i], p.y[i]);
    if (add[c] == 0) continue;
    atomicAdd(count + c, 1u);
    atomicMin(first + c, static_cast<std::uint32_t>(i));
  }
}

/// Equal shares of a cell's volume to the particles whose centres lie in it (the first takes the remainder).
__global__ void rain_share_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, const VolumeCount* add,
                                  const std::uint32_t* count, const std::uint32_t* first, ull* mine) {
  RAINFLOOD_GRID_STRIDE(i, p.n) {
    const std::int64_t c = t.cell_of(p.x[i], p.y[i]);
    const VolumeCount a = add[c];
    if (a == 0) {
      mine[i] = 0;
      continue;
    }
    const VolumeCount share = a / count[c];
    mine[i] = share + (first[c] == static_cast<std::uint32_t>(i) ? a - share * count[c] : 0);
  }
}

/// A cell with water, no particle centre, but under a footprint: its volume to the footprint's owner.
/// Else, a birth flag.
__global__ void rain_cover_kernel(const VolumeCount* add, const std::uint32_t* count, const ull* cover, std::int64_t cells, ull* mine,
                                  std::uint32_t* birth) {
  RAINFLOOD_GRID_STRIDE(c, cells) {
    birth[c] = 0;
    if (add[c] == 0 || count[c] > 0) continue;
    if (cover[c] != ~0ull)
      atomicAdd(mine + static_cast<std::uint32_t>(cover[c] & 0xffffffffull), static_cast<ull>(add[c]));
    else
      birth[c] = 1;
  }
}

/// Rain brings no horizontal momentum: the column slows as it gains mass.
__global__ void rain_take_kernel(physics::ShallowParticlesView p, const ull* mine, StepStats* stats) {
  RAINFLOOD_GRID_STRIDE(i, p.n) {
    const VolumeCount add = mine[i];
    if (add == 0) continue;
    if (p.volume[i] > physics::k_particle_volume_cap - add) {
      stats->too_full = 1;
      continue;
    }
    const double keep = static_cast<double>(p.volume[i]) / static_cast<double>(p.volume[i] + add);
    p.u[i] = static_cast<float>(p.u[i] * keep);
    p.v[i] = static_cast<float>(p.v[i] * keep);
    p.d[i] = static_cast<float>(p.d[i] / keep);
    p.volume[i] += add;
  }
}

__global__ void births_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, const VolumeCount* add,
                              const std::uint32_t* birth, const std::uint32_t* offset, std::int64_t cells, float cell_area, float h_birth) {
  RAINFLOOD_GRID_STRIDE(c, cells) {
    if (!birth[c]) continue;
    const std::int64_t i = p.n + offset[c];
    const int ix = static_cast<int>(c % t.nx), iy = static_cast<int>(c / t.nx);
    p.x[i] = (static_cast<float>(ix) + 0.5f) * t.dx;
    p.y[i] = (static_cast<float>(iy) + 0.5f) * t.dy;
    p.u[i] = p.v[i] = 0.0f;
    p.volume[i] = add[c];
    p.d[i] = static_cast<float>(add[c]) * physics::k_volume_unit_f / cell_area;
    p.h[i] = h_birth;
    p.area[i] = 0.0f;
    p.ax[i] = p.ay[i] = 0.0f;
  }
}

// --- depth map ---------------------------------------------------------------------------------------
__global__ void splat_norm_kernel(physics::ShallowParticlesView p, physics::ShallowTerrainView t, const float* eta, float splat_h_min,
                                  float* norm) {
  RAINFLOOD_GRID_STRIDE(i, p.n) norm[i] = physics::shallow_splat_norm(p, t, eta[i], fmaxf(p.h[i], splat_h_min), i);
}

__global__ void bin_reach_kernel(const float* h, const std::uint32_t* start, std::int64_t cells, float splat_h_min, float* reach,
                                 unsigned* top_bits) {
  RAINFLOOD_GRID_STRIDE(c, cells) {
    float r = 0;
    for (std::uint32_t j = start[c]; j < start[c + 1]; ++j) r = fmaxf(r, 2.0f * fmaxf(h[j], splat_h_min));
    reach[c] = r;
    atomicMax(top_bits, physics::ordered_bits(fmaxf(splat_h_min, 0.5f * r)));
  }
}

__global__ void splat_cell_kernel(physics::ShallowParticlesView p, physics::ShallowNeighbours nb, physics::ShallowTerrainView t,
                                  const float* eta, const float* norm, const float* reach, float splat_h_min, const unsigned* top_bits,
                                  float cell_area, float* depth, float* speed) {
  const float reach_top = 2.0f * physics::from_ordered_bits(*top_bits);
  const std::int64_t cells = static_cast<std::int64_t>(t.nx) * t.ny;
  RAINFLOOD_GRID_STRIDE(c, cells) {
    if (!t.valid[c]) {
      depth[c] = speed[c] = 0.0f;
      continue;
    }
    double vol = 0, mom = 0;
    physics::shallow_splat_cell(p, nb, t, eta, norm, reach, splat_h_min, reach_top, c, vol, mom);
    speed[c] = vol > 0 ? static_cast<float>(mom / vol) : 0.0f;
    depth[c] = static_cast<float>(vol / cell_area);
  }
}

class CudaShallowSolver final : public shallow::Solver {
public:
  CudaShallowSolver(const terrain::Terrain& t, const shallow::ShallowConfig& c)
      : m_config(c), m_k(shallow::solver_constants(t, c)), m_p(m_k.params) {
    m_device = query_device();
    RAINFLOOD_CUDA_CHECK(cudaStreamCreateWithFlags(&m_stream, cudaStreamNonBlocking));
    m_cells = static_cast<std::int64_t>(m_p.nx) * m_p.ny;
    m_bed.upload(sph::bed_elevations(t, 0.0).data, m_stream);
    m_valid.upload(t.valid.data, m_stream);
    m_near_wall.upload(shallow::near_nodata_walls(t.valid, c.nodata_open, m_k.h_max, m_p.cell_dx, m_p.cell_dy).data, m_stream);
    const std::vector<float> manning = sph::manning_per_cell(t);
    if (!manning.empty()) m_manning.upload(manning, m_stream);
    m_stats.resize(1);
    m_cell_scratch64.resize(static_cast<std::size_t>(m_cells));
    m_cover.resize(static_cast<std::size_t>(m_cells));
    m_depth.resize(static_cast<std::size_t>(m_cells));
    m_speed.resize(static_cast<std::size_t>(m_cells));
    m_wet.resize(static_cast<std::size_t>(m_cells));
    m_cell_count.resize(static_cast<std::size_t>(m_cells));
    m_cell_first.resize(static_cast<std::size_t>(m_cells));
    m_birth.resize(static_cast<std::size_t>(m_cells));
    m_birth_offset.resize(static_cast<std::size_t>(m_cells) + 1);
    sync();
  }
  ~CudaShallowSolver() override {
    if (m_stream) cudaStreamDestroy(m_stream);
  }

  [[nodiscard]] std::string backend_name() const override { return "cuda (" + m_device.name + ")"; }

  void add_particles(const shallow::Particles& b) override {
    invalidate();
    if (b.size() == 0) return;
    const shallow::Particles in = shallow::prepared_particles(b, m_k);
    for (std::size_t k = 0; k < in.size(); ++k) {
      m_h_sort = std::max(m_h_sort, in.h[k]);
      m_held += in.volume[k];
    }
    append(in, std::vector<float>(in.size(), 0.0f), std::vector<float>(in.size(), 0.0f));
  }

  [[nodiscard]] double stable_dt() override {
    if (m_n == 0) return 60.0;
    StepStats s{};
    s.dt_bits = physics::ordered_bits(std::numeric_limits<float>::infinity());
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(m_stats.get(), &s, sizeof s, cudaMemcpyHostToDevice, m_stream));
    stable_dt_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), terrain_view(), m_p, static_cast<float>(m_config.cfl), m_stats.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("stable_dt_kernel");
    s = read_stats();
    const float dt = physics::from_ordered_bits(s.dt_bits);
    return std::isfinite(dt) ? static_cast<double>(dt) : 60.0;
  }

  shallow::StepReport step(double dt_d) override {
    invalidate();
    shallow::StepReport r;
    r.dt = dt_d;
    if (m_n > 0) run_step(static_cast<float>(dt_d), r);
    m_time += dt_d;
    ++m_steps;
    return r;
  }

  [[nodiscard]] core::Grid<std::uint8_t> wet_cells() override {
    refresh_cover();
    m_wet.zero(m_stream);
    if (m_n) {
      wet_from_particles_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), terrain_view(), m_wet.get());
      RAINFLOOD_CUDA_CHECK_LAUNCH("wet_from_particles_kernel");
      wet_from_cover_kernel<<<blocks_for(m_cells), k_block, 0, m_stream>>>(m_cover.get(), m_cells, m_wet.get());
      RAINFLOOD_CUDA_CHECK_LAUNCH("wet_from_cover_kernel");
    }
    core::Grid<std::uint8_t> wet(m_p.nx, m_p.ny, 0);
    m_wet.download(wet.data, m_stream);
    return wet;
  }

  void add_cell_volume(const core::Grid<VolumeCount>& volume) override {
    refresh_cover();  // the footprints of the particles as wet_cells() saw them
    VolumeTotal total = 0;
    for (VolumeCount v : volume.data) total += v;
    if (total == 0) return;
    m_cell_scratch64.upload(volume.data, m_stream);
    const VolumeCount* add = m_cell_scratch64.get();
    m_cell_count.zero(m_stream);
    RAINFLOOD_CUDA_CHECK(cudaMemsetAsync(m_cell_first.get(), 0xff, static_cast<std::size_t>(m_cells) * sizeof(std::uint32_t), m_stream));
    StepStats s{};
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(m_stats.get(), &s, sizeof s, cudaMemcpyHostToDevice, m_stream));
    ensure_scratch(static_cast<std::size_t>(m_n));
    if (m_n) {
      rain_count_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), terrain_view(), add, m_cell_count.get(), m_cell_first.get());
      RAINFLOOD_CUDA_CHECK_LAUNCH("rain_count_kernel");
      rain_share_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), terrain_view(), add, m_cell_count.get(), m_cell_first.get(),
                                                                    reinterpret_cast<ull*>(m_rain.get()));
      RAINFLOOD_CUDA_CHECK_LAUNCH("rain_share_kernel");
    }
    rain_cover_kernel<<<blocks_for(m_cells), k_block, 0, m_stream>>>(add, m_cell_count.get(), m_cover.get(), m_cells,
                                                                      reinterpret_cast<ull*>(m_rain.get()), m_birth.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("rain_cover_kernel");
    if (m_n) {
      rain_take_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), reinterpret_cast<const ull*>(m_rain.get()), m_stats.get());
      RAINFLOOD_CUDA_CHECK_LAUNCH("rain_take_kernel");
    }
    const std::uint32_t born = exclusive_scan(m_birth.get(), m_birth_offset.get(), m_cells);
    s = read_stats();
    if (s.too_full) {
      invalidate();
      throw shallow::NumericalError(shallow::particle_cap_message(m_time, m_k.resolution));
    }
    m_held += total;
    if (born) {
      const std::size_t n = static_cast<std::size_t>(m_n) + born;
      grow_state(n);
      births_kernel<<<blocks_for(m_cells), k_block, 0, m_stream>>>(view(), terrain_view(), add, m_birth.get(), m_birth_offset.get(), m_cells,
                                                                    m_k.cell_area, m_k.h_birth);
      RAINFLOOD_CUDA_CHECK_LAUNCH("births_kernel");
      m_h_sort = std::max(m_h_sort, m_k.h_birth);
      m_n = static_cast<std::int64_t>(n);
    }
    sync();
    invalidate();
  }

  [[nodiscard]] core::Grid<float> depth_map() override {
    refresh_maps();
    return m_depth_host;
  }
  [[nodiscard]] core::Grid<float> speed_map() override {
    refresh_maps();
    return m_speed_host;
  }

  [[nodiscard]] const shallow::Particles& particles() override {
    download_particles(m_host);
    return m_host;
  }
  [[nodiscard]] std::int64_t particle_count() const override { return m_n; }
  [[nodiscard]] VolumeTotal held() const override { return m_held; }
  [[nodiscard]] VolumeTotal outflow() const override { return m_outflow; }
  [[nodiscard]] double time() const override { return m_time; }
  [[nodiscard]] std::int64_t splits() const override { return m_splits; }
  [[nodiscard]] std::int64_t merges() const override { return m_merges; }
  [[nodiscard]] VolumeCount birth_volume() const override { return m_k.birth_volume; }
  [[nodiscard]] double resolution_m() const override { return m_k.resolution; }

  [[nodiscard]] shallow::SolverState save_state() const override {
    shallow::SolverState s;
    download(m_a.ax, s.ax);
    download(m_a.ay, s.ay);
    download_particles(s.particles);  // synchronises
    s.outflow = m_outflow;
    s.time = m_time;
    s.steps = m_steps;
    s.splits = m_splits;
    s.merges = m_merges;
    return s;
  }

  void restore_state(const shallow::SolverState& s) override {
    invalidate();
    m_n = 0;
    m_h_sort = 0;
    for (float h : s.particles.h) m_h_sort = std::max(m_h_sort, h);
    std::vector<float> ax = s.ax, ay = s.ay;
    ax.resize(s.particles.size(), 0.0f);
    ay.resize(s.particles.size(), 0.0f);
    append(s.particles, ax, ay);
    m_outflow = s.outflow;
    m_time = s.time;
    m_steps = s.steps;
    m_splits = s.splits;
    m_merges = s.merges;
    m_held = s.particles.total_volume();
  }

private:
  // --- views ---------------------------------------------------------------------------------------
  physics::ShallowParticlesView view() { return m_a.view(m_n); }
  physics::ShallowTerrainView terrain_view() const {
    return {m_bed.get(), m_valid.get(), m_near_wall.get(), m_manning.size() ? m_manning.get() : nullptr, m_p.nx, m_p.ny,
            m_p.cell_dx, m_p.cell_dy, m_p.edges_open, m_p.nodata_open};
  }
  physics::ShallowNeighbours neighbours() const {
    return {m_start.get(), m_cell_h.get(), m_nb_size, m_nbx, m_nby, m_k.width, m_k.height};
  }

  void sync() const { RAINFLOOD_CUDA_CHECK(cudaStreamSynchronize(m_stream)); }
  StepStats read_stats() {
    StepStats s{};
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(&s, m_stats.get(), sizeof s, cudaMemcpyDeviceToHost, m_stream));
    sync();
    return s;
  }
  void invalidate() {
    m_maps_fresh = false;
    m_cover_fresh = false;
  }

  /// Queues the copy of the first m_n elements; the caller synchronises.
  template <class T>
  void download(const DeviceBuffer<T>& b, std::vector<T>& host) const {
    host.resize(static_cast<std::size_t>(m_n));
    if (m_n) RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(host.data(), b.get(), host.size() * sizeof(T), cudaMemcpyDeviceToHost, m_stream));
  }
  void download_particles(shallow::Particles& out) const {
    download(m_a.x, out.x);
    download(m_a.y, out.y);
    download(m_a.u, out.u);
    download(m_a.v, out.v);
    download(m_a.d, out.d);
    download(m_a.h, out.h);
    download(m_a.volume, out.volume);
    sync();
  }

  void grow_state(std::size_t n) { m_a.grow(n, static_cast<std::size_t>(m_n), m_stream); }
  void ensure_scratch(std::size_t n) {
    m_b.grow(n, 0, m_stream);
    for (auto* b : {&m_eta, &m_norm}) grow_keeping(*b, n, 0, m_stream);
    for (auto* b : {&m_key, &m_key_sorted, &m_index, &m_order, &m_partner, &m_claim, &m_keep, &m_offset}) grow_keeping(*b, n + 1, 0, m_stream);
    grow_keeping(m_gone, n, 0, m_stream);
    grow_keeping(m_merged, n, 0, m_stream);
    grow_keeping(m_rain, n, 0, m_stream);
  }

  template <class T>
  void put(DeviceBuffer<T>& b, const std::vector<T>& host) {
    if (!host.empty())
      RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(b.get() + m_n, host.data(), host.size() * sizeof(T), cudaMemcpyHostToDevice, m_stream));
  }
  /// Appends host particles (d and h set) with their accelerations.
  void append(const shallow::Particles& in, const std::vector<float>& ax, const std::vector<float>& ay) {
    const std::size_t n = static_cast<std::size_t>(m_n) + in.size();
    grow_state(n);
    put(m_a.x, in.x);
    put(m_a.y, in.y);
    put(m_a.u, in.u);
    put(m_a.v, in.v);
    put(m_a.d, in.d);
    put(m_a.h, in.h);
    put(m_a.volume, in.volume);
    put(m_a.ax, ax);
    put(m_a.ay, ay);
    if (!in.x.empty()) RAINFLOOD_CUDA_CHECK(cudaMemsetAsync(m_a.area.get() + m_n, 0, in.size() * sizeof(float), m_stream));
    m_n = static_cast<std::int64_t>(n);
    sync();  // the host vectors may go
  }

  /// out[k] = sum of in[< k] for k in [0, n], on the device.
  void exclusive_scan_on_device(const std::uint32_t* in, std::uint32_t* out, std::int64_t n) {
    RAINFLOOD_CUDA_CHECK(cudaMemsetAsync(out, 0, sizeof(std::uint32_t), m_stream));
    std::size_t bytes = 0;
    RAINFLOOD_CUDA_CHECK(cub::DeviceScan::InclusiveSum(nullptr, bytes, in, out + 1, n, m_stream));
    grow_keeping(m_temp, bytes, 0, m_stream);
    RAINFLOOD_CUDA_CHECK(cub::DeviceScan::InclusiveSum(m_temp.get(), bytes, in, out + 1, n, m_stream));
  }
  /// The same, and returns out[n] (a host read).
  std::uint32_t exclusive_scan(const std::uint32_t* in, std::uint32_t* out, std::int64_t n) {
    exclusive_scan_on_device(in, out, n);
    std::uint32_t total = 0;
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(&total, out + n, sizeof total, cudaMemcpyDeviceToHost, m_stream));
    sync();
    return total;
  }

  // --- sort ------------------------------------------------------------------------------------------
  void sort_and_bin() {
    m_cover_fresh = false;  // the owners are particle indices, which the sort permutes
    const shallow::NeighbourCells cells_now = neighbour_cells_for(m_h_sort, m_k);
    m_nb_size = cells_now.size;
    m_nbx = cells_now.nx;
    m_nby = cells_now.ny;
    const std::int64_t cells = static_cast<std::int64_t>(m_nbx) * m_nby;
    m_nb_cells = cells;
    const auto n = static_cast<std::size_t>(m_n);
    ensure_scratch(n);
    grow_keeping(m_start, static_cast<std::size_t>(cells) + 1, 0, m_stream);
    grow_keeping(m_counts, static_cast<std::size_t>(cells), 0, m_stream);
    grow_keeping(m_cell_h, static_cast<std::size_t>(cells), 0, m_stream);
    grow_keeping(m_bin_reach, static_cast<std::size_t>(cells), 0, m_stream);
    RAINFLOOD_CUDA_CHECK(cudaMemsetAsync(m_counts.get(), 0, static_cast<std::size_t>(cells) * sizeof(std::uint32_t), m_stream));
    keys_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(m_a.x.get(), m_a.y.get(), m_n, neighbours(), m_key.get(), m_index.get(),
                                                           m_counts.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("keys_kernel");
    exclusive_scan_on_device(m_counts.get(), m_start.get(), cells);
    int bits = 1;
    while (bits < 32 && (std::int64_t{1} << bits) < cells) ++bits;
    std::size_t bytes = 0;
    RAINFLOOD_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, bytes, m_key.get(), m_key_sorted.get(), m_index.get(), m_order.get(),
                                                         m_n, 0, bits, m_stream));
    grow_keeping(m_temp, bytes, 0, m_stream);
    RAINFLOOD_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(m_temp.get(), bytes, m_key.get(), m_key_sorted.get(), m_index.get(),
                                                         m_order.get(), m_n, 0, bits, m_stream));
    gather_all_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(m_a.view(m_n), m_b.view(m_n), m_order.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("gather_all_kernel");
    std::swap(m_a, m_b);
  }

  void run_step(float dt, shallow::StepReport& r) {
    sort_and_bin();
    StepStats s{};
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(m_stats.get(), &s, sizeof s, cudaMemcpyHostToDevice, m_stream));
    const physics::ShallowPassParams pp{m_k.lattice_norm, m_k.separating_share, m_nb_size, 0.0f};
    depth_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), neighbours(), terrain_view(), m_p, pp);
    RAINFLOOD_CUDA_CHECK_LAUNCH("depth_kernel");
    cell_h_kernel<<<blocks_for(m_nb_cells), k_block, 0, m_stream>>>(m_a.h.get(), m_start.get(), m_nb_cells, m_cell_h.get(), m_stats.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("cell_h_kernel");
    force_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), neighbours(), terrain_view(), m_p, pp, m_stats.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("force_kernel");
    integrate_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), terrain_view(), m_p, dt, m_gone.get(), m_stats.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("integrate_kernel");
    // Merge, then drop the merged and the departed.
    const float res2 = m_k.resolution * m_k.resolution;
    const float a_min = static_cast<float>(m_config.merge_area) * res2;
    const float a_max = static_cast<float>(m_config.split_area) * res2;
    RAINFLOOD_CUDA_CHECK(cudaMemsetAsync(m_claim.get(), 0xff, static_cast<std::size_t>(m_n) * sizeof(std::uint32_t), m_stream));
    RAINFLOOD_CUDA_CHECK(cudaMemsetAsync(m_merged.get(), 0, static_cast<std::size_t>(m_n), m_stream));
    merge_claim_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), neighbours(), m_gone.get(), a_min, m_k.resolution, m_partner.get(),
                                                                  m_claim.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("merge_claim_kernel");
    merge_apply_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), terrain_view(), m_partner.get(), m_claim.get(), m_merged.get(),
                                                                  m_stats.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("merge_apply_kernel");
    keep_flags_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(m_gone.get(), m_merged.get(), m_n, m_keep.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("keep_flags_kernel");
    exclusive_scan_on_device(m_keep.get(), m_offset.get(), m_n);
    compact_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(m_a.view(m_n), m_b.view(m_n), m_keep.get(), m_offset.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("compact_kernel");
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(&m_stats.get()->kept, m_offset.get() + m_n, sizeof(unsigned),
                                         cudaMemcpyDeviceToDevice, m_stream));
    std::swap(m_a, m_b);
    // Split flags over the kept particles; the one host read of the step.
    split_flags_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(m_a.view(m_n), terrain_view(), a_max, 7 * m_k.birth_volume, m_n,
                                                                  m_keep.get(), m_stats.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("split_flags_kernel");
    exclusive_scan_on_device(m_keep.get(), m_offset.get(), m_n);
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(&m_stats.get()->splits, m_offset.get() + m_n, sizeof(unsigned),
                                         cudaMemcpyDeviceToDevice, m_stream));
    s = read_stats();
    if (s.bad) throw shallow::NumericalError(shallow::non_finite_message(m_time, dt));
    m_n = s.kept;
    if (s.splits) {
      const std::size_t n = static_cast<std::size_t>(m_n) + 6 * static_cast<std::size_t>(s.splits);
      grow_state(n);
      split_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), m_keep.get(), m_offset.get());
      RAINFLOOD_CUDA_CHECK_LAUNCH("split_kernel");
      m_n = static_cast<std::int64_t>(n);
    }
    m_h_sort = m_n ? physics::from_ordered_bits(s.h_bits) : 0.0f;
    m_outflow += s.outflow;
    m_held -= s.outflow;
    m_splits += s.splits;
    m_merges += s.merges;
    r.left = s.left;
    r.splits = static_cast<int>(s.splits);
    r.merges = static_cast<int>(s.merges);
    r.max_speed = physics::from_ordered_bits(s.vmax_bits);
    r.max_depth = physics::from_ordered_bits(s.dmax_bits);
  }

  // --- footprints and maps -----------------------------------------------------------------------------
  void refresh_surfaces() {
    ensure_scratch(static_cast<std::size_t>(m_n));
    if (!m_n) return;
    surface_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), terrain_view(), m_eta.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("surface_kernel");
  }
  void refresh_cover() {
    if (m_cover_fresh) return;
    RAINFLOOD_CUDA_CHECK(cudaMemsetAsync(m_cover.get(), 0xff, static_cast<std::size_t>(m_cells) * sizeof(ull), m_stream));
    refresh_surfaces();
    if (m_n) {
      cover_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), terrain_view(), m_eta.get(), m_cover.get());
      RAINFLOOD_CUDA_CHECK_LAUNCH("cover_kernel");
    }
    m_cover_fresh = true;
  }
  void refresh_maps() {
    if (m_maps_fresh) return;
    m_depth_host = core::Grid<float>(m_p.nx, m_p.ny, 0.0f);
    m_speed_host = core::Grid<float>(m_p.nx, m_p.ny, 0.0f);
    m_maps_fresh = true;
    if (m_n == 0) return;
    sort_and_bin();  // the maps follow the particles as they are now
    refresh_surfaces();
    splat_norm_kernel<<<blocks_for(m_n), k_block, 0, m_stream>>>(view(), terrain_view(), m_eta.get(), m_k.splat_h, m_norm.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("splat_norm_kernel");
    StepStats s{};
    RAINFLOOD_CUDA_CHECK(cudaMemcpyAsync(m_stats.get(), &s, sizeof s, cudaMemcpyHostToDevice, m_stream));
    unsigned* top = &m_stats.get()->splat_top_bits;
    bin_reach_kernel<<<blocks_for(m_nb_cells), k_block, 0, m_stream>>>(m_a.h.get(), m_start.get(), m_nb_cells, m_k.splat_h, m_bin_reach.get(),
                                                                       top);
    RAINFLOOD_CUDA_CHECK_LAUNCH("bin_reach_kernel");
    splat_cell_kernel<<<blocks_for(m_cells), k_block, 0, m_stream>>>(view(), neighbours(), terrain_view(), m_eta.get(), m_norm.get(),
                                                                     m_bin_reach.get(), m_k.splat_h, top, m_k.cell_area, m_depth.get(),
                                                                     m_speed.get());
    RAINFLOOD_CUDA_CHECK_LAUNCH("splat_cell_kernel");
    m_depth.download(m_depth_host.data, m_stream);
    m_speed.download(m_speed_host.data, m_stream);
  }

  DeviceInfo m_device;
  cudaStream_t m_stream = nullptr;
  shallow::ShallowConfig m_config;
  const shallow::SolverConstants m_k;
  const physics::ShallowParams m_p;
  std::int64_t m_cells = 0;

  DeviceBuffer<float> m_bed, m_manning;
  DeviceBuffer<std::uint8_t> m_valid, m_near_wall;

  ParticleArrays m_a, m_b;  ///< the particles, and the double the sort and the compaction write into
  std::int64_t m_n = 0;
  float m_h_sort = 0;  ///< the largest h now [m]: the next sort's cell size
  DeviceBuffer<float> m_eta, m_norm;
  DeviceBuffer<std::uint32_t> m_key, m_key_sorted, m_index, m_order, m_partner, m_claim, m_keep, m_offset;
  DeviceBuffer<std::uint8_t> m_gone, m_merged;
  DeviceBuffer<VolumeCount> m_rain;
  DeviceBuffer<unsigned char> m_temp;
  DeviceBuffer<StepStats> m_stats;

  float m_nb_size = 1;
  int m_nbx = 1, m_nby = 1;
  std::int64_t m_nb_cells = 1;
  DeviceBuffer<std::uint32_t> m_start, m_counts;
  DeviceBuffer<float> m_cell_h, m_bin_reach;

  DeviceBuffer<VolumeCount> m_cell_scratch64;
  DeviceBuffer<ull> m_cover;
  DeviceBuffer<float> m_depth, m_speed;
  DeviceBuffer<std::uint8_t> m_wet;
  DeviceBuffer<std::uint32_t> m_cell_count, m_cell_first, m_birth, m_birth_offset;
  core::Grid<float> m_depth_host, m_speed_host;
  shallow::Particles m_host;
  bool m_maps_fresh = false, m_cover_fresh = false;

  VolumeTotal m_held = 0, m_outflow = 0;
  double m_time = 0;
  std::uint64_t m_steps = 0;
  std::int64_t m_splits = 0, m_merges = 0;
};

}  // namespace

std::unique_ptr<shallow::Solver> make_cuda_shallow_solver(const terrain::Terrain& terrain, const shallow::ShallowConfig& config) {
  if (!query_device().available) throw BackendUnavailable("cuda shallow-water SPH: " + query_device().why_unavailable);
  shallow::validate(config);
  return std::make_unique<CudaShallowSolver>(terrain, config);
}

}  // namespace rainflood::cuda
