#pragma once
// Numeric CSV tables (hyetographs, hydrographs, camera paths): one reader, one set of messages.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace rainflood::core {

/// Reads rows of `min_columns` to `max_columns` numbers (fields after those are ignored; an optional
/// header line, '#' comments, ';' accepted as separator) and at least `min_rows` of them. Every problem (missing file, bad number, a
/// row of the wrong length, too few rows) is a ConfigError naming `key`, the file, the line and the
/// value; `columns` ("time_s,intensity_mm_h") says what was expected.
std::vector<std::vector<double>> read_numeric_csv(const std::filesystem::path& path, const std::string& key, const std::string& columns,
                                                  std::size_t min_columns, std::size_t max_columns, std::size_t min_rows);

/// Reads "a,b" rows, at least 2 (the last one ends the series), as read_numeric_csv.
std::vector<std::array<double, 2>> read_two_column_csv(const std::filesystem::path& path, const std::string& key,
                                                       const std::string& columns);

}  // namespace rainflood::core
