#include "app/dem_loading.hpp"

#include <fmt/format.h>

#include "core/error.hpp"

namespace rainflood::app {

gis::Dem load_dem(const DemArgs& args, bool metadata_only) {
  gis::DemReadOptions options;
  options.crs_override = args.crs;
  options.metadata_only = metadata_only;
  options.shallow_engine = args.engine == "shallow";
  options.shallow_resolution_m = args.shallow_resolution_m;
  if (args.memory_limit_gib) {
    if (!(*args.memory_limit_gib > 0))
      throw ConfigError(fmt::format("--memory-limit-gib = {}: expected > 0", *args.memory_limit_gib));
    options.memory_limit_bytes = static_cast<std::uint64_t>(*args.memory_limit_gib * 1073741824.0);
  }
  return gis::read_dem(args.dem, options);
}

std::string human_bytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  int u = 0;
  while (bytes >= 1024.0 && u < 4) {
    bytes /= 1024.0;
    ++u;
  }
  return fmt::format("{:.{}f} {}", bytes, u == 0 ? 0 : 1, units[u]);
}

}  // namespace rainflood::app
