// The CF-NetCDF rain reader, through GDAL's netCDF driver and our resampling onto a small UTM 33N
// terrain. A storm it accepts must be one the run can use: frames in time order with finite,
// non-negative intensities on the terrain's grid.
#include <cmath>
#include <stdexcept>

#include "core/error.hpp"
#include "fuzz_targets.hpp"
#include "gis/storm_reader.hpp"

namespace rainflood::fuzz {

int storm_netcdf(const std::uint8_t* data, std::size_t size) {
  const auto path = scratch_file("rain.nc", data, size);
  const auto& t = utm33n_terrain();
  const core::Grid<std::uint8_t> all(t.nx(), t.ny(), 1);
  try {
    const rain::Storm storm = gis::read_storm_netcdf(path, "rain", t, all);
    for (std::size_t k = 0; k < storm.frames.size(); ++k) {
      const auto& f = storm.frames[k];
      if (!(f.end_s > f.start_s) || !std::isfinite(f.start_s) || !std::isfinite(f.end_s))
        throw std::logic_error("rain.grid took a frame whose times are not finite and increasing");
      if (k > 0 && f.start_s < storm.frames[k - 1].end_s) throw std::logic_error("rain.grid took frames that overlap");
      if (f.intensity_m_s.nx != t.nx() || f.intensity_m_s.ny != t.ny()) throw std::logic_error("rain.grid took a frame not on the terrain's grid");
      for (float v : f.intensity_m_s.data)
        if (!std::isfinite(v) || v < 0) throw std::logic_error("rain.grid took an intensity that is not finite and >= 0");
    }
  } catch (const Error& e) {
    require_one_line(e.what());
  }
  return 0;
}

}  // namespace rainflood::fuzz
