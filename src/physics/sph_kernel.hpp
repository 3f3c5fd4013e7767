#pragma once
// SPH smoothing kernels of Mueller, Charypar & Gross 2003, "Particle-based fluid simulation for
// interactive applications", SCA 2003, doi:10.2312/SCA03/154-159 (DESIGN.md §2). Written once for
// the CPU and the GPU. All kernels vanish for r >= h; r and h in metres, W in 1/m^3.
#include <cmath>

#include "physics/hd.hpp"

namespace rainflood::physics {

/// The kernel constants for one support radius h [m], computed once per run.
struct SphKernel {
  float h;           ///< support radius [m]
  float h2;          ///< h^2 [m^2]
  float poly6;       ///< 315 / (64 pi h^9)
  float poly6_grad;  ///< -945 / (32 pi h^9)
  float spiky_grad;  ///< -45 / (pi h^6)
  float visc_lap;    ///< 45 / (pi h^6)
};

RAINFLOOD_HD inline SphKernel make_sph_kernel(float h) {
  const float pi = 3.14159265358979f;
  const float h3 = h * h * h;
  const float h6 = h3 * h3;
  const float h9 = h6 * h3;
  return {h, h * h, 315.0f / (64.0f * pi * h9), -945.0f / (32.0f * pi * h9), -45.0f / (pi * h6), 45.0f / (pi * h6)};
}

/// W_poly6(r) with r^2 = r2.
RAINFLOOD_HD inline float poly6_w(const SphKernel& k, float r2) {
  if (r2 >= k.h2) return 0.0f;
  const float d = k.h2 - r2;
  return k.poly6 * d * d * d;
}

/// grad W_poly6 = poly6_grad_factor * r_vec (r_vec = r_i - r_j).
RAINFLOOD_HD inline float poly6_grad_factor(const SphKernel& k, float r2) {
  if (r2 >= k.h2) return 0.0f;
  const float d = k.h2 - r2;
  return k.poly6_grad * d * d;
}

/// lap W_poly6 = -945/(32 pi h^9) (h^2 - r^2)(3 h^2 - 7 r^2).
RAINFLOOD_HD inline float poly6_lap(const SphKernel& k, float r2) {
  if (r2 >= k.h2) return 0.0f;
  const float d = k.h2 - r2;
  return k.poly6_grad * d * (3.0f * k.h2 - 7.0f * r2);
}

/// grad W_spiky = spiky_grad_factor * r_vec; zero at r = 0 (no direction) and for r >= h.
RAINFLOOD_HD inline float spiky_grad_factor(const SphKernel& k, float r) {
  if (r >= k.h || r <= 0.0f) return 0.0f;
  const float d = k.h - r;
  return k.spiky_grad * d * d / r;
}

/// lap W_viscosity = 45 / (pi h^6) (h - r).
RAINFLOOD_HD inline float visc_lap(const SphKernel& k, float r) {
  if (r >= k.h) return 0.0f;
  return k.visc_lap * (k.h - r);
}

}  // namespace rainflood::physics
