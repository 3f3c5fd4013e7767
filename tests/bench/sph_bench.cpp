// SPH benchmark: particle steps and neighbour-pair evaluations per second against N, for a settled
// lake (a block of water at rest spacing in a closed flat basin: full neighbourhoods, the cost of the
// bulk of a lake) and a dam break (the same block against one wall of a basin twice as long, collapsing).
// CPU (all cores) and, where there is a GPU, the CUDA backend in the same process with the GPU/CPU
// ratio. The baseline is the paper's figure (Table I: ~7,600 particles at ~22 steps/s with rendering,
// 2008 hardware). On the GPU each figure is set against the floor that a hand count of its bytes and
// floating-point operations per particle step gives on the copy bandwidth and FMA rate measured here
// (docs/PERFORMANCE.md explains the count).
//
// Usage: sph_bench [--max-n N] [--gpu-max-n N] [--min-n N] [--seconds S] [--scene lake|dambreak|both]
//                  [--cells-per-h LIST]
//   N: the largest CPU / GPU size (default 1e6 / 1e7); S: time budget per size (default 2);
//   LIST: neighbour-grid cells per h to compare, e.g. 1,2 (default 1): each is timed in this process and
//   set against the first (column "vs first").
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "backends/backend.hpp"
#include "sph/neighbour_grid.hpp"
#include "sph/solver.hpp"
#if RAINFLOOD_HAS_CUDA
#include "kernels/cuda_backend.hpp"
#endif

using namespace rainflood;

namespace {

terrain::Terrain basin(int nx, int ny, double cell) {
  terrain::Terrain t;
  t.elevation = core::Grid<float>(nx, ny, 0.0f);
  t.valid = core::Grid<std::uint8_t>(nx, ny, 1);
  t.dx = t.dy = cell;
  t.grid.nx = nx;
  t.grid.ny = ny;
  return t;
}

struct Neighbours {
  double candidates = 0;  ///< particles examined per particle per pass ((2 reach + 1)^3 cells)
  double within_h = 0;    ///< neighbours within h per particle (itself included)
};

/// Counted on the host with the solver's own grid and visit order, over a sample of the particles.
Neighbours count_neighbours(const sph::ParticleSnapshot& snap, float h, int cells_per_h) {
  const auto& p = snap.particles;
  const auto n = static_cast<std::int64_t>(p.size());
  sph::NeighbourGrid grid;
  grid.build(p.x.data(), p.y.data(), p.z.data(), n, h, cells_per_h);
  std::vector<float> x(p.size()), y(p.size()), z(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) {
    x[k] = p.x[grid.order()[k]];
    y[k] = p.y[grid.order()[k]];
    z[k] = p.z[grid.order()[k]];
  }
  const physics::ParticleView v{x.data(), y.data(), z.data(), nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, n};
  const physics::NeighbourGridView g = grid.view();
  const std::int64_t stride = std::max<std::int64_t>(1, n / 20000);
  double cand = 0, near = 0, samples = 0;
  for (std::int64_t i = 0; i < n; i += stride) {
    physics::for_each_neighbour(g, v, x[i], y[i], z[i], h * h, [&](std::uint32_t, float, float, float, float) { near += 1; });
    physics::for_each_neighbour_range(g, x[i], y[i], z[i], [&](std::uint32_t first, std::uint32_t end) { cand += end - first; });
    samples += 1;
  }
  return {cand / samples, near / samples};
}

struct Result {
  std::int64_t n = 0;
  double steps_per_s = 0;
  Neighbours nb;
};

Result time_solver(std::int64_t target, double budget_s, bool gpu, bool dam_break, int cells_per_h) {
  const double s = 0.1;
  // A square block of depth 10 s (5 s for small N): side = sqrt(N / layers) particles.
  const int layers = target >= 10000 ? 10 : 5;
  const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(target) / layers)));
  const int cells = static_cast<int>(std::ceil(side * s / 0.5)) + 2;
  const terrain::Terrain t = basin(dam_break ? 2 * cells : cells, cells, 0.5);
  sph::SphConfig cfg;
  cfg.spacing_m = s;
  cfg.expected_depth_m = layers * s;
  cfg.edges_open = false;
  cfg.neighbour_cells_per_h = cells_per_h;
  if (dam_break) cfg.expected_speed_m_s = 2.0 * std::sqrt(9.81 * layers * s);
  std::string chosen;
  auto solver = gpu ? backends::make_sph_solver(backends::Backend::Cuda, t, cfg, chosen) : sph::make_cpu_solver(t, cfg);
  sph::ParticleBatch b;
  const double x0 = dam_break ? 0.05 : 0.5;  // the dam break's block stands against the west wall
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < side; ++j)
      for (int i = 0; i < side; ++i)
        b.push(static_cast<float>(x0 + (i + 0.5) * s), static_cast<float>(0.5 + (j + 0.5) * s), static_cast<float>((k + 0.5) * s));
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
  Result r{solver->particle_count(), steps / elapsed, {}};
  r.nb = count_neighbours(solver->read_particles(), solver->run().params.kernel.h, cells_per_h);
  return r;
}

