#pragma once
// Colour ramps of the flood products, shared by the quicklooks, the QGIS styles and the preview's
// depth colours: plain data and arithmetic (no cairo), so it is part of the core.
#include <vector>

namespace rainflood::report {

struct Rgb {
  double r = 0, g = 0, b = 0;  ///< 0..1
};

/// A stop of a continuous colour ramp: `value` in the raster's unit.
struct RampStop {
  double value = 0;
  Rgb colour;
};

/// Picks a nice rounded ramp top for data up to `max_value` (1, 2, 2.5, 5 x 10^k).
double nice_ceiling(double max_value);

/// The colour of `value` (legend units) on a ramp; clamped to the ends.
Rgb ramp_colour(const std::vector<RampStop>& ramp, double value);

}  // namespace rainflood::report
