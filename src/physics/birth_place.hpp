#pragma once
// Where a new SPH particle starts (paper eq. 22, DESIGN.md §6), written once for the host births
// (sph/births.cpp) and the device births of a GPU run (kernels/sph_cuda_solver.cu).
#include <cstdint>

#include "physics/philox.hpp"
#include "physics/sph_particle.hpp"

namespace rainflood::physics {

/// The stratified pattern of one birth step: m_x x m_y slots per terrain cell of dx x dy [m].
struct BirthPattern {
  int mx, my;      ///< slots per cell side (cell size / s, at least 1)
  double dx, dy;   ///< terrain cell [m]
  float spacing;   ///< s [m]
  std::uint64_t seed;
  std::uint32_t step;  ///< birth step: keys the draws
};

RAINFLOOD_HD inline BirthPattern birth_pattern(double dx, double dy, double spacing, std::uint64_t seed, std::uint32_t step) {
  int mx = static_cast<int>(floor(dx / spacing));
  int my = static_cast<int>(floor(dy / spacing));
  return {mx < 1 ? 1 : mx, my < 1 ? 1 : my, dx, dy, static_cast<float>(spacing), seed, step};
}

/// The centre height [m above datum] of a particle starting at (x, y): on the water already there
/// (top_above_datum, the column's highest particle top; NaN or -inf where dry) or on the bed.
RAINFLOOD_HD inline float birth_start_height(const BedView& b, float top_above_datum, float x, float y, float spacing) {
  float gx = 0;
  float gy = 0;
  const float on_bed = bed_height(b, x, y, gx, gy) + 0.5f * spacing;
  if (!(top_above_datum > -3.0e38f)) return on_bed;  // NaN or -inf: dry
  const float on_water = top_above_datum + 0.5f * spacing;
  return on_bed > on_water ? on_bed : on_water;
}

/// The k-th of a cell's births: the k-th slot of the pattern from a random first slot (distinct within
/// a layer), a random offset of up to s/4, one layer of s higher for every m_x m_y births.
/// @param cell the cell's row-major index on the terrain grid (cx, cy)
RAINFLOOD_HD inline void birth_position(const BirthPattern& pat, const BedView& b, float top_above_datum, int cx, int cy,
                                        std::uint32_t cell, std::uint32_t k, float& x, float& y, float& z) {
  const auto per_layer = static_cast<std::uint32_t>(pat.mx * pat.my);
  const auto key0 = static_cast<std::uint32_t>(pat.seed);
  const auto key1 = static_cast<std::uint32_t>(pat.seed >> 32);
  const Philox4 r0 = philox4x32({{cell, pat.step, 0xB1B1u, 0}}, key0, key1);
  const std::uint32_t first_slot = r0.v[0] % per_layer;
  const Philox4 r = philox4x32({{cell, pat.step, k, 1}}, key0, key1);
  const std::uint32_t slot = (first_slot + k) % per_layer;
  const auto layer = static_cast<float>(k / per_layer);
  const float sx = (static_cast<float>(slot % static_cast<std::uint32_t>(pat.mx)) + 0.5f) / static_cast<float>(pat.mx);
  const float sy = (static_cast<float>(slot / static_cast<std::uint32_t>(pat.mx)) + 0.5f) / static_cast<float>(pat.my);
  const float jx = (uniform01(r.v[0]) - 0.5f) * 0.5f * pat.spacing;
  const float jy = (uniform01(r.v[1]) - 0.5f) * 0.5f * pat.spacing;
  x = static_cast<float>((static_cast<double>(cx) + sx) * pat.dx) + jx;
  y = static_cast<float>((static_cast<double>(cy) + sy) * pat.dy) + jy;
  z = birth_start_height(b, top_above_datum, x, y, pat.spacing) + layer * pat.spacing;
}

}  // namespace rainflood::physics
