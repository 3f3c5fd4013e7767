#pragma once
// Scenario parameters of the SPH solver (units in the names) and the per-run constants derived
// from them (DESIGN.md §2 and §6).
#include <cstdint>

#include "physics/sph_particle.hpp"
#include "physics/volume_units.hpp"

namespace rainflood::sph {

struct SphConfig {
  double spacing_m = 0.0;              ///< particle spacing s [m]; 0 = default from the DEM cell and memory
  double support_factor = 2.0;         ///< h = support_factor * s (about 30 neighbours at 2)
  double rest_density_kg_m3 = 1000.0;  ///< rho_0
  double expected_depth_m = 1.0;       ///< H, the deepest water expected: c >= 10 sqrt(2 g H)
  double expected_speed_m_s = 3.0;     ///< the fastest flow expected: c >= 10 v
  double sound_speed_m_s = 0.0;        ///< numerical speed of sound c; 0 = derived from the two above
  double viscosity_pa_s = 1.0e-3;      ///< physical dynamic viscosity of water
  double artificial_viscosity = 0.05;  ///< alpha: adds mu = alpha rho_0 h c / 8 for stability
  bool surface_tension = false;        ///< colour-field surface tension (paper Fig. 8)
  double sigma_n_m = 0.0728;           ///< surface-tension coefficient [N/m]
  double surface_threshold_per_h = 0.5;  ///< |n| threshold l, in units of 1/h
  double restitution = 0.2;            ///< normal velocity kept after a bed reflection, 0..1
  double manning_n = 0.03;             ///< bed friction [s/m^(1/3)]; 0 = frictionless
  double gravity_m_s2 = 9.81;
  double cfl = 0.4;                    ///< dt <= cfl h / (c + |v|max)
  double force_factor = 0.25;          ///< dt <= force_factor sqrt(h / |a|max)
  double runaway_speed_m_s = 0.0;      ///< a particle faster than this is a failure; 0 = 2 c
  bool edges_open = true;              ///< domain edges: outflow (true) or walls
  bool nodata_open = true;             ///< nodata cells: outflow (true) or walls
  std::uint64_t seed = 1;              ///< birth positions (Philox)
  int neighbour_cells_per_h = 1;       ///< neighbour-grid cells per h, 1..3: speed only (the sums' order, so rounding)
};

/// Derived constants of one run.
struct SphRun {
  physics::SphParams params;
  double spacing_m = 0;
  double sound_speed_m_s = 0;
  double viscosity_pa_s = 0;                ///< total mu used
  physics::VolumeCount particle_volume = 0;  ///< s^3 in counts of 1e-12 m^3: the K of DESIGN.md §6
  double cfl = 0.4;
  double force_factor = 0.25;
  int neighbour_cells_per_h = 1;   ///< the neighbour grid's cells are h / this wide
  double rest_lattice_sum = 1;     ///< sum_j s^3 W_ij on the rest lattice (the density normalisation)
  double rest_lattice_moment = 1;  ///< the spiky gradient's first moment on it (the pressure normalisation)
};

/// sum_j s^3 W_poly6(r_ij) over a cubic lattice of spacing s, for h = support_factor * s.
double rest_lattice_kernel_sum(double support_factor);

/// The first moment of grad W_spiky on that lattice: 1 in the continuum, 0.956 at h = 2 s.
double rest_lattice_gradient_moment(double support_factor);

/// @pre config.spacing_m > 0 (resolve the default first); throws ConfigError naming the key otherwise.
SphRun make_sph_run(const SphConfig& config);

}  // namespace rainflood::sph
