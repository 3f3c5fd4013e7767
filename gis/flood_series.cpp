#include "flood_series.hpp"

#include <cmath>
#include <numbers>

#include "core/error.hpp"
#include "crs.hpp"
#include "raster_reader.hpp"

namespace rainflood::gis {
namespace {
std::string subdataset(const std::filesystem::path& path, const std::string& variable) {
  return "NETCDF:\"" + path.string() + "\":" + variable;
}

/// Slice `slice` of variable `name`, with nodata and negative values as 0.
core::Grid<float> read_slice(const FloodSeries& series, const std::string& name, std::size_t slice) {
  if (slice >= series.times_s.size())
    throw InputError("--replay " + series.path.string() + ": has no slice " + std::to_string(slice) + "; expected 0.." +
                     std::to_string(series.times_s.size() - 1));
  Raster r = read_raster(subdataset(series.path, name), "--replay " + series.path.string() + " (variable " + name + ")",
                         static_cast<int>(slice) + 1);
  for (float& d : r.values.data)
    if (!std::isfinite(d) || d < 0) d = 0.0f;
  return r.values;
}
}  // namespace

FloodSeries open_flood_series(const std::filesystem::path& path) {
  const std::string what = "--replay";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(what + " " + path.string() + ": no such file; expected a run's flood.nc");
  FloodSeries s;
  s.path = path;
  const Raster elevation = read_raster(subdataset(path, "elevation"), what + " " + path.string() + " (variable elevation)");
  const auto times = band_metadata(subdataset(path, "depth"), "NETCDF_DIM_time", what + " " + path.string() + " (variable depth)");
  if (times.empty() || times[0].empty())
    throw InputError(what + " " + path.string() + ": has no depth slices; expected a flood.nc written by rainflood run");
  for (const auto& t : times) s.times_s.push_back(std::stod(t));  // "seconds since" the run's start
  terrain::Terrain& t = s.terrain;
  t.grid = elevation.grid;
  t.elevation = core::Grid<float>(elevation.grid.nx, elevation.grid.ny, 0.0f);
  t.valid = core::Grid<std::uint8_t>(elevation.grid.nx, elevation.grid.ny, 0);
  for (std::size_t c = 0; c < t.elevation.size(); ++c)
    if (std::isfinite(elevation.values.data[c])) {
      t.elevation.data[c] = elevation.values.data[c];
      t.valid.data[c] = 1;
    }
  const CrsInfo crs = describe_crs(elevation.grid.crs_wkt);
  t.dx = std::fabs(elevation.grid.gt[1]);
  t.dy = std::fabs(elevation.grid.gt[5]);
  if (crs.geographic) {
    const double lat = (elevation.grid.gt[3] + 0.5 * elevation.grid.ny * elevation.grid.gt[5]) * std::numbers::pi / 180;
    const double metres_per_degree = 6371008.8 * std::numbers::pi / 180;
    t.dx *= metres_per_degree * std::cos(lat);
    t.dy *= metres_per_degree;
  } else {
    t.dx *= crs.linear_unit_m;
    t.dy *= crs.linear_unit_m;
  }
  return s;
}

core::Grid<float> read_flood_depth(const FloodSeries& series, std::size_t slice) { return read_slice(series, "depth", slice); }

core::Grid<float> read_flood_speed(const FloodSeries& series, std::size_t slice) { return read_slice(series, "speed", slice); }

}  // namespace rainflood::gis
