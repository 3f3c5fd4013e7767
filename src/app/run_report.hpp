#pragma once
// The run folder's pictures and styles (issue 20): report.html with its quicklook PNGs beside it,
// and a QGIS style (.qml) beside each GeoTIFF product.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/grid.hpp"
#include "gis/dem_reader.hpp"
#include "products/flood_products.hpp"
#include "scenario/scenario.hpp"

namespace rainflood::app {

/// Which colours a product's style takes.
enum class ProductStyle { Depth, Speed, Hazard, Time };

/// Writes "<tif without .tif>.qml" for `values` (as written into the GeoTIFF, NaN where nodata),
/// with the ramp fitted to their range.
void write_product_style(const std::filesystem::path& tif, const core::Grid<float>& values, ProductStyle style,
                         const std::string& unit);

struct RunReportInput {
  const gis::Dem* dem = nullptr;
  const products::FloodMaps* maps = nullptr;  ///< on the simulation grid
  const scenario::Scenario* scenario = nullptr;
  std::string scenario_toml;
  std::vector<std::string> balance_rows;  ///< mass_balance.csv rows, without the header
  std::string balance_header;
  nlohmann::json summary;                  ///< as written into summary.json
  std::vector<std::pair<std::string, std::string>> products;  ///< (file, what)
  const core::Grid<float>* infiltration = nullptr;  ///< cumulative [m] on the simulation grid; null without a soil
};

/// Writes report.html and the quicklooks max_depth.png, hazard.png and arrival_time.png (and
/// infiltration.png with a soil) into `out`.
/// Returns the report's path.
std::filesystem::path write_run_report(const std::filesystem::path& out, const RunReportInput& in);

}  // namespace rainflood::app
