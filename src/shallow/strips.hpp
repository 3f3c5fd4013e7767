#pragma once
// The shallow-water engine's domain decomposition over ranks (issue 22, docs/parallel.md): the DEM's
// rows in contiguous strips, one per rank, balanced by the particles each row holds.
#include <vector>

namespace rainflood::shallow {

/// Rank r owns the DEM rows [first_row[r], first_row[r + 1]) and every particle whose centre lies in
/// them (row = floor(y / dy), clamped into the grid).
struct Strips {
  std::vector<int> first_row;  ///< ranks + 1 entries, from 0 to the row count

  [[nodiscard]] int ranks() const { return static_cast<int>(first_row.size()) - 1; }
  [[nodiscard]] int rows(int rank) const { return first_row[rank + 1] - first_row[rank]; }
  /// The rank that owns a row (0 <= row < the row count).
  [[nodiscard]] int owner(int row) const;

  /// Rows in equal shares (the first ranks take one more where they do not divide).
  static Strips even(int rows, int ranks);
  /// Boundaries that give each rank about the same sum of row_weight, each rank at least one row.
  static Strips balanced(const std::vector<double>& row_weight, int ranks);
};

}  // namespace rainflood::shallow
