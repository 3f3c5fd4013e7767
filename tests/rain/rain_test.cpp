// Rain physics on both backends: volume conservation against I*A*t, uniformity of hits,
// the collision rule (step terrain, thin ridge), determinism.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>

#include "core/error.hpp"
#include "rain/rain_setup.hpp"
#include "rain/test_terrains.hpp"

using namespace rainflood;
using backends::Backend;
using test_support::flat_terrain;
using test_support::make_model;
using test_support::run_until;

namespace {

class RainBackend : public ::testing::TestWithParam<Backend> {};

std::string backend_label(const ::testing::TestParamInfo<Backend>& info) {
  return info.param == Backend::Cpu ? "cpu" : "cuda";
}

/// released = delivered + in flight + fallen outside, against the storm's own I*A*t.
void expect_volume_closes(rain::RainModel& model, double expected_m3) {
  const rain::RainTotals t = model.totals();
  ASSERT_GT(expected_m3, 0.0);
  EXPECT_NEAR(t.released_m3() / expected_m3, 1.0, 1e-6)
      << "delivered " << t.delivered_m3() << " in flight " << t.in_flight_m3() << " outside " << t.outside_m3();
  EXPECT_GT(t.delivered_m3(), 0.5 * expected_m3) << "most of the rain must have reached the ground";
}

}  // namespace

TEST_P(RainBackend, ConstantStormVolume) {
  const auto t = flat_terrain(40, 30, 2.0);
  rain::Storm storm;
  const double i_mm_h = 50.0;
  const double start = 5.0;
  const double end = 605.0;
  storm.uniform = rain::Hyetograph::constant(i_mm_h, start, end);
  std::string why;
  auto m = make_model(GetParam(), t, {}, {}, storm, why);
  if (!m) GTEST_SKIP() << why;
  run_until(*m, 400.0, 0.1);  // mid-storm: drops are in flight
  const double area = 40 * 2.0 * 30 * 2.0;
  expect_volume_closes(*m, i_mm_h / 3.6e6 * area * (400.0 - start));
  run_until(*m, 700.0, 0.1);
  expect_volume_closes(*m, i_mm_h / 3.6e6 * area * (end - start));
}

TEST_P(RainBackend, HyetographVolume) {
  const auto t = flat_terrain(30, 20, 3.0);
  rain::Storm storm;
  storm.uniform = rain::Hyetograph({{0, 0}, {200, 120}, {500, 20}, {800, 0}}, rain::Interpolation::Linear, "test");
  std::string why;
  auto m = make_model(GetParam(), t, {}, {}, storm, why);
  if (!m) GTEST_SKIP() << why;
  run_until(*m, 650.0, 0.2);
  // Trapezoids up to 650 s: 0..200 ramps to 120, 200..500 to 20, then 500..650 reaches 10 mm/h.
  const double depth_mm_s = 0.5 * 120 * 200 + 0.5 * (120 + 20) * 300 + 0.5 * (20 + 10) * 150;
  expect_volume_closes(*m, depth_mm_s / 3.6e6 * (90.0 * 60.0));
}

TEST_P(RainBackend, GriddedStormVolumeAndPattern) {
  const auto t = flat_terrain(40, 20, 2.0);
  rain::Storm storm;
  core::Grid<float> f1(40, 20, 0.0f);
  core::Grid<float> f2(40, 20, 0.0f);
  for (int iy = 0; iy < 20; ++iy)
    for (int ix = 0; ix < 40; ++ix) {
      f1.at(ix, iy) = static_cast<float>(rain::mm_per_h_to_m_per_s(ix < 20 ? 20.0 : 80.0));
      f2.at(ix, iy) = static_cast<float>(rain::mm_per_h_to_m_per_s(10.0 + ix));
    }
  storm.frames.push_back({0.0, 300.0, f1});
  storm.frames.push_back({300.0, 600.0, f2});
  double expected = 0;
  for (int ix = 0; ix < 40; ++ix)
    expected += 20 * 4.0 * (static_cast<double>(f1.at(ix, 0)) * 300.0 + static_cast<double>(f2.at(ix, 0)) * 300.0);
  std::string why;
  auto m = make_model(GetParam(), t, {}, {}, storm, why);
  if (!m) GTEST_SKIP() << why;
  run_until(*m, 300.0, 0.1);
  // After the first frame the east half has had four times the rain of the west half.
  const auto matrix = m->read_matrix();
  double west = 0;
  double east = 0;
  for (int iy = 0; iy < 20; ++iy)
    for (int ix = 2; ix < 38; ++ix) (ix < 20 ? west : east) += physics::to_m3(matrix.volume.at(ix, iy));
  EXPECT_NEAR(east / west, 4.0, 0.2);
  run_until(*m, 700.0, 0.1);
  expect_volume_closes(*m, expected);
}

