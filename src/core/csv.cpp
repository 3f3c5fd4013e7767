#include "core/csv.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace rainflood::core {

std::vector<std::array<double, 2>> read_two_column_csv(const std::filesystem::path& path, const std::string& key,
                                                       const std::string& columns) {
  std::ifstream in(path);
  if (!in) throw ConfigError(key + ": '" + path.string() + "': cannot open the file");
  std::vector<std::array<double, 2>> rows;
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  const std::string where = key + ": '" + path.string() + "' line ";
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (!header_seen) {
      header_seen = true;
      if (line.find_first_not_of("0123456789.+-eE,; \t") != std::string::npos) continue;  // a header line
    }
    std::replace(line.begin(), line.end(), ';', ',');
    std::istringstream fields(line);
    std::string a;
    std::string b;
    if (!std::getline(fields, a, ',') || !std::getline(fields, b, ','))
      throw ConfigError(where + std::to_string(line_no) + ": '" + line + "'; expected " + columns);
    try {
      rows.push_back({std::stod(a), std::stod(b)});
    } catch (const std::exception&) {
      throw ConfigError(where + std::to_string(line_no) + ": '" + line + "' is not two numbers; expected " + columns);
    }
  }
  if (rows.size() < 2)
    throw ConfigError(key + ": '" + path.string() + "': " + std::to_string(rows.size()) +
                      " data rows; expected at least 2 (the last one ends the series)");
  return rows;
}

}  // namespace rainflood::core
