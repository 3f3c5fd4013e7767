#pragma once
// How much memory a run needs, estimated from the grid alone (before any file is read in full).
#include <cstdint>

namespace rainflood::terrain {

/// The assumptions behind the estimate; docs/architecture.md explains each.
struct RunMemoryModel {
  double reference_water_depth_m = 0.10;  ///< mean water depth over the domain the SPH must hold [m]
  int carpet_cells_per_dem_cell = 4;      ///< per side (DESIGN.md §4, paper: 2048^2 over 512^2)
  double bytes_per_particle = 104;        ///< SPH state, sort buffers and neighbour grid share (CPU backend)
  /// On the GPU: 6 state + 7 derived + 6 correction floats, 4 sort keys, 2 flags, the 6-float retry copy,
  /// a gather buffer and the neighbour table (2 entries per particle): 140 B.
  double device_bytes_per_particle = 140;
  double bytes_per_drop = 32;             ///< rain drop state (position, velocity, volume)
  double bytes_per_dem_cell = 64;         ///< terrain, mask, precipitation matrix, product accumulators
  double bytes_per_carpet_cell = 16;      ///< height, velocity, min terrain; quadtree adds a third
};

/// Default SPH particle spacing s [m] for a DEM of the given cell size [m]: half a cell,
/// kept within [0.1, 1] m so that the depth resolution (about s) stays useful for flood maps.
/// particle_spacing_within_budget adds the memory-budget floor on top of this.
double default_particle_spacing(double cell_size_m);

struct RunMemoryEstimate {
  double particle_spacing_m = 0;
  std::int64_t particles = 0;
  std::int64_t drops = 0;
  std::int64_t carpet_cells = 0;
  double bytes = 0;  ///< total
};

/// @param nx,ny grid size in cells; @param dx,dy cell size [m]; @param spacing_m particle spacing
/// [m], 0 = default_particle_spacing
RunMemoryEstimate estimate_run_memory(std::int64_t nx, std::int64_t ny, double dx, double dy,
                                      const RunMemoryModel& model = {}, double spacing_m = 0);

/// `start_spacing_m` (0: default_particle_spacing) coarsened in 10 % steps until the run's estimate fits
/// within budget_bytes: the sph.spacing_m = 0 default of a run.
double particle_spacing_within_budget(std::int64_t nx, std::int64_t ny, double dx, double dy, double budget_bytes,
                                      const RunMemoryModel& model = {}, double start_spacing_m = 0);

/// Particles that fit in one GiB [1/GiB] at `bytes_per_particle`.
inline double particles_per_gib(double bytes_per_particle) { return 1073741824.0 / bytes_per_particle; }

/// Memory this process may still use [bytes]: MemAvailable from /proc/meminfo (or 0 when unknown).
std::uint64_t available_memory_bytes();

}  // namespace rainflood::terrain
