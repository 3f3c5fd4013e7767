#include "terrain/sample_dems.hpp"

#include <algorithm>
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


double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

/// A small town on a river: a hillside falling south to a floodplain, a meandering channel 1.5 m deep
/// that leaves at the east edge, three closed ponds, a road embankment across the floodplain, and a
/// block of raised cells (buildings 3 to 9 m high, 8 m streets) on the floodplain north of the river.
Terrain town(int nx, int ny, double cell) {
  Terrain t = make_grid(nx, ny, cell, 501000.0, 5201000.0);
  const double width = nx * cell;
  const double height = ny * cell;
  const double town_x0 = 0.55 * width, town_x1 = 0.78 * width;
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const double x = (ix + 0.5) * cell;  // [m] from the west edge
      const double y = (iy + 0.5) * cell;  // [m] from the north edge
      const double river = 0.70 * height + 0.04 * height * std::sin(3.0 * M_PI * x / width);  // channel centre line
      const double across = std::abs(y - river);
      double z = 100.0 + 0.002 * (width - x);                 // 0.2 % down-valley slope to the east
      z += 0.005 * std::min(across, 0.12 * height);           // floodplain cross-fall towards the river
      z += 0.05 * std::max(0.0, across - 0.12 * height) * (y < river ? 1.0 : 0.6);  // valley sides, the north one steeper
      z -= 1.5 * (1.0 - smoothstep(4.0, 8.0, across));       // channel: 8 m wide at the bed, banks over 4 m
      z += gaussian_pit(x, y, 0.25 * width, 0.25 * height, 20.0, 2.0);   // hillside pond
      z += gaussian_pit(x, y, 0.35 * width, river - 70.0, 30.0, 1.2);    // floodplain pond north of the river
      z += gaussian_pit(x, y, 0.85 * width, river + 60.0, 16.0, 1.5);    // floodplain pond south of the river
      const double road_x = 0.42 * width;                                // road embankment, 1 m, with the river under a bridge
      if (across > 10.0) z += 1.0 * std::exp(-((x - road_x) * (x - road_x)) / (2.0 * 9.0));
      // The town: buildings of 16 x 12 m between 8 m streets, 30 to 110 m north of the river.
      if (x > town_x0 && x < town_x1 && y < river - 30.0 && y > river - 110.0) {
        const int bx = static_cast<int>((x - town_x0) / 24.0), by = static_cast<int>(y / 20.0);
        const double in_x = std::fmod(x - town_x0, 24.0), in_y = std::fmod(y, 20.0);
        if (in_x >= 4.0 && in_x < 20.0 && in_y >= 4.0 && in_y < 16.0) z += 3.0 + 2.0 * ((bx * 7 + by * 3) % 4);
      }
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
  samples.push_back({"town_utm33n_2m.tif",
                     "512 x 512 cells at 2 m, WGS 84 / UTM 33N: a town on a river, with a meandering channel, three "
                     "closed ponds, a road embankment and a block of buildings on the floodplain",
                     32633, town(512, 512, 2.0)});
  return samples;
}

}  // namespace rainflood::terrain
