#pragma once
// GDAL set-up shared by every gis/ source: drivers registered once, GDAL's own error
// printing silenced, its last message available for our one-line errors.
#include <string>

namespace rainflood::gis {

/// Registers GDAL's drivers and installs a quiet error handler (idempotent, thread-safe).
void ensure_gdal();

/// The last message GDAL raised on this thread, or "no detail from GDAL".
std::string last_gdal_error();

/// Clears GDAL's last-error state before an operation whose failure we report.
void reset_gdal_error();

}  // namespace rainflood::gis
