// Rain benchmark: drop updates per second (advance, segment collision, matrix counters) from 1e5 to
// 1e8 drops, on the CPU (all cores) and on the GPU, with the memory traffic counted by hand and the
// achieved fraction of the copy bandwidth measured in the same process.
//
// Bytes per drop update (the floor): position and velocity, 6 floats read and written (48 B), the
// carried volume, 8 B read and written (16 B): 64 B. Heights (the carpet) are gathered from a grid
// that stays in cache for coherent drops, and matrix atomics touch ~1 % of drops per step.
//
// Usage: rain_bench [--max-drops N] [--cpu-max-drops N] [--steps S]
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "backends/backend.hpp"
#include "rain/rain_model.hpp"
#if RAINFLOOD_HAS_CUDA
#include "kernels/cuda_backend.hpp"
#endif

using namespace rainflood;

namespace {

constexpr double k_bytes_per_update = 64.0;

terrain::Terrain bench_terrain(int n, double cell) {
  terrain::Terrain t;
  t.elevation = core::Grid<float>(n, n);
  t.valid = core::Grid<std::uint8_t>(n, n, 1);
  t.dx = t.dy = cell;
  t.grid.nx = t.grid.ny = n;
  t.grid.gt = {0, cell, 0, 0, 0, -cell};
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix)
      t.elevation.at(ix, iy) = static_cast<float>(100.0 + 8.0 * std::sin(ix * 0.01) * std::cos(iy * 0.013));
  return t;
}

/// CPU copy bandwidth with all threads [bytes read + written per second].
double cpu_copy_bandwidth(std::size_t bytes) {
  std::vector<unsigned char> a(bytes, 1);
  std::vector<unsigned char> b(bytes, 0);
  const int threads = omp_get_max_threads();
  auto copy = [&] {
#pragma omp parallel for schedule(static)
    for (int k = 0; k < threads; ++k) {
      const std::size_t chunk = bytes / static_cast<std::size_t>(threads);
      std::memcpy(b.data() + k * chunk, a.data() + k * chunk, chunk);
    }
  };
  copy();
  const auto t0 = std::chrono::steady_clock::now();
  const int repeats = 5;
  for (int r = 0; r < repeats; ++r) copy();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return 2.0 * static_cast<double>(bytes) * repeats / s;
}

struct Result {
  double updates_per_s = 0;
  double hit_fraction = 0;
};

Result time_model(backends::Backend backend, std::int64_t drops, int steps, std::string& name) {
  const int n = 2048;
  const double cell = 1.0;
  const terrain::Terrain t = bench_terrain(n, cell);
  rain::RainConfig c;
  c.site_spacing_m = std::sqrt(n * cell * n * cell / static_cast<double>(drops));
  c.birth_height_m = 20.0;
  c.wind_east_m_s = 1.5;
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(50.0, 0.0, 1e9);
  auto setup = rain::make_rain_setup(t, c, {});
  auto model = backends::make_rain_model(backend, std::move(setup), std::move(storm), t.elevation, 1.0f, 1.0f, name);
  const double dt = 0.05;
  for (int k = 0; k < 20; ++k) model->step(dt);  // warm-up: the fill settles into its cycle
  model->synchronize();
  const auto hits_before = model->totals().hits;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) model->step(dt);
  model->synchronize();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto hits = model->totals().hits - hits_before;
  Result r;
  r.updates_per_s = static_cast<double>(model->setup().drop_count()) * steps / s;
  r.hit_fraction = static_cast<double>(hits) / (static_cast<double>(model->setup().drop_count()) * steps);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  double max_drops = 1e8;
  double cpu_max_drops = 1e7;
  int steps = 50;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--max-drops") max_drops = std::stod(argv[i + 1]);
    else if (a == "--cpu-max-drops") cpu_max_drops = std::stod(argv[i + 1]);
    else if (a == "--steps") steps = std::stoi(argv[i + 1]);
  }
  const double cpu_bw = cpu_copy_bandwidth(std::size_t{1} << 29);
  std::printf("rain_bench: %d CPU threads, CPU copy bandwidth %.1f GB/s (read + write)\n", omp_get_max_threads(),
              cpu_bw / 1e9);
  const auto gpu = backends::gpu_status();
  double gpu_bw = 0;
#if RAINFLOOD_HAS_CUDA
  if (gpu.device_present) {
    gpu_bw = cuda::measure_copy_bandwidth(std::size_t{1} << 31, 20);
    std::printf("rain_bench: GPU %s, device copy bandwidth %.1f GB/s (read + write)\n", gpu.device_name.c_str(),
                gpu_bw / 1e9);
  }
#endif
  if (!gpu.device_present) std::printf("rain_bench: no GPU (%s); CPU only\n", gpu.detail.c_str());
  std::printf("%-10s %-8s %14s %10s %12s %10s %10s\n", "drops", "backend", "updates/s", "GB/s", "of copy BW",
              "hits/upd", "GPU/CPU");
  for (double n = 1e5; n <= max_drops * 1.0001; n *= 10) {
    const auto drops = static_cast<std::int64_t>(n);
    double cpu_rate = 0;
    std::string name;
    if (n <= cpu_max_drops * 1.0001) {
      const Result r = time_model(backends::Backend::Cpu, drops, steps, name);
      cpu_rate = r.updates_per_s;
      std::printf("%-10.0e %-8s %14.3e %10.1f %11.1f%% %10.4f %10s\n", n, "cpu", r.updates_per_s,
                  r.updates_per_s * k_bytes_per_update / 1e9, 100.0 * r.updates_per_s * k_bytes_per_update / cpu_bw,
                  r.hit_fraction, "-");
    }
    if (gpu.device_present) {
      const Result r = time_model(backends::Backend::Cuda, drops, steps, name);
      std::printf("%-10.0e %-8s %14.3e %10.1f %11.1f%% %10.4f %10s\n", n, "cuda", r.updates_per_s,
                  r.updates_per_s * k_bytes_per_update / 1e9, 100.0 * r.updates_per_s * k_bytes_per_update / gpu_bw,
                  r.hit_fraction, cpu_rate > 0 ? std::to_string(r.updates_per_s / cpu_rate).substr(0, 6).c_str() : "-");
    }
    std::fflush(stdout);
  }
  return 0;
}
