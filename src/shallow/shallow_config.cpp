#include <algorithm>
#include <cmath>
#include <sstream>

#include "physics/shallow_passes.hpp"
#include "shallow/shallow_solver.hpp"

namespace rainflood::shallow {

namespace {
void check(const char* key, double value, double lo, double hi, const char* unit) {
  if (std::isfinite(value) && value >= lo && value <= hi) return;
  std::ostringstream msg;
  msg << key << " = " << value << ": expected " << lo << " to " << hi << (unit[0] ? " " : "") << unit;
  throw ConfigError(msg.str());
}
}  // namespace

void validate(const ShallowConfig& c) {
  check("shallow.gravity_m_s2", c.gravity_m_s2, 0.1, 100, "m/s^2");
  check("shallow.smoothing_ratio", c.smoothing_ratio, 1.0, 2.5, "");
  check("shallow.viscosity_alpha", c.viscosity_alpha, 0.0, 5.0, "");
  check("sph.manning_n", c.manning_n, 0.0, 1.0, "s/m^(1/3)");
  check("shallow.cfl", c.cfl, 0.01, 1.0, "");
  check("shallow.resolution_m", c.resolution_m, 0.0, 1e5, "m");
  check("shallow.birth_depth_m", c.birth_depth_m, 1e-6, 1.0, "m");
  check("shallow.friction_depth_min_m", c.friction_depth_min_m, 1e-7, 1.0, "m");
  check("shallow.split_area", c.split_area, 1.5, 100, "x resolution^2");
  check("shallow.merge_area", c.merge_area, 0.0, c.split_area / 8.0, "x resolution^2 (at most split_area / 8)");
  check("shallow.coarsest_m", c.coarsest_m, 0.0, 1e5, "m");  // against the finest size in solver_constants, which knows the DEM cell
}

namespace {
/// sum over a square lattice of spacing 1 of W(r, h = eta): 1.010 at eta = 1.3 (Wendland C2).
double square_lattice_sum(double eta) {
  double sum = 0;
  const int reach = static_cast<int>(std::ceil(2 * eta)) + 1;
  for (int m = -reach; m <= reach; ++m)
    for (int k = -reach; k <= reach; ++k) sum += physics::wendland2d(static_cast<float>(m * m + k * k), static_cast<float>(eta));
  return sum;
}
}  // namespace

SolverConstants solver_constants(const terrain::Terrain& t, const ShallowConfig& c) {
  SolverConstants k;
  physics::ShallowParams& p = k.params;
  p.gravity = static_cast<float>(c.gravity_m_s2);
  p.smoothing_ratio = static_cast<float>(c.smoothing_ratio);
  p.viscosity_alpha = static_cast<float>(c.viscosity_alpha);
  p.manning_n = static_cast<float>(c.manning_n);
  p.friction_depth_min = static_cast<float>(c.friction_depth_min_m);
  p.cell_dx = static_cast<float>(t.dx);
  p.cell_dy = static_cast<float>(t.dy);
  p.nx = t.nx();
  p.ny = t.ny();
  p.edges_open = c.edges_open;
  p.nodata_open = c.nodata_open;
  k.separating_share = static_cast<float>(c.viscosity_separating_share);
  k.cell_area = static_cast<float>(t.dx * t.dy);
  k.resolution = static_cast<float>(c.resolution_m > 0 ? c.resolution_m : std::sqrt(t.dx * t.dy));
  p.h_min = 0.25f * k.resolution;
  if (c.coarsest_m > 0 && c.coarsest_m < k.resolution) {
    std::ostringstream msg;
    msg << "shallow.coarsest_m = " << c.coarsest_m << ": expected at least the finest size, " << k.resolution
        << " m (shallow.resolution_m, or the DEM cell), or 0";
    throw ConfigError(msg.str());
  }
  k.coarsest = !c.adaptive ? k.resolution : static_cast<float>(c.coarsest_m > 0 ? c.coarsest_m : k_default_coarsening * k.resolution);
  k.adapt = physics::ShallowAdaptParams{c.adaptive && k.coarsest > k.resolution, k.resolution, k.coarsest,
                                        k_adapt_depth_scale_m, k_adapt_froude_scale, k_adapt_bed_share, k_adapt_edge_ratio,
                                        k_adapt_wall_ratio, k_adapt_split_froude_factor};
  k.cell_max = 2.0f * p.smoothing_ratio * k.resolution;
  k.h_max = 2.0f * p.smoothing_ratio * k.coarsest;
  k.splat_h = 0.6f * std::max(p.cell_dx, p.cell_dy);
  k.birth_volume = static_cast<physics::VolumeCount>(std::llround(c.birth_depth_m * t.dx * t.dy / physics::k_volume_unit_m3));
  if (k.birth_volume == 0) k.birth_volume = 1;
  k.width = p.cell_dx * static_cast<float>(p.nx);
  k.height = p.cell_dy * static_cast<float>(p.ny);
  k.lattice_norm = static_cast<float>(1.0 / square_lattice_sum(c.smoothing_ratio));
  k.h_birth = std::clamp(p.smoothing_ratio * std::sqrt(k.cell_area), p.h_min, k.h_max);
  return k;
}

NeighbourCells neighbour_cells_for(float h_top, const SolverConstants& k) {
  NeighbourCells c;
  c.size = std::max({1.25f * h_top, k.splat_h, k.params.h_min});
  c.size = std::min(std::max(c.size, k.splat_h), std::max(k.cell_max, k.splat_h));
  c.nx = std::max(1, static_cast<int>(std::ceil(k.width / c.size)));
  c.ny = std::max(1, static_cast<int>(std::ceil(k.height / c.size)));
  return c;
}

Particles prepared_particles(const Particles& in, const SolverConstants& k) {
  Particles out;
  for (std::size_t i = 0; i < in.size(); ++i) {
    out.push(in.x[i], in.y[i], in.volume[i], in.u[i], in.v[i]);
    out.d.back() = i < in.d.size() && in.d[i] > 0 ? in.d[i] : static_cast<float>(in.volume[i]) * physics::k_volume_unit_f / k.cell_area;
    out.h.back() = i < in.h.size() && in.h[i] > 0 ? std::clamp(in.h[i], k.params.h_min, k.h_max) : k.h_birth;
  }
  return out;
}

std::string particle_cap_message(double time_s, double resolution_m) {
  std::ostringstream msg;
  msg << "shallow-water SPH: at t = " << time_s << " s a particle would hold more than "
      << static_cast<double>(physics::k_particle_volume_cap) * physics::k_volume_unit_m3
      << " m3, the most its 64-bit volume count keeps; expected a finer shallow.resolution_m (now " << resolution_m << " m)";
  return msg.str();
}

std::string non_finite_message(double time_s, double dt_s) {
  std::ostringstream msg;
  msg << "shallow-water SPH: a non-finite velocity or position at t = " << time_s << " s (dt = " << dt_s
      << " s); expected a stable step: lower shallow.cfl";
  return msg.str();
}

core::Grid<std::uint8_t> near_nodata_walls(const core::Grid<std::uint8_t>& valid, bool nodata_open, float h_max, float dx, float dy) {
  core::Grid<std::uint8_t> near(valid.nx, valid.ny, 0);
  if (nodata_open) return near;
  const int reach = static_cast<int>(std::ceil(2.0f * h_max / std::min(dx, dy))) + 1;
  for (int iy = 0; iy < valid.ny; ++iy)
    for (int ix = 0; ix < valid.nx; ++ix) {
      if (valid.at(ix, iy)) continue;
      for (int oy = std::max(0, iy - reach); oy <= std::min(valid.ny - 1, iy + reach); ++oy)
        for (int ox = std::max(0, ix - reach); ox <= std::min(valid.nx - 1, ix + reach); ++ox) near.at(ox, oy) = 1;
    }
  return near;
}

ShallowConfig config_of(const scenario::Scenario& sc) {
  ShallowConfig c;
  c.manning_n = sc.manning_n;
  c.cfl = sc.sw_cfl;
  c.resolution_m = sc.sw_resolution_m;
  c.birth_depth_m = sc.sw_birth_depth_m;
  c.smoothing_ratio = sc.sw_smoothing_ratio;
  c.viscosity_alpha = sc.sw_viscosity_alpha;
  c.adaptive = sc.sw_adaptive;
  c.coarsest_m = sc.sw_coarsest_m;
  c.edges_open = sc.edges == "open";
  c.nodata_open = sc.nodata == "open";
  return c;
}

MemoryEstimate estimate_memory(int nx, int ny, double dx, double dy, double resolution_m) {
  MemoryEstimate e;
  e.resolution_m = resolution_m > 0 ? resolution_m : std::sqrt(dx * dy);
  const double cells = static_cast<double>(nx) * static_cast<double>(ny);
  e.particles = 1.5 * cells * dx * dy / (e.resolution_m * e.resolution_m);
  // Per cell: bed, validity, Manning's n, depth and speed maps, the rain's matrix (hits, volume) and
  // surface, the neighbour grid's share, the drops (about one per cell).
  const double per_cell = 4 + 1 + 4 + 8 + 12 + 4 + 8 + 28;
  e.bytes = e.particles * cpu_bytes_per_particle() + cells * per_cell;
  return e;
}

}  // namespace rainflood::shallow
