#include "sph/sph_config.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace rainflood::sph {
namespace {

void require(bool ok, const char* key, double value, const char* expected) {
  if (!ok) throw ConfigError(std::string("sph.") + key + " = " + std::to_string(value) + ": expected " + expected);
}

}  // namespace

double rest_lattice_kernel_sum(double support_factor) {
  // In units of s = 1: sum over the cubic lattice of W_poly6 with h = support_factor.
  const double h = support_factor;
  const int reach = static_cast<int>(std::ceil(h));
  const double pi = 3.14159265358979323846;
  const double norm = 315.0 / (64.0 * pi * std::pow(h, 9));
  double sum = 0;
  for (int k = -reach; k <= reach; ++k)
    for (int j = -reach; j <= reach; ++j)
      for (int i = -reach; i <= reach; ++i) {
        const double r2 = i * i + j * j + k * k;
        if (r2 < h * h) sum += norm * std::pow(h * h - r2, 3);
      }
  return sum;
}

double rest_lattice_gradient_moment(double support_factor) {
  // In units of s = 1: sum_j x_j^2 / r (-dW_spiky/dr), the lattice value of sum V (r_j - r_i) (x) grad W
  // (= 1 in the continuum).
  const double h = support_factor;
  const int reach = static_cast<int>(std::ceil(h));
  const double pi = 3.14159265358979323846;
  double sum = 0;
  for (int k = -reach; k <= reach; ++k)
    for (int j = -reach; j <= reach; ++j)
      for (int i = -reach; i <= reach; ++i) {
        const double r = std::sqrt(static_cast<double>(i * i + j * j + k * k));
        if (r <= 0 || r >= h) continue;
        sum += static_cast<double>(i * i) / r * 45.0 / (pi * std::pow(h, 6)) * (h - r) * (h - r);
      }
  return sum;
}

SphRun make_sph_run(const SphConfig& c) {
  require(c.spacing_m > 0 && c.spacing_m <= 100, "spacing_m", c.spacing_m, "0 < s <= 100 m");
  require(c.support_factor >= 1.0 && c.support_factor <= 4.0, "support_factor", c.support_factor, "1..4");
  require(c.rest_density_kg_m3 > 0, "rest_density_kg_m3", c.rest_density_kg_m3, "> 0");
  require(c.expected_depth_m > 0, "expected_depth_m", c.expected_depth_m, "> 0 m");
  require(c.expected_speed_m_s >= 0, "expected_speed_m_s", c.expected_speed_m_s, ">= 0 m/s");
  require(c.sound_speed_m_s >= 0, "sound_speed_m_s", c.sound_speed_m_s, ">= 0 m/s (0 = derived)");
  require(c.viscosity_pa_s >= 0, "viscosity_pa_s", c.viscosity_pa_s, ">= 0 Pa s");
  require(c.artificial_viscosity >= 0 && c.artificial_viscosity <= 1, "artificial_viscosity", c.artificial_viscosity,
          "0..1");
  require(c.sigma_n_m >= 0, "sigma_n_m", c.sigma_n_m, ">= 0 N/m");
  require(c.surface_threshold_per_h >= 0, "surface_threshold_per_h", c.surface_threshold_per_h, ">= 0");
  require(c.restitution >= 0 && c.restitution <= 1, "restitution", c.restitution, "0..1");
  require(c.manning_n >= 0 && c.manning_n <= 1, "manning_n", c.manning_n, "0..1 s/m^(1/3)");
  require(c.gravity_m_s2 > 0, "gravity_m_s2", c.gravity_m_s2, "> 0 m/s^2");
  require(c.cfl > 0 && c.cfl <= 1, "cfl", c.cfl, "0 < cfl <= 1");
  require(c.force_factor > 0 && c.force_factor <= 1, "force_factor", c.force_factor, "0 < f <= 1");
  require(c.runaway_speed_m_s >= 0, "runaway_speed_m_s", c.runaway_speed_m_s, ">= 0 m/s (0 = 2 c)");
  require(c.neighbour_cells_per_h >= 1 && c.neighbour_cells_per_h <= 3, "neighbour_cells_per_h", c.neighbour_cells_per_h, "1, 2 or 3");

  SphRun run;
  // The volume of a particle is exact in counts; s is what that volume's cube root is in float.
  run.particle_volume = static_cast<physics::VolumeCount>(std::llround(std::pow(c.spacing_m, 3) / physics::k_volume_unit_m3));
  require(run.particle_volume >= 1000, "spacing_m", c.spacing_m, "a particle volume of at least 1e-9 m^3");
  run.spacing_m = c.spacing_m;
  run.cfl = c.cfl;
  run.force_factor = c.force_factor;
  run.neighbour_cells_per_h = c.neighbour_cells_per_h;
  const double h = c.support_factor * c.spacing_m;
  const double g = c.gravity_m_s2;
  run.sound_speed_m_s = c.sound_speed_m_s > 0
                            ? c.sound_speed_m_s
                            : 10.0 * std::max(c.expected_speed_m_s, std::sqrt(2.0 * g * c.expected_depth_m));
  const double cs = run.sound_speed_m_s;
  run.viscosity_pa_s = c.viscosity_pa_s + c.artificial_viscosity * c.rest_density_kg_m3 * h * cs / 8.0;

  physics::SphParams& p = run.params;
  p.kernel = physics::make_sph_kernel(static_cast<float>(h));
  p.spacing = static_cast<float>(c.spacing_m);
  p.rho0 = static_cast<float>(c.rest_density_kg_m3);
  p.mass = static_cast<float>(c.rest_density_kg_m3 * physics::to_m3(run.particle_volume));
  run.rest_lattice_sum = rest_lattice_kernel_sum(c.support_factor);
  p.density_mass = static_cast<float>(p.mass / run.rest_lattice_sum);
  run.rest_lattice_moment = rest_lattice_gradient_moment(c.support_factor);
  p.pressure_scale = static_cast<float>(1.0 / run.rest_lattice_moment);
  p.stiffness = static_cast<float>(cs * cs);
  p.viscosity = static_cast<float>(run.viscosity_pa_s);
  p.surface_tension = c.surface_tension;
  p.sigma = static_cast<float>(c.sigma_n_m);
  p.surface_threshold = static_cast<float>(c.surface_threshold_per_h / h);
  p.gravity = static_cast<float>(g);
  p.restitution = static_cast<float>(c.restitution);
  p.manning_n = static_cast<float>(c.manning_n);
  p.contact_offset = static_cast<float>(0.5 * c.spacing_m);
  p.runaway_speed = static_cast<float>(c.runaway_speed_m_s > 0 ? c.runaway_speed_m_s : 2.0 * cs);
  p.edges_open = c.edges_open;
  p.nodata_open = c.nodata_open;
  return run;
}

}  // namespace rainflood::sph
