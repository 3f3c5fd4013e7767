// SPH benchmark: particle steps per second against N (1e3 .. 1e6) on the CPU backend, all cores,
// with the fitted scaling exponent (time per step ~ N^b; b = 1 is linear). Each N is a block of water
// at rest spacing in a closed flat basin (full neighbourhoods, about 30 neighbours each), the cost of
// the bulk of a lake. The paper's figure (Table I: ~7,600 particles at ~22 steps/s with rendering, 2008
// hardware) is printed beside ours as the baseline.
//
// Usage: sph_bench [--max-n N] [--seconds S]   (S: time budget per N, default 2)
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "backends/backend.hpp"
#include "sph/solver.hpp"

using namespace rainflood;

namespace {

terrain::Terrain basin(int cells, double cell) {
  terrain::Terrain t;
  t.elevation = core::Grid<float>(cells, cells, 0.0f);
  t.valid = core::Grid<std::uint8_t>(cells, cells, 1);
  t.dx = t.dy = cell;
  t.grid.nx = t.grid.ny = cells;
  return t;
}

struct Result {
  std::int64_t n = 0;
  double steps_per_s = 0;
};

Result time_solver(std::int64_t target, double budget_s, bool gpu) {
  const double s = 0.1;
  // A square block of depth 10 s (or less for small N): side = sqrt(N / layers) particles.
  const int layers = target >= 10000 ? 10 : 5;
  const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(target) / layers)));
  const int cells = static_cast<int>(std::ceil(side * s / 0.5)) + 2;
  const terrain::Terrain t = basin(cells, 0.5);
  sph::SphConfig cfg;
  cfg.spacing_m = s;
  cfg.expected_depth_m = layers * s;
  cfg.edges_open = false;
  std::string chosen;
  auto solver = gpu ? backends::make_sph_solver(backends::Backend::Cuda, t, cfg, chosen) : sph::make_cpu_solver(t, cfg);
  sph::ParticleBatch b;
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side; ++i)
        b.push(static_cast<float>(0.5 + (i + 0.5) * s), static_cast<float>(0.5 + (j + 0.5) * s), static_cast<float>((k + 0.5) * s));
  solver->add_particles(b);
  const double dt = solver->stable_dt();
  (void)solver->step(dt);  // warm-up: first sort, page faults
  int steps = 0;
  const auto t0 = std::chrono::steady_clock::now();
  double elapsed = 0;
  while (elapsed < budget_s || steps < 3) {
    (void)solver->step(dt);
    ++steps;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return {solver->particle_count(), steps / elapsed};
}

}  // namespace

int main(int argc, char** argv) {
  double max_n = 1e6;
  double gpu_max_n = 1e7;
  double budget = 2.0;
  for (int a = 1; a + 1 < argc; a += 2) {
    if (!std::strcmp(argv[a], "--max-n")) max_n = std::atof(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--gpu-max-n")) gpu_max_n = std::atof(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--seconds")) budget = std::atof(argv[a + 1]);
  }
  const bool gpu = backends::gpu_status().device_present;
  if (gpu) std::printf("sph_bench: GPU %s: the CUDA backend beside the CPU, GPU/CPU ratio in the same process\n",
                       backends::gpu_status().device_name.c_str());
  std::printf("sph_bench: cpu-openmp, %d threads; baseline: the paper, 7600 particles x 22 steps/s = %.3g particle-steps/s\n",
              omp_get_max_threads(), 7600.0 * 22.0);
  std::printf("%-10s %-5s %12s %18s %12s %10s\n", "particles", "on", "steps/s", "particle-steps/s", "vs paper", "GPU/CPU");
  std::vector<double> log_n, log_t;
  for (double n = 1e3; n <= std::max(max_n, gpu ? gpu_max_n : 0.0) * 1.0001; n *= std::sqrt(10.0)) {
    double cpu_rate = 0;
    if (n <= max_n * 1.0001) {
      const Result r = time_solver(static_cast<std::int64_t>(n), budget, false);
      cpu_rate = r.steps_per_s * static_cast<double>(r.n);
      std::printf("%-10lld %-5s %12.2f %18.4g %11.1fx %10s\n", static_cast<long long>(r.n), "cpu", r.steps_per_s, cpu_rate,
                  cpu_rate / (7600.0 * 22.0), "-");
      log_n.push_back(std::log(static_cast<double>(r.n)));
      log_t.push_back(std::log(1.0 / r.steps_per_s));
    }
    if (gpu && n <= gpu_max_n * 1.0001) {
      const Result r = time_solver(static_cast<std::int64_t>(n), budget, true);
      const double rate = r.steps_per_s * static_cast<double>(r.n);
      std::printf("%-10lld %-5s %12.2f %18.4g %11.1fx %10.2f\n", static_cast<long long>(r.n), "cuda", r.steps_per_s, rate,
                  rate / (7600.0 * 22.0), cpu_rate > 0 ? rate / cpu_rate : 0.0);
    }
    std::fflush(stdout);
  }
  // Least-squares slope of log(time per step) against log(N).
  const double m = static_cast<double>(log_n.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < log_n.size(); ++k) {
    sx += log_n[k];
    sy += log_t[k];
    sxx += log_n[k] * log_n[k];
    sxy += log_n[k] * log_t[k];
  }
  const double slope = (m * sxy - sx * sy) / (m * sxx - sx * sx);
  std::printf("sph_bench: CPU fitted scaling exponent b = %.3f (time per step ~ N^b over %.0f sizes)\n", slope, m);
  return 0;
}
