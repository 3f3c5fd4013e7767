// `rainflood rain DEM ...`: the rain model alone over a DEM (issue 3). It writes the rain delivered to
// each cell and the volume balance; `rainflood run` (issue 5) adds SPH, the carpet and the flood maps.
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <iostream>

#include "app/commands.hpp"
#include "app/dem_loading.hpp"
#include "app/progress.hpp"
#include "app/signals.hpp"
#include "backends/backend.hpp"
#include "core/error.hpp"
#include "gis/atomic_file.hpp"
#include "gis/geotiff_writer.hpp"
#include "gis/provenance.hpp"
#include "gis/storm_reader.hpp"
#include "rain/rain_model.hpp"

namespace rainflood::app {

void ensure_output_dir(const std::filesystem::path& dir);

namespace {

void require(bool ok, const std::string& key, double value, const std::string& expected) {
  if (!ok) throw ConfigError(fmt::format("{} = {}: expected {}", key, value, expected));
}

}  // namespace

rain::RainArea rain_area_of(const std::string& mask_file, const terrain::Terrain& terrain) {
  rain::RainArea area;
  if (!mask_file.empty()) {
    area.kind = rain::RainArea::Kind::Mask;
    area.mask = gis::read_area_mask(mask_file, terrain);
  }
  return area;
}

core::Grid<std::uint8_t> rain_cells_of(const rain::RainArea& area, const terrain::Terrain& terrain) {
  return area.kind == rain::RainArea::Kind::Mask ? area.mask : core::Grid<std::uint8_t>(terrain.nx(), terrain.ny(), 1);
}

rain::Storm build_storm(const RainArgs& a, const terrain::Terrain& terrain, const core::Grid<std::uint8_t>& rain_cells) {
  if (!a.rain_grid.empty()) return gis::read_storm_netcdf(a.rain_grid, a.rain_grid_variable, terrain, rain_cells);
  if (!a.rain_grid_list.empty()) return gis::read_storm_raster_list(a.rain_grid_list, terrain, rain_cells);
  rain::Storm storm;
  if (!a.hyetograph.empty()) {
    if (a.hyetograph_interp != "step" && a.hyetograph_interp != "linear")
      throw ConfigError("--hyetograph-interpolation = '" + a.hyetograph_interp + "': expected step or linear");
    storm.uniform = rain::read_hyetograph_csv(
        a.hyetograph, a.hyetograph_interp == "step" ? rain::Interpolation::Step : rain::Interpolation::Linear);
    return storm;
  }
  require(a.rain_mm_h >= 0 && a.rain_mm_h <= 500, "--rain-mm-h", a.rain_mm_h, "0..500 mm/h");
  require(a.rain_start_s >= 0, "--rain-start-s", a.rain_start_s, ">= 0 s");
  require(a.rain_hours > 0 && a.rain_hours <= 720, "--rain-hours", a.rain_hours, "0 < hours <= 720");
  storm.uniform = rain::Hyetograph::constant(a.rain_mm_h, a.rain_start_s, a.rain_start_s + a.rain_hours * 3600.0);
  return storm;
}

int run_rain(const RainArgs& a, const std::string& command_line) {
  require(a.end_hours > 0 && a.end_hours <= 720, "--end-hours", a.end_hours, "0 < hours <= 720");
  require(a.dt_s > 0 && a.dt_s <= 10, "--dt-s", a.dt_s, "0 < dt <= 10 s");
  const backends::Backend backend = backends::parse_backend(a.backend);
  const gis::Dem dem = load_dem(a.dem);
  const terrain::Terrain& terrain = dem.terrain;

  const rain::RainArea area = rain_area_of(a.area_mask, terrain);
  rain::Storm storm = build_storm(a, terrain, rain_cells_of(area, terrain));
  rain::RainConfig config;
  config.wind_east_m_s = a.wind_east;
  config.wind_north_m_s = a.wind_north;
  config.drop_diameter_mm = a.drop_diameter_mm;
  config.site_spacing_m = a.site_spacing_m;
  config.seed = a.seed;
  rain::RainSetup setup = rain::make_rain_setup(terrain, config, area);
  const double rain_area = setup.rain_area_m2();

  std::string chosen;
  auto model = backends::make_rain_model(backend, std::move(setup), std::move(storm), terrain::dry_surface(terrain),
                                         static_cast<float>(terrain.dx), static_cast<float>(terrain.dy), chosen);
  ensure_output_dir(a.out_dir);
  // Before the lines below: once they are out, Ctrl-C or SIGTERM stops the run with its products written.
  install_stop_handlers();
  std::cerr << "rainflood: rain backend " << chosen << "\n";
  std::cerr << fmt::format("rainflood: {} drops, terminal velocity {:.2f} m/s, rain area {:.0f} m2\n",
                           model->setup().drop_count(), model->setup().terminal_velocity_m_s, rain_area);

  const double end = a.end_hours * 3600.0;
  Progress progress(end);
  while (model->time() < end - 1e-9 && !stop_requested()) {
    const double dt = model->max_step(std::min(a.dt_s, end - model->time()));
    model->step(dt);
    progress.update(model->time(), [&] { return fmt::format("{} drops", model->setup().drop_count()); });
  }
  const rain::RainTotals totals = model->totals();
  progress.update(model->time(), [&] { return fmt::format("{} drops, {} hits", model->setup().drop_count(), totals.hits); }, true);
  progress.finish();
  const bool interrupted = stop_requested();

  // Products: rain delivered per cell, as a depth [m], on the input's own grid.
  const rain::PrecipitationMatrix matrix = model->read_matrix();
  core::Grid<float> depth(terrain.nx(), terrain.ny(), std::nanf(""));
  core::Grid<float> hits(terrain.nx(), terrain.ny(), std::nanf(""));
  const double cell_area = terrain.dx * terrain.dy;
  for (std::size_t i = 0; i < depth.size(); ++i) {
    if (!terrain.valid.data[i]) continue;
    depth.data[i] = static_cast<float>(physics::to_m3(matrix.volume.data[i]) / cell_area);
    hits.data[i] = static_cast<float>(matrix.hits.data[i]);
  }
  const std::string history = gis::provenance_line(command_line);
  const auto out = std::filesystem::path(a.out_dir);
  gis::write_geotiff(out / "rain_depth.tif", dem.transfer.to_input(depth, gis::Resampling::Bilinear), dem.info.grid,
                     {-9999.0, "rain delivered to the cell", "m", history});
  gis::write_geotiff(out / "rain_hits.tif", dem.transfer.to_input(hits, gis::Resampling::Nearest), dem.info.grid,
                     {-9999.0, "drop hits in the cell", "1", history});

  const double expected = model->storm().gridded() ? NAN : model->storm().uniform.cumulative_depth_m(model->time()) * rain_area;
  nlohmann::json j;
  j["backend"] = chosen;
  j["simulated_time_s"] = model->time();
  j["wall_time_s"] = progress.wall_seconds();
  j["interrupted"] = interrupted;
  j["drops"] = model->setup().drop_count();
  j["hits"] = totals.hits;
  j["rain_area_m2"] = rain_area;
  j["volume_m3"] = {{"delivered", totals.delivered_m3()}, {"in_flight", totals.in_flight_m3()},
                    {"fallen_outside", totals.outside_m3()}, {"released", totals.released_m3()}};
  if (std::isfinite(expected)) {
    j["volume_m3"]["storm_i_a_t"] = expected;
    j["volume_relative_error"] = expected > 0 ? (totals.released_m3() - expected) / expected : 0.0;
  }
  gis::write_file_atomically(out / "rain_balance.json", j.dump(2) + "\n");
  std::cout << fmt::format("rain: {:.3f} m3 delivered, {:.3f} m3 in flight, {:.3f} m3 fell outside", totals.delivered_m3(),
                           totals.in_flight_m3(), totals.outside_m3());
  if (std::isfinite(expected)) std::cout << fmt::format(" (storm I*A*t = {:.3f} m3)", expected);
  std::cout << fmt::format("\nwrote {}/rain_depth.tif, rain_hits.tif, rain_balance.json\n", a.out_dir);
  if (interrupted) {
    std::cerr << fmt::format("rainflood: interrupted by signal {} at t = {:.1f} s; the products above hold the rain so far\n",
                             stop_signal(), model->time());
    return 130;
  }
  return 0;
}

}  // namespace rainflood::app
