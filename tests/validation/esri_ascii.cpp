#include "esri_ascii.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace rainflood::test_support {

AsciiGrid read_esri_ascii(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot open the ESRI ASCII grid");
  AsciiGrid g;
  bool x_centre = false, y_centre = false, have_x = false, have_y = false;
  std::string key;
  // Header lines are "key value"; the first token that is a number starts the data.
  while (in >> std::ws && std::isalpha(in.peek())) {
    double value = 0;
    if (!(in >> key >> value)) throw Error(path.string() + ": bad header line at '" + key + "'");
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (key == "ncols") g.ncols = static_cast<int>(value);
    else if (key == "nrows") g.nrows = static_cast<int>(value);
    else if (key == "xllcorner" || key == "xllcenter") g.xll = value, x_centre = key == "xllcenter", have_x = true;
    else if (key == "yllcorner" || key == "yllcenter") g.yll = value, y_centre = key == "yllcenter", have_y = true;
    else if (key == "cellsize") g.cell = value;
    else if (key == "nodata_value") g.nodata = value;
    else throw Error(path.string() + ": unknown header key '" + key + "' (expected ncols, nrows, xllcorner, yllcorner, cellsize, nodata_value)");
  }
  if (g.ncols <= 0 || g.nrows <= 0 || g.cell <= 0 || !have_x || !have_y)
    throw Error(path.string() + ": incomplete header (expected ncols, nrows > 0, xllcorner, yllcorner, cellsize > 0)");
  if (x_centre) g.xll -= 0.5 * g.cell;
  if (y_centre) g.yll -= 0.5 * g.cell;
  const std::size_t n = static_cast<std::size_t>(g.ncols) * static_cast<std::size_t>(g.nrows);
  g.values.reserve(n);
  double v = 0;
  while (g.values.size() < n && in >> v) g.values.push_back(v);
  if (g.values.size() != n)
    throw Error(path.string() + ": " + std::to_string(g.values.size()) + " values, expected ncols x nrows = " + std::to_string(n));
  return g;
}

}  // namespace rainflood::test_support
