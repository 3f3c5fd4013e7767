#pragma once
// The CPU neighbour grid: cells of size h / cells_per_h hashed into a power-of-two table, particles
// sorted by bucket with a stable counting sort, so that neighbours sit close in memory. Cost O(N + table).
#include <cstdint>
#include <vector>

#include "physics/sph_particle.hpp"

namespace rainflood::sph {

class NeighbourGrid {
public:
  /// Sorts n particles by bucket. After it, sorted slot k holds the particle that was at order()[k];
  /// view() is valid for arrays gathered in that order. The order is deterministic (a stable sort).
  /// h: the support radius [m]; cells_per_h: 1 to 3 (cells of h / cells_per_h).
  void build(const float* x, const float* y, const float* z, std::int64_t n, float h, int cells_per_h = 1);
  [[nodiscard]] const std::vector<std::uint32_t>& order() const { return m_order; }
  [[nodiscard]] physics::NeighbourGridView view() const {
    return {m_offset.data(), m_mask, m_inv_cell, m_reach};
  }

private:
  std::vector<std::uint32_t> m_key;
  std::vector<std::uint32_t> m_offset;  ///< table + 2 entries
  std::vector<std::uint32_t> m_order;
  std::uint32_t m_mask = 0;
  float m_inv_cell = 1.0f;
  int m_reach = 1;
};

/// Table size for n particles: the power of two >= 2 n (at least 1024).
std::uint32_t neighbour_table_size(std::int64_t n);

}  // namespace rainflood::sph
