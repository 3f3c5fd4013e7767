#pragma once
// A reader for ESRI ASCII grids (.asc), the format of the published benchmark data in
// ../shared/benchmarks. A test utility: the product reads rasters through GDAL (gis/), but the
// validation driver must also build on the GPU machine, which has no GDAL.
#include <filesystem>
#include <string>
#include <vector>

namespace rainflood::test_support {

struct AsciiGrid {
  int ncols = 0, nrows = 0;
  double xll = 0, yll = 0;  ///< the lower-left corner of the grid [CRS units]
  double cell = 0;          ///< square cells [CRS units]
  double nodata = -9999;
  std::vector<double> values;  ///< row-major, the northern row first (as in the file)

  [[nodiscard]] double at(int col, int row) const { return values[static_cast<std::size_t>(row) * ncols + col]; }
  [[nodiscard]] bool is_nodata(int col, int row) const { return at(col, row) == nodata; }
};

/// Reads the header (ncols, nrows, xllcorner|xllcenter, yllcorner|yllcenter, cellsize, optional
/// nodata_value) and the values. Throws rainflood::Error naming the file and what was wrong.
AsciiGrid read_esri_ascii(const std::filesystem::path& path);

}  // namespace rainflood::test_support
