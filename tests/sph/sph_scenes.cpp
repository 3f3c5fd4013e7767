#include "sph_scenes.hpp"

#include <algorithm>
#include <functional>
#include <cmath>
#include <limits>

#include "physics/sph_particle.hpp"

namespace rainflood::test_support {

terrain::Terrain shaped_terrain(int nx, int ny, double cell, const std::function<double(double, double)>& z) {
  terrain::Terrain t;
  t.elevation = core::Grid<float>(nx, ny);
  t.valid = core::Grid<std::uint8_t>(nx, ny, 1);
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) t.elevation.at(ix, iy) = static_cast<float>(z((ix + 0.5) * cell, (iy + 0.5) * cell));
  t.dx = cell;
  t.dy = cell;
  t.grid.nx = nx;
  t.grid.ny = ny;
  t.grid.gt = {500000.0, cell, 0.0, 5200000.0, 0.0, -cell};
  return t;
}

sph::SphConfig test_config(double spacing, double depth) {
  sph::SphConfig c;
  c.spacing_m = spacing;
  c.expected_depth_m = depth;
  c.expected_speed_m_s = 0.0;
  c.edges_open = false;
  c.nodata_open = false;
  c.manning_n = 0.0;
  return c;
}

sph::ParticleBatch fill_lattice(const terrain::Terrain& t, double datum, double s, double level, double x0, double x1,
                                double y0, double y1) {
  const core::Grid<float> bed = sph::bed_elevations(t, datum);
  const physics::BedView b{bed.data.data(), t.valid.data.data(), nullptr, bed.nx, bed.ny, static_cast<float>(t.dx),
                           static_cast<float>(t.dy)};
  sph::ParticleBatch out;
  for (double y = y0 + 0.5 * s; y < y1; y += s)
    for (double x = x0 + 0.5 * s; x < x1; x += s) {
      float gx = 0, gy = 0;
      const double floor_z = physics::bed_height(b, static_cast<float>(x), static_cast<float>(y), gx, gy) + 0.5 * s;
      for (double z = 0.5 * s; z < level; z += s)
        if (z >= floor_z - 1e-6) out.push(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    }
  return out;
}

void run_solver(sph::Solver& solver, double t_end, double max_dt) {
  while (solver.time() < t_end - 1e-12) solver.step(std::min({solver.stable_dt(), max_dt, t_end - solver.time()}));
}

std::vector<double> column_tops(const sph::ParticleSnapshot& s, double spacing, double cell, double width, double height,
                                int& columns_x) {
  columns_x = static_cast<int>(std::ceil(width / cell));
  const int columns_y = static_cast<int>(std::ceil(height / cell));
  std::vector<double> top(static_cast<std::size_t>(columns_x * columns_y), -std::numeric_limits<double>::infinity());
  const auto& p = s.particles;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int cx = std::clamp(static_cast<int>(p.x[i] / cell), 0, columns_x - 1);
    const int cy = std::clamp(static_cast<int>(p.y[i] / cell), 0, columns_y - 1);
    auto& t = top[static_cast<std::size_t>(cy * columns_x + cx)];
    t = std::max(t, static_cast<double>(p.z[i]) + 0.5 * spacing);
  }
  return top;
}

double volume_front(const sph::ParticleSnapshot& snap, double spacing, double width, double volume_per_width) {
  std::vector<float> x = snap.particles.x;
  std::sort(x.begin(), x.end(), std::greater<>());
  const double per = spacing * spacing * spacing / width;
  double beyond = 0;
  for (float v : x) {
    beyond += per;
    if (beyond >= volume_per_width) return v;
  }
  return x.empty() ? 0.0 : static_cast<double>(x.back());
}

RitterFront ritter_front(double alpha, double H, double t, double L) {
  const double c0 = std::sqrt(9.81 * H);
  const double x = (2.0 - 3.0 * std::sqrt(alpha)) * c0 * t;
  const double edge = 3.0 * std::sqrt(alpha) * c0;  // 2 c0 - x / t
  const double reflected = c0 * t > L ? 2.0 * c0 * t - 3.0 * L * std::cbrt(c0 * t / L) : -L;
  return {x, t * edge * edge * edge / (27.0 * 9.81), x > reflected};
}

}  // namespace rainflood::test_support
