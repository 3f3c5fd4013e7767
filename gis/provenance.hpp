#pragma once
#include <string>

namespace rainflood::gis {

/// "2026-12-13T10:00:00Z rainflood 0.1.0 (commit abc): rainflood run x.toml" — the line written into
/// the NetCDF history attribute and the GeoTIFF metadata of every product.
std::string provenance_line(const std::string& command_line);

/// Current UTC time as ISO 8601, e.g. "2026-12-13T10:00:00Z".
std::string utc_now_iso8601();

}  // namespace rainflood::gis
