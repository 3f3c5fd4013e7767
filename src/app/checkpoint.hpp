#pragma once
// Checkpoints of `rainflood run`: everything the run needs to continue bit for bit (CPU backend),
// in one binary file written under a temporary name and renamed.
#include <filesystem>
#include <string>
#include <vector>

#include "pipeline/flow_engine.hpp"

namespace rainflood::app {

struct Checkpoint {
  pipeline::EngineState engine;  ///< rain and the flow engine's own state
  std::vector<float> maps;
  double next_output_s = 0;
  double last_sample_s = 0;
  std::uint64_t slices = 0;
  double last_slice_s = 0;
  std::vector<std::string> balance_rows;
  double wall_s = 0;  ///< wall time spent before this checkpoint
};

void write_checkpoint(const std::filesystem::path& path, const Checkpoint& c);
/// ConfigError naming the file when it is missing, truncated or of another version.
Checkpoint read_checkpoint(const std::filesystem::path& path);

}  // namespace rainflood::app
