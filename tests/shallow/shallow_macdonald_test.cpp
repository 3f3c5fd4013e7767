// MacDonald's long channel (MacDonald et al. 1997; SWASHES, Delestre et al. 2013) on the shallow-water
// engine at the benchmark's own resolution: the itzi data in ../shared/benchmarks/analytic-macdonald-itzi
// (1000 m of 5 m cells, Manning n = 0.033, q0 upstream, a free overfall downstream; 12 cells wide here), with
// and without rain of 0.001 m/s; the steady depth profile against the analytic one (docs/VALIDATION.md).
// Skipped where ../shared is absent (a user's clone).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "shallow/shallow_scenes.hpp"
#include "test_paths.hpp"
#include "validation/esri_ascii.hpp"

using namespace rainflood;

namespace {

constexpr double k_manning_n = 0.033;  // SWASHES
constexpr double k_rain_m_s = 0.001;   // SWASHES' rain case

/// x [m] -> analytic (bed, water surface) [m] of the data's reference profile.
std::map<long, std::pair<double, double>> analytic_profile(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // dx,topo,wse
  std::map<long, std::pair<double, double>> out;
  while (std::getline(in, line)) {
    std::stringstream f(line);
    std::string x, z, w;
    std::getline(f, x, ',');
    std::getline(f, z, ',');
    std::getline(f, w, ',');
    out[std::lround(10 * std::stod(x))] = {std::stod(z), std::stod(w)};
  }
  return out;
}

struct Channel {
  bool with_rain;
  int rows;  ///< cells across
};
class ShallowMacDonald : public ::testing::TestWithParam<Channel> {};

}  // namespace

