#include "terrain/terrain.hpp"

#include <algorithm>
#include <cmath>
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

std::size_t cell_of(const Terrain& t, double x, double y) {
  const int ix = std::clamp(static_cast<int>(std::floor(x / t.dx)), 0, t.nx() - 1);
  const int iy = std::clamp(static_cast<int>(std::floor(y / t.dy)), 0, t.ny() - 1);
  return t.elevation.index(ix, iy);
}

core::Grid<float> dry_surface(const Terrain& t) {
  core::Grid<float> h = t.elevation;
  for (std::size_t i = 0; i < h.size(); ++i)
    if (!t.valid.data[i]) h.data[i] = std::numeric_limits<float>::quiet_NaN();
  return h;
}

}  // namespace rainflood::terrain
