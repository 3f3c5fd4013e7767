#pragma once
// The shallow-water engine's per-particle passes, written once for the CPU (OpenMP) backend
// (shallow/cpu_shallow_solver.cpp) and the CUDA backend (kernels/shallow_cuda_solver.cu): the depth by
// summation with a variable h, the pair forces, the kick and drift, the merge's partner search, the
// footprint and the depth map's splat. Each function writes only the particle (or DEM cell) it is
// called for and reads the neighbours in the sorted order, so a pass gives the same numbers in any
// order of calls, on any thread count and on either backend.
//
// Units: positions and lengths [m] in the local frame (x east of the west edge, y south of the north
// edge), velocities [m/s], accelerations [m/s^2], depths [m], volumes in counts of k_volume_unit_m3.
#include <cmath>
#include <cstdint>

#include "physics/hd.hpp"
#include "physics/shallow_particle.hpp"
#include "physics/sph_particle.hpp"
#include "physics/volume_units.hpp"

namespace rainflood::physics {

inline constexpr float k_volume_unit_f = static_cast<float>(k_volume_unit_m3);
inline constexpr std::uint32_t k_no_shallow_particle = 0xffffffffu;

/// std::max and std::min of floats, on either side (fmaxf is a library call on the host).
RAINFLOOD_HD inline float max_f(float a, float b) { return a < b ? b : a; }
RAINFLOOD_HD inline float min_f(float a, float b) { return b < a ? b : a; }
RAINFLOOD_HD inline float fmax3(float a, float b, float c) { return max_f(a, max_f(b, c)); }
RAINFLOOD_HD inline int clamp_int(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }
RAINFLOOD_HD inline int max_int(int a, int b) { return a > b ? a : b; }
RAINFLOOD_HD inline int min_int(int a, int b) { return a < b ? a : b; }


/// The DEM the particles move over: bed, data mask, Manning's n, and what its edges and nodata are.
struct ShallowTerrainView {
  const float* bed;                      ///< [m] cell-centre elevations, nodata filled, nx * ny row-major
  const std::uint8_t* valid;             ///< 1 = data
  const std::uint8_t* near_nodata_wall;  ///< 1 = within a kernel's reach of a closed nodata cell
  const float* manning;                  ///< [s/m^(1/3)] per cell, or nullptr: ShallowParams::manning_n
  int nx, ny;
  float dx, dy;  ///< [m]
  bool edges_open, nodata_open;

  RAINFLOOD_HD bool inside(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < nx && iy < ny; }
  RAINFLOOD_HD bool is_wall(int ix, int iy) const {
    if (!inside(ix, iy)) return !edges_open;
    return !valid[iy * nx + ix] && !nodata_open;
  }
  RAINFLOOD_HD bool is_outflow(int ix, int iy) const {
    if (!inside(ix, iy)) return edges_open;
    return !valid[iy * nx + ix] && nodata_open;
  }
  /// Neither a wall nor an outflow: a particle may sit there.
  RAINFLOOD_HD bool is_free(float x, float y) const {
    const int cx = static_cast<int>(floorf(x / dx)), cy = static_cast<int>(floorf(y / dy));
    return !is_wall(cx, cy) && !is_outflow(cx, cy);
  }
  /// The DEM cell of a point, clamped into the grid.
  RAINFLOOD_HD std::int64_t cell_of(float x, float y) const {
    const int ix = clamp_int(static_cast<int>(floorf(x / dx)), 0, nx - 1);
    const int iy = clamp_int(static_cast<int>(floorf(y / dy)), 0, ny - 1);
    return static_cast<std::int64_t>(iy) * nx + ix;
  }
  RAINFLOOD_HD BedView bed_view() const { return BedView{bed, valid, nullptr, nx, ny, dx, dy}; }
  RAINFLOOD_HD float bed_at(float x, float y) const {
    float gx = 0, gy = 0;
    return bed_height(bed_view(), x, y, gx, gy);
  }
  /// Calls f(ix, iy, xc, yc) for every DEM cell (inside the grid or not) whose centre lies in the box of
  /// half-width `radius` around (x, y).
  template <class F>
  RAINFLOOD_HD void for_cells_near(float x, float y, float radius, const F& f) const {
    const int ix0 = static_cast<int>(floorf((x - radius) / dx - 0.5f)) + 1;
    const int ix1 = static_cast<int>(floorf((x + radius) / dx - 0.5f));
    const int iy0 = static_cast<int>(floorf((y - radius) / dy - 0.5f)) + 1;
    const int iy1 = static_cast<int>(floorf((y + radius) / dy - 0.5f));
    for (int iy = iy0; iy <= iy1; ++iy)
      for (int ix = ix0; ix <= ix1; ++ix)
        f(ix, iy, (static_cast<float>(ix) + 0.5f) * dx, (static_cast<float>(iy) + 0.5f) * dy);
  }
};

/// The particles, structure of arrays, in the sorted order of the neighbour grid.
struct ShallowParticlesView {
  float *x, *y, *u, *v, *d, *h;
  float *area;  ///< V / d [m^2]
  float *ax, *ay;
  VolumeCount* volume;
  std::int64_t n;
  RAINFLOOD_HD float volume_m3(std::int64_t j) const { return static_cast<float>(volume[j]) * k_volume_unit_f; }
};

/// out's particle k = in's particle i, every array (in and out may be the same arrays).
RAINFLOOD_HD inline void shallow_copy_particle(const ShallowParticlesView& in, std::int64_t i, const ShallowParticlesView& out, std::int64_t k) {
  out.x[k] = in.x[i];
  out.y[k] = in.y[i];
  out.u[k] = in.u[i];
  out.v[k] = in.v[i];
  out.d[k] = in.d[i];
  out.h[k] = in.h[i];
  out.area[k] = in.area[i];
  out.ax[k] = in.ax[i];
  out.ay[k] = in.ay[i];
  out.volume[k] = in.volume[i];
}

/// The neighbour grid: square cells of `size` over the domain, particles sorted by cell, the particles
/// of cell c at [start[c], start[c + 1]).
struct ShallowNeighbours {
  const std::uint32_t* start;  ///< nbx * nby + 1 offsets
  const float* cell_h;         ///< the largest h per cell [m] (the force pass's pruning), or nullptr
  float size;                  ///< [m]
  int nbx, nby;
  float width, height;  ///< of the domain [m]
  /// Per cell, the largest h of any particle whose support (2h) may reach into it [m] (the force pass's
  /// search radius), or nullptr: ShallowPassParams::h_top everywhere.
  const float* reach_h = nullptr;

