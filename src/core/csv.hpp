#pragma once
// Two-column numeric CSV series (hyetographs, hydrographs): one reader, one set of messages.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace rainflood::core {

/// Reads "a,b" rows (an optional header line, '#' comments, ';' accepted as separator).
/// Every problem (missing file, bad number, fewer than 2 rows) is a ConfigError naming `key`, the
/// file, the line and the value; `columns` ("time_s,intensity_mm_h") says what was expected.
std::vector<std::array<double, 2>> read_two_column_csv(const std::filesystem::path& path, const std::string& key,
                                                       const std::string& columns);

}  // namespace rainflood::core
