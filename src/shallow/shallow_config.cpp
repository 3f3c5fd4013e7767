#include <cmath>
#include <sstream>

#include "shallow/shallow_solver.hpp"

namespace rainflood::shallow {

namespace {
void check(const char* key, double value, double lo, double hi, const char* unit) {
  if (std::isfinite(value) && value >= lo && value <= hi) return;
  std::ostringstream msg;
  msg << key << " = " << value << ": expected " << lo << " to " << hi << (unit[0] ? " " : "") << unit;
  throw ConfigError(msg.str());
}
}  // namespace

void validate(const ShallowConfig& c) {
  check("shallow.gravity_m_s2", c.gravity_m_s2, 0.1, 100, "m/s^2");
  check("shallow.smoothing_ratio", c.smoothing_ratio, 1.0, 2.5, "");
  check("shallow.viscosity_alpha", c.viscosity_alpha, 0.0, 5.0, "");
  check("sph.manning_n", c.manning_n, 0.0, 1.0, "s/m^(1/3)");
  check("shallow.cfl", c.cfl, 0.01, 1.0, "");
  check("shallow.resolution_m", c.resolution_m, 0.0, 1e5, "m");
  check("shallow.birth_depth_m", c.birth_depth_m, 1e-6, 1.0, "m");
  check("shallow.friction_depth_min_m", c.friction_depth_min_m, 1e-7, 1.0, "m");
  check("shallow.split_area", c.split_area, 1.5, 100, "x resolution^2");
  check("shallow.merge_area", c.merge_area, 0.0, c.split_area / 8.0, "x resolution^2 (at most split_area / 8)");
}

MemoryEstimate estimate_memory(int nx, int ny, double dx, double dy, double resolution_m) {
  MemoryEstimate e;
  e.resolution_m = resolution_m > 0 ? resolution_m : std::sqrt(dx * dy);
  const double cells = static_cast<double>(nx) * static_cast<double>(ny);
  e.particles = 1.5 * cells * dx * dy / (e.resolution_m * e.resolution_m);
  // Per cell: bed, validity, Manning's n, depth and speed maps, the rain's matrix (hits, volume) and
  // surface, the neighbour grid's share, the drops (about one per cell).
  const double per_cell = 4 + 1 + 4 + 8 + 12 + 4 + 8 + 28;
  e.bytes = e.particles * cpu_bytes_per_particle() + cells * per_cell;
  return e;
}

}  // namespace rainflood::shallow
