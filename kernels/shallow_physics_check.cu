// nvcc compiles the shallow-water engine's per-particle physics (src/physics/shallow_particle.hpp) in
// every CUDA build, so that the header stays device code from the start. The engine's CUDA backend
// (issue 18) is not built yet; this unit holds only the kick of one particle, as it will run there.
#include "physics/shallow_particle.hpp"

namespace rainflood::cuda {

/// Walls for reflect_at_walls: outside the grid, or a nodata cell.
struct ValidMask {
  const unsigned char* valid;  ///< 1 = data
  int nx, ny;
  __device__ bool operator()(int ix, int iy) const { return ix < 0 || iy < 0 || ix >= nx || iy >= ny || !valid[iy * nx + ix]; }
};

/// Kick (acceleration, point-implicit Manning friction) and drift with walls, one thread per particle.
__global__ void shallow_kick_drift_kernel(float* x, float* y, float* u, float* v, const float* d, const float* ax, const float* ay,
                                          long long n, float dt, physics::ShallowParams p, ValidMask walls) {
  const long long i = static_cast<long long>(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i >= n) return;
  float ui = u[i] + dt * ax[i], vi = v[i] + dt * ay[i];
  physics::manning_friction(ui, vi, dt, p.gravity, p.manning_n, d[i], p.friction_depth_min);
  const float x0 = x[i], y0 = y[i];
  float xi = x0 + dt * ui, yi = y0 + dt * vi;
  physics::reflect_at_walls(x0, y0, xi, yi, ui, vi, p.cell_dx, p.cell_dy, walls);
  x[i] = xi;
  y[i] = yi;
  u[i] = ui;
  v[i] = vi;
}

}  // namespace rainflood::cuda
