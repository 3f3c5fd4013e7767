// The fill-spill-merge reference against cases whose equilibrium is known exactly on the grid: one
// bowl (the level whose discrete volume is the water's), two bowls joined by a saddle (the first fills
// to the saddle and spills, the second takes the rest; with more water, one flat lake over both), and
// the water given equals the water held in every case. The bilinear-bed connectivity against the
// solver's own bed (physics::bed_height) and against a diagonal ditch whose answer is known.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "fill_spill.hpp"
#include "physics/sph_particle.hpp"

using namespace rainflood;

namespace {

/// The level L with sum over cells of max(0, L - z) * area = volume, among the cells `in` selects.
template <class In>
double level_holding(const core::Grid<float>& z, double volume, double area, In in) {
  double lo = -1e3, hi = 1e4;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    double v = 0;
    for (int y = 0; y < z.ny; ++y)
      for (int x = 0; x < z.nx; ++x)
        if (in(x, y)) v += std::max(0.0, mid - z.at(x, y)) * area;
    (v < volume ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// Bowl A (pit 2 m at x = 10) and the deeper bowl B (pit 0 m at x = 30), z = min of the two: a saddle
/// where they meet (near x = 19).
core::Grid<float> two_bowls(int nx, int ny) {
  core::Grid<float> z(nx, ny);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const double a = 0.05 * ((x - 10.0) * (x - 10.0) + (y - 10.0) * (y - 10.0)) + 2.0;
      const double b = 0.05 * ((x - 30.0) * (x - 30.0) + (y - 10.0) * (y - 10.0));
      z.at(x, y) = static_cast<float>(std::min(a, b));
    }
  return z;
}

/// The lowest level at which the 8-connected cells at or below it join (x0, y0) to (x1, y1).
double pass_level(const core::Grid<float>& z, int x0, int y0, int x1, int y1) {
  double lo = 0, hi = 100;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    std::vector<char> seen(z.size(), 0);
    std::vector<std::pair<int, int>> stack{{x0, y0}};
    seen[z.index(x0, y0)] = 1;
    bool joined = false;
    while (!stack.empty() && !joined) {
      const auto [x, y] = stack.back();
      stack.pop_back();
      joined = x == x1 && y == y1;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int u = x + dx, v = y + dy;
          if (u < 0 || v < 0 || u >= z.nx || v >= z.ny || seen[z.index(u, v)] || z.at(u, v) > mid) continue;
          seen[z.index(u, v)] = 1;
          stack.push_back({u, v});
        }
    }
    (joined ? hi : lo) = mid;
  }
  return hi;
}

}  // namespace

TEST(FillSpillMerge, OneBowlFillsToTheLevelHoldingItsWater) {
  core::Grid<float> z(41, 41);
  for (int y = 0; y < 41; ++y)
    for (int x = 0; x < 41; ++x) z.at(x, y) = static_cast<float>(0.01 * ((x - 20) * (x - 20) + (y - 20) * (y - 20)));
  const core::Grid<float> rain(41, 41, 0.05f);
  const double area = 4.0;
  const auto r = validation::fill_spill_merge(z, rain, area);
  const double volume = 0.05 * 41 * 41 * area;
  EXPECT_NEAR(r.held_m3, volume, 1e-6 * volume);
  EXPECT_EQ(r.lakes, 1);
  const double expected = level_holding(z, volume, area, [](int, int) { return true; });
  EXPECT_NEAR(r.depth.at(20, 20) + z.at(20, 20), expected, 1e-6);
  // Flat: every wet cell's surface at the same level.
  for (int y = 0; y < 41; ++y)
    for (int x = 0; x < 41; ++x)
      if (r.depth.at(x, y) > 0) {
        ASSERT_NEAR(r.depth.at(x, y) + z.at(x, y), expected, 1e-5);
      }
}

