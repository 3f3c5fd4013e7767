#pragma once
// Georeferencing of a north-up raster, without any GIS library.
#include <array>
#include <string>

namespace rainflood::core {

/// GDAL-order affine geotransform: x = gt[0] + col*gt[1] + row*gt[2], y = gt[3] + col*gt[4] + row*gt[5].
/// rainflood only accepts north-up grids: gt[2] == gt[4] == 0, gt[1] > 0, gt[5] < 0. Kept in double.
using GeoTransform = std::array<double, 6>;

/// The grid of a raster: size, geotransform (CRS units) and CRS as WKT2.
struct GeoGrid {
  int nx = 0;
  int ny = 0;
  GeoTransform gt{0, 1, 0, 0, 0, -1};
  std::string crs_wkt;

  /// Centre of column ix / row iy in CRS units.
  [[nodiscard]] double x_centre(int ix) const { return gt[0] + (ix + 0.5) * gt[1]; }
  [[nodiscard]] double y_centre(int iy) const { return gt[3] + (iy + 0.5) * gt[5]; }
};

}  // namespace rainflood::core
