#include "terrain/sample_dems.hpp"

#include <cmath>

namespace rainflood::terrain {
namespace {

Terrain make_grid(int nx, int ny, double cell, double x_west, double y_north) {
  Terrain t;
  t.elevation = core::Grid<float>(nx, ny, 0.0f);
  t.valid = core::Grid<std::uint8_t>(nx, ny, 1);
  t.dx = cell;
  t.dy = cell;
  t.grid.nx = nx;
  t.grid.ny = ny;
  t.grid.gt = {x_west, cell, 0.0, y_north, 0.0, -cell};
  return t;
}

double gaussian_pit(double x, double y, double cx, double cy, double radius, double depth) {
  const double r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (radius * radius);
  return -depth * std::exp(-r2);
}

/// A west-to-east valley (outlet at the east edge) with two closed depressions and a
/// road embankment across the floor that ponds water behind it.
Terrain valley(int nx, int ny, double cell) {
  Terrain t = make_grid(nx, ny, cell, 500000.0, 5200000.0);
  const double width = nx * cell;
  const double height = ny * cell;
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const double x = (ix + 0.5) * cell;  // [m] from the west edge
      const double y = (iy + 0.5) * cell;  // [m] from the north edge
      const double thalweg = 0.5 * height + 0.08 * height * std::sin(2.0 * M_PI * x / width);
      const double across = std::abs(y - thalweg);
      double z = 120.0 + 0.01 * (width - x);         // 1 % down-valley slope
      z += 0.06 * across + 0.0009 * across * across;  // V-shaped flanks steepening upwards
      z += gaussian_pit(x, y, 0.30 * width, thalweg, 9.0 * cell, 1.8);
      z += gaussian_pit(x, y, 0.55 * width, 0.25 * height, 7.0 * cell, 1.2);  // flank pond
      const double embankment_x = 0.75 * width;
      z += 1.0 * std::exp(-((x - embankment_x) * (x - embankment_x)) / (2.0 * cell * cell));
      t.elevation.at(ix, iy) = static_cast<float>(z);
    }
  }
  return t;
}

}  // namespace

std::vector<SampleDem> make_sample_dems() {
  std::vector<SampleDem> samples;
  samples.push_back({"valley_utm33n_2m.tif",
                     "160 x 120 cells at 2 m, WGS 84 / UTM 33N: a valley draining east, two closed "
                     "depressions and an embankment that ponds water",
                     32633, valley(160, 120, 2.0)});
  samples.push_back({"valley_utm33n_8m_small.tif",
                     "48 x 36 cells at 8 m, WGS 84 / UTM 33N: the same kind of valley, small enough "
                     "for quick tests",
                     32633, valley(48, 36, 8.0)});
  return samples;
}

}  // namespace rainflood::terrain
