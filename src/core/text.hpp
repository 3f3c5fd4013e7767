#pragma once
// Numbers in messages, written as a person would type them (shortest default stream form).
#include <sstream>
#include <string>

namespace rainflood::core {

/// 0.1 -> "0.1", 1e+12 -> "1e+12": the stream's default format, no trailing zeros.
inline std::string format_number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace rainflood::core
