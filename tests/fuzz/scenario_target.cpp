// The scenario reader: TOML syntax, sections, keys, types and ranges. A scenario it accepts and that
// validates must come back unchanged through to_toml and a second read.
#include <stdexcept>

#include "app/scenario_file.hpp"
#include "core/error.hpp"
#include "fuzz_targets.hpp"

namespace rainflood::fuzz {

int scenario(const std::uint8_t* data, std::size_t size) {
  const auto path = scratch_file("scenario.toml", data, size);
  scenario::Scenario s;
  try {
    app::read_scenario_file(path, s);
    scenario::validate(s);
  } catch (const Error& e) {
    require_one_line(e.what());
    return 0;
  }
  const std::string first = scenario::to_toml(s);
  if (read_back(first, "a scenario") != first) throw std::logic_error("a valid scenario changes through to_toml and a second read");
  return 0;
}

}  // namespace rainflood::fuzz
