// Shallow-water engine benchmark: particle steps per second and steps per simulated second against N
// for a lake 1 m deep at rest in a closed basin (one particle per cell: the bulk of a flood's ponds),
// with the 3D engine on the same water in the same process as the baseline (its particle steps per
// second, its step, and so the wall time per simulated second of each). CPU, all cores.
//
// With --gpu: the CUDA backend at 1e5, 1e6 and 1e7 particles beside the CPU backend at the same sizes
// in the same process, with the bytes and flops per particle step counted by hand (docs/PERFORMANCE.md)
// as shares of the copy bandwidth and the FMA rate measured here.
//
// Usage: shallow_bench [--max-n N] [--seconds S] [--no-3d] [--gpu] [--cpu-max-n N]
//   N: the largest shallow-water size (default 1e6; 1e7 with --gpu); S: time budget per size (default 2);
//   --cpu-max-n: the largest size the CPU baseline runs with --gpu (default 1e7).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "backends/backend.hpp"
#include "shallow/shallow_scenes.hpp"
#include "shallow/shallow_solver.hpp"
#include "sph/solver.hpp"
#if RAINFLOOD_HAS_CUDA
#include "kernels/cuda_backend.hpp"
#endif

using namespace rainflood;
using Clock = std::chrono::steady_clock;

namespace {

/// A flat closed basin of side x side cells of 1 m.
terrain::Terrain basin(int side) { return test_support::shaped_terrain(side, side, 1.0, [](double, double) { return 0.0; }); }

struct Timing {
  long long particles = 0;
  double steps_per_s = 0;       ///< wall
  double dt = 0;                ///< [s] simulated per step
  [[nodiscard]] double particle_steps_per_s() const { return static_cast<double>(particles) * steps_per_s; }
  [[nodiscard]] double wall_per_simulated_s() const { return 1.0 / (steps_per_s * dt); }
};

/// Steps a solver (either engine's) at its stable step for `budget` seconds of wall time, after a
/// warm-up of three steps in which h and the neighbour grid settle.
template <class Solver>
Timing time_steps(Solver& s, double budget) {
  for (int k = 0; k < 3; ++k) s.step(s.stable_dt());
  Timing r;
  r.particles = s.particle_count();
  int steps = 0;
  double dt_sum = 0, wall = 0;
  const auto t0 = Clock::now();
  do {
    const double dt = s.stable_dt();
    s.step(dt);
    dt_sum += dt;
    ++steps;
    wall = std::chrono::duration<double>(Clock::now() - t0).count();
  } while (wall < budget || steps < 3);
  r.steps_per_s = steps / wall;
  r.dt = dt_sum / steps;
  return r;
}

/// A lake 1 m deep over side x side cells of 1 m, one particle per cell.
Timing time_shallow(int side, double budget, backends::Backend backend = backends::Backend::Cpu) {
  const auto t = basin(side);
  shallow::ShallowConfig c;
  c.edges_open = false;
  c.manning_n = 0.03;
  std::string chosen;
  auto s = backends::make_shallow_solver(backend, t, c, chosen);
  shallow::Particles p;
  for (int iy = 0; iy < side; ++iy)
    for (int ix = 0; ix < side; ++ix)
      p.push(static_cast<float>(ix + 0.5), static_cast<float>(iy + 0.5), static_cast<physics::VolumeCount>(1e12));
  s->add_particles(p);
  return time_steps(*s, budget);
}

/// The same lake in the 3D engine at spacing s (1 m / s particles per cell column and layer).
Timing time_3d(int side, double spacing, double budget) {
  const auto t = basin(side);
  sph::SphConfig c;
  c.spacing_m = spacing;
  c.expected_depth_m = 1.0;
  c.edges_open = false;
  auto s = sph::make_cpu_solver(t, c);
  sph::ParticleBatch b;
  const int n = static_cast<int>(std::lround(side / spacing)), layers = static_cast<int>(std::lround(1.0 / spacing));
  for (int k = 0; k < layers; ++k)
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix)
        b.push(static_cast<float>((ix + 0.5) * spacing), static_cast<float>((iy + 0.5) * spacing), static_cast<float>((k + 0.5) * spacing));
  s->add_particles(b);
  return time_steps(*s, budget);
}

// Per particle step of the CUDA backend, counted by hand (docs/PERFORMANCE.md, "shallow-water step"):
// DRAM bytes when the neighbours' reads hit in cache, and flops at about 60 candidates and 21
// neighbours per pass (2 depth sums, 1 force pass).
constexpr double k_bytes_per_particle_step = 500;
constexpr double k_flops_per_particle_step = 2650;

