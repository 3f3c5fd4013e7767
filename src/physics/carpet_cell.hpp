#pragma once
// Per-particle and per-leaf carpet physics (DESIGN.md §4), written once for the CPU carpet
// (carpet/carpet.cpp) and the CUDA carpet (kernels/carpet_cuda.cu).
#include <cmath>
#include <cstdint>

#include "physics/hd.hpp"

namespace rainflood::physics {

/// The carpet's leaf grid: nx x ny cells of cdx x cdy [m] in a padded square of `side` leaves.
struct CarpetGrid {
  int nx, ny, side;
  double cdx, cdy;  ///< [m]
  double radius;    ///< footprint radius [m] (footprint_per_s x s)
};

/// Calls f(leaf) for every leaf covered by the footprint of a particle at (x, y) [m, local]: the
/// cells whose centres lie within `radius`, and always the particle's own cell.
template <class F>
RAINFLOOD_HD inline void for_each_footprint_leaf(const CarpetGrid& g, float x, float y, F&& f) {
  const double r = g.radius;
  const double r2 = r * r;
  int x0 = static_cast<int>(floor((x - r) / g.cdx));
  int x1 = static_cast<int>(floor((x + r) / g.cdx));
  int y0 = static_cast<int>(floor((y - r) / g.cdy));
  int y1 = static_cast<int>(floor((y + r) / g.cdy));
  x0 = x0 < 0 ? 0 : x0;
  y0 = y0 < 0 ? 0 : y0;
  x1 = x1 > g.nx - 1 ? g.nx - 1 : x1;
  y1 = y1 > g.ny - 1 ? g.ny - 1 : y1;
  const int own_x = static_cast<int>(x / g.cdx);
  const int own_y = static_cast<int>(y / g.cdy);
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) {
      const double dx = (ix + 0.5) * g.cdx - x;
      const double dy = (iy + 0.5) * g.cdy - y;
      if (dx * dx + dy * dy > r2 && (ix != own_x || iy != own_y)) continue;
      f(static_cast<std::int64_t>(iy) * g.side + ix);
    }
}

/// One leaf over dt [s]: pushed up at once to max(ground, water top), or falling under gravity g
/// [m/s^2] towards it where the water has gone. h [m, absolute] and v [m/s, downwards] are updated.
RAINFLOOD_HD inline void settle_leaf(float ground, float water_top, float g, float dt, float& h, float& v) {
  const float floor_here = ground > water_top ? ground : water_top;
  if (floor_here >= h) {
    h = floor_here;
    v = 0.0f;
    return;
  }
  v += g * dt;
  const float fallen = h - v * dt;
  h = fallen > floor_here ? fallen : floor_here;
  if (h == floor_here) v = 0.0f;
}

}  // namespace rainflood::physics