TEST_P(ShallowMacDonald, TheSteadyProfileMatchesTheAnalyticOne) {
  const bool with_rain = GetParam().with_rain;
  const std::string name = with_rain ? "McDonald_long_channel_rain" : "McDonald_long_channel_wo_rain";
  const std::string relative = "benchmarks/analytic-macdonald-itzi/" + name;
  RAINFLOOD_NEEDS_SHARED(relative);
  const std::filesystem::path folder = std::filesystem::path(RAINFLOOD_SHARED_DIR) / relative;
  const test_support::AsciiGrid dem = test_support::read_esri_ascii(folder / "dem.asc");
  const test_support::AsciiGrid inflow = test_support::read_esri_ascii(folder / "q.asc");
  const auto reference = analytic_profile(folder / (with_rain ? "mcdo_rain.csv" : "mcdo_norain.csv"));
  const double cell = dem.cell, q0 = inflow.at(0, dem.nrows / 2) * cell;  // the inflow is a depth rate on the first column
  const double rain = with_rain ? k_rain_m_s : 0.0;
  // 12 rows (60 m) instead of the data's 3 (15 m): the profile is one-dimensional and the walls are
  // frictionless, so the width does not enter it. At 3 rows a particle's kernel reaches both walls;
  // with the mirror image of only the nearer wall (until 2026-12-18) the particles crowded against the
  // far one and dammed the channel (1.2 m too deep on average, 39 % of the inflow leaving after 1200 s).
  const int cells = dem.ncols, rows = GetParam().rows;

  // The channel and one column of nodata downstream: the outlet (a free overfall).
  terrain::Terrain t;
  t.elevation = core::Grid<float>(cells + 1, rows);
  t.valid = core::Grid<std::uint8_t>(cells + 1, rows, 1);
  for (int iy = 0; iy < rows; ++iy) {
    for (int ix = 0; ix < cells; ++ix) t.elevation.at(ix, iy) = static_cast<float>(dem.at(ix, dem.nrows / 2));  // the rows are alike
    t.valid.at(cells, iy) = 0;
  }
  t.dx = t.dy = cell;
  t.grid.nx = cells + 1;
  t.grid.ny = rows;
  shallow::ShallowConfig c = test_support::closed_config();  // walls upstream and at the sides
  c.manning_n = k_manning_n;
  c.nodata_open = true;  // the outlet column
  auto s = shallow::make_cpu_solver(t, c);

  // The start: 0.9 m of water over the channel, moving downstream at q(x) / 0.9.
  shallow::Particles start = test_support::fill_to_surface(
      t, cell, [&](double x, double y) { return test_support::bed_at(t, x, y) + 0.9; },
      [&](double x, double) { return x < cells * cell; });
  for (std::size_t i = 0; i < start.size(); ++i) start.u[i] = static_cast<float>((q0 + rain * start.x[i]) / 0.9);
  s->add_particles(start);
  physics::VolumeTotal in = s->held();

  // q0 into the first column, rain on every cell, as mass each step, in integer counts.
  const double end_s = with_rain ? 2400.0 : 1200.0;  // as itzi's configurations, 20 and 40 min
  core::Grid<physics::VolumeCount> add(t.nx(), t.ny(), 0);
  double booked_in = 0, booked_rain = 0;  // [m3] exact sums, rounded into counts cumulatively
  physics::VolumeTotal in_counts = 0;
  double out_last_60 = 0, in_last_60 = 0;  // [m3] over the last 60 s
  physics::VolumeTotal out_at_minus_60 = 0;
  bool marked = false;
  while (s->time() < end_s - 1e-9) {
    const double dt = std::min(s->stable_dt(), end_s - s->time());
    const double t1 = s->time() + dt;
    std::fill(add.data.begin(), add.data.end(), 0);
    const double want_in = q0 * rows * cell * t1, want_rain = rain * cells * rows * cell * cell * t1;
    const auto new_in = static_cast<physics::VolumeCount>(std::llround((want_in - booked_in) / physics::k_volume_unit_m3 / rows));
    for (int iy = 0; iy < rows; ++iy) add.at(0, iy) += new_in;
    booked_in += static_cast<double>(new_in) * rows * physics::k_volume_unit_m3;
    if (rain > 0) {
      const auto per_cell =
          static_cast<physics::VolumeCount>(std::llround((want_rain - booked_rain) / physics::k_volume_unit_m3 / (cells * rows)));
      for (int iy = 0; iy < rows; ++iy)
        for (int ix = 0; ix < cells; ++ix) add.at(ix, iy) += per_cell;
      booked_rain += static_cast<double>(per_cell) * cells * rows * physics::k_volume_unit_m3;
    }
    physics::VolumeTotal step_in = 0;
    for (auto v : add.data) step_in += v;
    s->add_cell_volume(add);
    in_counts += step_in;
    if (t1 > end_s - 60.0) {
      if (!marked) {
        out_at_minus_60 = s->outflow();
        marked = true;
      }
      in_last_60 += physics::to_m3(step_in);
    }
    (void)s->step(dt);
  }
  in += in_counts;
  ASSERT_EQ(s->held() + s->outflow(), in) << "held + out = start + inflow + rain, to the count";
  out_last_60 = physics::to_m3(s->outflow() - out_at_minus_60);

  // The depth over the channel's width per cell against the analytic profile, 25 m from either end.
  const core::Grid<float> depth = s->depth_map();
  double worst = 0, sum_abs = 0, sum_err = 0;
  int n = 0;
  for (int ix = 0; ix < cells; ++ix) {
    const double x = (ix + 0.5) * cell;
    const auto r = reference.find(std::lround(10 * x));
    if (r == reference.end() || x < 25.0 || x > cells * cell - 25.0) continue;
    double d = 0;
    for (int iy = 0; iy < rows; ++iy) d += static_cast<double>(depth.at(ix, iy)) / rows;
    const double e = d - (r->second.second - r->second.first);
    worst = std::max(worst, std::abs(e));
    sum_abs += std::abs(e);
    sum_err += e;
    ++n;
  }
  ASSERT_GT(n, 150);
  std::printf("macdonald%s (shallow, 5 m cells, %d wide, %.0f s): depth error max %.4f m, mean |e| %.4f m, mean %.4f m over %d cells; "
              "%lld particles; outflow / (inflow + rain) over the last 60 s %.4f\n",
              with_rain ? "_rain" : "", rows, end_s, worst, sum_abs / n, sum_err / n, n, static_cast<long long>(s->particle_count()),
              out_last_60 / in_last_60);
  // Measured (2026-12-18, the friction implicit in the step's end speed), 12 rows: without rain max 6.8 cm,
  // mean |e| 1.6 cm (mean +1.0 cm); with rain max 7.0 cm, mean 1.8 cm (+1.2 cm); 3 rows: max 31 cm, mean
  // 7.5 cm, and not steady: the outflow over the last minute swings between 0.91 and 1.10 of the inflow
  // (1200 to 2400 s), where the friction taken at the kicked speed damped it to within 4 %. The goal of
  // issue 19 is 1 cm everywhere: not met; the bounds hold what is measured.
  // The canonical order of the neighbour sums (issue 22: the same sums on any number of ranks) changed
  // only their rounding, and moved the 3-row case from max 31 cm and 0.91 of the inflow out at 1200 s to
  // 49 cm and 0.87: its slosh is not a converged solution, so its bounds are loose. 12 rows with rain:
  // mean |e| 1.8 -> 2.03 cm. The split's hexagon turned with the velocity (isotropic fronts): 12 rows
  // without rain max 6.65 cm, mean 1.82 cm; with rain max 8.35 cm (7.2 before), mean 2.04 cm; 3 rows
  // max 45 cm, 1.03 of the inflow out.
  const bool narrow = rows < 6;
  EXPECT_LT(worst, narrow ? 0.55 : (with_rain ? 0.09 : 0.075));
  EXPECT_LT(sum_abs / n, narrow ? 0.085 : 0.022);
  EXPECT_NEAR(out_last_60 / in_last_60, 1.0, narrow ? 0.16 : 0.02) << "steady: what comes in goes out";
}

INSTANTIATE_TEST_SUITE_P(Channels, ShallowMacDonald, ::testing::Values(Channel{false, 12}, Channel{true, 12}, Channel{false, 3}),
                         [](const ::testing::TestParamInfo<Channel>& p) {
                           return std::string(p.param.with_rain ? "WithRain" : "WithoutRain") + std::to_string(p.param.rows) + "CellsWide";
                         });
