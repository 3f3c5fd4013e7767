#include "shallow/strips.hpp"

#include <algorithm>

#include "core/error.hpp"

namespace rainflood::shallow {

int Strips::owner(int row) const {
  const auto it = std::upper_bound(first_row.begin(), first_row.end(), row);
  return std::clamp(static_cast<int>(it - first_row.begin()) - 1, 0, ranks() - 1);
}

Strips Strips::even(int rows, int ranks) {
  if (ranks > rows)
    throw ConfigError("mpirun -np " + std::to_string(ranks) + ": the DEM has " + std::to_string(rows) +
                      " rows; expected at most one rank per row");
  Strips s;
  s.first_row.resize(static_cast<std::size_t>(ranks) + 1);
  for (int r = 0; r <= ranks; ++r)
    s.first_row[r] = static_cast<int>(static_cast<long long>(rows) * r / ranks);
  return s;
}

Strips Strips::balanced(const std::vector<double>& row_weight, int ranks) {
  const int rows = static_cast<int>(row_weight.size());
  Strips s = even(rows, ranks);
  double total = 0;
  for (double w : row_weight) total += w;
  if (!(total > 0)) return s;
  // Rank r starts at the first row where the prefix sum reaches r / ranks of the total, keeping at
  // least one row for every rank before and after it.
  double prefix = 0;
  int row = 0;
  for (int r = 1; r < ranks; ++r) {
    const double target = total * r / ranks;
    while (row < rows && prefix + row_weight[row] <= target) prefix += row_weight[row++];
    const int lo = s.first_row[r - 1] + 1, hi = rows - (ranks - r);
    s.first_row[r] = std::clamp(row, std::max(lo, 0), hi);
    while (row < s.first_row[r]) prefix += row_weight[row++];
  }
  return s;
}

}  // namespace rainflood::shallow