TEST(FillSpillMerge, ABowlFullToItsSaddleSpillsIntoTheNextAndMoreWaterMergesThem) {
  const int nx = 41, ny = 21;
  const double area = 1.0;
  const core::Grid<float> z = two_bowls(nx, ny);
  // The saddle on the grid, exactly: the pass level between the two pits.
  const double saddle = pass_level(z, 10, 10, 30, 10);
  auto in_a = [&](int x, int) { return x < 19; };
  auto in_b = [&](int x, int) { return x >= 19; };
  // A's side is x < 19 (there a < b). Rain on A only. A little: A holds it, B stays dry.
  core::Grid<float> rain(nx, ny, 0.0f);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < 19; ++x) rain.at(x, y) = 0.02f;
  auto r = validation::fill_spill_merge(z, rain, area);
  double given = 0.02 * 19 * ny * area;
  EXPECT_NEAR(r.held_m3, given, 1e-6 * given);
  EXPECT_NEAR(r.depth.at(10, 10) + z.at(10, 10), level_holding(z, given, area, in_a), 1e-5);
  EXPECT_EQ(r.depth.at(30, 10), 0.0f) << "B gets nothing while A is below its saddle";
  // A lot: A stands at the saddle, B holds the rest.
  for (auto& v : rain.data) {
    v = v > 0 ? 1.5f : 0.0f;
  }
  r = validation::fill_spill_merge(z, rain, area);
  given = 1.5 * 19 * ny * area;
  const double a_full = [&] {
    double v = 0;
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < 19; ++x) v += std::max(0.0, saddle - z.at(x, y)) * area;
    return v;
  }();
  ASSERT_LT(a_full, given) << "the case must spill";
  EXPECT_NEAR(r.held_m3, given, 1e-6 * given);
  EXPECT_NEAR(r.depth.at(10, 10) + z.at(10, 10), saddle, 1e-5) << "A full to its saddle";
  const double b_level = level_holding(z, given - a_full, area, in_b);
  ASSERT_LT(b_level, saddle) << "the case must not merge yet";
  EXPECT_NEAR(r.depth.at(30, 10) + z.at(30, 10), b_level, 1e-5);
  EXPECT_EQ(r.lakes, 2);
  // Very much, everywhere: one flat lake over both and the saddle.
  const core::Grid<float> flood(nx, ny, 3.0f);
  r = validation::fill_spill_merge(z, flood, area);
  given = 3.0 * nx * ny * area;
  EXPECT_NEAR(r.held_m3, given, 1e-6 * given);
  const double level = level_holding(z, given, area, [](int, int) { return true; });
  ASSERT_GT(level, saddle);
  EXPECT_NEAR(r.depth.at(10, 10) + z.at(10, 10), level, 1e-5);
  EXPECT_NEAR(r.depth.at(30, 10) + z.at(30, 10), level, 1e-5);
  EXPECT_EQ(r.lakes, 1);
}

namespace {

/// The lowest level at which the points of the solver's bed at or below it join the centre of cell a
/// to the centre of cell b: physics::bed_height over 2 x 2 cells of 1 m, a at (0, 0), b at (1, 1),
/// c at (1, 0), d at (0, 1), sampled on a lattice of `steps` intervals between the centres.
double bed_pass_level(float a, float b, float c, float d, int steps) {
  const float cells[4] = {a, c, d, b};  // row-major: (0,0) (1,0) / (0,1) (1,1)
  const std::uint8_t valid[4] = {1, 1, 1, 1};
  physics::BedView bed{cells, valid, nullptr, 2, 2, 1.0f, 1.0f};
  const int m = steps + 1;
  core::Grid<float> height(m, m);
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < m; ++i) {
      float gx = 0, gy = 0;
      height.at(i, j) =
          physics::bed_height(bed, 0.5f + static_cast<float>(i) / static_cast<float>(steps), 0.5f + static_cast<float>(j) / static_cast<float>(steps), gx, gy);
    }
  // pass_level counts the start as joined whatever its height; the way starts at a and ends at b.
  return std::max({pass_level(height, 0, 0, m - 1, m - 1), static_cast<double>(a), static_cast<double>(b)});
}

}  // namespace

