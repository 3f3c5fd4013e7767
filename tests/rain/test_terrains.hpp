#pragma once
// Small analytic terrains and a rain-model factory for the rain tests.
#include <memory>

#include "backends/backend.hpp"
#include "rain/rain_model.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::test_support {

/// nx x ny cells of `cell` metres, all at elevation z.
terrain::Terrain flat_terrain(int nx, int ny, double cell, float z = 100.0f);

/// A rain model on `backend` over `t`; nullptr (and `why` set) when that backend is absent here.
std::unique_ptr<rain::RainModel> make_model(backends::Backend backend, const terrain::Terrain& t,
                                            const rain::RainConfig& config, const rain::RainArea& area,
                                            rain::Storm storm, std::string& why);

/// Runs the model to `end_s` in steps of at most `dt_s`.
void run_until(rain::RainModel& model, double end_s, double dt_s);

}  // namespace rainflood::test_support
