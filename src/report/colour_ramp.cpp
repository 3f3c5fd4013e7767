#include "report/colour_ramp.hpp"

#include <cmath>

namespace rainflood::report {

double nice_ceiling(double max_value) {
  if (!(max_value > 0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(max_value)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * p >= max_value * (1 - 1e-12)) return m * p;
  return 10 * p;
}

Rgb ramp_colour(const std::vector<RampStop>& ramp, double value) {
  if (value <= ramp.front().value) return ramp.front().colour;
  for (std::size_t k = 1; k < ramp.size(); ++k)
    if (value <= ramp[k].value) {
      const double f = (value - ramp[k - 1].value) / (ramp[k].value - ramp[k - 1].value);
      const Rgb &a = ramp[k - 1].colour, &b = ramp[k].colour;
      return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b)};
    }
  return ramp.back().colour;
}

}  // namespace rainflood::report