TEST(FillSpillMerge, TheBilinearPassIsTheLowestWayOverTheSolversBed) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> height(0.0f, 4.0f);
  int saddles = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const float a = height(rng), b = height(rng), c = height(rng), d = height(rng);
    const double pass = validation::bilinear_diagonal_pass(a, b, c, d);
    saddles += pass > std::max(a, b) + 1e-6;
    // A lattice of 1/400 of a cell on a bed whose slope is at most 4 m per cell: within 1 cm.
    EXPECT_NEAR(pass, bed_pass_level(a, b, c, d, 400), 0.01) << a << " " << b << " " << c << " " << d;
  }
  EXPECT_GT(saddles, 5) << "the draw must include patches whose saddle holds the water";
  // The ditch of the next test: a = 1.0, b = 0.9 between banks of 3 m: the saddle at 1.976 m.
  EXPECT_NEAR(validation::bilinear_diagonal_pass(1.0, 0.9, 3.0, 3.0), 8.1 / 4.1, 1e-12);
}

TEST(FillSpillMerge, ADiagonalDitchDrainsInD8AndHoldsToItsSaddlesOnTheBilinearBed) {
  // Banks at 3 m; a ditch one cell wide falling 0.1 m a cell, on the diagonal and along a row.
  const double area = 4.0;
  const float floor_m[4] = {1.0f, 0.9f, 0.8f, 0.7f};
  for (const bool diagonal : {true, false}) {
    core::Grid<float> z(6, 6, 3.0f), water(6, 6, 0.0f);
    auto ditch = [&](int k) { return diagonal ? std::pair{1 + k, 1 + k} : std::pair{1 + k, 2}; };
    for (int k = 0; k < 4; ++k) {
      const auto [x, y] = ditch(k);
      z.at(x, y) = floor_m[k];
      water.at(x, y) = 0.2f;
    }
    // One lake in the ditch: 4 L - 3.4 = 0.8 (4 cells of 0.2 m over floors summing to 3.4 m).
    const double one_lake = 1.05;
    for (const auto connectivity : {validation::Connectivity::D8, validation::Connectivity::BilinearBed}) {
      const auto r = validation::fill_spill_merge(z, water, area, connectivity);
      const bool held_apart = diagonal && connectivity == validation::Connectivity::BilinearBed;
      SCOPED_TRACE(std::string(diagonal ? "diagonal" : "straight") + (held_apart ? ", bilinear" : ""));
      EXPECT_NEAR(r.held_m3, 0.8 * area, 1e-6);
      EXPECT_EQ(r.lakes, held_apart ? 4 : 1);
      for (int k = 0; k < 4; ++k) {
        const auto [x, y] = ditch(k);
        // Held apart, each cell keeps its own 0.2 m, below its saddles at about 1.97 m.
        EXPECT_NEAR(r.depth.at(x, y) + z.at(x, y), held_apart ? floor_m[k] + 0.2 : one_lake, 1e-5) << "ditch cell " << k;
      }
    }
  }
}

TEST(FillSpillMerge, ABasinsOverflowRunsOnToTheLakeItsSpillPointDrainsTo) {
  // 1 m of water on each of 9 cells of 1 m2 (x east, y south). Steepest descent gives the pits
  // (0,0), (2,0), (0,2) and (2,2) the water of 4, 2, 2 and 1 cells. (2,0) spills at 6.1 m through
  // (1,0) to (0,0), holding 1.6 m3 of its 2; (2,2) spills at 6.2 m through (1,2) to (0,2), holding
  // 0.7 m3 of its 1. (0,0) and (0,2), whose spill (6.0 m) is far above, take 4.4 and 2.3 m3.
  core::Grid<float> z(3, 3);
  const float rows[3][3] = {{0.0f, 6.1f, 4.5f}, {6.0f, 7.0f, 9.0f}, {0.1f, 6.2f, 5.5f}};
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 3; ++x) z.at(x, y) = rows[y][x];
  const core::Grid<float> water(3, 3, 1.0f);
  for (const auto connectivity : {validation::Connectivity::D8, validation::Connectivity::BilinearBed}) {
    const auto r = validation::fill_spill_merge(z, water, 1.0, connectivity);
    EXPECT_NEAR(r.held_m3, 9.0, 1e-5);
    EXPECT_NEAR(r.depth.at(0, 0), 4.4, 1e-5);
    EXPECT_NEAR(r.depth.at(0, 2), 2.3, 1e-5);
    EXPECT_NEAR(r.depth.at(2, 0) + z.at(2, 0), 6.1, 1e-5);
    EXPECT_NEAR(r.depth.at(2, 2) + z.at(2, 2), 6.2, 1e-5);
    EXPECT_EQ(r.lakes, 4);
  }
}

