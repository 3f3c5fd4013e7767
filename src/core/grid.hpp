#pragma once
// A dense 2-D array in row-major order, row 0 first (north-up for rasters).
#include <cstddef>
#include <vector>

namespace rainflood::core {

template <class T>
struct Grid {
  int nx = 0;  ///< columns
  int ny = 0;  ///< rows
  std::vector<T> data;

  Grid() = default;
  Grid(int columns, int rows, T fill = T{})
      : nx(columns), ny(rows), data(static_cast<std::size_t>(columns) * static_cast<std::size_t>(rows), fill) {}

  [[nodiscard]] std::size_t size() const { return data.size(); }
  [[nodiscard]] std::size_t index(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(ix);
  }
  T& at(int ix, int iy) { return data[index(ix, iy)]; }
  const T& at(int ix, int iy) const { return data[index(ix, iy)]; }
};

}  // namespace rainflood::core
