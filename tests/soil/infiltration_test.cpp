// Infiltration (src/soil/): Green-Ampt's implicit equation solved to round-off; Green-Ampt under constant
// rain on a flat closed plot against the analytic ponding time and cumulative infiltration (shallow
// engine); a constant loss on a flat closed plot, held = rain - loss to the count, the loss against its
// closed form, on both engines; the soil's state through a checkpoint; the land-cover table's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "core/error.hpp"
#include "pipeline/flow_engine.hpp"
#include "rain/rain_model.hpp"
#include "shallow/shallow_scenes.hpp"
#include "soil/soil.hpp"
#include "sph/sph_scenes.hpp"

using namespace rainflood;
using test_support::shaped_terrain;

namespace {

constexpr double k_mm_h = 1e-3 / 3600.0;  // [m/s]

/// Straight down from a site in every cell, no jitter sideways: every cell of a flat plot gets the same rain.
std::unique_ptr<rain::RainModel> plot_rain(const terrain::Terrain& t, double mm_h, double hours) {
  rain::RainConfig rc;
  rc.birth_height_m = 5.0;
  rc.birth_jitter_m = 2.0;
  rc.velocity_jitter_m_s = 0.0;
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(mm_h, 0.0, hours * 3600.0);
  return rain::make_cpu_rain_model(rain::make_rain_setup(t, rc, rain::RainArea{}), std::move(storm), terrain::dry_surface(t),
                                   static_cast<float>(t.dx), static_cast<float>(t.dy));
}

soil::Soil uniform_soil(const terrain::Terrain& t, const scenario::Scenario& sc) {
  return soil::Soil(soil::uniform_parameters(soil::settings_of(sc), t.nx(), t.ny()), t.valid, t.dx * t.dy);
}

std::unique_ptr<pipeline::FlowEngine> shallow_engine(const terrain::Terrain& t, double mm_h, double hours) {
  shallow::ShallowConfig c = test_support::closed_config();
  c.manning_n = 0.03;
  return pipeline::make_shallow_engine(t, plot_rain(t, mm_h, hours), shallow::make_cpu_solver(t, c), {});
}

/// Green-Ampt's ponded curve from (t0, F0): the t at which it reaches F [s].
double green_ampt_time(double F, double F0, double t0, double ks, double P) {
  return t0 + (F - F0 - P * std::log((F + P) / (F0 + P))) / ks;
}

}  // namespace

TEST(GreenAmpt, TheImplicitEquationIsSolvedToRoundOff) {
  const double ks = 10 * k_mm_h, P = 0.11 * 0.3;
  for (double F : {0.0, 1e-5, 0.004, 0.05, 0.8})
    for (double dt : {1e-3, 0.1, 1.0, 60.0, 3600.0, 86400.0}) {
      const double F2 = soil::green_ampt_after(F, ks, P, dt);
      ASSERT_GE(F2, F);
      const double residual = F2 - F - P * std::log((F2 + P) / (F + P)) - ks * dt;
      EXPECT_NEAR(residual, 0.0, 1e-12 + 1e-9 * (F2 - F)) << "F = " << F << " m, dt = " << dt << " s";
    }
  // A short step from F > 0 infiltrates at the Green-Ampt rate f = Ks (1 + P / F).
  const double F = 0.01, dt = 0.01;
  EXPECT_NEAR((soil::green_ampt_after(F, ks, P, dt) - F) / dt, ks * (1 + P / F), 1e-5 * ks * (1 + P / F));
  // Without suction the soil takes Ks dt; without conductivity nothing.
  EXPECT_DOUBLE_EQ(soil::green_ampt_after(0.02, ks, 0.0, 100.0), 0.02 + ks * 100.0);
  EXPECT_DOUBLE_EQ(soil::green_ampt_after(0.02, 0.0, P, 100.0), 0.02);
}

