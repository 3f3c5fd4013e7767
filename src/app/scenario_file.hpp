#pragma once
// Reads a scenario TOML file into a scenario::Scenario through the parameter registry.
#include <filesystem>

#include "scenario/scenario.hpp"

namespace rainflood::app {

/// Every problem (missing file, TOML syntax, unknown section or key, wrong type, out of range) is a
/// ConfigError naming the file, the key and the value. Relative file paths are taken relative to the
/// scenario file's folder.
void read_scenario_file(const std::filesystem::path& path, scenario::Scenario& s);

}  // namespace rainflood::app
