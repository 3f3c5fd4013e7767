// The fill-spill-merge reference against cases whose equilibrium is known exactly on the grid: one
// bowl (the level whose discrete volume is the water's), two bowls joined by a saddle (the first fills
// to the saddle and spills, the second takes the rest; with more water, one flat lake over both), and
// the water given equals the water held in every case.
#include <gtest/gtest.h>

#include <cmath>

#include "fill_spill.hpp"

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
