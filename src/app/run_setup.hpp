#pragma once
// The run a scenario describes, built once for `rainflood run` and for the preview's `preview` and
// `render`: the DEM, the storm, rain and the flow engine (run.engine: shallow-water or 3D SPH) on the
// chosen backend, after the memory check.

#include <memory>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "gis/dem_reader.hpp"
#include "pipeline/flow_engine.hpp"
#include "scenario/scenario.hpp"

namespace rainflood::app {

struct RunSetup {
  scenario::Scenario scenario;
  std::unique_ptr<gis::Dem> dem;  ///< owns the terrain the coupling refers to
  std::string rain_backend;
  std::string flow_backend;  ///< the engine's solver, as chosen ("auto: ..." when auto chose)
  std::unique_ptr<pipeline::FlowEngine> engine;
  std::vector<std::string> notes;  ///< lines for the log, printed once the set-up has succeeded
};

/// Throws ConfigError (one line naming the key or file) on bad input or a run that would not fit;
/// prints the backends, the particle spacing and the memory estimate to stderr.
RunSetup set_up_run(const RunArgs& args);

}  // namespace rainflood::app
