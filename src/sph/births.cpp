#include "sph/births.hpp"

#include <algorithm>
#include <cmath>

#include "physics/birth_place.hpp"

namespace rainflood::sph {
namespace {

physics::BedView plain_bed(const core::Grid<float>& bed, double dx, double dy) {
  return {bed.data.data(), nullptr, nullptr, bed.nx, bed.ny, static_cast<float>(dx), static_cast<float>(dy)};
}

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

void place_point_births(ParticleBatch& out, std::int64_t count, double x, double y, const core::Grid<float>& bed,
                        const core::Grid<float>& column_top, double datum, double dx, double dy, double spacing,
                        std::uint64_t seed, std::uint32_t step, std::uint32_t source) {
  const physics::BedView b = plain_bed(bed, dx, dy);
  const auto s = static_cast<float>(spacing);
  // A square pattern of side m around the point, m^2 >= count per layer up to the cell size.
  const int m = std::max(1, std::min(static_cast<int>(std::ceil(std::sqrt(static_cast<double>(count)))),
                                     static_cast<int>(std::floor(std::min(dx, dy) / spacing))));
  const int per_layer = m * m;
  const int cx = std::clamp(static_cast<int>(std::floor(x / dx)), 0, bed.nx - 1);
  const int cy = std::clamp(static_cast<int>(std::floor(y / dy)), 0, bed.ny - 1);
  for (std::int64_t k = 0; k < count; ++k) {
    const physics::Philox4 r = physics::philox4x32({{static_cast<std::uint32_t>(k), step, source, 2}},
                                                   static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32));
    const auto slot = static_cast<int>(k % per_layer);
    const auto layer = static_cast<float>(k / per_layer);
    const float px = static_cast<float>(x + (slot % m - 0.5 * (m - 1)) * spacing) +
                     (physics::uniform01(r.v[0]) - 0.5f) * 0.5f * s;
    const float py = static_cast<float>(y + (slot / m - 0.5 * (m - 1)) * spacing) +
                     (physics::uniform01(r.v[1]) - 0.5f) * 0.5f * s;
    const float inside_x = std::clamp(px, 0.0f, static_cast<float>(dx * bed.nx) * 0.9999999f);
    const float inside_y = std::clamp(py, 0.0f, static_cast<float>(dy * bed.ny) * 0.9999999f);
    const float z = physics::birth_start_height(b, top_above_datum(column_top, datum, cx, cy), inside_x, inside_y, s) + layer * s;
    out.push(inside_x, inside_y, z);
  }
}

}  // namespace rainflood::sph
