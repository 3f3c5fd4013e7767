#include "rain/test_terrains.hpp"

#include <cmath>

#include "core/error.hpp"

namespace rainflood::test_support {

terrain::Terrain flat_terrain(int nx, int ny, double cell, float z) {
  terrain::Terrain t;
  t.elevation = core::Grid<float>(nx, ny, z);
  t.valid = core::Grid<std::uint8_t>(nx, ny, 1);
  t.dx = cell;
  t.dy = cell;
  t.grid.nx = nx;
  t.grid.ny = ny;
  t.grid.gt = {500000.0, cell, 0.0, 5200000.0, 0.0, -cell};
  return t;
}

std::unique_ptr<rain::RainModel> make_model(backends::Backend backend, const terrain::Terrain& t,
                                            const rain::RainConfig& config, const rain::RainArea& area,
                                            rain::Storm storm, std::string& why) {
  if (backend == backends::Backend::Cuda) {
    const auto gpu = backends::gpu_status();
    if (!gpu.device_present) {
      why = "no GPU here (" + gpu.detail + "): the CUDA backend is tested on the GPU machine";
      return nullptr;
    }
  }
  std::string chosen;
  return backends::make_rain_model(backend, rain::make_rain_setup(t, config, area), std::move(storm), terrain::dry_surface(t),
                                   static_cast<float>(t.dx), static_cast<float>(t.dy), chosen);
}

void run_until(rain::RainModel& model, double end_s, double dt_s) {
  while (model.time() < end_s - 1e-9) model.step(model.max_step(std::min(dt_s, end_s - model.time())));
}

}  // namespace rainflood::test_support
