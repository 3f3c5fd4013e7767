#pragma once
// The run a scenario describes, built once for `rainflood run` and for the preview's `preview` and
// `render`: the DEM, the storm, and rain, SPH and carpet on the chosen backend, after the memory check.
#include <memory>
#include <string>

#include "app/commands.hpp"
#include "carpet/carpet.hpp"
#include "gis/dem_reader.hpp"
#include "pipeline/coupling.hpp"
#include "scenario/scenario.hpp"

namespace rainflood::app {

struct RunSetup {
  scenario::Scenario scenario;
  std::unique_ptr<gis::Dem> dem;  ///< owns the terrain the coupling refers to
  std::string rain_backend;
  std::string sph_backend;
  std::unique_ptr<carpet::Carpet> carpet;
  std::unique_ptr<pipeline::Coupling> coupling;  ///< with the carpet and the backend's hand-off set
};

/// Throws ConfigError (one line naming the key or file) on bad input or a run that would not fit;
/// prints the backends, the particle spacing and the memory estimate to stderr.
RunSetup set_up_run(const RunArgs& args);

}  // namespace rainflood::app
