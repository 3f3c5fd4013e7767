#pragma once
// Single maps as Cloud-Optimized GeoTIFF.
#include <filesystem>
#include <string>

#include "core/georef.hpp"
#include "core/grid.hpp"

namespace rainflood::gis {

struct GeoTiffOptions {
  double nodata = -9999.0;     ///< written where the grid holds NaN, and declared as the band's nodata
  std::string description;     ///< band description, e.g. "maximum water depth"
  std::string units;           ///< band unit type, e.g. "m"
  std::string provenance;      ///< provenance_line(...), stored as metadata item RAINFLOOD_HISTORY
};

/// Writes `values` on `grid` as a COG (DEFLATE, floating-point predictor, nodata, CRS, geotransform).
/// The file is written under a temporary name in the same folder and renamed when complete.
void write_geotiff(const std::filesystem::path& path, const core::Grid<float>& values, const core::GeoGrid& grid,
                   const GeoTiffOptions& options);

}  // namespace rainflood::gis
