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

StokerSolution stoker_solution(double h0, double h1, double g) {
  const double c0 = std::sqrt(g * h0);
  auto plateau = [&](double S) { return 0.5 * h1 * (std::sqrt(1 + 8 * S * S / (g * h1)) - 1); };
  auto mismatch = [&](double S) { return S * (1 - h1 / plateau(S)) - 2 * (c0 - std::sqrt(g * plateau(S))); };
  double lo = std::sqrt(g * h1), hi = 2 * c0;  // the bore is faster than still water's waves, slower than Ritter's front
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    (mismatch(mid) < 0 ? lo : hi) = mid;
  }
  const double S = lo, hm = plateau(S);
  return {h0, h1, S, hm, S * (1 - h1 / hm), std::sqrt(g * hm), c0, g};
}

double StokerSolution::depth(double xi) const {
  if (xi >= S) return h1;
  if (xi > um - cm) return hm;
  if (xi > -c0) return std::pow(2 * c0 - xi, 2) / (9 * g);
  return h0;
}

double column_mean_l1(const core::Grid<float>& depth, double dx, const std::function<double(double)>& exact, std::vector<double>& along) {
  along.assign(static_cast<std::size_t>(depth.nx), 0.0);
  double err = 0, norm = 0;
  for (int ix = 0; ix < depth.nx; ++ix) {
    for (int iy = 0; iy < depth.ny; ++iy) along[static_cast<std::size_t>(ix)] += static_cast<double>(depth.at(ix, iy)) / depth.ny;
    const double e = exact((ix + 0.5) * dx);
    err += std::fabs(along[static_cast<std::size_t>(ix)] - e);
    norm += e;
  }
  return err / norm;
}

double front_position(const std::vector<double>& along, double dx, double height, double fallback) {
  for (std::size_t ix = along.size() - 1; ix > 0; --ix) {
    const double a = along[ix - 1], b = along[ix];
    if (a >= height && b < height) return (static_cast<double>(ix) - 0.5 + (a - height) / (a - b)) * dx;
  }
  return fallback;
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
