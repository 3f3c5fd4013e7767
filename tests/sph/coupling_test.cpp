// The rain-to-SPH loop (pipeline/coupling.hpp): a closed bowl fed by rain settles at the level whose
// volume equals the rain's; inflow hydrographs and open boundaries keep the exact water balance;
// the SPH is sub-stepped or waits as its stable step demands.
#include <gtest/gtest.h>

#include <cmath>

#include "pipeline/coupling.hpp"
#include "rain/rain_model.hpp"
#include "sph_scenes.hpp"

using namespace rainflood;
using test_support::shaped_terrain;
using test_support::test_config;

namespace {

std::unique_ptr<rain::RainModel> cpu_rain(const terrain::Terrain& t, rain::Storm storm) {
  rain::RainConfig rc;
  rc.birth_height_m = 5.0;
  rc.birth_jitter_m = 2.0;
  return rain::make_cpu_rain_model(rain::make_rain_setup(t, rc, rain::RainArea{}), std::move(storm), terrain::dry_surface(t),
                                   static_cast<float>(t.dx), static_cast<float>(t.dy));
}

/// Water level [m] at which the bed (bilinear through the cell centres, sampled finely) holds `volume`.
double level_holding(const terrain::Terrain& t, double volume) {
  const core::Grid<float> bed = sph::bed_elevations(t, 0.0);
  const physics::BedView b{bed.data.data(), t.valid.data.data(), nullptr, bed.nx, bed.ny, static_cast<float>(t.dx),
                           static_cast<float>(t.dy)};
  const int n = 200;
  const double w = t.width() / n, hgt = t.height() / n;
  std::vector<double> z;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      float gx = 0, gy = 0;
      z.push_back(physics::bed_height(b, static_cast<float>((i + 0.5) * w), static_cast<float>((j + 0.5) * hgt), gx, gy));
    }
  double lo = 0, hi = 100;
  for (int it = 0; it < 80; ++it) {
    const double mid = 0.5 * (lo + hi);
    double v = 0;
    for (double zb : z) v += std::max(0.0, mid - zb) * w * hgt;
    (v < volume ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

TEST(Coupling, AClosedBowlFedByRainSettlesAtTheLevelHoldingTheRain) {
  const double s = 0.1;
  const double a = 0.2;  // z = a r^2 [m]
  const terrain::Terrain t = shaped_terrain(16, 16, 0.25, [&](double x, double y) {
    return 20.0 + a * ((x - 2) * (x - 2) + (y - 2) * (y - 2));
  });
  // 20 000 mm/h for 8 s over 16 m^2: 0.71 m^3, a lake about 0.3 m deep.
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(20000.0, 0.0, 8.0);
  sph::SphConfig cfg = test_config(s, 0.4);
  pipeline::Coupling run(t, cpu_rain(t, storm), sph::make_cpu_solver(t, cfg), sph::InflowSet{}, 7);
  int waited = 0;
  while (run.time() < 14.0 - 1e-9) {
    const auto step = run.step(run.rain()->max_step(0.02));
    waited += step.sph_substeps == 0 ? 1 : 0;
  }
  const pipeline::WaterBalance b = run.balance();
  ASSERT_TRUE(b.closes()) << b.error_m3();
  const double rain_m3 = physics::to_m3(b.rain_delivered);
  EXPECT_NEAR(rain_m3 + physics::to_m3(b.rain_in_flight) + physics::to_m3(b.rain_outside),
              16.0 * 20000.0 / 3.6e6 * 8.0, 1e-6 * rain_m3);
  EXPECT_EQ(b.outflow, 0u) << "closed walls";
  // The level holding the water now in particles (the rest is still in the matrix: < 1 particle per cell).
  const double held = physics::to_m3(b.held);
  const double expected = level_holding(t, held);  // absolute, like the bed
  // The mean water top over the columns at least 2 s deep.
  const auto snap = run.sph().read_particles();
  const double datum = run.sph().datum();
  int cols = 0;
  const auto tops = test_support::column_tops(snap, s, 0.25, 4.0, 4.0, cols);
  double sum = 0;
  int count = 0;
  for (int cy = 0; cy < cols; ++cy)
    for (int cx = 0; cx < cols; ++cx) {
      const double top = tops[static_cast<std::size_t>(cy * cols + cx)] + datum;
      if (top - t.elevation.at(cx, cy) < 2 * s) continue;
      sum += top;
      ++count;
    }
  ASSERT_GT(count, 4);
  const double level = sum / count;
  std::printf("bowl: rain %.4f m^3, held %.4f m^3 in %lld particles; level %.3f m, expected %.3f m (s = %.2f); "
              "SPH waited on %d rain steps\n",
              rain_m3, held, static_cast<long long>(run.sph().particle_count()), level, expected, s, waited);
  EXPECT_NEAR(level, expected, s);
}

TEST(Coupling, InflowAndOpenEdgesKeepTheExactBalance) {
  // A plane sloping east to an open edge; a point source (step hydrograph) and a line source (linear)
  // upstream. Every step the balance is checked exactly by Coupling::step itself.
  const terrain::Terrain t = shaped_terrain(24, 8, 0.25, [](double x, double) { return 5.0 - 0.2 * x; });
  sph::SphConfig cfg = test_config(0.1, 0.2);
  cfg.edges_open = true;
  cfg.manning_n = 0.03;
  std::vector<sph::InflowSource> sources;
  sources.push_back({"culvert", 0.5, 1.0, 0.5, 1.0,
                     sph::Hydrograph({{0.0, 0.02}, {3.0, 0.0}}, rain::Interpolation::Step, "culvert")});
  sources.push_back({"ditch", 0.5, 0.2, 0.5, 1.8,
                     sph::Hydrograph({{0.0, 0.0}, {1.0, 0.03}, {2.0, 0.0}}, rain::Interpolation::Linear, "ditch")});
  auto solver = sph::make_cpu_solver(t, cfg);
  const auto volume = solver->run().particle_volume;
  pipeline::Coupling run(t, nullptr, std::move(solver), sph::InflowSet(std::move(sources), volume), 3);
  while (run.time() < 8.0 - 1e-9) (void)run.step(0.02);
  const pipeline::WaterBalance b = run.balance();
  EXPECT_TRUE(b.closes());
  // Delivered exactly as the hydrographs integrate: 0.06 + 0.03 m^3, in counts.
  EXPECT_EQ(b.inflow_delivered, static_cast<physics::VolumeTotal>(std::llround(0.06 / 1e-12)) +
                                    static_cast<physics::VolumeTotal>(std::llround(0.03 / 1e-12)));
  EXPECT_GT(b.outflow, 0u) << "water must leave through the open east edge";
  std::printf("inflow: delivered %.4f m^3, held %.4f, outflow %.4f, remainder %.6f m^3\n",
              physics::to_m3(b.inflow_delivered), physics::to_m3(b.held), physics::to_m3(b.outflow),
              physics::to_m3(b.inflow_remainder));
}

TEST(Coupling, StrongInflowBirthsLandInTheWaterInsteadOfStacking) {
  // A point source giving its cell a particle every step. Births used to start above the highest
  // particle of the whole DEM cell, the birth of the step before, still falling: the stack climbed by
  // about s every step (2026-12-14: 54 m/s falls in the MacDonald channel). Now each birth takes the
  // next slot of the source's lattice and starts on the water within that slot.
  const terrain::Terrain t = shaped_terrain(3, 3, 1.0, [](double, double) { return 2.0; });
  const double s = 0.1;
  sph::SphConfig cfg = test_config(s, 0.1);
  cfg.expected_speed_m_s = 1.0;
  std::vector<sph::InflowSource> sources;
  sources.push_back({"culvert", 1.5, 1.5, 1.5, 1.5, sph::Hydrograph({{0.0, 0.05}, {4.0, 0.0}}, rain::Interpolation::Step, "culvert")});
  auto solver = sph::make_cpu_solver(t, cfg);
  const auto volume = solver->run().particle_volume;
  pipeline::Coupling run(t, nullptr, std::move(solver), sph::InflowSet(std::move(sources), volume), 5);
  float highest = 0, fastest = 0;
  while (run.time() < 4.0 - 1e-9) {
    (void)run.step(0.02);  // 0.05 m^3/s = 50 particles/s: one per step
    for (std::size_t i = 0; i < run.particles().size(); ++i) {
      const auto& p = run.particles();
      highest = std::max(highest, p.z[i]);
      fastest = std::max(fastest, std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]));
    }
  }
  const pipeline::WaterBalance b = run.balance();
  EXPECT_TRUE(b.closes());
  EXPECT_EQ(run.sph().particle_count(), 200);
  // 0.2 m^3 over 9 m^2 is 2.2 cm of water: nothing should start or fly more than a few s above it.
  std::printf("strong inflow: highest particle %.3f m above the bed, fastest %.2f m/s\n", highest, fastest);
  EXPECT_LT(highest, 5 * s);
  EXPECT_LT(fastest, std::sqrt(2 * 9.81 * 5 * s));
}

TEST(Coupling, SphIsSubSteppedOrWaitsAsItsStableStepDemands) {
  const terrain::Terrain t = shaped_terrain(8, 8, 0.5, [](double, double) { return 1.0; });
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(100.0, 0.0, 10.0);
  // Coarse particles on a shallow sheet: a stable step far longer than 1 ms rain steps -> it waits.
  {
    sph::SphConfig cfg = test_config(0.5, 0.01);
    cfg.expected_speed_m_s = 0.1;
    pipeline::Coupling run(t, cpu_rain(t, storm), sph::make_cpu_solver(t, cfg), sph::InflowSet{}, 1);
    int waits = 0, steps = 0;
    for (int k = 0; k < 100; ++k) {
      const auto r = run.step(0.001);
      waits += r.sph_substeps == 0;
      steps += r.sph_substeps;
    }
    EXPECT_GT(waits, 50);
    EXPECT_GT(steps, 0);
    EXPECT_NEAR(run.sph().time(), run.time(), run.sph().stable_dt());
  }
  // Fine particles, deep water expected: a stable step far below a 0.1 s rain step -> sub-steps.
  {
    pipeline::Coupling run(t, cpu_rain(t, storm), sph::make_cpu_solver(t, test_config(0.05, 2.0)), sph::InflowSet{}, 1);
    const auto r = run.step(0.1);
    EXPECT_GT(r.sph_substeps, 10);
    EXPECT_NEAR(r.sph_dt * r.sph_substeps, 0.1, 1e-12);
    EXPECT_DOUBLE_EQ(run.sph().time(), run.time());
  }
}
