#pragma once
// Per-particle physics of the shallow-water (depth-integrated) SPH engine (../shared/SHALLOW.md,
// docs/shallow.md), written once for the CPU (OpenMP) backend and, later, the CUDA backend.
//
// Each particle carries a water column: position (x, y) [m, local frame: x east of the west edge, y
// south of the north edge], depth-averaged velocity (u, v) [m/s], volume V [m^3] (kept exactly in
// integer counts by the engine), depth d [m] and smoothing length h [m]. Kernels are 2D with support 2h.
#include <cmath>
#include <cstdint>

#include "physics/hd.hpp"

namespace rainflood::physics {

/// Constants of one shallow-water run, by value (uploaded once on the GPU).
struct ShallowParams {
  float gravity;            ///< g [m/s^2]
  float smoothing_ratio;    ///< eta in h = eta sqrt(V / d) (1.2 to 1.5: about 18 to 28 neighbours)
  float h_min;              ///< [m] lower bound of h
  float viscosity_alpha;    ///< Monaghan's artificial viscosity coefficient (stabilising term)
  float manning_n;          ///< Manning's n [s/m^(1/3)] where no raster gives one
  float friction_depth_min; ///< [m] the friction's depth is at least this (films)
  float cell_dx, cell_dy;   ///< DEM cell [m]
  int nx, ny;               ///< DEM cells
  bool edges_open;          ///< domain edges: true = outflow, false = walls
  bool nodata_open;         ///< nodata cells: true = outflow, false = walls
};

/// Wendland C2 kernel in 2D, support 2h: W = 7 / (4 pi h^2) (1 - q/2)^4 (2q + 1), q = r / h.
RAINFLOOD_HD inline float wendland2d(float r2, float h) {
  const float inv_h2 = 1.0f / (h * h);
  const float q2 = r2 * inv_h2;
  if (q2 >= 4.0f) return 0.0f;
  const float q = sqrtf(q2);
  const float a = 1.0f - 0.5f * q;
  const float a2 = a * a;
  return 0.557042300f * inv_h2 * a2 * a2 * (2.0f * q + 1.0f);  // 7 / (4 pi) = 0.5570423
}

/// F(r) with grad_i W(x_i - x_j, h) = F (x_j - x_i) [1/m^4]: F = 5 alpha_D (1 - q/2)^3 / h^2 >= 0.
RAINFLOOD_HD inline float wendland2d_grad_factor(float r2, float h) {
  const float inv_h2 = 1.0f / (h * h);
  const float q2 = r2 * inv_h2;
  if (q2 >= 4.0f) return 0.0f;
  const float a = 1.0f - 0.5f * sqrtf(q2);
  return 5.0f * 0.557042300f * inv_h2 * inv_h2 * a * a * a;
}

/// One fixed-point update of h (Vacondio, Rogers & Stansby 2012): h = eta sqrt(V / d), clamped.
RAINFLOOD_HD inline float smoothing_length_for(float volume, float depth, float eta, float h_lo, float h_hi) {
  float h = depth > 0.0f ? eta * sqrtf(volume / depth) : h_hi;
  h = h < h_lo ? h_lo : h;
  return h > h_hi ? h_hi : h;
}

/// The variational (symmetric) pressure term of a pair, p = g d^2 / 2 per column: the acceleration of i
/// is -F (x_j - x_i) with F = g V_j (F_W(h_i) + F_W(h_j)) / 2 [1/s^2] (repulsive; momentum conserving).
RAINFLOOD_HD inline float shallow_pressure_pair(float g, float volume_j, float r2, float h_i, float h_j) {
  return 0.5f * g * volume_j * (wendland2d_grad_factor(r2, h_i) + wendland2d_grad_factor(r2, h_j));
}

/// Monaghan's artificial viscosity between particles i and j, in its depth-integrated form:
/// the acceleration of i [m/s^2] is -V_j Pi_ij grad_i W(h_ij); returned as Pi_ij [m/s^2]. Pairs moving
/// apart take separating_share of alpha (0: Monaghan's original, approaching pairs only).
/// rx, ry = x_j - x_i; du, dv = u_j - u_i.
RAINFLOOD_HD inline float artificial_viscosity(float alpha, float g, float rx, float ry, float r2, float du, float dv,
                                               float d_i, float d_j, float h_ij, float separating_share = 0.0f) {
  const float approach = du * rx + dv * ry;  // u_ij . x_ij with u_ij = u_i - u_j, x_ij = x_i - x_j: < 0 approaching
  if (approach >= 0.0f && separating_share <= 0.0f) return 0.0f;
  const float mu = h_ij * approach / (r2 + 0.01f * h_ij * h_ij);
  const float c = 0.5f * (sqrtf(g * d_i) + sqrtf(g * d_j));
  const float d = 0.5f * (d_i + d_j);
  return -(approach < 0.0f ? alpha : alpha * separating_share) * c * mu / (d > 1e-6f ? d : 1e-6f);
}

/// Point-implicit Manning friction: u <- u / (1 + dt g n^2 |u| / d^(4/3)). Unconditionally stable,
/// so it never sets the time step.
RAINFLOOD_HD inline void manning_friction(float& u, float& v, float dt, float g, float n, float depth, float depth_min) {
  if (n <= 0.0f) return;
  const float d = depth > depth_min ? depth : depth_min;
  const float speed = sqrtf(u * u + v * v);
  const float k = 1.0f + dt * g * n * n * speed / (d * cbrtf(d));
  u /= k;
  v /= k;
}

/// The largest stable step of one particle [s]: CFL on the wave speed, and the acceleration bound.
RAINFLOOD_HD inline float particle_dt(float h, float u, float v, float depth, float ax, float ay, float g, float cfl) {
  const float c = sqrtf(g * (depth > 0.0f ? depth : 0.0f));
  const float speed = sqrtf(u * u + v * v);
  float dt = cfl * h / (c + speed + 1e-6f);
  const float a = sqrtf(ax * ax + ay * ay);
  if (a > 0.0f) {
    const float da = 0.5f * sqrtf(h / a);
    dt = da < dt ? da : dt;
  }
  return dt;
}

/// Where a particle goes when it crosses a wall: its move along each axis is undone (and that velocity
/// component zeroed) when the cell it would enter is a wall. `is_wall(ix, iy)` answers for any cell,
/// inside the grid or not. The result lies in a cell that is not a wall if the start did.
template <class IsWall>
RAINFLOOD_HD inline void reflect_at_walls(float x0, float y0, float& x, float& y, float& u, float& v, float dx, float dy,
                                          const IsWall& is_wall) {
  const int cy0 = static_cast<int>(floorf(y0 / dy));
  if (is_wall(static_cast<int>(floorf(x / dx)), cy0)) {
    x = x0;
    u = 0.0f;
  }
  if (is_wall(static_cast<int>(floorf(x / dx)), static_cast<int>(floorf(y / dy)))) {
    y = y0;
    v = 0.0f;
  }
}

/// Vacondio et al. (2012)'s hexagonal split: the centre child keeps this share of the volume, each of
/// the six on a hexagon of radius k_split_radius h the rest in equal parts.
inline constexpr float k_split_centre_share = 0.178705f;
inline constexpr float k_split_radius = 0.4f;    ///< hexagon radius / h of the parent
inline constexpr float k_split_h_ratio = 0.9f;   ///< child h / parent h (recomputed next step)

}  // namespace rainflood::physics