TEST_P(RainBackend, HitsAreUniformOnAFlatPlane) {
  const auto t = flat_terrain(24, 24, 2.0);
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(20.0, 0.0, 1e6);
  rain::RainConfig c;
  c.site_spacing_m = 1.37;  // not aligned with the cells
  c.velocity_jitter_m_s = 1.0;
  c.birth_height_m = 5.0;
  c.birth_jitter_m = 3.0;
  std::string why;
  auto m = make_model(GetParam(), t, c, {}, storm, why);
  if (!m) GTEST_SKIP() << why;
  run_until(*m, 400.0, 0.05);
  const auto matrix = m->read_matrix();
  // Interior cells only: the outer ring loses drops that drift out and gains none from outside.
  std::vector<double> counts;
  for (int iy = 1; iy < 23; ++iy)
    for (int ix = 1; ix < 23; ++ix) counts.push_back(matrix.hits.at(ix, iy));
  double mean = 0;
  for (double v : counts) mean += v;
  mean /= static_cast<double>(counts.size());
  ASSERT_GT(mean, 100.0);
  double chi2 = 0;
  for (double v : counts) chi2 += (v - mean) * (v - mean) / mean;
  const double dof = static_cast<double>(counts.size()) - 1.0;
  // Wilson-Hilferty: the 0.999 quantile of chi-square(dof), z = 3.09.
  const double q999 = dof * std::pow(1.0 - 2.0 / (9.0 * dof) + 3.09 * std::sqrt(2.0 / (9.0 * dof)), 3.0);
  EXPECT_LT(chi2, q999) << "mean hits per cell " << mean << ", dof " << dof;
}

TEST_P(RainBackend, NoDropFliesBelowAStepTerrain) {
  auto t = flat_terrain(30, 6, 2.0, 0.0f);
  for (int iy = 0; iy < 6; ++iy)
    for (int ix = 15; ix < 30; ++ix) t.elevation.at(ix, iy) = 5.0f;
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(30.0, 0.0, 1e6);
  rain::RainConfig c;
  c.wind_east_m_s = 6.0;
  c.birth_height_m = 2.0;
  std::string why;
  auto m = make_model(GetParam(), t, c, {}, storm, why);
  if (!m) GTEST_SKIP() << why;
  std::int64_t checked = 0;
  for (int k = 0; k < 300; ++k) {
    m->step(0.05);
    const auto d = m->read_drops();
    for (std::size_t i = 0; i < d.x.size(); ++i) {
      const int ix = static_cast<int>(std::floor(d.x[i] / 2.0f));
      const int iy = static_cast<int>(std::floor(d.y[i] / 2.0f));
      if (ix < 0 || iy < 0 || ix >= 30 || iy >= 6) continue;
      ASSERT_GE(d.z[i], t.elevation.at(ix, iy)) << "drop " << i << " below the terrain at step " << k;
      ++checked;
    }
  }
  EXPECT_GT(checked, 10000);
  // Drops blown into the step's face hit the first high cell, so it collects more than its neighbours.
  const auto matrix = m->read_matrix();
  double face = 0;
  double beyond = 0;
  for (int iy = 0; iy < 6; ++iy) {
    face += matrix.hits.at(15, iy);
    beyond += matrix.hits.at(20, iy);
  }
  EXPECT_GT(face, 1.5 * beyond);
}

TEST_P(RainBackend, FastDropsCannotTunnelThroughAThinRidge) {
  auto t = flat_terrain(40, 4, 2.0, 0.0f);
  for (int iy = 0; iy < 4; ++iy) t.elevation.at(10, iy) = 40.0f;  // one cell wide, at x in [20, 22) m
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(30.0, 0.0, 1e6);
  rain::RainConfig c;
  c.wind_east_m_s = 30.0;           // 30 m (15 cells) per 1 s step
  c.terminal_velocity_m_s = 10.0;
  c.birth_height_m = 1.0;           // births at 41 m: below the crest by the time they reach it
  c.birth_jitter_m = 0.0;
  c.velocity_jitter_m_s = 0.0;
  rain::RainArea area;
  area.kind = rain::RainArea::Kind::Rectangle;
  area.x_min = 0.0;
  area.x_max = 6.0;
  area.y_min = 0.0;
  area.y_max = 8.0;
  std::string why;
  auto m = make_model(GetParam(), t, c, area, storm, why);
  if (!m) GTEST_SKIP() << why;
  for (int k = 0; k < 50; ++k) m->step(1.0);
  const auto matrix = m->read_matrix();
  std::uint64_t on_ridge = 0;
  std::uint64_t elsewhere = 0;
  for (int iy = 0; iy < 4; ++iy)
    for (int ix = 0; ix < 40; ++ix) (ix == 10 ? on_ridge : elsewhere) += matrix.hits.at(ix, iy);
  EXPECT_GT(on_ridge, 500u);
  EXPECT_EQ(elsewhere, 0u) << "a drop passed through the ridge";
  EXPECT_EQ(m->totals().outside, 0u);
}