/// The hand count (docs/PERFORMANCE.md) for one particle step of the CUDA backend.
struct Cost {
  double bytes = 0;  ///< DRAM traffic if every neighbour read hits in cache
  double flops = 0;
};
Cost hand_count(const Neighbours& nb) {
  Cost c;
  // sort keys 20, radix sort 3 passes x 16 + histograms 8, six gathers 6 x 12, bucket scan 16,
  // save 6 x 8, column tops 12, density 12 + 32, acceleration 56 + 12, integrate 36 + 24 + 1, stats 25 + 1.
  c.bytes = 20 + 56 + 72 + 16 + 48 + 12 + 44 + 68 + 61 + 26;
  // Per candidate and pass: the distance (8); per neighbour: density 31
  // (poly6, sqrt, spiky factor, six products of M), acceleration 50 (pressure, viscosity, colour field).
  c.flops = 2 * nb.candidates * 8 + nb.within_h * (31 + 50);
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  double max_n = 1e6, gpu_max_n = 1e7, min_n = 1e3, budget = 2.0;
  std::string scene = "both";
  std::vector<int> reaches{1};
  for (int a = 1; a + 1 < argc; a += 2) {
    if (!std::strcmp(argv[a], "--max-n")) max_n = std::atof(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--gpu-max-n")) gpu_max_n = std::atof(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--min-n")) min_n = std::atof(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--seconds")) budget = std::atof(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--scene")) scene = argv[a + 1];
    else if (!std::strcmp(argv[a], "--cells-per-h")) {
      reaches.clear();
      for (const char* c = argv[a + 1]; *c; ++c)
        if (*c >= '1' && *c <= '3') reaches.push_back(*c - '0');
        else if (*c != ',') {
          std::fprintf(stderr, "sph_bench: --cells-per-h %s: expected a list of 1, 2 or 3, such as 1,2\n", argv[a + 1]);
          return 2;
        }
      if (reaches.empty()) {
        std::fprintf(stderr, "sph_bench: --cells-per-h is empty: expected a list of 1, 2 or 3, such as 1,2\n");
        return 2;
      }
    } else {
      std::fprintf(stderr, "sph_bench: unknown option %s (expected --max-n, --gpu-max-n, --min-n, --seconds, --scene, --cells-per-h)\n", argv[a]);
      return 2;
    }
  }
  if (scene != "lake" && scene != "dambreak" && scene != "both") {
    std::fprintf(stderr, "sph_bench: --scene %s: expected lake, dambreak or both\n", scene.c_str());
    return 2;
  }
  const bool gpu = backends::gpu_status().device_present;
  double bandwidth = 0, fp32 = 0;
#if RAINFLOOD_HAS_CUDA
  if (gpu) {
    bandwidth = cuda::measure_copy_bandwidth(std::size_t{1} << 30, 10);
    fp32 = cuda::measure_fp32_rate();
    std::printf("sph_bench: GPU %s: copy bandwidth %.0f GB/s, FMA rate %.1f Tflop/s (measured now)\n",
                backends::gpu_status().device_name.c_str(), bandwidth / 1e9, fp32 / 1e12);
  }
