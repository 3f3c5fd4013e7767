#include "sph/neighbour_grid.hpp"

#include <algorithm>

namespace rainflood::sph {

std::uint32_t neighbour_table_size(std::int64_t n) {
  std::uint32_t size = 1024;
  while (static_cast<std::int64_t>(size) < 2 * n && size < (1u << 30)) size <<= 1;
  return size;
}

void NeighbourGrid::build(const float* x, const float* y, const float* z, std::int64_t n, float h, int cells_per_h) {
  const std::uint32_t table = neighbour_table_size(n);
  m_mask = table - 1;
  m_reach = cells_per_h;
  m_inv_cell = static_cast<float>(cells_per_h) / h;
  m_key.resize(static_cast<std::size_t>(n));
  const float inv = m_inv_cell;
  const std::uint32_t mask = m_mask;
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i)
    m_key[static_cast<std::size_t>(i)] =
        physics::hash_cell(physics::grid_coord(x[i], inv), physics::grid_coord(y[i], inv), physics::grid_coord(z[i], inv), mask);
  // Counting sort: offset[b + 1] counts bucket b, then an exclusive prefix sum gives the starts.
  m_offset.assign(static_cast<std::size_t>(table) + 2, 0);
  for (std::int64_t i = 0; i < n; ++i) ++m_offset[m_key[static_cast<std::size_t>(i)] + 1];
  for (std::size_t b = 1; b < m_offset.size(); ++b) m_offset[b] += m_offset[b - 1];
  m_order.resize(static_cast<std::size_t>(n));
  std::vector<std::uint32_t> cursor(m_offset.begin(), m_offset.end() - 1);
  for (std::int64_t i = 0; i < n; ++i) m_order[cursor[m_key[static_cast<std::size_t>(i)]]++] = static_cast<std::uint32_t>(i);
}

}  // namespace rainflood::sph
