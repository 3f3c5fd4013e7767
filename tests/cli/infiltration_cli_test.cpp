// `rainflood run` with a soil (infiltration.*), read back through GDAL and xarray: a plot of two soils,
// the permeable half dry and the sealed half holding its rain; the same soils from a land-cover raster
// and a table give the same run; every bad soil input gets its one-line error and no run starts.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "gis/dem_reader.hpp"
#include "gis/geotiff_writer.hpp"
#include "gis/gis_test_util.hpp"

using namespace rainflood;
using test_support::band_values;
using test_support::quoted;
using test_support::read_text;
using test_support::run_command;
using test_support::TempDir;

namespace {

const std::string k_exe = RAINFLOOD_EXE;
const std::filesystem::path k_valley = std::filesystem::path(RAINFLOOD_SAMPLE_DEMS_DIR) / "valley_utm33n_8m_small.tif";
constexpr int k_nx = 24, k_ny = 10;  // 2 m cells; columns 0..11 permeable, 12..23 sealed

/// The plot's grid: k_nx x k_ny cells of 2 m in the valley DEM's CRS (UTM 33N).
core::GeoGrid plot_grid() {
  gis::DemReadOptions header_only;
  header_only.metadata_only = true;
  core::GeoGrid g = gis::read_dem(k_valley, header_only).info.grid;
  g.nx = k_nx;
  g.ny = k_ny;
  g.gt = {500000.0, 2.0, 0.0, 5200000.0, 0.0, -2.0};
  return g;
}

core::Grid<float> halves(float left, float right) {
  core::Grid<float> g(k_nx, k_ny, 0.0f);
  for (int iy = 0; iy < k_ny; ++iy)
    for (int ix = 0; ix < k_nx; ++ix) g.at(ix, iy) = ix < k_nx / 2 ? left : right;
  return g;
}

std::string plot_run_args(const std::filesystem::path& dem) {
  // 30 mm/h for 15 min (7.5 mm), 20 min simulated, closed edges.
  return " --dem " + quoted(dem) + " --rain-mm-h 30 --rain-hours 0.25 --end-hours 0.3333 --output-every-s 300 --set sph.edges=closed" +
         " --set run.rain_dt_s=1 --set infiltration.model=constant";
}

}  // namespace

