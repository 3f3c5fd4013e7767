#include "storm_reader.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "raster_reader.hpp"
#include "resample.hpp"

namespace rainflood::gis {
namespace {

/// Factor from the file's intensity unit to mm/h; negative when unknown.
double to_mm_per_h(std::string unit) {
  for (auto& c : unit) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (unit == "mm/h" || unit == "mm h-1" || unit == "mm hr-1" || unit == "mm/hr" || unit == "mm h**-1") return 1.0;
  if (unit == "mm/s" || unit == "mm s-1" || unit == "kg m-2 s-1" || unit == "kg/m2/s") return 3600.0;
  if (unit == "m/s" || unit == "m s-1") return 3.6e6;
  return -1.0;
}

/// Seconds per unit of a CF time-units string ("hours since ...").
double seconds_per_time_unit(const std::string& units, const std::string& what) {
  std::istringstream in(units);
  std::string word;
  in >> word;
  for (auto& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (word == "seconds" || word == "second" || word == "s") return 1.0;
  if (word == "minutes" || word == "minute" || word == "min") return 60.0;
  if (word == "hours" || word == "hour" || word == "h") return 3600.0;
  if (word == "days" || word == "day" || word == "d") return 86400.0;
  throw InputError(what + ": time units '" + units + "' are not seconds, minutes, hours or days since a date");
}

/// Resamples one frame onto the terrain grid and checks that it covers every cell it must rain on.
core::Grid<float> frame_on_terrain(const Raster& r, double factor_m_s, const terrain::Terrain& terrain,
                                   const core::Grid<std::uint8_t>& rain_cells, const std::string& what) {
  core::Grid<float> values = r.values;
  for (float& v : values.data)
    if (std::isfinite(v)) v = static_cast<float>(v * factor_m_s);
  core::Grid<float> out;
  try {
    out = resample(values, r.grid, terrain.grid, Resampling::Bilinear);
  } catch (const Error& e) {
    throw InputError(what + ": cannot be transformed to the DEM's CRS (" + std::string(e.what()) + ")");
  }
  std::int64_t needed = 0;
  std::int64_t missing = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!terrain.valid.data[i] || !rain_cells.data[i]) continue;
    ++needed;
    if (!std::isfinite(out.data[i])) ++missing;
  }
  if (missing > 0) {
    std::ostringstream msg;
    msg << what << ": covers " << 100.0 * static_cast<double>(needed - missing) / static_cast<double>(needed)
        << " % of the cells it must rain on; expected a grid that covers the whole rainfall area";
    throw InputError(msg.str());
  }
  for (float& v : out.data) {
    if (!std::isfinite(v)) v = 0.0f;
    if (v < 0.0f)
      throw InputError(what + ": holds a negative intensity (" + std::to_string(v * 3.6e6) + " mm/h); expected >= 0");
  }
  return out;
}

}  // namespace

rain::Storm read_storm_netcdf(const std::filesystem::path& path, const std::string& variable,
                              const terrain::Terrain& terrain, const core::Grid<std::uint8_t>& rain_cells) {
  const std::string what = "rain.grid: '" + path.string() + "'";
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(what + ": no such file");
  const std::string sub = "NETCDF:\"" + path.string() + "\":" + variable;
  const auto times = band_metadata(sub, "NETCDF_DIM_time", what + " variable '" + variable + "'");
  const std::string time_units = dataset_metadata(sub, "time#units", what);
  if (times.size() < 2 || times[0].empty())
    throw InputError(what + ": variable '" + variable + "' has " + std::to_string(times.size()) +
                     " time steps; expected a time dimension with at least 2 (the last frame lasts as long as the one before)");
  const double unit_s = seconds_per_time_unit(time_units, what);
  std::vector<double> t;
  for (const auto& s : times) {
    // strtod, not stod: a time too small for a normal double is a time (0), not an error.
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v * unit_s))
      throw InputError(what + ": variable '" + variable + "' has the time '" + s + "'; expected a finite number of " + time_units);
    t.push_back(v * unit_s);
  }
  rain::Storm storm;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const Raster r = read_raster(sub, what, static_cast<int>(k) + 1);
    const double factor = to_mm_per_h(r.units);
    if (factor < 0)
      throw InputError(what + ": variable '" + variable + "' has units '" + r.units +
                       "'; expected mm/h, mm s-1, kg m-2 s-1 or m s-1");
    const double end = k + 1 < t.size() ? t[k + 1] : t[k] + (t[k] - t[k - 1]);
    storm.frames.push_back({t[k] - t[0], end - t[0],
                            frame_on_terrain(r, rain::mm_per_h_to_m_per_s(factor), terrain, rain_cells, what)});
  }
  storm.validate(what);
  return storm;
}

rain::Storm read_storm_raster_list(const std::filesystem::path& csv, const terrain::Terrain& terrain,
                                   const core::Grid<std::uint8_t>& rain_cells) {
  const std::string what = "rain.grid_list: '" + csv.string() + "'";
  std::ifstream in(csv);
  if (!in) throw InputError(what + ": cannot open the file");
  rain::Storm storm;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#' || line_no == 1) continue;  // header: start_s,end_s,file
    std::istringstream fields(line);
    std::string a, b, file;
    if (!std::getline(fields, a, ',') || !std::getline(fields, b, ',') || !std::getline(fields, file))
      throw InputError(what + " line " + std::to_string(line_no) + ": '" + line + "'; expected start_s,end_s,file");
    double start = 0;
    double end = 0;
    try {
      start = std::stod(a);
      end = std::stod(b);
    } catch (const std::exception&) {
      throw InputError(what + " line " + std::to_string(line_no) + ": '" + line + "': times are not numbers");
    }
    std::filesystem::path raster = file;
    if (raster.is_relative()) raster = csv.parent_path() / raster;
    const std::string frame_what = what + " line " + std::to_string(line_no) + " '" + raster.string() + "'";
    const Raster r = read_raster(raster.string(), frame_what);
    storm.frames.push_back({start, end, frame_on_terrain(r, rain::mm_per_h_to_m_per_s(1.0), terrain, rain_cells, frame_what)});
  }
  if (storm.frames.empty()) throw InputError(what + ": lists no raster; expected rows start_s,end_s,file");
  storm.validate(what);
  return storm;
}

core::Grid<std::uint8_t> read_area_mask(const std::filesystem::path& path, const terrain::Terrain& terrain) {
  const std::string what = "rain.area_mask: '" + path.string() + "'";
  const Raster r = read_raster(path.string(), what);
  core::Grid<float> on_terrain;
  try {
    on_terrain = resample(r.values, r.grid, terrain.grid, Resampling::Nearest);
  } catch (const Error& e) {
    throw InputError(what + ": cannot be transformed to the DEM's CRS (" + std::string(e.what()) + ")");
  }
  core::Grid<std::uint8_t> mask(terrain.nx(), terrain.ny(), 0);
  for (std::size_t i = 0; i < mask.size(); ++i)
    mask.data[i] = std::isfinite(on_terrain.data[i]) && on_terrain.data[i] != 0.0f ? 1 : 0;
  return mask;
}

}  // namespace rainflood::gis
