#pragma once
// The inundation products on the simulation grid (DESIGN.md §6): the state at an output time (depth,
// water-surface elevation, speed) and the running maps (maximum depth and speed, time of maximum depth,
// arrival time, duration above the threshold, hazard rating d (v + 0.5), final depth).
#include <vector>

#include "core/grid.hpp"
#include "sph/solver.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::products {

/// The state of the water on the DEM grid at one time; NaN at nodata.
struct WaterState {
  core::Grid<float> depth;  ///< [m], 0 where dry
  core::Grid<float> wse;    ///< water-surface elevation [m], NaN where dry
  core::Grid<float> speed;  ///< mean horizontal particle speed in the cell [m/s], 0 where dry
};

/// Speed per DEM cell: the mean horizontal speed of its particles [m/s].
core::Grid<float> cell_speed(const terrain::Terrain& t, const sph::ParticleBatch& particles);

/// depth from the carpet, speed from the particles, WSE = terrain + depth where depth > threshold.
WaterState water_state(const terrain::Terrain& t, const core::Grid<float>& depth, const core::Grid<float>& speed,
                       double wet_threshold_m);

/// Volume under a depth grid [m^3].
double volume_under(const terrain::Terrain& t, const core::Grid<float>& depth);

/// Area [m^2] of the valid cells deeper than threshold_m.
double wet_area(const terrain::Terrain& t, const core::Grid<float>& depth, double threshold_m);

/// The largest depth [m] over the valid cells; 0 when none is above 0 (NaN cells are skipped).
double largest_depth(const terrain::Terrain& t, const core::Grid<float>& depth);

class FloodMaps {
public:
  FloodMaps(const terrain::Terrain& t, double arrival_threshold_m);
  /// Folds in the state at time t [s], held over the dt [s] since the previous sample.
  void sample(const WaterState& s, double t, double dt);

  core::Grid<float> max_depth, max_speed, time_of_max_depth, arrival_time, duration, hazard, final_depth;

  /// All maps as one vector (checkpoints), and back.
  [[nodiscard]] std::vector<float> save_state() const;
  void restore_state(const std::vector<float>& state);

private:
  const terrain::Terrain& m_t;
  double m_threshold;
};

}  // namespace rainflood::products
