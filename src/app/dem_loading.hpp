#pragma once
#include "app/commands.hpp"
#include "gis/dem_reader.hpp"

namespace rainflood::app {

/// Reads the DEM named on the command line with the user's --crs and --memory-limit-gib.
gis::Dem load_dem(const DemArgs& args, bool metadata_only = false);

/// "12.3 MiB"
std::string human_bytes(double bytes);

}  // namespace rainflood::app
