#pragma once
// QGIS layer styles (.qml) for the GeoTIFF products (issue 20): QGIS loads "<name>.qml" beside
// "<name>.tif" when the raster is opened, so depth, speed, hazard and times open styled.
#include <string>
#include <vector>

#include "report/quicklook.hpp"

namespace rainflood::report {

/// A single-band style: a continuous ramp over [minimum, maximum] (raster units), or classes.
struct RasterStyle {
  std::string unit;                  ///< for the labels, e.g. "m"
  double minimum = 0, maximum = 1;   ///< the ramp's range, raster units
  double transparent_at_or_below = -1e300;  ///< values not above this are drawn transparent (dry cells)
  std::vector<RampStop> ramp;        ///< stop values as fractions 0..1 of [minimum, maximum]
  std::vector<ColourClass> classes;  ///< in raster units; when not empty the style is classified
};

/// The .qml document (QGIS 3 raster style, band 1).
std::string qgis_raster_style(const RasterStyle& style);

/// "#rrggbb".
std::string hex_colour(const Rgb& c);

}  // namespace rainflood::report
