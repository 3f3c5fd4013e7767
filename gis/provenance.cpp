#include "provenance.hpp"

#include <ctime>

#include "core/version.hpp"

namespace rainflood::gis {

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buf;
}

std::string provenance_line(const std::string& command_line) {
  return utc_now_iso8601() + " " + core::version_line() + ": " + command_line;
}

}  // namespace rainflood::gis
