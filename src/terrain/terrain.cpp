#include "terrain/terrain.hpp"

#include <algorithm>
#include <limits>

namespace rainflood::terrain {

TerrainStats compute_stats(const Terrain& t) {
  TerrainStats s;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (std::size_t i = 0; i < t.elevation.size(); ++i) {
    if (t.valid.data[i] == 0) {
      ++s.nodata_cells;
      continue;
    }
    ++s.valid_cells;
    lo = std::min(lo, static_cast<double>(t.elevation.data[i]));
    hi = std::max(hi, static_cast<double>(t.elevation.data[i]));
  }
  s.min_elevation = s.valid_cells ? lo : 0.0;
  s.max_elevation = s.valid_cells ? hi : 0.0;
  return s;
}

core::Grid<float> dry_surface(const Terrain& t) {
  core::Grid<float> h = t.elevation;
  for (std::size_t i = 0; i < h.size(); ++i)
    if (!t.valid.data[i]) h.data[i] = std::numeric_limits<float>::quiet_NaN();
  return h;
}

}  // namespace rainflood::terrain
