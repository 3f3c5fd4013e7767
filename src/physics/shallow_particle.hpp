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

/// The Wendland C2 kernel with 1 / h^2 given [1/m^2] (h fixed over a loop of pairs).
RAINFLOOD_HD inline float wendland2d_inv(float r2, float inv_h2) {
  const float q2 = r2 * inv_h2;
  if (q2 >= 4.0f) return 0.0f;
  const float q = sqrtf(q2);
  const float a = 1.0f - 0.5f * q;
  const float a2 = a * a;
  return 0.557042300f * inv_h2 * a2 * a2 * (2.0f * q + 1.0f);  // 7 / (4 pi) = 0.5570423
}

/// Wendland C2 kernel in 2D, support 2h: W = 7 / (4 pi h^2) (1 - q/2)^4 (2q + 1), q = r / h.
RAINFLOOD_HD inline float wendland2d(float r2, float h) { return wendland2d_inv(r2, 1.0f / (h * h)); }

/// F(r) with grad_i W(x_i - x_j, h) = F (x_j - x_i) [1/m^4]: F = 5 alpha_D (1 - q/2)^3 / h^2 >= 0.
RAINFLOOD_HD inline float wendland2d_grad_factor(float r2, float h) {
  const float inv_h2 = 1.0f / (h * h);
  const float q2 = r2 * inv_h2;
  if (q2 >= 4.0f) return 0.0f;
  const float a = 1.0f - 0.5f * sqrtf(q2);
  return 5.0f * 0.557042300f * inv_h2 * inv_h2 * a * a * a;
}

/// wendland2d_grad_factor from the distance r [m] and 1 / h [1/m]: one square root per pair, shared
/// by the pair's three kernels.
RAINFLOOD_HD inline float wendland2d_grad_factor_r(float r, float inv_h) {
  const float q = r * inv_h;
  if (q >= 2.0f) return 0.0f;
  const float a = 1.0f - 0.5f * q;
  const float inv_h2 = inv_h * inv_h;
  return 5.0f * 0.557042300f * inv_h2 * inv_h2 * a * a * a;
}

/// One fixed-point update of h (Vacondio, Rogers & Stansby 2012): h = eta sqrt(V / d), clamped.
RAINFLOOD_HD inline float smoothing_length_for(float volume, float depth, float eta, float h_lo, float h_hi) {
  float h = depth > 0.0f ? eta * sqrtf(volume / depth) : h_hi;
  h = h < h_lo ? h_lo : h;
  return h > h_hi ? h_hi : h;
}

/// One side of a pair: smoothing length h [m], its inverse [1/m], depth d [m] and wave speed
/// c = sqrt(g d) [m/s], each taken once per particle.
struct PairSide {
  float h, inv_h, d, c;
};
RAINFLOOD_HD inline PairSide pair_side(float h, float d, float g) { return {h, 1.0f / h, d, sqrtf(g * (d > 0.0f ? d : 0.0f))}; }

/// Monaghan's artificial viscosity's part of a pair's force factor [1/s^2] (shallow_pair_factor), 0 for
/// a pair moving apart when separating_share is 0.
RAINFLOOD_HD inline float shallow_viscosity_factor(float alpha, float separating_share, float volume_j, float r, float r2, float approach,
                                                   const PairSide& i, const PairSide& j) {
  if (!(approach < 0.0f || separating_share > 0.0f)) return 0.0f;
  const float hij = 0.5f * (i.h + j.h);
  const float mu = hij * approach / (r2 + 0.01f * hij * hij);
  const float c = 0.5f * (i.c + j.c);
  const float d = 0.5f * (i.d + j.d);
  const float pi = -(approach < 0.0f ? alpha : alpha * separating_share) * c * mu / (d > 1e-6f ? d : 1e-6f);
  return volume_j * pi * wendland2d_grad_factor_r(r, 1.0f / hij);
}

/// One pair's force factor F [1/s^2]: the acceleration of i is -F (x_j - x_i). It is
/// - the variational (symmetric) pressure term, p = g d^2 / 2 per column: g V_j (F_W(h_i) + F_W(h_j)) / 2
///   (repulsive; momentum conserving);
/// - plus Monaghan's artificial viscosity in its depth-integrated form, V_j Pi_ij F_W(h_ij) with
///   h_ij = (h_i + h_j) / 2; pairs moving apart take separating_share of alpha (0: Monaghan's original).
/// r = |x_j - x_i| > 0 and r2 = r^2; approach = (u_j - u_i).(x_j - x_i) [m^2/s], < 0 approaching.
/// One square root and three divisions per pair: the three kernels share r.
RAINFLOOD_HD inline float shallow_pair_factor(float g, float alpha, float separating_share, float volume_j, float r, float r2, float approach,
                                              const PairSide& i, const PairSide& j) {
  float f = 0.5f * g * volume_j * (wendland2d_grad_factor_r(r, i.inv_h) + wendland2d_grad_factor_r(r, j.inv_h));
  if (approach < 0.0f || separating_share > 0.0f) f += shallow_viscosity_factor(alpha, separating_share, volume_j, r, r2, approach, i, j);
  return f;
}

