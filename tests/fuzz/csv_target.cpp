// The CSV readers: the first byte picks one, the rest is the file. A hyetograph or hydrograph that is
// taken must be one the run can use: finite, non-negative values at increasing times.
#include <cmath>
#include <stdexcept>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "fuzz_targets.hpp"
#include "gis/storm_reader.hpp"
#include "rain/storm.hpp"
#include "soil/soil.hpp"
#include "sph/inflow.hpp"

namespace rainflood::fuzz {
namespace {

void check_series(const std::vector<double>& times, const std::vector<double>& values, const char* what) {
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (!std::isfinite(times[k]) || !std::isfinite(values[k]) || values[k] < 0)
      throw std::logic_error(std::string(what) + " took a value that is not finite and >= 0");
    if (k > 0 && !(times[k] > times[k - 1])) throw std::logic_error(std::string(what) + " took times that do not increase");
  }
}

}  // namespace

int csv(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto path = scratch_file("table.csv", data + 1, size - 1);
  try {
    switch (data[0] % 6) {
      case 0:
      case 1: {
        const auto h = rain::read_hyetograph_csv(path, data[0] % 2 ? rain::Interpolation::Linear : rain::Interpolation::Step);
        std::vector<double> t, v;
        for (const auto& p : h.points()) {
          t.push_back(p.time_s);
          v.push_back(p.intensity_mm_h);
        }
        check_series(t, v, "rain.hyetograph");
        if (!std::isfinite(h.cumulative_depth_m(t.back()))) throw std::logic_error("rain.hyetograph: a taken series sums to a non-finite depth");
        break;
      }
      case 2: {
        const auto q = sph::read_hydrograph_csv(path, rain::Interpolation::Linear, "inflow.hydrograph");
        if (!std::isfinite(q.cumulative_volume_m3(1e9))) throw std::logic_error("inflow.hydrograph: a taken series sums to a non-finite volume");
        break;
      }
      case 3:  // the camera path's shape: 4 to 6 columns, at least one row
        (void)core::read_numeric_csv(path, "render.camera_path", "time_s,x,y,z[,yaw_deg,pitch_deg]", 4, 6, 1);
        break;
      case 4: {
        const auto t = soil::read_land_cover_table(path.string(), "infiltration.landcover_table");
        for (const auto& row : t.values)
          for (double v : row)
            if (!std::isfinite(v) || v < 0) throw std::logic_error("infiltration.landcover_table took a value that is not finite and >= 0");
        break;
      }
      default: {
        const core::Grid<std::uint8_t> all(4, 4, 1);
        (void)gis::read_storm_raster_list(path, utm33n_terrain(), all);
        break;
      }
    }
  } catch (const Error& e) {
    require_one_line(e.what());
  }
  return 0;
}

}  // namespace rainflood::fuzz