TEST_P(RainBackend, DropsLeavingSidewaysAreBookedOutside) {
  const auto t = flat_terrain(10, 10, 2.0);
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(40.0, 0.0, 1e6);
  rain::RainConfig c;
  c.wind_east_m_s = 8.0;
  c.birth_height_m = 20.0;
  std::string why;
  auto m = make_model(GetParam(), t, c, {}, storm, why);
  if (!m) GTEST_SKIP() << why;
  run_until(*m, 120.0, 0.1);
  const auto totals = m->totals();
  EXPECT_GT(totals.outside_m3(), 0.1 * totals.released_m3()) << "an 8 m/s wind blows rain out of a 20 m domain";
  EXPECT_NEAR(totals.released_m3() / (40.0 / 3.6e6 * 400.0 * 120.0), 1.0, 1e-6);
}

TEST_P(RainBackend, DrainTakesWholeParticlesAndKeepsTheRemainder) {
  // Paper eq. 22 with K from the volumes: births = floor(volume / V) per cell, the rest stays.
  const auto t = flat_terrain(20, 20, 2.0);
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(200.0, 0.0, 300.0);
  std::string why;
  auto m = make_model(GetParam(), t, {}, {}, storm, why);
  if (!m) GTEST_SKIP() << why;
  run_until(*m, 120.0, 0.1);
  const rain::PrecipitationMatrix before = m->read_matrix();
  const rain::RainTotals totals_before = m->totals();
  const physics::VolumeCount v = 10000000000ull;  // 0.01 m^3 (cells hold about 0.027 m^3 by now)
  const core::Grid<std::uint32_t> births = m->drain_particles(v);
  const rain::PrecipitationMatrix after = m->read_matrix();
  std::uint64_t total_births = 0;
  for (std::size_t c = 0; c < births.size(); ++c) {
    ASSERT_EQ(births.data[c], before.volume.data[c] / v) << "cell " << c;
    ASSERT_EQ(after.volume.data[c], before.volume.data[c] % v) << "cell " << c;
    total_births += births.data[c];
  }
  EXPECT_GT(total_births, 0u);
  const rain::RainTotals totals_after = m->totals();
  EXPECT_TRUE(totals_after.delivered == totals_before.delivered) << "draining moves water, it does not add or lose it";
  EXPECT_TRUE(totals_after.drained == totals_before.drained + static_cast<physics::VolumeTotal>(total_births) * v);
}

TEST_P(RainBackend, SavedStateContinuesExactlyAsTheOriginal) {
  // Checkpoints: restoring a saved state and stepping on gives the same drops and matrix, to the bit.
  const auto t = flat_terrain(30, 20, 2.0);
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(80.0, 0.0, 600.0);
  std::string why;
  auto m = make_model(GetParam(), t, {}, {}, storm, why);
  if (!m) GTEST_SKIP() << why;
  run_until(*m, 30.0, 0.1);
  const rain::RainState saved = m->save_state();
  run_until(*m, 60.0, 0.1);
  const rain::PrecipitationMatrix first = m->read_matrix();
  const rain::DropSnapshot first_drops = m->read_drops();
  m->restore_state(saved);
  EXPECT_DOUBLE_EQ(m->time(), 30.0);
  run_until(*m, 60.0, 0.1);
  const rain::PrecipitationMatrix second = m->read_matrix();
  EXPECT_EQ(second.hits.data, first.hits.data);
  EXPECT_EQ(second.volume.data, first.volume.data);
  EXPECT_EQ(m->read_drops().z, first_drops.z);
  EXPECT_EQ(m->read_drops().carried, first_drops.carried);
}