/// shallow_pair_factor with the pair's kernel the larger particle's, W(r, max(h_i, h_j)), for the pressure
/// (the gradient of the depth sum with that kernel) and the viscosity's mean h as there: for particles
/// of unequal sizes (adaptive resolution).
RAINFLOOD_HD inline float shallow_pair_factor_larger_kernel(float g, float alpha, float separating_share, float volume_j, float r, float r2,
                                                            float approach, const PairSide& i, const PairSide& j) {
  return g * volume_j * wendland2d_grad_factor_r(r, i.h > j.h ? i.inv_h : j.inv_h) +
         shallow_viscosity_factor(alpha, separating_share, volume_j, r, r2, approach, i, j);
}

/// The speed [m/s] after implicit Manning friction over dt [s] of a kicked speed s [m/s]: the root of
/// s' (1 + dt F s') = s with F = g n^2 / d^(4/3), in the form that stays accurate where dt F s is small.
RAINFLOOD_HD inline float manning_damped_speed(float s, float dt, float g, float n, float depth, float depth_min) {
  const float d = depth > depth_min ? depth : depth_min;
  const float x = dt * g * n * n * s / (d * cbrtf(d));
  return 2.0f * s / (1.0f + sqrtf(1.0f + 4.0f * x));
}

/// Implicit Manning friction in the speed the step ends with: u' = u - dt g n^2 |u'| u' / d^(4/3) for
/// the kicked velocity u. Unconditionally stable, so it never sets the time step; and at steady state
/// the kick g S dt is balanced by exactly Manning's friction, so a film on a slope flows at the Manning
/// speed of its depth. (Until 2026-12-18 the friction took |u| before it, u' = u / (1 + dt g n^2 |u| /
/// d^(4/3)): the steady speed then solves F u (u + g S dt) = g S and falls short of Manning's by the
/// kick of one step, 25 % on the kinematic-wave plane.)
RAINFLOOD_HD inline void manning_friction(float& u, float& v, float dt, float g, float n, float depth, float depth_min) {
  if (n <= 0.0f) return;
  const float speed = sqrtf(u * u + v * v);
  if (!(speed > 0.0f)) return;
  const float k = manning_damped_speed(speed, dt, g, n, depth, depth_min) / speed;
  u *= k;
  v *= k;
}

/// The largest stable step of one particle [s]: CFL on the wave speed and on the speed the step
/// itself reaches (travel within cfl h). Without friction that speed is |u| + dt |a|, and dt solves
/// dt (c + |u| + dt |a|) = cfl h (about the usual 0.5 sqrt(h / |a|) where u and c vanish). With
/// implicit Manning friction (manning_friction) the kick is damped in the same step, to
/// manning_damped_speed(s) for a kicked speed s: a film on a steep bed, whose |a| is large
/// but whose speed stays near the friction's, takes the step that speed allows. n [s/m^(1/3)] and
/// depth_min [m] are manning_friction's.
RAINFLOOD_HD inline float particle_dt(float h, float u, float v, float depth, float ax, float ay, float g, float cfl, float n,
                                      float depth_min) {
  const float c = sqrtf(g * (depth > 0.0f ? depth : 0.0f));
  const float speed = sqrtf(u * u + v * v);
  const float travel = cfl * h;  // [m] that a wave or the particle may cover in one step
  float dt = travel / (c + speed + 1e-6f);
  const float a = sqrtf(ax * ax + ay * ay);
  if (a > 0.0f) {
    const float b = c + speed;
    const float dt_kick = 2.0f * travel / (b + sqrtf(b * b + 4.0f * a * travel));
    float dt_friction = 0.0f;
    if (n > 0.0f) {
      const float kicked = speed + dt * a;  // the most the kick of a step dt can give
      const float damped = manning_damped_speed(kicked, dt, g, n, depth, depth_min);
      dt_friction = travel / (c + (damped > speed ? damped : speed) + 1e-6f);  // <= dt: safe for that dt
    }
    const float bound = dt_kick > dt_friction ? dt_kick : dt_friction;
    dt = bound < dt ? bound : dt;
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
