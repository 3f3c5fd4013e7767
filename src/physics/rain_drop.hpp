#pragma once
// Per-drop rain physics (paper II-D and III, DESIGN.md §3), shared by the CPU (OpenMP) backend
// and the CUDA backend. Plain IEEE float arithmetic only (+, -, *, /, floor, compare), built without
// FMA contraction on both sides, so both backends compute bit-identical drops.
//
// Frame: local metres. x east from the domain's west edge, y south from its north edge, z up
// (elevation above the vertical datum). Cell (ix, iy) = (floor(x/dx), floor(y/dy)).
#include <cmath>
#include <cstdint>

#include "physics/hd.hpp"
#include "physics/philox.hpp"
#include "physics/volume_units.hpp"

namespace rainflood::physics {

/// Structure of arrays of the drops (no ownership). Index i is drop i, born at site site[i].
struct DropView {
  float* x;
  float* y;
  float* z;
  float* vx;
  float* vy;
  float* vz;
  VolumeCount* carried;      ///< water the drop stands for, gathered at its site since its birth
  const std::uint32_t* site;  ///< birth-site index (row-major on the site mesh)
  std::int64_t n;
};

/// Height field the drops collide with: the carpet (water surface where wet, terrain where dry).
/// NaN marks a cell outside the domain (nodata): a drop that reaches it has left the domain.
struct HeightFieldView {
  const float* z;  ///< [m], row-major, nx * ny
  int nx;
  int ny;
  float dx;  ///< [m]
  float dy;  ///< [m]
};

/// Precipitation matrix: per cell the hits and the volume they carried (paper eq. 21).
struct PrecipitationView {
  std::uint32_t* hits;
  VolumeCount* volume;
  int nx;
  int ny;
  float dx;  ///< [m]
  float dy;  ///< [m]
};

/// Everything a step needs, by value (uploaded once per step on the GPU).
struct RainStepParams {
  // Motion: exact integration of dv/dt = g + (w - v)/tau, with w = (wind_x, wind_y, -v_terminal).
  float target_vx, target_vy, target_vz;  ///< w [m/s]
  float decay;                            ///< exp(-dt/tau), computed on the host in double
  float relax_length_factor;              ///< tau (1 - decay) [s]
  float dt;                               ///< [s]
  float no_drag_gravity_drop;             ///< g dt^2 / 2 [m] when drag is off (paper eq. 23), else 0
  float no_drag_gravity_dv;               ///< g dt [m/s] when drag is off, else 0
  bool drag;                              ///< false: the paper's eq. 23 without air drag
  // Birth.
  int site_nx;           ///< birth-site mesh columns
  float site_dx, site_dy;  ///< site mesh cell [m]
  float site_x0, site_y0;  ///< site mesh north-west corner [m]
  float birth_z;           ///< [m]
  float birth_jitter_z;    ///< births spread over [birth_z, birth_z + jitter] [m]
  float velocity_jitter;   ///< horizontal velocity perturbation, uniform in +-this [m/s]
  std::uint32_t seed_lo, seed_hi;
  std::uint32_t step;      ///< counter for Philox: the step in which a rebirth happens (0: initial fill)
  std::int64_t first_drop; ///< the run's index of drop 0 here (a rank's share of the drops; 0 on one rank)
  // Volume gathered per drop per step.
  VolumeCount uniform_gain;     ///< same for every site (uniform storm), counts
  const double* site_gain_rate; ///< per site [counts/s] for a gridded storm, or nullptr
  double dt_seconds;            ///< the step in double, for site_gain_rate
  int max_cells_per_step;       ///< bound on the segment walk
};

enum class DropFate : int { Flying = 0, Hit = 1, Left = 2 };

/// Births drop i at its site (also the initial fill, with step == 0 and a random height in the column).
RAINFLOOD_HD inline void respawn_drop(const DropView& d, std::int64_t i, const RainStepParams& p, float fill_low_z) {
  const std::uint32_t s = d.site[i];
  const std::int64_t g = p.first_drop + i;  // the drop's number in the whole run: the same path on any rank
  const Philox4 r = philox4x32(Philox4{{static_cast<std::uint32_t>(g), static_cast<std::uint32_t>(g >> 32), p.step, 0x5241494Eu}},
                               p.seed_lo, p.seed_hi);
  const int sx = static_cast<int>(s % static_cast<std::uint32_t>(p.site_nx));
  const int sy = static_cast<int>(s / static_cast<std::uint32_t>(p.site_nx));
  d.x[i] = p.site_x0 + (static_cast<float>(sx) + uniform01(r.v[0])) * p.site_dx;
  d.y[i] = p.site_y0 + (static_cast<float>(sy) + uniform01(r.v[1])) * p.site_dy;
  const float u = uniform01(r.v[3]);
  d.z[i] = p.step == 0 ? fill_low_z + u * (p.birth_z + p.birth_jitter_z - fill_low_z) : p.birth_z + u * p.birth_jitter_z;
  const float j = p.velocity_jitter;
  d.vx[i] = p.target_vx + j * (2.0f * uniform01_16(r.v[2] >> 16) - 1.0f);
  d.vy[i] = p.target_vy + j * (2.0f * uniform01_16(r.v[2] & 0xFFFFu) - 1.0f);
  d.vz[i] = p.target_vz;
}

/// Advances drop i by one step and tests the segment it travelled against the height field.
/// A hit is the first cell along the segment where the drop is below the field (z < h(cell)),
/// so a fast drop cannot pass through a ridge one cell wide.
/// @param[out] hit_x, hit_y where it hit or left [m]
RAINFLOOD_HD inline DropFate advance_drop(const DropView& d, std::int64_t i, const RainStepParams& p,
                                          const HeightFieldView& h, float& hit_x, float& hit_y) {
  const float x0 = d.x[i], y0 = d.y[i], z0 = d.z[i];
  float vx = d.vx[i], vy = d.vy[i], vz = d.vz[i];
  float x1, y1, z1;
  if (p.drag) {
    const float ex = vx - p.target_vx, ey = vy - p.target_vy, ez = vz - p.target_vz;
    x1 = x0 + p.target_vx * p.dt + ex * p.relax_length_factor;
    y1 = y0 + p.target_vy * p.dt + ey * p.relax_length_factor;
    z1 = z0 + p.target_vz * p.dt + ez * p.relax_length_factor;
    vx = p.target_vx + ex * p.decay;
    vy = p.target_vy + ey * p.decay;
    vz = p.target_vz + ez * p.decay;
  } else {
    x1 = x0 + vx * p.dt;
    y1 = y0 + vy * p.dt;
    z1 = z0 + vz * p.dt - p.no_drag_gravity_drop;
    vz = vz - p.no_drag_gravity_dv;
  }
  d.x[i] = x1;
  d.y[i] = y1;
  d.z[i] = z1;
  d.vx[i] = vx;
  d.vy[i] = vy;
  d.vz[i] = vz;

  // Walk the cells the horizontal segment crosses (Amanatides & Woo 1987 grid traversal).
  const float gx0 = x0 / h.dx, gy0 = y0 / h.dy;
  const float gx1 = x1 / h.dx, gy1 = y1 / h.dy;
  int cx = static_cast<int>(floorf(gx0));
  int cy = static_cast<int>(floorf(gy0));
  const int ex = static_cast<int>(floorf(gx1));
  const int ey = static_cast<int>(floorf(gy1));
  const float ddx = gx1 - gx0, ddy = gy1 - gy0;
  const int step_x = ddx > 0.0f ? 1 : -1;
  const int step_y = ddy > 0.0f ? 1 : -1;
  const float inf = 3.0e38f;
  const float t_dx = ddx != 0.0f ? static_cast<float>(step_x) / ddx : inf;  // parameter per cell in x
  const float t_dy = ddy != 0.0f ? static_cast<float>(step_y) / ddy : inf;
  float t_x = ddx != 0.0f ? ((step_x > 0 ? static_cast<float>(cx + 1) : static_cast<float>(cx)) - gx0) / ddx : inf;
  float t_y = ddy != 0.0f ? ((step_y > 0 ? static_cast<float>(cy + 1) : static_cast<float>(cy)) - gy0) / ddy : inf;
  float t_enter = 0.0f;
  for (int walked = 0; walked < p.max_cells_per_step; ++walked) {
    const bool last = (cx == ex && cy == ey);
    float t_exit = last ? 1.0f : (t_x < t_y ? t_x : t_y);
    if (t_exit > 1.0f) t_exit = 1.0f;
    const float xe = x0 + t_enter * (x1 - x0), ye = y0 + t_enter * (y1 - y0);
    if (cx < 0 || cy < 0 || cx >= h.nx || cy >= h.ny) {
      hit_x = xe;
      hit_y = ye;
      return DropFate::Left;
    }
    const float hz = h.z[static_cast<std::int64_t>(cy) * h.nx + cx];
    if (hz != hz) {  // NaN: nodata, outside the domain
      hit_x = xe;
      hit_y = ye;
      return DropFate::Left;
    }
    const float za = z0 + t_enter * (z1 - z0), zb = z0 + t_exit * (z1 - z0);
    if (za < hz || zb < hz) {
      // Hit inside this cell: report a point of the segment inside it (its centre in t).
      const float tm = 0.5f * (t_enter + t_exit);
      hit_x = x0 + tm * (x1 - x0);
      hit_y = y0 + tm * (y1 - y0);
      return DropFate::Hit;
    }
    if (last) break;
    t_enter = t_exit;
    if (t_x < t_y) {
      cx += step_x;
      t_x += t_dx;
    } else {
      cy += step_y;
      t_y += t_dy;
    }
  }
  return DropFate::Flying;
}

/// The counts drop i gathers in this step at its site.
RAINFLOOD_HD inline VolumeCount step_gain(const DropView& d, std::int64_t i, const RainStepParams& p) {
  if (p.site_gain_rate == nullptr) return p.uniform_gain;
  const double counts = p.site_gain_rate[d.site[i]] * p.dt_seconds;
  return static_cast<VolumeCount>(counts + 0.5);
}

/// Matrix cell of a point [m]; false when outside the matrix.
RAINFLOOD_HD inline bool matrix_cell(const PrecipitationView& m, float x, float y, std::int64_t& cell) {
  const int ix = static_cast<int>(floorf(x / m.dx));
  const int iy = static_cast<int>(floorf(y / m.dy));
  if (ix < 0 || iy < 0 || ix >= m.nx || iy >= m.ny) return false;
  cell = static_cast<std::int64_t>(iy) * m.nx + ix;
  return true;
}

/// Terminal fall speed [m/s] of a raindrop of diameter d_mm [mm] at sea level
/// (Atlas, Srivastava & Sekhon 1973, Rev. Geophys. 11(1), doi:10.1029/RG011i001p00001), valid 0.6-5.8 mm.
inline double terminal_velocity_atlas1973(double d_mm) { return 9.65 - 10.3 * std::exp(-0.6 * d_mm); }

}  // namespace rainflood::physics