TEST(GreenAmpt, PondingTimeAndCumulativeInfiltrationUnderConstantRainOnAFlatClosedPlot) {
  // 50 mm/h on a loam (Ks 10 mm/h, psi 110 mm, dtheta 0.3): t_p = Ks P / (i (i - Ks)) = 594 s, then
  // the ponded curve from F_p = i t_p. The shallow engine, 10 x 10 cells of 1 m, closed, 1 h.
  const terrain::Terrain t = shaped_terrain(10, 10, 1.0, [](double, double) { return 10.0; });
  scenario::Scenario sc;
  sc.infiltration_model = "green_ampt";
  sc.ks_mm_h = 10;
  sc.psi_mm = 110;
  sc.dtheta = 0.3;
  const double i = 50 * k_mm_h, ks = 10 * k_mm_h, P = 0.110 * 0.3, area = 100.0;
  const double t_p = ks * P / (i * (i - ks)), F_p = i * t_p;
  auto engine = shallow_engine(t, 50.0, 1.0);
  engine->set_soil(uniform_soil(t, sc));
  // The drops bring a cell's rain in bursts (one every second or so), so a catch-up can leave a few
  // microns standing before the soil is ponded; ponding is timed by the standing water passing
  // 0.2 mm, which the analytic curves reach at t_s: i (t_s - t_p) - (F(t_s) - F_p) = 0.2 mm.
  const double standing_mark = 2e-4;
  double lo = t_p, hi = 3600.0;
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    const double standing = i * (mid - t_p) - (soil::green_ampt_after(F_p, ks, P, mid - t_p) - F_p);
    (standing < standing_mark ? lo : hi) = mid;
  }
  const double t_s = lo;
  double standing_at = -1, before_ponding_most = 0;
  std::vector<std::pair<double, double>> F_at;  // (t, mean F [m]) at catch-ups
  while (engine->time() < 3600.0 - 1e-9) {
    const pipeline::CoupledStep step = engine->step(engine->rain().max_step(1.0));
    if (step.sph_substeps == 0) continue;
    const pipeline::WaterBalance b = engine->balance();
    ASSERT_TRUE(b.closes()) << b.error_m3();
    // Right after a catch-up the soil has had the water: what is left stands on the plot.
    const double standing = physics::to_m3(b.held + b.matrix_remainder) / area;
    if (engine->time() < 0.9 * t_p) before_ponding_most = std::max(before_ponding_most, standing);
    if (standing_at < 0 && standing > standing_mark) standing_at = engine->time();
    F_at.emplace_back(engine->time(), physics::to_m3(b.infiltrated) / area);
  }
  std::printf("green-ampt: 0.2 mm standing at %.1f s (analytic %.1f s, ponding at t_p = %.1f s); at most %.2g mm standing before 0.9 t_p\n",
              standing_at, t_s, t_p, 1e3 * before_ponding_most);
  EXPECT_NEAR(standing_at, t_s, 0.01 * t_p);
  EXPECT_LT(before_ponding_most, 0.02 * standing_mark) << "before ponding the soil takes all the rain";
  // Before ponding every drop enters the soil: F = i t.
  for (const auto& [tk, F] : F_at)
    if (tk < 0.9 * t_p && tk > 60) {
      EXPECT_NEAR(F, i * tk, 0.01 * i * tk) << "t = " << tk << " s";
    }
  // The analytic F(t) after ponding, from the implicit equation, within 1 % at 20, 30, 45 and 60 min.
  for (double when : {1200.0, 1800.0, 2700.0, 3599.0}) {
    std::size_t k = 0;
    while (k + 1 < F_at.size() && F_at[k].first < when) ++k;
    const double tk = F_at[k].first, F = F_at[k].second;
    const double F_exact = soil::green_ampt_after(F_p, ks, P, tk - t_p);
    std::printf("green-ampt: t = %.0f s: F = %.3f mm (analytic %.3f mm; implicit-equation time of that F %.1f s)\n", tk, 1e3 * F,
                1e3 * F_exact, green_ampt_time(F, F_p, t_p, ks, P));
    EXPECT_NEAR(F, F_exact, 0.01 * F_exact) << "t = " << tk << " s";
  }
  // The soil took its share only: the rest stands on the plot, and no cell took more than the curve allows.
  const core::Grid<float> infiltrated = engine->infiltration_on_dem();
  const double F_end = soil::green_ampt_after(F_p, ks, P, engine->time() - t_p);
  for (float f : infiltrated.data) EXPECT_LE(f, F_end * 1.01);
}

class ConstantLoss : public ::testing::TestWithParam<std::string> {};

TEST_P(ConstantLoss, AFlatClosedPlotHoldsTheRainLessTheLossToTheCount) {
  // 360 mm/h for 2 min on a flat closed plot of 8 x 8 cells of 0.5 m, an initial loss of 4 mm and then
  // 72 mm/h. As in HEC-HMS's initial and constant loss, the soil takes all the rain until it has taken
  // Ia (at Ia / i = 40 s), then the rate, which the rain outruns: F(T) = Ia + fc (T - Ia / i).
  const bool sph3d = GetParam() == "sph3d";
  const terrain::Terrain t = shaped_terrain(8, 8, 0.5, [](double, double) { return 5.0; });
  scenario::Scenario sc;
  sc.infiltration_model = "constant";
  sc.initial_loss_mm = 4;
  sc.loss_rate_mm_h = 72;
  const double T = 120.0, area = 16.0;
  std::unique_ptr<pipeline::FlowEngine> engine;
  std::unique_ptr<pipeline::Coupling> coupling;
  if (sph3d) {
    // Particles of 0.1 m (4 mm over a cell): the soil takes the rain waiting in the matrix first.
    sph::SphConfig cfg = test_support::test_config(0.1, 0.05);
    cfg.edges_open = false;
    coupling = std::make_unique<pipeline::Coupling>(t, plot_rain(t, 360.0, T / 3600.0), sph::make_cpu_solver(t, cfg),
                                                    sph::InflowSet{}, 3);
    coupling->set_soil(uniform_soil(t, sc));
  } else {
    engine = shallow_engine(t, 360.0, T / 3600.0);
    engine->set_soil(uniform_soil(t, sc));
  }
  auto time = [&]() { return sph3d ? coupling->time() : engine->time(); };
  while (time() < T - 1e-9) {
    if (sph3d) (void)coupling->step(coupling->rain()->max_step(0.05));
    else (void)engine->step(engine->rain().max_step(0.5));
  }
  const pipeline::WaterBalance b = sph3d ? coupling->balance() : engine->balance();
  ASSERT_TRUE(b.closes()) << b.error_m3();
  EXPECT_EQ(b.outflow, 0u);
  EXPECT_GT(b.held, 0u) << "water stands on the plot";
  // held + waiting = rain - loss, to the count (the drops in flight are not yet rain in).
  EXPECT_EQ(b.held + b.matrix_remainder, b.rain_delivered - b.infiltrated);
  const double loss = physics::to_m3(b.infiltrated), expected = area * (0.004 + 72 * k_mm_h * (T - 0.004 / (360 * k_mm_h)));
  std::printf("%s: loss %.6f m3, (Ia + fc T) over the plot %.6f m3, rain in %.6f m3, held %.6f m3\n", GetParam().c_str(), loss, expected,
              physics::to_m3(b.rain_delivered), physics::to_m3(b.held));
  // The last catch-up may be up to a step short of T.
  EXPECT_LE(loss, expected * (1 + 1e-9));
  EXPECT_GE(loss, expected * (1 - 5e-3));
}

