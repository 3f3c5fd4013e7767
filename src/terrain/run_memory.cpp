#include "terrain/run_memory.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

namespace rainflood::terrain {

namespace {
/// A count held as a double, as an int64 that saturates (a file's header may claim any size).
std::int64_t saturated_count(double x) {
  constexpr double k_max = 9.0e18;  // below INT64_MAX (9.22e18), which a double cannot hold exactly
  return x < k_max ? static_cast<std::int64_t>(std::max(x, 0.0)) : static_cast<std::int64_t>(k_max);
}
}  // namespace

double default_particle_spacing(double cell_size_m) { return std::clamp(0.5 * cell_size_m, 0.1, 1.0); }

RunMemoryEstimate estimate_run_memory(std::int64_t nx, std::int64_t ny, double dx, double dy,
                                      const RunMemoryModel& model, double spacing_m) {
  RunMemoryEstimate e;
  const double cells = static_cast<double>(nx) * static_cast<double>(ny);
  const double area = cells * dx * dy;
  e.particle_spacing_m = spacing_m > 0 ? spacing_m : default_particle_spacing(std::sqrt(dx * dy));
  const double s3 = std::pow(e.particle_spacing_m, 3);
  e.particles = saturated_count(std::ceil(area * model.reference_water_depth_m / s3));
  e.drops = saturated_count(cells);  // one birth site per DEM cell by default
  const double c = model.carpet_cells_per_dem_cell;
  e.carpet_cells = saturated_count(cells * c * c);
  e.bytes = static_cast<double>(e.particles) * model.bytes_per_particle +
            static_cast<double>(e.drops) * model.bytes_per_drop + cells * model.bytes_per_dem_cell +
            static_cast<double>(e.carpet_cells) * model.bytes_per_carpet_cell * (4.0 / 3.0);
  return e;
}

double particle_spacing_within_budget(std::int64_t nx, std::int64_t ny, double dx, double dy, double budget_bytes,
                                      const RunMemoryModel& model, double start_spacing_m) {
  double s = start_spacing_m > 0 ? start_spacing_m : default_particle_spacing(std::sqrt(dx * dy));
  // Coarsen by 10 % steps until the run fits; the grids alone may not fit, so stop at 100 m.
  while (s < 100.0 && estimate_run_memory(nx, ny, dx, dy, model, s).bytes > budget_bytes) s *= 1.1;
  return s;
}

std::uint64_t available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("MemAvailable:", 0) == 0) {
      std::istringstream fields(line.substr(13));
      std::uint64_t kib = 0;
      fields >> kib;
      return kib * 1024;
    }
  }
  return 0;
}

}  // namespace rainflood::terrain
