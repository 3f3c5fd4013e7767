#pragma once
// CF-1.8 NetCDF-4 time series on a raster grid: dims (time, y, x), slices appended during a run.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/georef.hpp"
#include "core/grid.hpp"

namespace rainflood::gis {

struct NetcdfVariable {
  std::string name;           ///< e.g. "depth"
  std::string long_name;      ///< e.g. "water depth"
  std::string units;          ///< UDUNITS, e.g. "m", "m s-1"
  std::string standard_name;  ///< CF standard name, empty when none fits
  bool time_varying = true;   ///< false: dims (y, x), written once with write_static()
};

struct NetcdfOptions {
  std::string run_start_iso8601;  ///< time units become "seconds since <this>"
  std::string title = "rainflood flood simulation";
  std::string history;            ///< provenance_line(...)
  float fill_value = -9999.0f;    ///< _FillValue, written where a grid holds NaN
};

/// Creates the file (under a temporary name, renamed once its header and coordinates are complete);
/// each append() then opens it, writes one time slice and closes it again, so the file is valid after
/// every append and an interrupted run leaves a readable file with the slices so far.
class NetcdfSeriesWriter {
public:
  NetcdfSeriesWriter(std::filesystem::path path, const core::GeoGrid& grid, std::vector<NetcdfVariable> variables,
                     NetcdfOptions options);

  /// Continues a file an earlier, interrupted run wrote (checkpoint resume): nothing is written now;
  /// the file must hold at least `slices` slices (the last at `last_time_s`); later ones are overwritten.
  NetcdfSeriesWriter(std::filesystem::path path, const core::GeoGrid& grid, std::vector<NetcdfVariable> variables,
                     NetcdfOptions options, std::size_t slices, double last_time_s);

  /// Writes a time-invariant variable (declared with time_varying = false).
  void write_static(const std::string& name, const core::Grid<float>& values);
  /// Appends one time slice: `slices` holds one grid per time-varying variable, in declaration order.
  /// @param time_s seconds since the run start; must increase from slice to slice
  void append(double time_s, const std::vector<const core::Grid<float>*>& slices);

  [[nodiscard]] std::size_t slice_count() const { return m_slices; }
  [[nodiscard]] const std::filesystem::path& path() const { return m_path; }

private:
  /// Runs a write into the file in place; if it fails, the file is renamed to "<name>.damaged" and
  /// the IoError says so.
  void in_place(const std::function<void()>& write);
  void write_static_in_place(const std::string& name, const core::Grid<float>& values);
  void append_in_place(double time_s, const std::vector<const core::Grid<float>*>& slices);

  std::filesystem::path m_path;
  core::GeoGrid m_grid;
  std::vector<NetcdfVariable> m_variables;
  NetcdfOptions m_options;
  std::size_t m_slices = 0;
  double m_last_time = 0;
};

}  // namespace rainflood::gis
