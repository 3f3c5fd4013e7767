// CPU and CUDA give the same precipitation matrix for the same seed: exactly. Both run the same
// per-drop code (physics/rain_drop.hpp) in IEEE float with no FMA contraction, random numbers come
// from integer Philox, and the matrix sums integer volume counts, so no tolerance is needed.
#include <gtest/gtest.h>

#include "rain/test_terrains.hpp"

using namespace rainflood;
using backends::Backend;

TEST(RainParity, CpuAndCudaMatricesAreIdentical) {
  auto t = test_support::flat_terrain(64, 48, 2.0, 10.0f);
  for (int iy = 0; iy < 48; ++iy)
    for (int ix = 0; ix < 64; ++ix)
      t.elevation.at(ix, iy) = static_cast<float>(10.0 + 3.0 * std::sin(0.2 * ix) * std::cos(0.15 * iy) + 0.05 * ix);
  t.valid.at(5, 5) = 0;  // a nodata cell: drops reaching it leave the domain
  rain::Storm storm;
  storm.uniform = rain::Hyetograph({{0, 10}, {120, 80}, {240, 5}}, rain::Interpolation::Linear, "parity");
  rain::RainConfig c;
  c.seed = 2026;
  c.wind_east_m_s = 2.5;
  c.wind_north_m_s = -1.0;
  c.velocity_jitter_m_s = 1.0;
  c.site_spacing_m = 1.3;
  std::string why;
  auto gpu = test_support::make_model(Backend::Cuda, t, c, {}, storm, why);
  if (!gpu) GTEST_SKIP() << why;
  auto cpu = test_support::make_model(Backend::Cpu, t, c, {}, storm, why);
  test_support::run_until(*cpu, 200.0, 0.05);
  test_support::run_until(*gpu, 200.0, 0.05);
  const auto a = cpu->read_matrix();
  const auto b = gpu->read_matrix();
  EXPECT_EQ(a.hits.data, b.hits.data);
  EXPECT_EQ(a.volume.data, b.volume.data);
  const auto da = cpu->read_drops();
  const auto db = gpu->read_drops();
  EXPECT_EQ(da.x, db.x);
  EXPECT_EQ(da.z, db.z);
  EXPECT_EQ(da.carried, db.carried);
  const auto ta = cpu->totals();
  const auto tb = gpu->totals();
  EXPECT_TRUE(ta.outside == tb.outside && ta.in_flight == tb.in_flight && ta.delivered == tb.delivered);
  EXPECT_GT(ta.hits, 100000u);
}
