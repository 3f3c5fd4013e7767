#pragma once
// Generic single-band raster reading (storm grids, area masks, tests).
#include <filesystem>
#include <string>
#include <vector>

#include "core/georef.hpp"
#include "core/grid.hpp"

namespace rainflood::gis {

struct Raster {
  core::GeoGrid grid;
  core::Grid<float> values;  ///< NaN where the band's nodata
  std::string units;         ///< the band's unit type, may be empty
};

/// Reads band `band` (1-based) of any raster GDAL opens ("NETCDF:file:var" too). Throws InputError
/// naming `what` and the file: missing file, not a raster, no CRS, unreadable cells.
Raster read_raster(const std::string& path, const std::string& what, int band = 1);

/// Number of bands of a raster, with the metadata item `key` of each band ("" when absent).
std::vector<std::string> band_metadata(const std::string& path, const std::string& key, const std::string& what);
/// A dataset-level metadata item ("" when absent).
std::string dataset_metadata(const std::string& path, const std::string& key, const std::string& what);

}  // namespace rainflood::gis
