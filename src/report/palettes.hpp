#pragma once
// The colours of the flood products, one set for the quicklooks and the QGIS styles.
#include <vector>

#include "report/colour_ramp.hpp"
#include "report/quicklook.hpp"  // ColourClass

namespace rainflood::report {

/// Ramps with stop values as fractions 0..1 of the range shown.
std::vector<RampStop> depth_ramp();    ///< pale to deep blue
std::vector<RampStop> speed_ramp();    ///< yellow to dark red
std::vector<RampStop> time_ramp();     ///< early (dark red) to late (blue)

/// The flood hazard rating HR = d (v + 0.5) [m2/s] in the classes of Defra/EA FD2320 (Table 13.1):
/// below 0.75 low, to 1.25 moderate, to 2.0 significant, above 2.0 extreme.
std::vector<ColourClass> hazard_classes();

/// `ramp` with its fractions mapped onto [lo, hi].
std::vector<RampStop> scaled(const std::vector<RampStop>& ramp, double lo, double hi);

}  // namespace rainflood::report
