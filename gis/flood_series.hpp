#pragma once
// A finished run's flood.nc read back for a replay (`rainflood render --replay`): the terrain from its
// elevation variable, its output times, and the depth of any slice, all on the file's own grid.
#include <filesystem>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::gis {

struct FloodSeries {
  std::filesystem::path path;
  terrain::Terrain terrain;    ///< elevation [m] (0 and invalid where the file has none), cell size [m]
  std::vector<double> times_s; ///< each slice's time [s since the run's start]
};

/// Opens a rainflood flood.nc (CF-NetCDF with elevation(y, x) and depth(time, y, x)). Throws
/// InputError naming the file: missing, not such a file, no slices. On a geographic grid the cell
/// size in metres is taken at the grid's centre latitude (a display scale, not an area).
FloodSeries open_flood_series(const std::filesystem::path& path);

/// The depth [m] of slice `slice` (0-based), 0 where the file has none (nodata, dry).
core::Grid<float> read_flood_depth(const FloodSeries& series, std::size_t slice);
/// The depth-averaged speed [m/s] of slice `slice`, 0 where the file has none.
core::Grid<float> read_flood_speed(const FloodSeries& series, std::size_t slice);

}  // namespace rainflood::gis
