// The carpet: the quadtree extraction against a brute-force max per cell, lying on dry sloping terrain,
// falling under gravity where water has gone, and flat within s/2 on a settled lake.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "carpet/carpet.hpp"
#include "sph/sph_scenes.hpp"

using namespace rainflood;
using test_support::shaped_terrain;

TEST(Carpet, QuadtreeExtractionEqualsABruteForceMaxPerCell) {
  const terrain::Terrain t = shaped_terrain(24, 17, 1.0, [](double x, double y) { return 50.0 + 0.3 * std::sin(x) + 0.1 * y; });
  const double datum = sph::terrain_datum(t);
  carpet::CpuCarpet c(t, {}, 0.1);
  // Particles in two puddles (most of the domain stays dry, so the traversal must prune).
  std::mt19937 gen(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  sph::ParticleBatch p;
  for (int i = 0; i < 3000; ++i) {
    const bool first = i % 3;
    const float x = first ? 2.0f + 3.0f * u(gen) : 15.0f + 4.0f * u(gen);
    const float y = first ? 3.0f + 2.0f * u(gen) : 10.0f + 5.0f * u(gen);
    p.push(x, y, static_cast<float>(55.0 - datum + u(gen)));  // well above the terrain
  }
  c.update(p, datum, 0.01);
  // Brute force: per carpet cell, the highest top of the particles whose footprint (1 s) covers
  // its centre, or whose own cell it is.
  std::map<std::pair<int, int>, float> top;
  const double r = 1.0 * 0.1;
  for (int iy = 0; iy < c.ny(); ++iy)
    for (int ix = 0; ix < c.nx(); ++ix)
      for (std::size_t i = 0; i < p.size(); ++i) {
        const double dx = (ix + 0.5) * c.cell_dx() - p.x[i], dy = (iy + 0.5) * c.cell_dy() - p.y[i];
        const bool own = static_cast<int>(p.x[i] / c.cell_dx()) == ix && static_cast<int>(p.y[i] / c.cell_dy()) == iy;
        if (!own && dx * dx + dy * dy > r * r) continue;
        const float h = p.z[i] + static_cast<float>(datum) + 0.05f;
        auto it = top.find({ix, iy});
        if (it == top.end() || h > it->second) top[{ix, iy}] = h;
      }
  const auto wet = c.wet_cells();
  ASSERT_EQ(wet.size(), top.size());
  for (const auto& w : wet) {
    const auto it = top.find({w.ix, w.iy});
    ASSERT_NE(it, top.end()) << w.ix << "," << w.iy;
    EXPECT_FLOAT_EQ(w.height, it->second);
    EXPECT_NEAR(w.depth, it->second - c.leaf_terrain(w.ix, w.iy), 1e-5);
  }
  const std::int64_t leaves = static_cast<std::int64_t>(c.nx()) * c.ny();
  const std::int64_t side = std::int64_t{1} << (c.levels() - 1);
  const std::int64_t nodes = (side * side * 4 - 1) / 3;
  EXPECT_LT(c.last_visits(), nodes / 2) << "dry subtrees must be skipped: fewer visits than half the tree";
  std::printf("carpet: %zu wet of %lld cells, %lld nodes visited\n", wet.size(), static_cast<long long>(leaves),
              static_cast<long long>(c.last_visits()));
}

TEST(Carpet, LiesOnDrySlopingTerrainAndFallsUnderGravityWhereWaterHasGone) {
  const terrain::Terrain t = shaped_terrain(8, 8, 2.0, [](double x, double y) { return 10.0 + 0.5 * x - 0.2 * y; });
  carpet::CpuCarpet c(t, {}, 0.2);
  c.update({}, sph::terrain_datum(t), 0.1);
  EXPECT_TRUE(c.wet_cells().empty());
  for (int iy = 0; iy < c.ny(); ++iy)
    for (int ix = 0; ix < c.nx(); ++ix) ASSERT_EQ(c.leaf_height(ix, iy), c.leaf_terrain(ix, iy));
  // A column of water 1 m above cell (10, 10), then gone: the carpet falls as h0 - g t^2 / 2 (semi-implicit).
  const double datum = sph::terrain_datum(t);
  sph::ParticleBatch p;
  const float x = static_cast<float>(10.5 * c.cell_dx()), y = static_cast<float>(10.5 * c.cell_dy());
  const float ground = c.leaf_terrain(10, 10);
  p.push(x, y, static_cast<float>(ground + 1.0 - datum - 0.1));
  c.update(p, datum, 0.01);
  EXPECT_NEAR(c.leaf_height(10, 10), ground + 1.0, 1e-5);
  const double dt = 0.01;
  double fallen_t = -1;
  for (int k = 1; k <= 100; ++k) {
    c.update({}, datum, dt);
    const double expected = ground + 1.0 - 9.81 * dt * dt * k * (k + 1) / 2;  // v_k = g k dt, h -= v_k dt
    if (expected > ground) {
      EXPECT_NEAR(c.leaf_height(10, 10), expected, 1e-4) << "step " << k;
    }
    if (fallen_t < 0 && c.leaf_height(10, 10) == ground) fallen_t = k * dt;
  }
  EXPECT_NEAR(fallen_t, std::sqrt(2.0 / 9.81), 0.02) << "a free fall of 1 m takes 0.45 s";
  EXPECT_EQ(c.leaf_velocity(10, 10), 0.0f);
}

TEST(Carpet, IsFlatWithinHalfASpacingOnASettledLake) {
  const double s = 0.1;
  const terrain::Terrain t = shaped_terrain(10, 10, 0.2, [](double, double) { return 3.0; });
  auto solver = sph::make_cpu_solver(t, test_support::test_config(s, 0.4));
  solver->add_particles(test_support::fill_lattice(t, solver->datum(), s, 0.4, 0, 2, 0, 2));
  carpet::CpuCarpet c(t, {}, s);
  while (solver->time() < 1.0) {
    solver->step(std::min(solver->stable_dt(), 0.01));
    solver->scale_velocities(0.98f);
  }
  while (solver->time() < 1.5) {
    const double dt = std::min(solver->stable_dt(), 0.01);
    solver->step(dt);
    c.update(solver->read_particles().particles, solver->datum(), dt);
  }
  // Away from the walls (h = 2 s), where the wall treatment lowers the edge of the water.
  float lo = 1e9f, hi = -1e9f;
  for (const auto& w : c.wet_cells()) {
    const double x = (w.ix + 0.5) * c.cell_dx(), y = (w.iy + 0.5) * c.cell_dy();
    if (x < 2 * s || y < 2 * s || x > 2.0 - 2 * s || y > 2.0 - 2 * s) continue;
    lo = std::min(lo, w.height);
    hi = std::max(hi, w.height);
  }
  std::printf("carpet: settled lake surface %.3f..%.3f m (spread %.3f, s/2 = %.2f)\n", lo, hi, hi - lo, s / 2);
  EXPECT_EQ(c.wet_cells().size(), static_cast<std::size_t>(c.nx()) * c.ny());
  EXPECT_LT(hi - lo, s / 2);
}
