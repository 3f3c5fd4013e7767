#include <gtest/gtest.h>

#include "terrain/run_memory.hpp"
#include "terrain/sample_dems.hpp"
#include "terrain/terrain.hpp"

using namespace rainflood;

TEST(Terrain, StatsSkipNodata) {
  terrain::Terrain t;
  t.elevation = core::Grid<float>(3, 1, 0.0f);
  t.valid = core::Grid<std::uint8_t>(3, 1, 1);
  t.elevation.data = {5.0f, -1000.0f, 7.0f};
  t.valid.data = {1, 0, 1};
  const auto s = terrain::compute_stats(t);
  EXPECT_EQ(s.valid_cells, 2);
  EXPECT_EQ(s.nodata_cells, 1);
  EXPECT_DOUBLE_EQ(s.min_elevation, 5.0);
  EXPECT_DOUBLE_EQ(s.max_elevation, 7.0);
}

TEST(RunMemory, ScalesWithAreaAndSpacing) {
  const auto a = terrain::estimate_run_memory(100, 100, 1.0, 1.0);
  const auto b = terrain::estimate_run_memory(200, 200, 1.0, 1.0);
  EXPECT_DOUBLE_EQ(a.particle_spacing_m, 0.5);
  EXPECT_EQ(a.particles, 8000);  // 1e4 m2 * 0.1 m / 0.125 m3
  EXPECT_NEAR(b.bytes / a.bytes, 4.0, 1e-9);
}

TEST(RunMemory, DefaultSpacingCoarsensToFitTheBudget) {
  // 2000 x 2000 cells of 1 m: at s = 0.5 m the particles need 3.2e6 x 104 B = 0.33 GB of the total.
  const auto full = terrain::estimate_run_memory(2000, 2000, 1.0, 1.0);
  EXPECT_DOUBLE_EQ(terrain::particle_spacing_within_budget(2000, 2000, 1.0, 1.0, 2.0 * full.bytes), 0.5);
  const double budget = full.bytes - 0.15e9;  // room for half of those particles
  const double s = terrain::particle_spacing_within_budget(2000, 2000, 1.0, 1.0, budget);
  EXPECT_GT(s, 0.5);
  EXPECT_LE(terrain::estimate_run_memory(2000, 2000, 1.0, 1.0, {}, s).bytes, budget);
  EXPECT_GT(terrain::estimate_run_memory(2000, 2000, 1.0, 1.0, {}, s / 1.1).bytes, budget) << "the coarsest needed, no more";
}

TEST(SampleDems, HaveClosedDepressions) {
  // A closed depression: a cell lower than every cell on a ring around it.
  for (const auto& s : terrain::make_sample_dems()) {
    const auto& z = s.terrain.elevation;
    int pits = 0;
    for (int iy = 1; iy + 1 < z.ny; ++iy)
      for (int ix = 1; ix + 1 < z.nx; ++ix) {
        bool lowest = true;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            if ((dx || dy) && z.at(ix + dx, iy + dy) <= z.at(ix, iy)) lowest = false;
        pits += lowest;
      }
    EXPECT_GE(pits, 2) << s.file_name;
    EXPECT_GT(s.epsg, 32600) << "a UTM zone";
  }
}
