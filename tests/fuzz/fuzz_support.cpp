#include "fuzz_targets.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "app/scenario_file.hpp"
#include "core/error.hpp"
#include "gis/crs.hpp"

namespace rainflood::fuzz {

void require_one_line(const std::string& message) {
  static const bool say = std::getenv("RAINFLOOD_FUZZ_SAY") != nullptr;  // to see what the seeds reach
  if (say) std::fprintf(stderr, "refused: %s\n", message.c_str());
  if (message.empty()) throw std::logic_error("a reader refused an input with an empty message");
  if (message.find('\n') != std::string::npos || message.find('\r') != std::string::npos)
    throw std::logic_error("a reader's message is more than one line: " + message);
}

std::filesystem::path scratch_file(const std::string& name, const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path folder = [] {
    auto p = std::filesystem::temp_directory_path() / ("rainflood_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(p);
    return p;
  }();
  const auto path = folder / name;
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  f.close();
  if (!f) throw std::runtime_error("fuzz harness: cannot write " + path.string());
  return path;
}

std::string read_back(const std::string& toml, const std::string& what) {
  const auto path = scratch_file("read_back.toml", reinterpret_cast<const std::uint8_t*>(toml.data()), toml.size());
  scenario::Scenario s;
  try {
    app::read_scenario_file(path, s);
    scenario::validate(s);
  } catch (const Error& e) {
    throw std::logic_error(what + " was taken, but its to_toml does not read back: " + e.what());
  }
  return scenario::to_toml(s);
}

const terrain::Terrain& utm33n_terrain() {
  static const terrain::Terrain t = [] {
    terrain::Terrain r;
    r.elevation = core::Grid<float>(4, 4, 100.0f);
    r.valid = core::Grid<std::uint8_t>(4, 4, 1);
    r.dx = r.dy = 8.0;
    r.grid.nx = r.grid.ny = 4;
    r.grid.gt = {500000.0, 8.0, 0.0, 5200000.0, 0.0, -8.0};
    r.grid.crs_wkt = gis::crs_wkt_from_epsg(32633);
    return r;
  }();
  return t;
}

}  // namespace rainflood::fuzz
