#include "core/csv.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace rainflood::core {

std::vector<std::vector<double>> read_numeric_csv(const std::filesystem::path& path, const std::string& key, const std::string& columns,
                                                  std::size_t min_columns, std::size_t max_columns, std::size_t min_rows) {
  std::ifstream in(path);
  if (!in) throw ConfigError(key + ": '" + path.string() + "': cannot open the file");
  std::vector<std::vector<double>> rows;
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  const std::string where = key + ": '" + path.string() + "' line ";
  const std::string count = min_columns == max_columns ? std::to_string(min_columns)
                                                       : std::to_string(min_columns) + " to " + std::to_string(max_columns);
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
    std::vector<double> row;
    std::string field;
    try {
      while (row.size() < max_columns && std::getline(fields, field, ',')) {  // later fields: ignored
        std::size_t used = 0;
        row.push_back(std::stod(field, &used));
        if (field.find_first_not_of(" \t", used) != std::string::npos) throw std::invalid_argument(field);
      }
    } catch (const std::exception&) {
      throw ConfigError(where + std::to_string(line_no) + ": '" + line + "' is not " + count + " numbers; expected " + columns);
    }
    if (row.size() < min_columns)
      throw ConfigError(where + std::to_string(line_no) + ": '" + line + "' has " + std::to_string(row.size()) + " values; expected " +
                        count + ": " + columns);
    rows.push_back(std::move(row));
  }
  if (rows.size() < min_rows)
    throw ConfigError(key + ": '" + path.string() + "': " + std::to_string(rows.size()) + " data rows; expected at least " +
                      std::to_string(min_rows));
  return rows;
}

std::vector<std::array<double, 2>> read_two_column_csv(const std::filesystem::path& path, const std::string& key,
                                                       const std::string& columns) {
  const std::vector<std::vector<double>> rows = read_numeric_csv(path, key, columns, 2, 2, 2);
  std::vector<std::array<double, 2>> out;
  out.reserve(rows.size());
  for (const auto& r : rows) out.push_back({r[0], r[1]});
  return out;
}

}  // namespace rainflood::core