TEST(Infiltration, APlotOfTwoSoilsDriesOnThePermeableHalfAndHoldsTheRainOnTheSealedHalf) {
  TempDir dir("infiltration_two_soils");
  const core::GeoGrid g = plot_grid();
  gis::write_geotiff(dir / "flat.tif", core::Grid<float>(k_nx, k_ny, 100.0f), g, {});
  gis::write_geotiff(dir / "rate.tif", halves(200.0f, 0.0f), g, {});  // mm/h
  const auto r = run_command(k_exe + " run" + plot_run_args(dir / "flat.tif") + " --set infiltration.rate_raster=" +
                             quoted(dir / "rate.tif") + " --out " + quoted(dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("infiltration constant: initial loss 0 mm, then 0..200 mm/h"), std::string::npos) << r.output;
  // GDAL reads the maps back.
  const std::vector<float> depth = band_values(dir / "out" / "final_depth.tif");
  const std::vector<float> infiltrated = band_values(dir / "out" / "infiltration.tif");
  ASSERT_EQ(depth.size(), static_cast<std::size_t>(k_nx * k_ny));
  ASSERT_EQ(infiltrated.size(), depth.size());
  const auto summary = nlohmann::json::parse(read_text(dir / "out" / "summary.json"));
  const auto& v = summary["volume_m3"];
  ASSERT_TRUE(summary["mass_balance_closes"].get<bool>());
  const double rain_depth = v["rain_in"].get<double>() / (k_nx * k_ny * 4.0);  // [m] over the plot
  double left_rain = 0, left_depth_max = 0, right_held = 0, right_infiltrated = 0, map_infiltrated = 0;
  for (int iy = 0; iy < k_ny; ++iy)
    for (int ix = 0; ix < k_nx; ++ix) {
      const std::size_t c = static_cast<std::size_t>(iy) * k_nx + ix;
      map_infiltrated += infiltrated[c] * 4.0;
      if (ix < k_nx / 2 - 2) {  // the permeable half, two cells from the seam
        left_depth_max = std::max(left_depth_max, static_cast<double>(depth[c]));
        left_rain += infiltrated[c];
        EXPECT_NEAR(infiltrated[c], rain_depth, 0.2 * rain_depth) << "the permeable half took its rain, cell " << ix << ", " << iy;
      } else if (ix >= k_nx / 2) {
        right_held += depth[c] * 4.0;
        right_infiltrated += infiltrated[c];
      }
    }
  std::printf("two soils: rain %.2f mm; permeable half took %.2f mm on average, largest depth left %.2g m; sealed half holds %.4f m3 "
              "of its %.4f m3\n",
              1e3 * rain_depth, 1e3 * left_rain / ((k_nx / 2 - 2) * k_ny), left_depth_max, right_held, rain_depth * k_nx / 2 * k_ny * 4.0);
  EXPECT_LT(left_depth_max, 1e-3) << "the permeable half ends dry";
  EXPECT_EQ(right_infiltrated, 0.0) << "the sealed half takes nothing";
  // Less what ran onto the permeable half, and what the particles next to the seam spread there (their
  // kernels reach about two cells).
  EXPECT_GT(right_held, 0.5 * rain_depth * (k_nx / 2) * k_ny * 4.0) << "the sealed half holds the excess";
  EXPECT_NEAR(map_infiltrated, v["infiltrated"].get<double>(), 1e-4 * v["infiltrated"].get<double>())
      << "infiltration.tif holds the summary's infiltrated volume";
  // The mass balance's rows carry the infiltrated column, and close with it.
  std::istringstream csv(read_text(dir / "out" / "mass_balance.csv"));
  std::string header;
  std::getline(csv, header);
  EXPECT_NE(header.find(",infiltrated_m3"), std::string::npos) << header;
  // xarray reads the infiltration series (cumulative, in m) from flood.nc.
  const auto wkt_file = dir / "crs.wkt";
  std::ofstream(wkt_file) << g.crs_wkt;
  const auto py = run_command(std::string(RAINFLOOD_PYTHON) + " " + quoted(std::filesystem::path(RAINFLOOD_TESTS_DIR) / "cli/check_run_xarray.py") +
                              " " + quoted(dir / "out" / "flood.nc") + " --nx " + std::to_string(k_nx) + " --ny " + std::to_string(k_ny) +
                              " --crs-wkt-file " + quoted(wkt_file) + " --min-times 4");
  EXPECT_EQ(py.exit_code, 0) << py.output;

  // The same soils as classes of a land-cover raster and a table: the same run, to the bit.
  gis::write_geotiff(dir / "landcover.tif", halves(1.0f, 7.0f), g, {});
  std::ofstream(dir / "landcover.csv") << "class,initial_loss_mm,rate_mm_h\n1,0,200\n7,0,0\n";
  const auto lc = run_command(k_exe + " run" + plot_run_args(dir / "flat.tif") + " --set infiltration.landcover_raster=" +
                              quoted(dir / "landcover.tif") + " --set infiltration.landcover_table=" + quoted(dir / "landcover.csv") +
                              " --out " + quoted(dir / "landcover"));
  ASSERT_EQ(lc.exit_code, 0) << lc.output;
  EXPECT_EQ(band_values(dir / "landcover" / "infiltration.tif"), infiltrated);
  EXPECT_EQ(band_values(dir / "landcover" / "final_depth.tif"), depth);
}

TEST(Infiltration, BadSoilInputGetsOneLineErrorsAndNoRunStarts) {
  TempDir dir("infiltration_bad");
  const core::GeoGrid g = plot_grid();
  gis::write_geotiff(dir / "flat.tif", core::Grid<float>(k_nx, k_ny, 100.0f), g, {});
  core::GeoGrid no_crs = g;
  no_crs.crs_wkt.clear();
  gis::write_geotiff(dir / "no_crs.tif", halves(10.0f, 0.0f), no_crs, {});
  gis::write_geotiff(dir / "negative.tif", halves(10.0f, -5.0f), g, {});
  gis::write_geotiff(dir / "classes.tif", halves(1.0f, 3.0f), g, {});
  gis::write_geotiff(dir / "fraction.tif", halves(1.0f, 2.5f), g, {});
  std::ofstream(dir / "table.csv") << "class,initial_loss_mm,rate_mm_h\n1,2,10\n2,0,5\n";
  std::ofstream(dir / "ga_table.csv") << "class,ks_mm_h,psi_mm\n1,2,10\n";
  std::ofstream(dir / "bad_value.csv") << "class,initial_loss_mm,rate_mm_h\n1,2,nan\n";
  const std::string base = " --dem " + quoted(dir / "flat.tif") + " --end-hours 0.1";
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {" --set infiltration.model=horton", "infiltration.model = \"horton\": expected none | constant | green_ampt"},
      {" --set infiltration.model=green_ampt --set infiltration.ks_mm_h=-1", "infiltration.ks_mm_h = -1: expected >= 0"},
      {" --set infiltration.model=green_ampt --set infiltration.dtheta=1.5", "infiltration.dtheta = 1.5: expected >= 0 and <= 1"},
      {" --set infiltration.model=constant --set infiltration.rate_mm_h=inf", "infiltration.rate_mm_h = inf: expected >= 0"},
      {" --set infiltration.model=constant --set infiltration.rate_raster=" + quoted(dir / "no_crs.tif"),
       "infiltration.rate_raster: '" + (dir / "no_crs.tif").string() + "': has no CRS"},
      {" --set infiltration.model=constant --set infiltration.rate_raster=" + quoted(dir / "negative.tif"),
       "infiltration.rate_raster: '" + (dir / "negative.tif").string() + "': rate_mm_h = -5 at column 12, row 0 of the DEM grid; expected 0..10000"},
      {" --set infiltration.model=constant --set infiltration.ks_raster=" + quoted(dir / "negative.tif"),
       "infiltration.ks_raster = '" + (dir / "negative.tif").string() + "' is set, but infiltration.model = constant does not use it"},
      {" --set infiltration.model=constant --set infiltration.landcover_raster=" + quoted(dir / "classes.tif"),
       "infiltration.landcover_raster is set without infiltration.landcover_table"},
      {" --set infiltration.model=constant --set infiltration.landcover_raster=" + quoted(dir / "classes.tif") +
           " --set infiltration.landcover_table=" + quoted(dir / "table.csv"),
       "has no row for class 3, which the land-cover raster holds"},
      {" --set infiltration.model=constant --set infiltration.landcover_raster=" + quoted(dir / "fraction.tif") +
           " --set infiltration.landcover_table=" + quoted(dir / "table.csv"),
       "class 2.5 at column 12, row 0 of the DEM grid; expected integer class codes"},
      {" --set infiltration.model=green_ampt --set infiltration.landcover_raster=" + quoted(dir / "classes.tif") +
           " --set infiltration.landcover_table=" + quoted(dir / "ga_table.csv"),
       "has no column 'dtheta'; expected the columns of infiltration.model = green_ampt"},
      {" --set infiltration.model=constant --set infiltration.landcover_raster=" + quoted(dir / "classes.tif") +
           " --set infiltration.landcover_table=" + quoted(dir / "bad_value.csv"),
       "class 1 rate_mm_h = nan; expected a finite value >= 0"},
      {" --set infiltration.model=constant --set infiltration.landcover_raster=" + quoted(dir / "classes.tif") +
           " --set infiltration.landcover_table=" + quoted(dir / "absent.csv"),
       "absent.csv': cannot open the file"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const auto r = run_command(k_exe + " run" + base + c.args + " --out " + quoted(dir / "out"));
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "out")) << "no run starts";
  }
}

