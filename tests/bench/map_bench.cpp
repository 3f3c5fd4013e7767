// The depth map's cost against the DEM's size, the water held fixed: a pond of 64 x 64 cells in the
// corner of a dry DEM of side 128 to 2048 cells (1 m). The uniform engine's splat visits every valid
// cell of the DEM; the adaptive engine's surface map (shallow/surface_map.hpp) only the cells under the
// particles' kernels. Prints ms per map for both, with the uniform splat at the smallest DEM as the
// baseline of the ratios, in the same process. CPU, all cores.
//
// Usage: map_bench [--repeats R]   (default 20 maps per size)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "shallow/shallow_scenes.hpp"
#include "shallow/shallow_solver.hpp"

using namespace rainflood;
using Clock = std::chrono::steady_clock;

namespace {

/// ms per depth map of the pond on a DEM of side x side cells, and the particles.
double ms_per_map(int side, bool adaptive, int repeats, long long& particles) {
  const auto t = test_support::shaped_terrain(side, side, 1.0, [](double x, double y) { return x < 64 && y < 64 ? -1.0 : 0.5; });
  shallow::ShallowConfig c = test_support::closed_config();
  c.adaptive = adaptive;
  auto s = shallow::make_cpu_solver(t, c);
  s->add_particles(test_support::fill_to_surface(t, 1.0, [](double, double) { return 0.0; }));
  particles = s->particle_count();
  double total = 0;
  for (int k = 0; k < repeats; ++k) {
    s->step(1e-4);  // a new state: the next map is drawn anew
    const auto t0 = Clock::now();
    (void)s->depth_map();
    total += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  }
  return total / repeats;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 20;
  for (int a = 1; a < argc; ++a)
    if (std::strcmp(argv[a], "--repeats") == 0 && a + 1 < argc) repeats = std::stoi(argv[++a]);
  std::printf("map_bench: a 64 x 64-cell pond, 1 m deep, in the corner of a dry DEM; ms per depth map, %d maps per size\n", repeats);
  std::printf("%8s %12s %12s %14s %14s %12s %12s\n", "side", "particles", "(adaptive)", "splat ms", "surface ms", "splat/base", "surface/base");
  double base = 0;
  for (int side : {128, 256, 512, 1024, 2048}) {
    long long n_uniform = 0, n_adaptive = 0;
    const double splat = ms_per_map(side, false, repeats, n_uniform);
    const double surface = ms_per_map(side, true, repeats, n_adaptive);
    if (base == 0) base = splat;
    std::printf("%8d %12lld %12lld %14.3f %14.3f %12.2f %12.2f\n", side, n_uniform, n_adaptive, splat, surface, splat / base, surface / base);
  }
  return 0;
}