INSTANTIATE_TEST_SUITE_P(Engines, ConstantLoss, ::testing::Values("shallow", "sph3d"));

TEST(SoilState, SavedAndRestoredContinuesBitForBit) {
  // The shallow engine with Green-Ampt: 10 min, saved at 5 min into a second engine, both on to 10 min.
  const terrain::Terrain t = shaped_terrain(12, 6, 1.0, [](double x, double) { return 0.02 * (12 - x); });
  scenario::Scenario sc;
  sc.infiltration_model = "green_ampt";
  sc.ks_mm_h = 20;
  auto a = shallow_engine(t, 80.0, 0.2);
  a->set_soil(uniform_soil(t, sc));
  while (a->time() < 300.0 - 1e-9) (void)a->step(a->rain().max_step(1.0));
  const pipeline::EngineState saved = a->save_state();
  ASSERT_EQ(saved.soil.infiltrated.size(), 72u);
  auto b = shallow_engine(t, 80.0, 0.2);
  b->set_soil(uniform_soil(t, sc));
  b->restore_state(saved);
  while (a->time() < 600.0 - 1e-9) (void)a->step(a->rain().max_step(1.0));
  while (b->time() < 600.0 - 1e-9) (void)b->step(b->rain().max_step(1.0));
  EXPECT_EQ(a->save_state().soil.infiltrated, b->save_state().soil.infiltrated);
  EXPECT_EQ(a->balance().infiltrated, b->balance().infiltrated);
  EXPECT_EQ(a->balance().held, b->balance().held);
  EXPECT_EQ(a->depth_on_dem().data, b->depth_on_dem().data);
  EXPECT_GT(physics::to_m3(a->balance().infiltrated), 0.0);
  // A state of another grid is refused with a one-line error.
  soil::Soil other = uniform_soil(shaped_terrain(3, 3, 1.0, [](double, double) { return 0.0; }), sc);
  EXPECT_THROW(other.restore_state(saved.soil), ConfigError);
}

TEST(LandCoverTable, ReadsClassesAndNamesWhatIsWrong) {
  const auto dir = std::filesystem::temp_directory_path() / ("rainflood_landcover_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const auto good = write("good.csv", "# soils\nclass,ks_mm_h,psi_mm,dtheta\n1, 10, 110, 0.3\n2,0.5,250,0.1\r\n");
  const soil::LandCoverTable t = soil::read_land_cover_table(good, "infiltration.landcover_table");
  ASSERT_EQ(t.classes.size(), 2u);
  EXPECT_DOUBLE_EQ(t.value(2, "psi_mm", good), 250.0);
  EXPECT_DOUBLE_EQ(t.value(1, "dtheta", good), 0.3);
  auto message = [&](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { (void)t.value(7, "ks_mm_h", good); }).find("no row for class 7"), std::string::npos);
  EXPECT_NE(message([&] { (void)t.value(1, "rate_mm_h", good); }).find("no column 'rate_mm_h'"), std::string::npos);
  const auto negative = write("negative.csv", "class,rate_mm_h\n3,-2\n");
  EXPECT_NE(message([&] { soil::read_land_cover_table(negative, "k"); }).find("class 3 rate_mm_h = -2; expected a finite value >= 0"),
            std::string::npos);
  const auto short_row = write("short.csv", "class,ks_mm_h,psi_mm\n3,2\n");
  EXPECT_NE(message([&] { soil::read_land_cover_table(short_row, "k"); }).find("2 fields; expected 3"), std::string::npos);
  const auto twice = write("twice.csv", "class,ks_mm_h\n3,2\n3,4\n");
  EXPECT_NE(message([&] { soil::read_land_cover_table(twice, "k"); }).find("class 3 appears twice"), std::string::npos);
  const auto header = write("header.csv", "code,ks_mm_h\n3,2\n");
  EXPECT_NE(message([&] { soil::read_land_cover_table(header, "k"); }).find("expected a header 'class,"), std::string::npos);
  std::filesystem::remove_all(dir);
}