namespace {

/// mass_balance.csv as columns by name.
std::map<std::string, std::vector<double>> balance_columns(const std::filesystem::path& csv_path) {
  std::istringstream csv(read_text(csv_path));
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> names;
  std::stringstream header(line);
  for (std::string n; std::getline(header, n, ',');) names.push_back(n);
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(csv, line)) {
    std::stringstream fields(line);
    std::string x;
    for (std::size_t k = 0; k < names.size() && std::getline(fields, x, ','); ++k) cols[names[k]].push_back(std::stod(x));
  }
  return cols;
}

}  // namespace

TEST(Validation, GreenAmptOnTheSiltLoamOfChowMaidmentMays1988) {
  // Chow, Maidment and Mays (1988), Applied Hydrology, examples 4.3.1 and 4.4.1: a silt loam (Rawls et al.
  // 1983: K = 0.65 cm/h, psi = 16.7 cm, effective porosity 0.486) at an initial effective saturation of
  // 0.3 (dtheta = 0.340). Published answers: ponded from the start, F = 3.17 cm and f = 1.81 cm/h after
  // 1 h; under 5 cm/h, ponding at t_p = 0.17 h with F_p = 0.85 cm. Run end to end on a flat closed plot
  // of 10 x 10 cells of 10 m (docs/VALIDATION.md): cells well wider than the drops' drift (about 1.5 m
  // at the default 0.3 m/s sideways over a 30 m fall), so each gets the plot's rain.
  TempDir dir("validation_green_ampt");
  core::GeoGrid g = plot_grid();
  g.nx = g.ny = 10;
  g.gt = {500000.0, 10.0, 0.0, 5200000.0, 0.0, -10.0};
  gis::write_geotiff(dir / "plot.tif", core::Grid<float>(10, 10, 50.0f), g, {});
  const std::string soil = " --dem " + quoted(dir / "plot.tif") +
                           " --set sph.edges=closed --set run.rain_dt_s=1 --set infiltration.model=green_ampt"
                           " --set infiltration.ks_mm_h=6.5 --set infiltration.psi_mm=167 --set infiltration.dtheta=0.3402";
  const double area = 10000.0;
  // Example 4.3.1: ponded from the start (500 mm/h for 4 min puts 33 mm on the plot, ponding after 5 s).
  const auto ponded = run_command(k_exe + " run" + soil + " --rain-mm-h 500 --rain-hours 0.066667 --end-hours 1 --output-every-s 60" +
                                  " --out " + quoted(dir / "ponded"));
  ASSERT_EQ(ponded.exit_code, 0) << ponded.output;
  auto cols = balance_columns(dir / "ponded" / "mass_balance.csv");
  ASSERT_EQ(cols["time_s"].size(), 60u);
  const double F_ponded = cols["infiltrated_m3"].back() / area;
  const double f_ponded = (cols["infiltrated_m3"].back() - cols["infiltrated_m3"][58]) / area / 60.0 * 3.6e5;  // [cm/h] over the last minute
  std::printf("chow 4.3.1: after 1 h ponded F = %.3f cm (published 3.17), f = %.3f cm/h (published 1.81); standing %.2f mm\n", 100 * F_ponded,
              f_ponded, 1e3 * (cols["water_held_m3"].back() + cols["counter_remainder_m3"].back()) / area);
  EXPECT_NEAR(100 * F_ponded, 3.17, 0.01 * 3.17);
  EXPECT_NEAR(f_ponded, 1.81, 0.02 * 1.81);
  EXPECT_GT(cols["water_held_m3"].back() + cols["counter_remainder_m3"].back(), 0.0) << "still ponded at 1 h";
  // Example 4.4.1: 5 cm/h. Before ponding all the rain enters the soil (F = i t); after it, F follows the
  // ponded curve from (t_p, F_p = i t_p) (the textbook's equations, solved here by fixed-point iteration).
  // The drops bring a cell's rain in bursts of a few seconds' worth, so the water standing on the plot is
  // not a sharp clock for ponding (about 0.05 mm waits for the soil just before it); F before ponding,
  // F after it and the rainfall excess are compared instead.
  const auto rain5 = run_command(k_exe + " run" + soil + " --rain-mm-h 50 --rain-hours 1 --end-hours 1 --output-every-s 10" +
                                 " --out " + quoted(dir / "rain5"));
  ASSERT_EQ(rain5.exit_code, 0) << rain5.output;
  cols = balance_columns(dir / "rain5" / "mass_balance.csv");
  const double K = 0.65 / 3.6e5, P = 0.167 * 0.3402, i = 0.05 / 3600;  // [m/s], [m], [m/s]
  auto curve = [&](double t, double t_p) {  // F(t) [m] ponded from (t_p, i t_p)
    const double Fp = i * t_p;
    double F = Fp;
    for (int it = 0; it < 500; ++it) F = Fp + K * (t - t_p) + P * std::log((F + P) / (Fp + P));
    return F;
  };
  const double tp = K * P / (i * (i - K)), Fp = i * tp;
  const auto& time = cols["time_s"];
  auto row_at = [&](double t) {
    std::size_t k = 0;
    while (k + 1 < time.size() && time[k] < t - 1e-6) ++k;
    return k;
  };
  const std::size_t k_tp = row_at(610);
  const double F_tp = cols["infiltrated_m3"][k_tp] / area, rain_tp = cols["rain_in_m3"][k_tp] / area;
  std::printf("chow 4.4.1: t_p %.3f h, F_p %.3f cm from the published parameters (published 0.17 h, 0.85 cm); at %.0f s F = %.4f cm of %.4f cm "
              "of rain in\n",
              tp / 3600, 100 * Fp, time[k_tp], 100 * F_tp, 100 * rain_tp);
  EXPECT_NEAR(tp / 3600, 0.17, 0.005) << "the published parameters give the published ponding time";
  EXPECT_NEAR(100 * Fp, 0.85, 0.005);
  EXPECT_NEAR(F_tp, rain_tp, 0.01 * rain_tp) << "until ponding the soil takes all the rain";
  for (double t : {1800.0, 3600.0}) {
    const std::size_t k = row_at(t);
    const double F = cols["infiltrated_m3"][k] / area, excess = cols["rain_in_m3"][k] / area - F;
    std::printf("chow 4.4.1: at %.0f s F = %.3f cm (ponded curve %.3f cm), rainfall excess %.3f cm (%.3f cm)\n", time[k], 100 * F,
                100 * curve(time[k], tp), 100 * excess, 100 * (i * time[k] - curve(time[k], tp)));
    EXPECT_NEAR(F, curve(time[k], tp), 0.01 * curve(time[k], tp));
    EXPECT_NEAR(excess, i * time[k] - curve(time[k], tp), 0.02 * (i * time[k] - curve(time[k], tp))) << "the rainfall excess";
  }
}