TEST(FillSpillMerge, OnRandomTerrainTheWaterIsKeptAndLevelOverEveryJoinItCovers) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> step(0, 9);
  std::uniform_real_distribution<float> depth(0.0f, 1.5f);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 3 + trial % 6;
    core::Grid<float> z(n, n);
    for (auto& v : z.data) v = static_cast<float>(step(rng)) + 0.01f * static_cast<float>(step(rng));
    const float given = depth(rng);
    const core::Grid<float> water(n, n, given);
    for (const auto connectivity : {validation::Connectivity::D8, validation::Connectivity::BilinearBed}) {
      const bool bed = connectivity == validation::Connectivity::BilinearBed;
      const auto r = validation::fill_spill_merge(z, water, 2.0, connectivity);
      ASSERT_NEAR(r.held_m3, static_cast<double>(given) * n * n * 2.0, 1e-4) << "trial " << trial << (bed ? " bilinear" : " D8");
      // Water standing above a join stands at one level on both sides of it.
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
          for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}, std::pair{1, 1}, std::pair{-1, 1}}) {
            const int u = x + dx, v = y + dy;
            if (u < 0 || v >= n || u >= n) continue;
            const double a = z.at(x, y), b = z.at(u, v);
            const double join = bed && dx != 0 && dy != 0 ? validation::bilinear_diagonal_pass(a, b, z.at(u, y), z.at(x, v)) : std::max(a, b);
            const double la = a + r.depth.at(x, y), lb = b + r.depth.at(u, v);
            if (std::max(la, lb) > join + 1e-4) {
              ASSERT_NEAR(la, lb, 1e-4) << "trial " << trial << (bed ? " bilinear" : " D8") << " at (" << x << "," << y << ")";
            }
          }
    }
  }
}

TEST(FillSpillMerge, WetAgreementCountsTheWetCellsAndLeavesNodataOut) {
  // Reference: wet, wet, dry, nodata; map: wet (0.1 m deeper), dry, wet, wet (ignored: nodata).
  core::Grid<float> reference(4, 1, 0.0f);
  reference.data = {0.5f, 0.2f, 0.0f, std::nanf("")};
  const std::vector<double> map = {0.6, std::nan(""), 0.3, 1.0};
  const auto g = validation::wet_agreement(map, reference, 0.05);
  EXPECT_EQ(g.hits, 1);
  EXPECT_EQ(g.misses, 1);
  EXPECT_EQ(g.false_alarms, 1);
  EXPECT_NEAR(g.csi, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(g.level_error_m, 0.1, 1e-6);
  // Two dry maps show no agreement: 0, not 1.
  const std::vector<double> dry(4, 0.0);
  core::Grid<float> dry_reference(4, 1, 0.0f);
  EXPECT_EQ(validation::wet_agreement(dry, dry_reference, 0.05).csi, 0.0);
  // The water spread evenly over the three cells that have an elevation, none on nodata.
  core::Grid<float> z(4, 1, 1.0f);
  z.data[2] = std::nanf("");
  const auto water = validation::spread_evenly(z, 6.0, 2.0);
  EXPECT_FLOAT_EQ(water.data[0], 1.0f);
  EXPECT_FLOAT_EQ(water.data[3], 1.0f);
  EXPECT_EQ(water.data[2], 0.0f);
}
