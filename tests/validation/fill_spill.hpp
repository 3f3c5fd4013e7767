#pragma once
// The static equilibrium of water on a closed DEM: fill-spill-merge (Barnes, Callaghan and Wickert
// 2020, "Computing water flow through complex landscapes, part 3: fill-spill-merge", Earth Surf.
// Dynam. 8, 431-445, doi:10.5194/esurf-8-431-2020), written here as a test utility: the reference
// the rain-on-real-DEM validation compares rainflood's final lakes with.
//
// Water given per cell runs down the steepest D8 descent to its pit; each pit's lake fills, level
// and flat, until it reaches its spill point, beyond which the excess runs on to the lake downstream;
// two lakes that meet at a spill level merge and fill together. The domain's edge is closed.
//
// Connectivity::BilinearBed joins the cells as the SPH's bed does (physics::bed_height, bilinear
// through the cell centres): across an edge at the higher of the two cells, and across a corner at
// the saddle of the patch between the four centres. A ditch one cell wide on a diagonal is open in
// D8 but a chain of pits on that bed, held by its saddles.
#include <cmath>
#include <cstddef>
#include <vector>

#include "core/grid.hpp"

namespace rainflood::validation {

struct FillSpillResult {
  core::Grid<float> depth;  ///< water depth per cell [m]
  double held_m3 = 0;       ///< water in the lakes, = the water given
  int lakes = 0;            ///< lakes holding water at the end
};

enum class Connectivity {
  D8,           ///< Barnes et al.: eight neighbours, a diagonal open at the two cells' own heights
  BilinearBed,  ///< the bed the particles stand on: a diagonal passes over its patch's saddle
};

/// The lowest water level [m] at which the bilinear patch with corners a, b (diagonal to each other)
/// and c, d joins a to b: the saddle (ab - cd) / (a + b - c - d) where c and d both stand above a and
/// b, else max(a, b) (the diagonal or an edge through the lower of c and d joins them no higher).
double bilinear_diagonal_pass(double a, double b, double c, double d);

/// @param elevation [m], NaN = nodata (no water goes there, none comes from there)
/// @param water_m depth of water given per cell [m] (e.g. the storm's depth over the rain area)
/// @param cell_area_m2 the area of one cell
FillSpillResult fill_spill_merge(const core::Grid<float>& elevation, const core::Grid<float>& water_m, double cell_area_m2,
                                 Connectivity connectivity = Connectivity::D8);

/// `volume_m3` spread evenly over the cells that have an elevation, as a uniform storm spreads it:
/// the depth per cell [m], 0 at nodata (the water a run holds, as fill_spill_merge's input).
core::Grid<float> spread_evenly(const core::Grid<float>& elevation, double volume_m3, double cell_area_m2);

/// Wet-area agreement of a depth map with a reference depth map.
struct WetAgreement {
  int hits = 0;              ///< cells wet in both
  int misses = 0;            ///< wet in the reference only
  int false_alarms = 0;      ///< wet in the map only
  double csi = 0;            ///< hits / (hits + misses + false alarms); 0 when neither is wet (no agreement shown)
  double level_error_m = 0;  ///< mean |depth - reference| over the cells wet in both
};

/// @param depth_m the map's depth per cell [m], row-major as `reference` (NaN = dry)
/// @param reference [m]; its NaN cells (nodata, as fill_spill_merge leaves them) are left out
/// @param wet_m a cell is wet where deeper than this
template <class Depths>
WetAgreement wet_agreement(const Depths& depth_m, const core::Grid<float>& reference, double wet_m) {
  WetAgreement g;
  double level_error = 0;
  for (std::size_t c = 0; c < reference.data.size(); ++c) {
    if (std::isnan(reference.data[c])) continue;
    const double d = std::isnan(depth_m[c]) ? 0.0 : static_cast<double>(depth_m[c]), r = reference.data[c];
    const bool a = d > wet_m, b = r > wet_m;
    g.hits += a && b;
    g.misses += !a && b;
    g.false_alarms += a && !b;
    if (a && b) level_error += std::abs(d - r);
  }
  const int any = g.hits + g.misses + g.false_alarms;
  g.csi = any ? static_cast<double>(g.hits) / any : 0.0;
  g.level_error_m = g.hits ? level_error / g.hits : 0.0;
  return g;
}

}  // namespace rainflood::validation
