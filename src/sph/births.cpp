#include "sph/births.hpp"

#include <algorithm>
#include <cmath>

#include "physics/birth_place.hpp"

namespace rainflood::sph {
physics::BedView plain_bed(const core::Grid<float>& bed, double dx, double dy) {
  return {bed.data.data(), nullptr, nullptr, bed.nx, bed.ny, static_cast<float>(dx), static_cast<float>(dy)};
}

namespace {

/// The column top above the datum, as the shared birth functions take it (NaN = dry).
float top_above_datum(const core::Grid<float>& column_top, double datum, int cx, int cy) {
  const float top = column_top.at(cx, cy);
  return std::isnan(top) ? top : static_cast<float>(top - datum);
}

}  // namespace

ParticleBatch place_births(const core::Grid<std::uint32_t>& births, const core::Grid<float>& bed,
                           const core::Grid<float>& column_top, double datum, double dx, double dy, double spacing,
                           std::uint64_t seed, std::uint32_t step) {
  ParticleBatch out;
  const physics::BedView b = plain_bed(bed, dx, dy);
  const physics::BirthPattern pattern = physics::birth_pattern(dx, dy, spacing, seed, step);
  for (int cy = 0; cy < births.ny; ++cy)
    for (int cx = 0; cx < births.nx; ++cx) {
      const std::uint32_t count = births.at(cx, cy);
      if (count == 0) continue;
      const auto cell = static_cast<std::uint32_t>(births.index(cx, cy));
      const float top = top_above_datum(column_top, datum, cx, cy);
      for (std::uint32_t k = 0; k < count; ++k) {
        float x = 0, y = 0, z = 0;
        physics::birth_position(pattern, b, top, cx, cy, cell, k, x, y, z);
        out.push(x, y, z);
      }
    }
  return out;
}

}  // namespace rainflood::sph
