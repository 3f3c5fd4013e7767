#pragma once
// The terrain the simulation runs on: a north-up metric grid of elevations with a validity mask.
#include <cstdint>

#include "core/georef.hpp"
#include "core/grid.hpp"

namespace rainflood::terrain {

/// Elevations [m] on a north-up projected grid. Local simulation coordinates are metres from the
/// north-west corner: cell (ix, iy) covers x in [ix*dx, (ix+1)*dx), y in [iy*dy, (iy+1)*dy) southwards.
/// @post valid(ix,iy) == 0 exactly where the input had nodata; elevation is finite where valid.
struct Terrain {
  core::Grid<float> elevation;   ///< [m] above the vertical datum; 0 where invalid
  core::Grid<std::uint8_t> valid;  ///< 1 = data, 0 = nodata (open or closed boundary, per scenario)
  core::GeoGrid grid;            ///< simulation grid in its CRS (CRS units; metres unless a projected
                                 ///< input uses feet, in which case dx, dy still hold metres)
  double dx = 1.0;               ///< cell width [m]
  double dy = 1.0;               ///< cell height [m], positive
  core::Grid<float> manning_n;   ///< per-cell Manning's n [s/m^(1/3)] (roads, fields, buildings), or
                                 ///< empty: SphConfig::manning_n everywhere

  [[nodiscard]] int nx() const { return elevation.nx; }
  [[nodiscard]] int ny() const { return elevation.ny; }
  [[nodiscard]] double width() const { return dx * nx(); }   ///< [m]
  [[nodiscard]] double height() const { return dy * ny(); }  ///< [m]
};

/// Summary statistics of a terrain's valid cells.
struct TerrainStats {
  double min_elevation = 0;  ///< [m]
  double max_elevation = 0;  ///< [m]
  std::int64_t valid_cells = 0;
  std::int64_t nodata_cells = 0;
  [[nodiscard]] double nodata_share() const {
    const auto total = valid_cells + nodata_cells;
    return total > 0 ? static_cast<double>(nodata_cells) / static_cast<double>(total) : 0.0;
  }
};

TerrainStats compute_stats(const Terrain& t);

/// The index of the cell holding the local point (x, y) [m], clamped into the grid.
std::size_t cell_of(const Terrain& t, double x, double y);

/// The dry collision surface of the rain: the elevations [m], NaN at nodata.
core::Grid<float> dry_surface(const Terrain& t);

}  // namespace rainflood::terrain
