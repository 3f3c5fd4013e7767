// `--set key=value`: the first two bytes pick a registered key, the rest is the value's text. A value
// that is taken and validates must read back through to_toml, and then stay as it is.
#include <stdexcept>

#include "core/error.hpp"
#include "fuzz_targets.hpp"
#include "scenario/scenario.hpp"

namespace rainflood::fuzz {

int set_value(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const auto& keys = scenario::registry();
  const std::size_t pick = (std::size_t(data[0]) << 8 | data[1]) % keys.size();
  const std::string key = keys[pick].key;
  const std::string text(reinterpret_cast<const char*>(data + 2), size - 2);
  scenario::Scenario s;
  s.dem = "/nonexistent/dem.tif";  // validate() asks for a DEM
  try {
    scenario::set_from_text(s, key, text, "--set");
    scenario::validate(s);
  } catch (const Error& e) {
    require_one_line(e.what());
    return 0;
  }
  // A relative file value is made absolute by the read (relative to the file's folder): compare from there on.
  const std::string second = read_back(scenario::to_toml(s), "--set " + key);
  if (read_back(second, "--set " + key) != second) throw std::logic_error("--set " + key + " changes through to_toml and a second read");
  return 0;
}

}  // namespace rainflood::fuzz
