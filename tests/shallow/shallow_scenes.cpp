#include "shallow/shallow_scenes.hpp"

#include <algorithm>
#include <cmath>

#include "physics/shallow_passes.hpp"
#include "physics/sph_particle.hpp"

namespace rainflood::test_support {

shallow::ShallowConfig closed_config() {
  shallow::ShallowConfig c;
  c.manning_n = 0.0;
  c.edges_open = false;
  c.nodata_open = false;
  return c;
}

double bed_at(const terrain::Terrain& t, double x, double y) {
  physics::BedView b{t.elevation.data.data(), t.valid.data.data(), nullptr, t.nx(), t.ny(), static_cast<float>(t.dx),
                     static_cast<float>(t.dy)};
  float gx = 0, gy = 0;
  return physics::bed_height(b, static_cast<float>(x), static_cast<float>(y), gx, gy);
}

double smoothed_bed_at(const terrain::Terrain& t, double x, double y, double h) {
  const physics::ShallowTerrainView v{t.elevation.data.data(), t.valid.data.data(), nullptr, nullptr, t.nx(), t.ny(),
                                      static_cast<float>(t.dx), static_cast<float>(t.dy), false, false};
  return physics::smoothed_bed(v, static_cast<float>(x), static_cast<float>(y), static_cast<float>(h));
}

shallow::Particles fill_to_surface(const terrain::Terrain& t, double spacing, const std::function<double(double, double)>& surface,
                                   const std::function<bool(double, double)>& inside) {
  shallow::Particles p;
  const int nx = static_cast<int>(std::floor(t.width() / spacing + 1e-9));
  const int ny = static_cast<int>(std::floor(t.height() / spacing + 1e-9));
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) {
      const double x = (ix + 0.5) * spacing, y = (iy + 0.5) * spacing;
      if (inside && !inside(x, y)) continue;
      const double depth = surface(x, y) - bed_at(t, x, y);
      if (depth <= 0) continue;
      const auto v = static_cast<physics::VolumeCount>(std::llround(depth * spacing * spacing / physics::k_volume_unit_m3));
      p.push(static_cast<float>(x), static_cast<float>(y), v);
    }
  return p;
}

long run_until(shallow::Solver& s, double t_end, double max_dt) {
  long steps = 0;
  while (s.time() < t_end - 1e-9) {
    const double dt = std::min({s.stable_dt(), max_dt, t_end - s.time()});
    s.step(dt);
    ++steps;
  }
  return steps;
}

}  // namespace rainflood::test_support
