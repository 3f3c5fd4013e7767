// `rainflood export DEM --out DIR` and `rainflood make-sample-dems DIR`: the DEM through both writers.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <iostream>

#include "app/commands.hpp"
#include "app/dem_loading.hpp"
#include "core/error.hpp"
#include "gis/crs.hpp"
#include "gis/geotiff_writer.hpp"
#include "gis/netcdf_writer.hpp"
#include "gis/provenance.hpp"
#include "terrain/sample_dems.hpp"

namespace rainflood::app {

void ensure_output_dir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw IoError("--out '" + dir.string() + "': cannot create the folder (" + ec.message() + ")");
}

int run_export(const DemArgs& args, const std::string& out_dir, const std::string& command_line) {
  const gis::Dem dem = load_dem(args);
  ensure_output_dir(out_dir);
  const std::string history = gis::provenance_line(command_line);
  // The simulation terrain, written back on the input's own grid and CRS as every product is.
  core::Grid<float> metric(dem.terrain.nx(), dem.terrain.ny(), std::nanf(""));
  for (std::size_t i = 0; i < metric.size(); ++i)
    if (dem.terrain.valid.data[i]) metric.data[i] = dem.terrain.elevation.data[i];
  const core::Grid<float> on_input = dem.transfer.to_input(metric, gis::Resampling::Bilinear);
  const auto grid = dem.info.grid;

  const std::filesystem::path tif = std::filesystem::path(out_dir) / "elevation.tif";
  gis::write_geotiff(tif, on_input, grid, {-9999.0, "terrain elevation", "m", history});
  const std::filesystem::path nc = std::filesystem::path(out_dir) / "elevation.nc";
  gis::NetcdfSeriesWriter writer(nc, grid,
                                 {{"elevation", "terrain elevation", "m", "surface_altitude", false}},
                                 {gis::utc_now_iso8601(), "rainflood terrain export", history, -9999.0f});
  writer.write_static("elevation", on_input);
  std::cout << fmt::format("wrote {}\nwrote {}\n", tif.string(), nc.string());
  return 0;
}

int run_make_sample_dems(const std::string& out_dir, const std::string& command_line) {
  ensure_output_dir(out_dir);
  const std::string history = gis::provenance_line(command_line);
  for (auto& sample : terrain::make_sample_dems()) {
    auto grid = sample.terrain.grid;
    grid.crs_wkt = gis::crs_wkt_from_epsg(sample.epsg);
    const auto path = std::filesystem::path(out_dir) / sample.file_name;
    gis::write_geotiff(path, sample.terrain.elevation, grid, {-9999.0, "terrain elevation", "m", history});
    std::cout << fmt::format("wrote {}: {}\n", path.string(), sample.description);
  }
  return 0;
}

}  // namespace rainflood::app