int gpu_table(double max_n, double cpu_max_n, double budget) {
  const backends::GpuStatus gpu = backends::gpu_status();
  if (!gpu.device_present) {
    std::printf("shallow_bench --gpu: no GPU here (%s)\n", gpu.detail.c_str());
    return 0;
  }
  double bandwidth = 0, fp32 = 0;
#if RAINFLOOD_HAS_CUDA
  bandwidth = cuda::measure_copy_bandwidth(std::size_t{1} << 30, 10);
  fp32 = cuda::measure_fp32_rate();
#endif
  std::printf("shallow_bench --gpu: %s; copy bandwidth %.4g GB/s, FMA rate %.4g Tflop/s (measured here); CPU baseline %d threads\n",
              gpu.device_name.c_str(), bandwidth / 1e9, fp32 / 1e12, omp_get_max_threads());
  std::printf("%10s %14s %10s %8s %8s | %14s %10s | %10s\n", "N", "GPU part-st/s", "dt [s]", "%bytes", "%flops", "CPU part-st/s", "dt [s]",
              "GPU/CPU");
  for (double n = 1e5; n <= max_n * 1.0001; n *= 10) {
    const int side = static_cast<int>(std::lround(std::sqrt(n)));
    const Timing g = time_shallow(side, budget, backends::Backend::Cuda);
    const double rate = g.particle_steps_per_s();
    std::printf("%10lld %14.4g %10.4f %7.1f%% %7.1f%% |", g.particles, rate, g.dt, 100 * rate * k_bytes_per_particle_step / bandwidth,
                100 * rate * k_flops_per_particle_step / fp32);
    if (n <= cpu_max_n * 1.0001) {
      const Timing c = time_shallow(side, budget, backends::Backend::Cpu);
      std::printf(" %14.4g %10.4f | %10.1f\n", c.particle_steps_per_s(), c.dt, rate / c.particle_steps_per_s());
    } else {
      std::printf(" %14s %10s | %10s\n", "-", "-", "-");
    }
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  double max_n = 0, budget = 2.0, cpu_max_n = 1e7;
  bool with_3d = true, gpu = false;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--max-n" && a + 1 < argc) max_n = std::atof(argv[++a]);
    else if (arg == "--seconds" && a + 1 < argc) budget = std::atof(argv[++a]);
    else if (arg == "--cpu-max-n" && a + 1 < argc) cpu_max_n = std::atof(argv[++a]);
    else if (arg == "--no-3d") with_3d = false;
    else if (arg == "--gpu") gpu = true;
    else {
      std::fprintf(stderr, "shallow_bench: unknown argument '%s'; usage: shallow_bench [--max-n N] [--seconds S] [--no-3d] [--gpu] "
                           "[--cpu-max-n N]\n", argv[a]);
      return 2;
    }
  }
  if (gpu) return gpu_table(max_n > 0 ? max_n : 1e7, cpu_max_n, budget);
  if (max_n <= 0) max_n = 1e6;
  std::printf("shallow_bench: a lake 1 m deep at rest in a closed basin of 1 m cells; CPU, %d OpenMP threads\n",
              omp_get_max_threads());
  std::printf("%10s %12s %14s %10s %14s | %10s %14s %10s %12s | %12s\n", "N (2D)", "steps/s", "particle-st/s", "dt [s]",
              "wall/sim s", "N (3D)", "particle-st/s", "dt [s]", "wall/sim s", "3D/2D wall");
  for (double n = 1e4; n <= max_n * 1.0001; n *= 10) {
    const int side = static_cast<int>(std::lround(std::sqrt(n)));
    const Timing sw = time_shallow(side, budget);
    std::printf("%10lld %12.1f %14.3g %10.4f %14.4g |", sw.particles, sw.steps_per_s, sw.particle_steps_per_s(), sw.dt,
                sw.wall_per_simulated_s());
    // The 3D engine at s = 0.25 m: 64 particles per cell of the 1 m lake (16 per layer, 4 layers), so only the
    // smaller sizes fit a budget of seconds.
    if (with_3d && n <= 1e4 * 1.0001) {
      const Timing d3 = time_3d(side, 0.25, budget);
      std::printf(" %10lld %14.3g %10.5f %12.4g | %12.1f\n", d3.particles, d3.particle_steps_per_s(), d3.dt, d3.wall_per_simulated_s(),
                  d3.wall_per_simulated_s() / sw.wall_per_simulated_s());
    } else {
      std::printf(" %10s %14s %10s %12s | %12s\n", "-", "-", "-", "-", "-");
    }
  }
  return 0;
}