  RAINFLOOD_HD std::uint32_t cell_of(float x, float y) const {
    const int cx = clamp_int(static_cast<int>(floorf(x / size)), 0, nbx - 1);
    const int cy = clamp_int(static_cast<int>(floorf(y / size)), 0, nby - 1);
    return static_cast<std::uint32_t>(cy * nbx + cx);
  }
  /// Calls f(c, cx, cy) for every cell within the box of half-width `radius` around (x, y), row by row.
  template <class F>
  RAINFLOOD_HD void for_cells_within(float x, float y, float radius, const F& f) const {
    const int cx0 = max_int(0, static_cast<int>(floorf((x - radius) / size)));
    const int cx1 = min_int(nbx - 1, static_cast<int>(floorf((x + radius) / size)));
    const int cy0 = max_int(0, static_cast<int>(floorf((y - radius) / size)));
    const int cy1 = min_int(nby - 1, static_cast<int>(floorf((y + radius) / size)));
    RAINFLOOD_NO_UNROLL
    for (int cy = cy0; cy <= cy1; ++cy)
      for (int cx = cx0; cx <= cx1; ++cx) f(static_cast<std::int64_t>(cy) * nbx + cx, cx, cy);
  }
  /// Calls f(j) for every particle in the cells within `radius` of (x, y), in sorted order.
  template <class F>
  RAINFLOOD_HD void for_near(float x, float y, float radius, const F& f) const {
    for_cells_within(x, y, radius, [&](std::int64_t c, int, int) {
      for (std::uint32_t j = start[c]; j < start[c + 1]; ++j) f(j);
    });
  }
  /// Calls f(j) for every particle in the cells within `radius` of (x, y) whose box lies closer to
  /// (x, y) than reach_of(c) [m], in sorted order.
  template <class Reach, class F>
  RAINFLOOD_HD void for_reaching(float x, float y, float radius, const Reach& reach_of, const F& f) const {
    for_cells_within(x, y, radius, [&](std::int64_t c, int cx, int cy) {
      if (start[c] == start[c + 1]) return;
      const float bx = fmax3(0.0f, static_cast<float>(cx) * size - x, x - static_cast<float>(cx + 1) * size);
      const float by = fmax3(0.0f, static_cast<float>(cy) * size - y, y - static_cast<float>(cy + 1) * size);
      const float reach = reach_of(c);
      if (bx * bx + by * by >= reach * reach) return;
      for (std::uint32_t j = start[c]; j < start[c + 1]; ++j) f(j);
    });
  }
};

/// Which closed domain edges lie within reach of a point: their mirror images take part in its sums.
/// A domain narrower than twice the reach has both edges of an axis in reach, and both images count.
struct ShallowMirrors {
  bool x0 = false, x1 = false, y0 = false, y1 = false;
  RAINFLOOD_HD bool any() const { return x0 || x1 || y0 || y1; }
  /// Calls f(mx, my, flip_x, flip_y) for every image of (px, py) across the edges in reach and their
  /// corners (flip: the image's velocity component is reflected).
  template <class F>
  RAINFLOOD_HD void for_images(float px, float py, float width, float height, const F& f) const {
    const float xs[3] = {px, -px, 2.0f * width - px};
    const float ys[3] = {py, -py, 2.0f * height - py};
    const bool use_x[3] = {true, x0, x1};
    const bool use_y[3] = {true, y0, y1};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        if ((a > 0 || b > 0) && use_x[a] && use_y[b]) f(xs[a], ys[b], a > 0, b > 0);
  }
};
RAINFLOOD_HD inline ShallowMirrors mirrors_for(const ShallowTerrainView& t, const ShallowNeighbours& nb, float x, float y, float reach) {
  ShallowMirrors m;
  if (t.edges_open) return m;
  m.x0 = x < reach;
  m.x1 = x > nb.width - reach;
  m.y0 = y < reach;
  m.y1 = y > nb.height - reach;
  return m;
}

/// The constants of the passes beyond ShallowParams.
struct ShallowPassParams {
  float lattice_norm;        ///< 1 / sum of W over the square lattice at this smoothing ratio
  float separating_share;    ///< of alpha, for pairs moving apart
  float h_hi;                ///< the largest h the neighbour grid searches [m] (its cell size)
  float h_top;               ///< the largest h of the depth pass [m] (the force pass's reach)
  /// Particles of unequal sizes (adaptive resolution): a pair's kernel is the larger particle's,
  /// W(r, max(h_i, h_j)), in the depth sum and the pressure, so that a small particle beside large ones
  /// sees their water spread as they spread it (with its own h alone it saw too few neighbours, and the
  /// depth swung by tens of per cent). The depth pass reads the neighbours' h of the last step from
  /// `neighbour_h` (it writes its own particle's). nullptr: every kernel is the particle's own h_i (and
  /// the pressure the mean of both particles' gradients), as without adaptivity.
  const float* neighbour_h = nullptr;
};

/// The share of the kernel W(., h) around (x, y) that lies in closed nodata cells, by a 3 x 3
/// quadrature per cell; at most 0.75, so that a depth renormalised by it stays bounded.
RAINFLOOD_HD inline float nodata_wall_share(const ShallowTerrainView& t, float x, float y, float h) {
  if (!t.near_nodata_wall[t.cell_of(x, y)]) return 0.0f;
  float share = 0;
  const float qx = t.dx / 3.0f, qy = t.dy / 3.0f;
  t.for_cells_near(x, y, 2.0f * h + t.dx + t.dy, [&](int ix, int iy, float xc, float yc) {
    if (!t.inside(ix, iy) || t.valid[iy * t.nx + ix] || t.nodata_open) return;
    for (int sy = -1; sy <= 1; ++sy)
      for (int sx = -1; sx <= 1; ++sx) {
        const float rx = xc + static_cast<float>(sx) * qx - x, ry = yc + static_cast<float>(sy) * qy - y;
        share += qx * qy * wendland2d(rx * rx + ry * ry, h);
      }
  });
  return min_f(share, 0.75f);
}

/// sum_j V_j W(x_i - x_j, h) [m] with the mirror images across closed domain edges (and corners),
/// renormalised by the kernel's share in nodata walls and by the lattice sum.
RAINFLOOD_HD inline float shallow_depth_sum(const ShallowParticlesView& p, const ShallowNeighbours& nb, const ShallowTerrainView& t,
                                            float lattice_norm, float xi, float yi, float h, const float* neighbour_h = nullptr,
                                            float reach_h = 0.0f) {
  const float reach = 2.0f * max_f(h, neighbour_h ? reach_h : 0.0f);
  const ShallowMirrors mirror = mirrors_for(t, nb, xi, yi, reach);
  const float inv_h2 = 1.0f / (h * h);
  float sum = 0;
  nb.for_near(xi, yi, reach, [&](std::uint32_t j) {
    const float xj = p.x[j], yj = p.y[j];
    const float hj = neighbour_h ? neighbour_h[j] : 0.0f;
    const float inv_hij2 = hj > h ? 1.0f / (hj * hj) : inv_h2;
    auto add = [&](float px, float py) {
      const float rx = px - xi, ry = py - yi;
      const float w = wendland2d_inv(rx * rx + ry * ry, inv_hij2);
      if (w > 0.0f) sum += p.volume_m3(j) * w;
    };
    add(xj, yj);
    if (mirror.any()) mirror.for_images(xj, yj, nb.width, nb.height, [&](float mx, float my, bool, bool) { add(mx, my); });
  });
  return sum / (1.0f - nodata_wall_share(t, xi, yi, h)) * lattice_norm;
}

/// Depth and smoothing length of particle i together, by fixed-point iteration from its last h
/// (Vacondio, Rogers & Stansby 2012; 2 to 3 sums to 1e-3). Writes d, h and area of i.
RAINFLOOD_HD inline void shallow_depth(const ShallowParticlesView& p, const ShallowNeighbours& nb, const ShallowTerrainView& t,
                                       const ShallowParams& prm, const ShallowPassParams& pp, std::int64_t i) {
  const float xi = p.x[i], yi = p.y[i];
  const float vi = p.volume_m3(i);
  float h = min_f(max_f(p.h[i], prm.h_min), pp.h_hi);
  const float reach_h = pp.neighbour_h && nb.reach_h ? nb.reach_h[nb.cell_of(xi, yi)] : pp.h_top;
  float d = shallow_depth_sum(p, nb, t, pp.lattice_norm, xi, yi, h, pp.neighbour_h, reach_h);
  for (int it = 0; it < 2; ++it) {
    const float h_new = smoothing_length_for(vi, d, prm.smoothing_ratio, prm.h_min, pp.h_hi);
    if (fabsf(h_new - h) <= 1e-3f * h) break;
    h = h_new;
    d = shallow_depth_sum(p, nb, t, pp.lattice_norm, xi, yi, h, pp.neighbour_h, reach_h);
  }
  p.d[i] = d;
  p.h[i] = h;
  p.area[i] = vi / d;
}

/// The bed at (x, y) seen through the kernel of smoothing length h: the kernel-weighted mean of the
/// valid DEM cell centres within 2h (the bilinear bed where none is). A particle's surface is its
/// depth plus this bed: both are smoothed at its h.
RAINFLOOD_HD inline float smoothed_bed(const ShallowTerrainView& t, float x, float y, float h) {
  float sum = 0, weight = 0;
  t.for_cells_near(x, y, 2.0f * h, [&](int ix, int iy, float xc, float yc) {
    if (!t.inside(ix, iy) || !t.valid[static_cast<std::int64_t>(iy) * t.nx + ix]) return;
    const float w = wendland2d((xc - x) * (xc - x) + (yc - y) * (yc - y), h);
    sum += w * t.bed[static_cast<std::int64_t>(iy) * t.nx + ix];
    weight += w;
  });
  return weight > 0 ? sum / weight : t.bed_at(x, y);
}

/// Calls f(c, rx, ry) for every k-th valid DEM cell centre within 2h of (x, y), on the grid's own
/// multiples of k = h / (1.3 cell) (at least 1), with (rx, ry) [m] from (x, y) to the centre: about 20
/// samples whatever h is, for the bed seen through a kernel many cells wide.
template <class F>
RAINFLOOD_HD inline void for_sampled_cells(const ShallowTerrainView& t, float x, float y, float h, const F& f) {
  const int k = max_int(1, static_cast<int>(h / (1.3f * max_f(t.dx, t.dy))));
  const float radius = 2.0f * h;
  const int ix0 = max_int(0, static_cast<int>(floorf((x - radius) / t.dx - 0.5f)) + 1);
  const int ix1 = min_int(t.nx - 1, static_cast<int>(floorf((x + radius) / t.dx - 0.5f)));
  const int iy0 = max_int(0, static_cast<int>(floorf((y - radius) / t.dy - 0.5f)) + 1);
  const int iy1 = min_int(t.ny - 1, static_cast<int>(floorf((y + radius) / t.dy - 0.5f)));
  for (int iy = (iy0 + k - 1) / k * k; iy <= iy1; iy += k)
    for (int ix = (ix0 + k - 1) / k * k; ix <= ix1; ix += k) {
      const std::int64_t c = static_cast<std::int64_t>(iy) * t.nx + ix;
      if (!t.valid[c]) continue;
      f(c, (static_cast<float>(ix) + 0.5f) * t.dx - x, (static_cast<float>(iy) + 0.5f) * t.dy - y);
    }
}

/// smoothed_bed from the cells for_sampled_cells gives: the surface of a particle many cells wide, for
/// the maps.
RAINFLOOD_HD inline float smoothed_bed_sampled(const ShallowTerrainView& t, float x, float y, float h) {
  const float inv_h2 = 1.0f / (h * h);
  float sum = 0, weight = 0;
  for_sampled_cells(t, x, y, h, [&](std::int64_t c, float rx, float ry) {
    const float w = wendland2d_inv(rx * rx + ry * ry, inv_h2);
    sum += w * t.bed[c];
    weight += w;
  });
  return weight > 0 ? sum / weight : t.bed_at(x, y);
}

/// The bed's gradient at (x, y) seen through the kernel of smoothing length h: the kernel-weighted
/// least-squares gradient over the DEM cell centres within 2h, which is grad (W * b) in the continuum,
/// the same smoothing the depth by summation gives the water (so a lake at rest balances); exact for
/// a plane. Nodata cells take no part. Falls back to the bilinear gradient where too few cells lie
/// within reach.
RAINFLOOD_HD inline void smoothed_bed_gradient(const ShallowTerrainView& t, float x, float y, float h, float& gx, float& gy) {
  const float b0 = bed_height(t.bed_view(), x, y, gx, gy);
  float sx = 0, sy = 0, mxx = 0, mxy = 0, myy = 0;
  for_sampled_cells(t, x, y, h, [&](std::int64_t c, float rx, float ry) {
    const float f = wendland2d_grad_factor(rx * rx + ry * ry, h);
    if (f <= 0.0f) return;
    const float db = t.bed[c] - b0;
    sx += f * db * rx;
    sy += f * db * ry;
    mxx += f * rx * rx;
    mxy += f * rx * ry;
    myy += f * ry * ry;
  });
  const float det = mxx * myy - mxy * mxy;
  if (!(det > 1e-3f * (mxx * myy))) return;
  gx = (myy * sx - mxy * sy) / det;
  gy = (mxx * sy - mxy * sx) / det;
}

/// The acceleration of particle i: the variational pressure pairs, Monaghan's viscosity (both with the
/// mirror images across closed edges, their velocity reflected) and the raster's bed slope. Pairs
/// interact within 2 max(h_i, h_j); the neighbour cells farther than 2 max(h_i, their largest h) are
/// skipped. Writes ax, ay of i.
RAINFLOOD_HD inline void shallow_force(const ShallowParticlesView& p, const ShallowNeighbours& nb, const ShallowTerrainView& t,
                                       const ShallowParams& prm, const ShallowPassParams& pp, std::int64_t i) {
  const float g = prm.gravity, alpha = prm.viscosity_alpha, separating = pp.separating_share;
  const float xi = p.x[i], yi = p.y[i], ui = p.u[i], vi = p.v[i];
  const float hi = p.h[i], di = p.d[i];
  const PairSide side_i = pair_side(hi, di, g);
  float ax = 0, ay = 0;
  const float reach = 2.0f * max_f(hi, nb.reach_h ? nb.reach_h[nb.cell_of(xi, yi)] : pp.h_top);
  auto neighbour = [&](float xj, float yj, float uj, float vj, std::uint32_t j) {
    const float rx = xj - xi, ry = yj - yi;
    const float r2 = rx * rx + ry * ry;
    const float hj = p.h[j];
    const float reach_ij = 2.0f * max_f(hi, hj);  // every term of the pair vanishes beyond it
    if (r2 <= 0.0f || r2 >= reach_ij * reach_ij) return;
    const float approach = (uj - ui) * rx + (vj - vi) * ry;
    const PairSide side_j = pair_side(hj, p.d[j], g);
    const float f = pp.neighbour_h ? shallow_pair_factor_larger_kernel(g, alpha, separating, p.volume_m3(j), sqrtf(r2), r2, approach, side_i, side_j)
                                   : shallow_pair_factor(g, alpha, separating, p.volume_m3(j), sqrtf(r2), r2, approach, side_i, side_j);
    ax -= f * rx;
    ay -= f * ry;
  };
  const ShallowMirrors mirror = mirrors_for(t, nb, xi, yi, reach);
  nb.for_reaching(xi, yi, reach, [&](std::int64_t c) { return 2.0f * max_f(hi, nb.cell_h[c]); }, [&](std::uint32_t j) {
    const float xj = p.x[j], yj = p.y[j], uj = p.u[j], vj = p.v[j];
    if (j != static_cast<std::uint32_t>(i)) neighbour(xj, yj, uj, vj, j);
    if (!mirror.any()) return;
    mirror.for_images(xj, yj, nb.width, nb.height,
                      [&](float mx, float my, bool flip_x, bool flip_y) { neighbour(mx, my, flip_x ? -uj : uj, flip_y ? -vj : vj, j); });
  });
  float gx = 0, gy = 0;
  smoothed_bed_gradient(t, xi, yi, hi, gx, gy);
  p.ax[i] = ax - g * gx;
  p.ay[i] = ay - g * gy;
}

/// particle_dt of particle i [s], with the Manning n of the DEM cell it stands on.
RAINFLOOD_HD inline float shallow_particle_dt(const ShallowParticlesView& p, const ShallowTerrainView& t, const ShallowParams& prm, float cfl,
                                              std::int64_t i) {
  const float n = t.manning ? t.manning[t.cell_of(p.x[i], p.y[i])] : prm.manning_n;
  return particle_dt(p.h[i], p.u[i], p.v[i], p.d[i], p.ax[i], p.ay[i], prm.gravity, cfl, n, prm.friction_depth_min);
}

/// What the kick and drift did to a particle.
struct ShallowMove {
  bool leaving;  ///< it crossed into an open edge or open nodata: its volume is outflow
  bool finite;   ///< its velocity and position are finite
};

/// Kick, implicit Manning friction and drift of particle i over dt [s]; a particle that would
/// enter a wall has that part of its move undone.
RAINFLOOD_HD inline ShallowMove shallow_kick_drift(const ShallowParticlesView& p, const ShallowTerrainView& t, const ShallowParams& prm,
                                                   float dt, std::int64_t i) {
  float u = p.u[i] + dt * p.ax[i];
  float v = p.v[i] + dt * p.ay[i];
  const float x0 = p.x[i], y0 = p.y[i];
  const float n = t.manning ? t.manning[t.cell_of(x0, y0)] : prm.manning_n;
  manning_friction(u, v, dt, prm.gravity, n, p.d[i], prm.friction_depth_min);
  float x = x0 + dt * u, y = y0 + dt * v;
  const int cx = static_cast<int>(floorf(x / t.dx)), cy = static_cast<int>(floorf(y / t.dy));
  ShallowMove m{false, true};
  if (t.is_outflow(cx, cy)) {
    m.leaving = true;
  } else {
    reflect_at_walls(x0, y0, x, y, u, v, t.dx, t.dy, [&t](int wx, int wy) { return t.is_wall(wx, wy) || t.is_outflow(wx, wy); });
  }
  m.finite = is_finite(u) && is_finite(v) && is_finite(x) && is_finite(y);
  p.u[i] = u;
  p.v[i] = v;
  p.x[i] = x;
  p.y[i] = y;
  return m;
}

/// shallow_kick_drift of particle i with its outcome as flags: leaving[i] = 1 where it crossed into an
/// open edge or open nodata, not_finite[i] = 1 where its velocity or position is no longer finite.
RAINFLOOD_HD inline void shallow_kick_drift_flags(const ShallowParticlesView& p, const ShallowTerrainView& t, const ShallowParams& prm,
                                                  float dt, std::int64_t i, std::uint8_t* leaving, std::uint8_t* not_finite) {
  const ShallowMove m = shallow_kick_drift(p, t, prm, dt, i);
  leaving[i] = m.leaving ? 1 : 0;
  not_finite[i] = m.finite ? 0 : 1;
}

/// The adaptive resolution's criteria (docs/shallow.md, "Adaptive resolution"): each particle's target
/// size is the finest size times the smallest of five factors, clamped to [1, coarsest / finest].
struct ShallowAdaptParams {
  bool on;              ///< false: every particle's target is the finest size
  float finest;         ///< [m] shallow.resolution_m
  float coarsest;       ///< [m] shallow.coarsest_m
  float depth_scale;    ///< [m] the depth at which the depth factor d / depth_scale is 1: films stay fine
  float froude_scale;   ///< the Froude number at which froude_scale / Fr is 1: fast water stays fine
  float bed_share;      ///< the bed may vary by this share of the depth across a particle: steep beds stay fine
  float edge_ratio;     ///< sizes grow by at most 1 / edge_ratio of the distance from a dry cell or a finer particle
  float wall_ratio;     ///< a particle is at most 1 / wall_ratio of its distance to a wall, nodata or the domain's edge
  float split_froude_factor;  ///< the split's Froude scale as a multiple of froude_scale (the merge's)
};

/// The target size [m] of a particle of depth d [m] and speed [m/s] over a bed of slope `slope` (rise
/// over run), at `edge_distance` [m] from the nearest nodata cell or domain edge (the distance from dry
/// cells and finer particles is the grading's, after this).
/// flow_only: the flow's criteria alone (depth and speed), which decide when a particle must split; the
/// ground's (bed, walls) only stop it from merging, so a particle that drifts in still water next to a
/// steep bank or a wall does not split and merge again and again.
RAINFLOOD_HD inline float shallow_target_size(const ShallowAdaptParams& a, float d, float speed, float g, float slope, float edge_distance,
                                              bool flow_only = false) {
  if (!a.on) return a.finest;
  const float top = a.coarsest / a.finest;
  float f = d / a.depth_scale;
  const float froude = speed / sqrtf(g * max_f(d, 1e-6f));
  // The split's Froude scale is split_froude_factor times the merge's: a lake's slow noise neither
  // coarsens it further nor splits it.
  const float froude_scale = flow_only ? a.split_froude_factor * a.froude_scale : a.froude_scale;
  if (froude * top > froude_scale) f = min_f(f, froude_scale / froude);
  if (!flow_only) {
    if (slope * a.finest * top > a.bed_share * d) f = min_f(f, a.bed_share * d / (slope * a.finest));
    f = min_f(f, edge_distance / (a.wall_ratio * a.finest));
  }
  f = f < 1.0f ? 1.0f : f;
  return a.finest * (f > top ? top : f);
}

/// The nearest particle to i within max(h_i, resolution) that is not `gone` (the lower index on a tie),
/// or k_no_shallow_particle: the partner a crowded particle merges with. With adaptive sizes (`size`, the
/// particles' target sizes [m], not null) the search reaches max(h_i, resolution, size_i / 2), and a
/// partner qualifies only if the pair's area stays under merged_area_max x the smaller target size^2, so
/// that the merged particle does not split again at once (the hysteresis), and if it is at most twice
/// as large as i (so that particles coarsen in like pairs and neighbours keep like sizes) and crowded
/// itself (area under crowded_share x its own target^2: a fine particle at a shore is not swallowed by a
/// coarser one beside it, which would move the shore's water inwards).
RAINFLOOD_HD inline std::uint32_t shallow_merge_partner(const ShallowParticlesView& p, const ShallowNeighbours& nb, const std::uint8_t* gone,
                                                        float resolution, std::int64_t i, const float* size = nullptr,
                                                        float merged_area_max = 0.0f, float crowded_share = 0.0f) {
  const float xi = p.x[i], yi = p.y[i];
  const float reach = size ? fmax3(p.h[i], resolution, 0.5f * size[i]) : max_f(p.h[i], resolution);
  std::uint32_t best = k_no_shallow_particle;
  float best_r2 = reach * reach;
  nb.for_near(xi, yi, reach, [&](std::uint32_t j) {
    if (static_cast<std::int64_t>(j) == i || static_cast<std::int64_t>(j) >= p.n || gone[j]) return;
    if (size) {
      const float s = min_f(size[i], size[j]);
      if (!(p.area[i] + p.area[j] < merged_area_max * s * s)) return;
      if (!(p.area[j] < crowded_share * size[j] * size[j])) return;  // both crowded (Vacondio et al. 2013)
      if (p.area[j] > 2.0f * p.area[i]) return;  // like sizes only: coarsening stays graded
    }
    const float rx = p.x[j] - xi, ry = p.y[j] - yi;
    const float r2 = rx * rx + ry * ry;
    if (r2 < best_r2 || (r2 == best_r2 && j < best)) {
      best_r2 = r2;
      best = j;
    }
  });
  return best;
}

/// Whether particle j's water may be drawn on DEM cell (ix, iy): a valid cell whose bed lies below
/// the particle's surface eta_j [m].
RAINFLOOD_HD inline bool shallow_splat_target(const ShallowTerrainView& t, float eta_j, int ix, int iy) {
  if (!t.inside(ix, iy)) return false;
  const std::int64_t c = static_cast<std::int64_t>(iy) * t.nx + ix;
  return t.valid[c] && t.bed[c] < eta_j;
}

/// The radius [m] of particle i's footprint: the disc of its area V / d (0 for a particle without depth).
RAINFLOOD_HD inline float shallow_footprint_radius(const ShallowParticlesView& p, std::int64_t i) {
  const float area = p.d[i] > 0 ? p.volume_m3(i) / p.d[i] : 0.0f;
  return sqrtf(area / 3.14159265f);
}

/// Calls f(c, r2) for every DEM cell c under particle i's footprint: the disc of its area V / d around
/// it, where the bed lies below its surface eta_i; r2 [m^2] is the squared distance to the cell's centre.
template <class F>
RAINFLOOD_HD inline void for_footprint_cells(const ShallowParticlesView& p, const ShallowTerrainView& t, float eta_i, std::int64_t i, const F& f) {
  const float r = shallow_footprint_radius(p, i);
  const float xi = p.x[i], yi = p.y[i];
  t.for_cells_near(xi, yi, r, [&](int ix, int iy, float xc, float yc) {
    if (!shallow_splat_target(t, eta_i, ix, iy)) return;
    const float r2 = (xc - xi) * (xc - xi) + (yc - yi) * (yc - yi);
    if (r2 <= r * r) f(static_cast<std::int64_t>(iy) * t.nx + ix, r2);
  });
}

/// The depth map's splat of particle i: 1 / (sum of its kernel over the DEM cells it may wet), or 0
/// when its kernel meets no such cell centre (its volume then stays in its own cell). splat_h [m] is
/// the particle's splat smoothing length, max(h_i, the DEM cell's reach).
RAINFLOOD_HD inline float shallow_splat_norm(const ShallowParticlesView& p, const ShallowTerrainView& t, float eta_i, float splat_h, std::int64_t i) {
  // Row by row over the cells of the disc of radius 2 splat_h (the support), each row's cells in eight
  // lanes summed apart: the weights the gather gives (wendland2d), in a fixed order.
  const float xi = p.x[i], yi = p.y[i];
  const float inv_h2 = 1.0f / (splat_h * splat_h);
  const float radius = 2.0f * splat_h;
  const int iy0 = max_int(0, static_cast<int>(floorf((yi - radius) / t.dy - 0.5f)) + 1);
  const int iy1 = min_int(t.ny - 1, static_cast<int>(floorf((yi + radius) / t.dy - 0.5f)));
  float s = 0;
  for (int iy = iy0; iy <= iy1; ++iy) {
    const float ry = (static_cast<float>(iy) + 0.5f) * t.dy - yi;
    const float ry2 = ry * ry;
    const float chord2 = radius * radius - ry2;
    if (!(chord2 > 0.0f)) continue;
    const float half = sqrtf(chord2) + t.dx;  // a cell wider than the chord: the kernel is 0 beyond the support
    const int ix0 = max_int(0, static_cast<int>(floorf((xi - half) / t.dx - 0.5f)) + 1);
    const int ix1 = min_int(t.nx - 1, static_cast<int>(floorf((xi + half) / t.dx - 0.5f)));
    const std::int64_t row = static_cast<std::int64_t>(iy) * t.nx;
    float lane[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    auto weight = [&](int ix) {
      const float rx = (static_cast<float>(ix) + 0.5f) * t.dx - xi;
      const float w = wendland2d_inv(rx * rx + ry2, inv_h2);
      return (t.valid[row + ix] != 0 && t.bed[row + ix] < eta_i) ? w : 0.0f;
    };
    int ix = ix0;
    for (; ix + 8 <= ix1 + 1; ix += 8)
      for (int k = 0; k < 8; ++k) lane[k] += weight(ix + k);
    for (; ix <= ix1; ++ix) lane[0] += weight(ix);
    s += ((lane[0] + lane[1]) + (lane[2] + lane[3])) + ((lane[4] + lane[5]) + (lane[6] + lane[7]));
  }
  return s > 0 ? 1.0f / s : 0.0f;
}

/// The water [m^3] particle j puts on DEM cell c = (ix, iy), centre (xc, yc), by the splat:
/// V_j W(r, max(h_j, splat_h_min)) norm_j where the cell is one of its targets; a particle without a
/// footprint (norm 0) puts all of V_j on the valid cell it stands in; 0 elsewhere.
RAINFLOOD_HD inline double shallow_splat_weight(const ShallowParticlesView& p, const ShallowTerrainView& t, const float* eta, const float* norm,
                                                float splat_h_min, std::uint32_t j, int ix, int iy, std::int64_t c, float xc, float yc) {
  double w = 0;
  if (norm[j] > 0) {
    const float rx = p.x[j] - xc, ry = p.y[j] - yc, h = max_f(p.h[j], splat_h_min);
    const float r2 = rx * rx + ry * ry;
    if (r2 > 4.001f * h * h) return 0.0;  // beyond the support (with a margin for the kernel's own rounding)
    if (!shallow_splat_target(t, eta[j], ix, iy)) return 0.0;
    w = static_cast<double>(wendland2d(r2, h)) * norm[j];
  } else if (t.valid[c] && t.cell_of(p.x[j], p.y[j]) == c) {
    w = 1.0;
  }
  return w * (static_cast<double>(p.volume[j]) * k_volume_unit_m3);
}

/// |u_j| [m/s] in double, the splat's weight for the speed map.
RAINFLOOD_HD inline double shallow_splat_speed(const ShallowParticlesView& p, std::uint32_t j) {
  return sqrt(static_cast<double>(p.u[j]) * p.u[j] + static_cast<double>(p.v[j]) * p.v[j]);
}

/// The water [m^3] and its |u|-weighted sum [m^4/s] the particles put on DEM cell c by the splat: a
/// gather over the neighbour cells whose particles can reach it (bin_reach [m] per neighbour cell,
/// reach_top [m] their largest), in sorted order.
RAINFLOOD_HD inline void shallow_splat_cell(const ShallowParticlesView& p, const ShallowNeighbours& nb, const ShallowTerrainView& t,
                                            const float* eta, const float* norm, const float* bin_reach, float splat_h_min, float reach_top,
                                            std::int64_t c, double& vol, double& mom) {
  const int ix = static_cast<int>(c % t.nx), iy = static_cast<int>(c / t.nx);
  const float xc = (static_cast<float>(ix) + 0.5f) * t.dx, yc = (static_cast<float>(iy) + 0.5f) * t.dy;
  vol = 0;
  mom = 0;
  nb.for_reaching(xc, yc, reach_top, [&](std::int64_t b) { return bin_reach[b]; }, [&](std::uint32_t j) {
    const double w = shallow_splat_weight(p, t, eta, norm, splat_h_min, j, ix, iy, c, xc, yc);
    if (w == 0.0) return;
    vol += w;
    mom += w * shallow_splat_speed(p, j);
  });
}

/// The same sums as shallow_splat_cell, scattered from particle j onto the DEM cells of rows
/// [row0, row1): f(c, w) for every cell c where its weight w [m^3] is not 0. Scattering the particles in
/// their sorted order gives each cell the gather's terms in the gather's order.
template <class F>
RAINFLOOD_HD inline void shallow_splat_scatter(const ShallowParticlesView& p, const ShallowTerrainView& t, const float* eta, const float* norm,
                                               float splat_h_min, std::uint32_t j, int row0, int row1, const F& f) {
  const float reach = norm[j] > 0 ? 2.0f * max_f(p.h[j], splat_h_min) : 0.5f * max_f(t.dx, t.dy);
  const float xj = p.x[j], yj = p.y[j];
  const int ix0 = max_int(0, static_cast<int>(floorf((xj - reach) / t.dx - 0.5f)));
  const int ix1 = min_int(t.nx - 1, static_cast<int>(floorf((xj + reach) / t.dx - 0.5f)) + 1);
  const int iy0 = max_int(row0, static_cast<int>(floorf((yj - reach) / t.dy - 0.5f)));
  const int iy1 = min_int(row1 - 1, static_cast<int>(floorf((yj + reach) / t.dy - 0.5f)) + 1);
  for (int iy = iy0; iy <= iy1; ++iy) {
    const float yc = (static_cast<float>(iy) + 0.5f) * t.dy;
    for (int ix = ix0; ix <= ix1; ++ix) {
      const std::int64_t c = static_cast<std::int64_t>(iy) * t.nx + ix;
      const double w = shallow_splat_weight(p, t, eta, norm, splat_h_min, j, ix, iy, c, (static_cast<float>(ix) + 0.5f) * t.dx, yc);
      if (w != 0.0) f(c, w);
    }
  }
}

/// The most one particle may hold: half the 64-bit count (9.2e6 m3), so that a merge or a rain share
/// can never wrap around.
inline constexpr VolumeCount k_particle_volume_cap = VolumeCount{1} << 63;

/// Merges particle j into particle i if the pair stays under the volume cap and its volume-weighted
/// position is a free cell: volume exact, momentum kept, h the larger. grow_h (adaptive resolution): the
/// merged h is sqrt(h_i^2 + h_j^2) instead, since h^2 grows with the area V / d and the pair's areas add,
/// so the merged particle starts at the h its depth sum converges to (Vacondio et al. 2013 choose it to
/// keep the density; from the larger h the first sums overestimate the merged depth and push the
/// neighbours away, which repeated merging turns into noise). Returns whether it did.
RAINFLOOD_HD inline bool shallow_merge_into(const ShallowParticlesView& p, const ShallowTerrainView& t, std::int64_t i, std::int64_t j,
                                            bool grow_h = false) {
  if (p.volume[i] > k_particle_volume_cap - p.volume[j]) return false;
  const double vi = static_cast<double>(p.volume[i]), vj = static_cast<double>(p.volume[j]), v = vi + vj;
  const auto x = static_cast<float>((vi * p.x[i] + vj * p.x[j]) / v);
  const auto y = static_cast<float>((vi * p.y[i] + vj * p.y[j]) / v);
  if (!t.is_free(x, y)) return false;
  p.x[i] = x;
  p.y[i] = y;
  p.u[i] = static_cast<float>((vi * p.u[i] + vj * p.u[j]) / v);
  p.v[i] = static_cast<float>((vi * p.v[i] + vj * p.v[j]) / v);
  p.d[i] = static_cast<float>((vi * p.d[i] + vj * p.d[j]) / v);
  p.h[i] = grow_h ? sqrtf(p.h[i] * p.h[i] + p.h[j] * p.h[j]) : max_f(p.h[i], p.h[j]);
  p.volume[i] += p.volume[j];
  p.area[i] = static_cast<float>(v * k_volume_unit_f) / p.d[i];
  return true;
}

/// cos and sin of k * 60 degrees as single-precision math gives them: the hexagon of the split.
RAINFLOOD_HD inline void split_direction(int k, float& c, float& s) {
  switch (k) {
    case 0: c = 1.0f; s = 0.0f; break;
    case 1: c = 0x1.fffffep-2f; s = 0x1.bb67bp-1f; break;
    case 2: c = -0x1.000002p-1f; s = 0x1.bb67aep-1f; break;
    case 3: c = -1.0f; s = -0x1.777a5cp-24f; break;
    case 4: c = -0x1.fffffap-2f; s = -0x1.bb67bp-1f; break;
    default: c = 0x1.fffffap-2f; s = -0x1.bb67bp-1f; break;
  }
}

/// The direction of the split's child k of particle i: the hexagon turned so that child 0 points along
/// the particle's velocity (along +x when it is at rest), so that a front spreads its children ahead of
/// it in whatever direction it runs (a fixed hexagon advanced fronts along x further than along y).
RAINFLOOD_HD inline void split_child_direction(const ShallowParticlesView& p, std::int64_t i, int k, float& c, float& s) {
  split_direction(k, c, s);
  const float u = p.u[i], v = p.v[i];
  const float speed2 = u * u + v * v;
  if (!(speed2 > 1e-12f)) return;
  const float inv = 1.0f / sqrtf(speed2);
  const float cu = u * inv, su = v * inv;
  const float rc = c * cu - s * su, rs = c * su + s * cu;
  c = rc;
  s = rs;
}

/// Whether particle i splits: spread over more than a_max [m^2], holding at least min_volume counts,
/// with the six children's places (a hexagon of radius k_split_radius h) in free cells.
RAINFLOOD_HD inline bool shallow_wants_split(const ShallowParticlesView& p, const ShallowTerrainView& t, float a_max, VolumeCount min_volume,
                                             std::int64_t i) {
  if (!(p.area[i] > a_max) || p.volume[i] < min_volume) return false;
  const float radius = k_split_radius * p.h[i];
  for (int k = 0; k < 6; ++k) {
    float c = 0, s = 0;
    split_child_direction(p, i, k, c, s);
    if (!t.is_free(p.x[i] + radius * c, p.y[i] + radius * s)) return false;
  }
  return true;
}

/// Vacondio et al. (2012)'s hexagonal split of particle i: six children at indices first .. first + 5
/// (arrays already that long), i the centre child. Volumes add up exactly; every child keeps the
/// velocity, the depth and the acceleration of the parent.
RAINFLOOD_HD inline void shallow_split(const ShallowParticlesView& p, std::int64_t i, std::int64_t first) {
  const float radius = k_split_radius * p.h[i];
  const VolumeCount total = p.volume[i];
  const auto side = static_cast<VolumeCount>(static_cast<double>(total) * (1.0 - k_split_centre_share) / 6.0);
  const float h = k_split_h_ratio * p.h[i];
  const float area = p.area[i] / 7.0f;
  for (int k = 0; k < 6; ++k) {
    float c = 0, s = 0;
    split_child_direction(p, i, k, c, s);
    const std::int64_t o = first + k;
    p.x[o] = p.x[i] + radius * c;
    p.y[o] = p.y[i] + radius * s;
    p.u[o] = p.u[i];
    p.v[o] = p.v[i];
    p.d[o] = p.d[i];
    p.h[o] = h;
    p.area[o] = area;
    p.ax[o] = p.ax[i];
    p.ay[o] = p.ay[i];
    p.volume[o] = side;
  }
  p.volume[i] = total - 6 * side;
  p.h[i] = h;
  p.area[i] = area;
}

}  // namespace rainflood::physics
