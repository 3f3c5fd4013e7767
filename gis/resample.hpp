#pragma once
// Resampling between the input DEM's grid and the metric simulation grid, both ways.
#include "core/georef.hpp"
#include "core/grid.hpp"

namespace rainflood::gis {

enum class Resampling { Nearest, Bilinear };

/// Values of `values` (on grid `from`) resampled onto grid `to` with GDAL's warper.
/// NaN is nodata on both sides; a target cell that no valid source cell reaches is NaN.
core::Grid<float> resample(const core::Grid<float>& values, const core::GeoGrid& from, const core::GeoGrid& to,
                           Resampling method);

/// The metric grid on which a DEM in a geographic CRS is simulated: the WGS 84 UTM zone of its
/// centre, square cells with GDAL's suggested size, covering the whole input footprint.
core::GeoGrid utm_grid_for(const core::GeoGrid& geographic, int& utm_epsg);

/// The two grids of a run and the transfer between them. When the input is already metric
/// (projected), both grids are the same cells and the transfer is exact (a copy).
class GridTransfer {
public:
  GridTransfer() = default;
  GridTransfer(core::GeoGrid input, core::GeoGrid metric, bool warped)
      : m_input(std::move(input)), m_metric(std::move(metric)), m_warped(warped) {}

  [[nodiscard]] const core::GeoGrid& input_grid() const { return m_input; }
  [[nodiscard]] const core::GeoGrid& metric_grid() const { return m_metric; }
  [[nodiscard]] bool warped() const { return m_warped; }

  /// Input grid -> simulation grid.
  [[nodiscard]] core::Grid<float> to_metric(const core::Grid<float>& on_input, Resampling method) const;
  /// Simulation grid -> input grid, for every product.
  [[nodiscard]] core::Grid<float> to_input(const core::Grid<float>& on_metric, Resampling method) const;

private:
  core::GeoGrid m_input;
  core::GeoGrid m_metric;
  bool m_warped = false;
};

}  // namespace rainflood::gis
