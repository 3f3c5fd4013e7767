#pragma once
// Reads a single-band elevation raster through GDAL into a metric Terrain.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "core/georef.hpp"
#include "core/grid.hpp"
#include "resample.hpp"
#include "terrain/run_memory.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::gis {

struct DemReadOptions {
  std::string crs_override;                        ///< `--crs`: used when the file has no CRS
  std::optional<std::uint64_t> memory_limit_bytes;  ///< default: MemAvailable of this machine
  bool metadata_only = false;                      ///< stop after the header checks (for `info` on huge files)
  bool shallow_engine = false;  ///< check the size against the shallow-water engine's memory (every cell wet), not the 3D engine's
  double shallow_resolution_m = 0.0;  ///< the shallow-water particles' resolution for that check [m]; 0 = the DEM cell
};

/// What the file says about itself.
struct DemInfo {
  std::filesystem::path path;
  std::string driver;
  core::GeoGrid grid;             ///< the input's own grid and CRS (WKT2)
  std::string crs_name;
  int epsg = 0;
  bool geographic = false;
  double linear_unit_m = 1.0;     ///< metres per horizontal CRS unit (projected CRSs)
  double vertical_unit_m = 1.0;   ///< metres per elevation unit (band unit type)
  std::optional<double> nodata;   ///< the band's nodata value, as stored
  double scale = 1.0;
  double offset = 0.0;
  double cell_width_m = 0;        ///< on the ground, at the centre
  double cell_height_m = 0;
  terrain::RunMemoryEstimate memory;  ///< at the default particle spacing
};

struct Dem {
  DemInfo info;
  core::Grid<float> elevation_on_input;  ///< [m] on the input grid, NaN where nodata
  terrain::Terrain terrain;              ///< [m] on the metric simulation grid
  GridTransfer transfer;                 ///< input grid <-> simulation grid
  int metric_epsg = 0;                   ///< EPSG of the simulation grid when known (the UTM zone if warped)
};

/// Reads and checks a DEM. Every problem is an InputError whose one-line message names the file:
/// missing/unreadable, not a raster, truncated, not single-band, rotated/sheared, no CRS,
/// all nodata, NaN/Inf, elevations outside -500..9000 m, too large for the available memory.
/// @post terrain.valid marks the input's nodata; terrain elevations are finite metres.
Dem read_dem(const std::filesystem::path& path, const DemReadOptions& options = {});

/// Elevation limits [m] a DEM must lie within.
inline constexpr double k_min_elevation_m = -500.0;
inline constexpr double k_max_elevation_m = 9000.0;

}  // namespace rainflood::gis