#endif
  std::printf("sph_bench: cpu-openmp, %d threads; baseline: the paper, 7600 particles x 22 steps/s = %.3g particle-steps/s\n",
              omp_get_max_threads(), 7600.0 * 22.0);
  for (const bool dam_break : {false, true}) {
    if ((dam_break && scene == "lake") || (!dam_break && scene == "dambreak")) continue;
    std::printf("\n== %s\n", dam_break ? "dam break (a block collapsing along a basin twice its length)" : "settled lake (a block at rest)");
    std::printf("%-10s %-5s %5s %10s %16s %9s %6s %6s %14s %9s %8s %7s %7s %8s\n", "particles", "on", "c/h", "steps/s", "particle-steps/s",
                "vs paper", "cand", "nbrs", "pair-evals/s", "GPU/CPU", "vs first", "%bytes", "%flops", "B/step");
    std::vector<double> log_n, log_t;
    for (double n = min_n; n <= std::max(max_n, gpu ? gpu_max_n : 0.0) * 1.0001; n *= std::sqrt(10.0)) {
      std::vector<double> cpu_rate(reaches.size(), 0.0);
      double cpu_first = 0, gpu_first = 0;
      for (std::size_t q = 0; q < reaches.size(); ++q) {
        if (n > max_n * 1.0001) break;
        const Result r = time_solver(static_cast<std::int64_t>(n), budget, false, dam_break, reaches[q]);
        cpu_rate[q] = r.steps_per_s * static_cast<double>(r.n);
        if (q == 0) cpu_first = cpu_rate[q];
        std::printf("%-10lld %-5s %5d %10.2f %16.4g %8.1fx %6.0f %6.1f %14.4g %9s %8.2f %7s %7s %8s\n", static_cast<long long>(r.n), "cpu",
                    reaches[q], r.steps_per_s, cpu_rate[q], cpu_rate[q] / (7600.0 * 22.0), r.nb.candidates, r.nb.within_h,
                    2 * cpu_rate[q] * r.nb.within_h, "-", cpu_rate[q] / cpu_first, "-", "-", "-");
        if (q == 0) {
          log_n.push_back(std::log(static_cast<double>(r.n)));
          log_t.push_back(std::log(1.0 / r.steps_per_s));
        }
      }
      for (std::size_t q = 0; q < reaches.size(); ++q) {
        if (!gpu || n > gpu_max_n * 1.0001) break;
        const Result r = time_solver(static_cast<std::int64_t>(n), budget, true, dam_break, reaches[q]);
        const double rate = r.steps_per_s * static_cast<double>(r.n);
        if (q == 0) gpu_first = rate;
        const Cost c = hand_count(r.nb);
        std::printf("%-10lld %-5s %5d %10.2f %16.4g %8.1fx %6.0f %6.1f %14.4g %9.2f %8.2f %6.1f%% %6.1f%% %8.0f\n", static_cast<long long>(r.n),
                    "cuda", reaches[q], r.steps_per_s, rate, rate / (7600.0 * 22.0), r.nb.candidates, r.nb.within_h, 2 * rate * r.nb.within_h,
                    cpu_rate[q] > 0 ? rate / cpu_rate[q] : 0.0, rate / gpu_first, 100 * rate * c.bytes / bandwidth,
                    100 * rate * c.flops / fp32, c.bytes);
      }
      std::fflush(stdout);
    }
    if (log_n.size() >= 2) {
      // Least-squares slope of log(time per step) against log(N), for the first cells-per-h.
      const double m = static_cast<double>(log_n.size());
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      for (std::size_t k = 0; k < log_n.size(); ++k) {
        sx += log_n[k];
        sy += log_t[k];
        sxx += log_n[k] * log_n[k];
        sxy += log_n[k] * log_t[k];
      }
      std::printf("sph_bench: CPU fitted scaling exponent b = %.3f (time per step ~ N^b over %.0f sizes)\n",
                  (m * sxy - sx * sy) / (m * sxx - sx * sx), m);
    }
  }
  std::printf("\npair-evals/s = particle-steps/s x neighbours x 2 passes; c/h: neighbour-grid cells per h; vs first: against the\n"
              "first c/h on the same device and size; %%bytes and %%flops: the achieved fraction of the floor that the hand\n"
              "count (B/step bytes, cand/nbrs-based flops) sets on the measured bandwidth and FMA rate.\n");
  return 0;
}