TEST_P(RainBackend, TheSharesOfTheDropsStepExactlyTheWholeRunsDrops) {
  // Over MPI ranks each rank steps a share of the drops (issue 22): the shares together are the whole
  // run's drops to the bit, whatever their number, and their matrices and counters sum to its own.
  const auto t = flat_terrain(37, 23, 2.0);  // 851 drops: shares of unequal size
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(60.0, 0.0, 600.0);
  rain::RainConfig c;
  c.wind_east_m_s = 6.0;  // some drops leave the domain sideways
  c.birth_height_m = 15.0;
  std::string why;
  auto whole = make_model(GetParam(), t, c, {}, storm, why);
  if (!whole) GTEST_SKIP() << why;
  run_until(*whole, 90.0, 0.1);
  const rain::DropSnapshot w = whole->read_drops();
  const rain::PrecipitationMatrix wm = whole->read_matrix();
  const rain::RainTotals wt = whole->totals();
  const rain::RainSetup all = rain::make_rain_setup(t, c, {});
  for (int ranks : {2, 3}) {
    rain::DropSnapshot joined;
    core::Grid<physics::VolumeCount> volume(t.nx(), t.ny(), 0);
    core::Grid<std::uint32_t> hits(t.nx(), t.ny(), 0u);
    physics::VolumeTotal in_flight = 0, outside = 0;
    for (int r = 0; r < ranks; ++r) {
      const rain::RainSetup share = rain::share_of_drops(all, r, ranks);
      EXPECT_LE(std::abs(share.drop_count() - all.all_drops / ranks), 1) << "share " << r << " of " << ranks;
      EXPECT_EQ(share.rain_area_m2(), all.rain_area_m2()) << "the rain's area is the whole run's on every share";
      std::string chosen;
      auto m = backends::make_rain_model(GetParam(), share, storm, terrain::dry_surface(t), static_cast<float>(t.dx),
                                         static_cast<float>(t.dy), chosen);
      run_until(*m, 90.0, 0.1);
      const rain::DropSnapshot d = m->read_drops();
      joined.x.insert(joined.x.end(), d.x.begin(), d.x.end());
      joined.vy.insert(joined.vy.end(), d.vy.begin(), d.vy.end());
      joined.z.insert(joined.z.end(), d.z.begin(), d.z.end());
      joined.carried.insert(joined.carried.end(), d.carried.begin(), d.carried.end());
      const rain::PrecipitationMatrix pm = m->read_matrix();
      for (std::size_t k = 0; k < volume.size(); ++k) {
        volume.data[k] += pm.volume.data[k];
        hits.data[k] += pm.hits.data[k];
      }
      const rain::RainTotals mt = m->totals();
      in_flight += mt.in_flight;
      outside += mt.outside;
    }
    EXPECT_EQ(joined.x, w.x) << ranks << " shares";
    EXPECT_EQ(joined.vy, w.vy);
    EXPECT_EQ(joined.z, w.z);
    EXPECT_EQ(joined.carried, w.carried);
    EXPECT_EQ(volume.data, wm.volume.data) << "the shares' matrices sum to the whole run's";
    EXPECT_EQ(hits.data, wm.hits.data);
    EXPECT_TRUE(in_flight == wt.in_flight && outside == wt.outside);
    EXPECT_GT(wt.outside, 0u) << "the wind blew some drops out, so the outside counter is tested too";
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, RainBackend, ::testing::Values(Backend::Cpu, Backend::Cuda), backend_label);

TEST(RainDeterminism, SameSeedSameMatrixAnyThreadCount) {
  const auto t = flat_terrain(30, 30, 2.0);
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(60.0, 0.0, 1e6);
  rain::RainConfig c;
  c.seed = 42;
  c.velocity_jitter_m_s = 1.5;
  auto run = [&](int threads) {
    const int before = omp_get_max_threads();
    omp_set_num_threads(threads);
    std::string why;
    auto m = make_model(Backend::Cpu, t, c, {}, storm, why);
    run_until(*m, 120.0, 0.1);
    omp_set_num_threads(before);
    return m->read_matrix();
  };
  const auto a = run(2);
  const auto b = run(2);
  const auto one = run(1);
  EXPECT_EQ(a.hits.data, b.hits.data);
  EXPECT_EQ(a.volume.data, b.volume.data);
  EXPECT_EQ(a.hits.data, one.hits.data);
  EXPECT_EQ(a.volume.data, one.volume.data);
  c.seed = 43;
  const auto other = run(2);
  EXPECT_NE(a.hits.data, other.hits.data) << "another seed must give other drops";
}

TEST(RainSetup, RejectsBadValuesNamingTheKey) {
  const auto t = flat_terrain(4, 4, 1.0);
  rain::RainConfig c;
  c.drop_diameter_mm = -1;
  try {
    (void)rain::make_rain_setup(t, c, {});
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("rain.drop_diameter_mm = -1"), std::string::npos) << e.what();
  }
}

TEST(RainPhysics, TerminalVelocityOfAtlas1973) {
  EXPECT_NEAR(physics::terminal_velocity_atlas1973(2.0), 6.55, 0.01);
  EXPECT_NEAR(physics::terminal_velocity_atlas1973(5.0), 9.14, 0.01);
}
