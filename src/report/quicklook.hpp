#pragma once
// Quicklook maps of the flood products (issue 20): a value raster in colour over a hillshade of the
// DEM, with a legend in the value's unit, a scale bar, a north arrow and the CRS, as a PNG in memory.
// Drawn with cairo (text through fontconfig and FreeType); no GDAL here.
#include <cstdint>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "report/colour_ramp.hpp"

namespace rainflood::report {

/// A class of a classified legend: values in (previous upper, upper] take `colour`.
struct ColourClass {
  double upper = 0;  ///< +inf for the last class
  std::string label;
  Rgb colour;
};

/// The geometry and labels every quicklook shares.
struct MapFrame {
  const core::Grid<float>* elevation = nullptr;  ///< [m], NaN where nodata
  double cell_dx_m = 1, cell_dy_m = 1;            ///< cell size on the ground [m]
  std::string crs;                                ///< e.g. "WGS 84 / UTM zone 33N (EPSG:32633)"
};

/// What one quicklook shows: either a continuous ramp (legend as a colour bar with ticks) or classes.
struct QuicklookSpec {
  std::string title;             ///< e.g. "Maximum water depth"
  std::string unit;              ///< legend unit, e.g. "m" or "min"
  double value_scale = 1.0;      ///< legend value = raster value x value_scale (e.g. 1/60 for s -> min)
  double show_above = 0.0;       ///< cells whose raster value is not above this (or NaN) show the hillshade only
  std::vector<RampStop> ramp;    ///< in legend units, ascending; used when `classes` is empty
  std::vector<ColourClass> classes;  ///< in raster units, ascending
};

/// A rendered quicklook: the PNG and where the map lies in it [px].
struct Quicklook {
  std::vector<std::uint8_t> png;
  int map_x = 0, map_y = 0, map_w = 0, map_h = 0;
  double cells_per_px = 1;  ///< grid cells per picture pixel along x and y
};

/// Renders the quicklook of `values` (same grid as the frame's elevation). Over the map, a pixel shows
/// the value's colour (ramp or class) times the relief's light 0.55 + 0.45 shade, or grey relief where
/// the value is NaN or not above spec.show_above, or light grey at nodata.
/// @pre values.nx == frame.elevation->nx and values.ny == frame.elevation->ny
Quicklook render_quicklook(const MapFrame& frame, const core::Grid<float>& values, const QuicklookSpec& spec);

/// The width and height [px] of a PNG in memory (its IHDR); {0, 0} if it is not a PNG.
std::pair<int, int> png_size(const std::vector<std::uint8_t>& png);

}  // namespace rainflood::report
