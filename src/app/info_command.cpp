// `rainflood info DEM`: what the DEM is and what a run on it would need.
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <iostream>

#include "app/commands.hpp"
#include "shallow/shallow_solver.hpp"
#include "terrain/run_memory.hpp"
#include "app/dem_loading.hpp"
#include "backends/backend.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::app {

int run_info(const DemArgs& args, bool json) {
  const gis::Dem dem = load_dem(args);
  const gis::DemInfo& i = dem.info;
  // Statistics on the input grid (what the file holds), not the resampled metric grid.
  double lo = 1e300;
  double hi = -1e300;
  std::int64_t valid = 0;
  for (float v : dem.elevation_on_input.data) {
    if (v != v) continue;
    ++valid;
    lo = std::min(lo, static_cast<double>(v));
    hi = std::max(hi, static_cast<double>(v));
  }
  const auto cells = static_cast<std::int64_t>(dem.elevation_on_input.size());
  const double nodata_share = 1.0 - static_cast<double>(valid) / static_cast<double>(cells);
  const double x_min = i.grid.gt[0];
  const double x_max = i.grid.gt[0] + i.grid.nx * i.grid.gt[1];
  const double y_max = i.grid.gt[3];
  const double y_min = i.grid.gt[3] + i.grid.ny * i.grid.gt[5];
  const backends::GpuStatus gpu = backends::gpu_status();
  // The default engine's bound: every cell wet, at the DEM's resolution.
  const shallow::MemoryEstimate shallow_memory =
      shallow::estimate_memory(dem.terrain.nx(), dem.terrain.ny(), dem.terrain.dx, dem.terrain.dy, 0.0);

  if (json) {
    nlohmann::json j;
    j["file"] = i.path.string();
    j["driver"] = i.driver;
    j["size"] = {{"columns", i.grid.nx}, {"rows", i.grid.ny}};
    j["crs"] = {{"name", i.crs_name}, {"epsg", i.epsg}, {"geographic", i.geographic}};
    j["cell_size_m"] = {i.cell_width_m, i.cell_height_m};
    j["extent"] = {{"x_min", x_min}, {"x_max", x_max}, {"y_min", y_min}, {"y_max", y_max}};
    j["elevation_m"] = {{"min", lo}, {"max", hi}};
    j["nodata_share"] = nodata_share;
    j["simulation_grid"] = {{"warped", dem.transfer.warped()}, {"epsg", dem.metric_epsg},
                            {"columns", dem.terrain.nx()}, {"rows", dem.terrain.ny()},
                            {"cell_size_m", {dem.terrain.dx, dem.terrain.dy}}};
    j["run_memory"] = {{"bytes", i.memory.bytes}, {"particle_spacing_m", i.memory.particle_spacing_m},
                       {"particles", i.memory.particles}, {"drops", i.memory.drops}, {"engine", "sph3d"}};
    j["shallow_memory"] = {{"bytes", shallow_memory.bytes}, {"resolution_m", shallow_memory.resolution_m},
                           {"particles", shallow_memory.particles}, {"engine", "shallow"}};
    j["gpu"] = {{"present", gpu.device_present}, {"name", gpu.device_name}, {"memory_bytes", gpu.device_memory_bytes}};
    const terrain::RunMemoryModel model;
    j["particles_per_gib"] = {{"cpu", terrain::particles_per_gib(model.bytes_per_particle)},
                              {"gpu", terrain::particles_per_gib(model.device_bytes_per_particle)}};
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << fmt::format("file        {} ({})\n", i.path.string(), i.driver);
  std::cout << fmt::format("size        {} x {} cells\n", i.grid.nx, i.grid.ny);
  std::cout << fmt::format("CRS         {}{}\n", i.crs_name, i.epsg ? fmt::format(" (EPSG:{})", i.epsg) : "");
  std::cout << fmt::format("cell size   {:.4f} x {:.4f} m{}\n", i.cell_width_m, i.cell_height_m,
                           i.geographic ? fmt::format(" at the centre ({:.4g} x {:.4g} degrees)", i.grid.gt[1], -i.grid.gt[5]) : "");
  std::cout << fmt::format("extent      x {:.6f} .. {:.6f}, y {:.6f} .. {:.6f} ({})\n", x_min, x_max, y_min, y_max,
                           i.geographic ? "degrees" : "CRS units");
  std::cout << fmt::format("elevation   {:.2f} .. {:.2f} m\n", lo, hi);
  std::cout << fmt::format("nodata      {:.2f} % of cells{}\n", 100.0 * nodata_share,
                           i.nodata ? fmt::format(" (value {:g})", *i.nodata) : " (no nodata value)");
  if (dem.transfer.warped())
    std::cout << fmt::format("simulation  warped to EPSG:{}: {} x {} cells of {:.3f} m (products go back to the input grid)\n",
                             dem.metric_epsg, dem.terrain.nx(), dem.terrain.ny(), dem.terrain.dx);
  else
    std::cout << fmt::format("simulation  on the input grid, {} x {} cells of {:.3f} x {:.3f} m\n", dem.terrain.nx(),
                             dem.terrain.ny(), dem.terrain.dx, dem.terrain.dy);
  std::cout << fmt::format("shallow     run.engine = \"shallow\" (the default): at most about {} for {:.3g} particles "
                           "(every cell wet at the DEM's {:.3g} m, with room for splits)\n",
                           human_bytes(shallow_memory.bytes), shallow_memory.particles, shallow_memory.resolution_m);
  std::cout << fmt::format("sph3d       run.engine = \"sph3d\": about {} at the default particle spacing {:.2f} m "
                           "({} particles for 0.1 m of water over the domain, {} rain drops)\n",
                           human_bytes(i.memory.bytes), i.memory.particle_spacing_m, i.memory.particles, i.memory.drops);
  const terrain::RunMemoryModel model;
  std::cout << fmt::format("particles   3D: {:.3g} per GiB of host memory (CPU backend), {:.3g} per GiB of device memory (GPU)\n",
                           terrain::particles_per_gib(model.bytes_per_particle),
                           terrain::particles_per_gib(model.device_bytes_per_particle));
  std::cout << fmt::format("GPU         {}{}\n", gpu.device_present ? gpu.device_name : "none (" + gpu.detail + ")",
                           gpu.device_present ? fmt::format(", {} of device memory: about {:.3g} particles", human_bytes(static_cast<double>(gpu.device_memory_bytes)),
                                                            static_cast<double>(gpu.device_memory_bytes) / model.device_bytes_per_particle)
                                              : "");
  return 0;
}

}  // namespace rainflood::app
