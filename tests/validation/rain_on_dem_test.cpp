// Validation, rain on a real-shaped DEM (docs/VALIDATION.md): the bundled sample valley, closed edges,
// the demo's storm, run until the water settles; its final depth map against the fill-spill-merge
// equilibrium of the same water on the same DEM. Reports the critical success index of the wet area
// and the lake-level error, and checks them against tests/validation/rain_on_dem/reference.json.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

#include "gis/gis_test_util.hpp"
#include "validation/fill_spill.hpp"

using namespace rainflood;
using test_support::quoted;
using test_support::run_command;
using test_support::TempDir;

namespace {

std::vector<float> band(const std::filesystem::path& p, int& nx, int& ny) {
  auto ds = test_support::gdal_open(p);
  nx = ds->GetRasterXSize();
  ny = ds->GetRasterYSize();
  std::vector<float> v(static_cast<std::size_t>(nx) * ny);
  int has_nodata = 0;
  const double nodata = ds->GetRasterBand(1)->GetNoDataValue(&has_nodata);
  if (ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, nx, ny, v.data(), nx, ny, GDT_Float32, 0, 0) != CE_None) v.clear();
  if (has_nodata)
    for (float& x : v)
      if (x == static_cast<float>(nodata)) x = std::nanf("");
  return v;
}

}  // namespace

TEST(Validation, RainOnTheSampleValleySettlesAsFillSpillMerge) {
  TempDir dir("val_rain_on_dem");
  const auto dem = std::filesystem::path(RAINFLOOD_SAMPLE_DEMS_DIR) / "valley_utm33n_8m_small.tif";
  const auto out = dir / "out";
  // The shallow-water engine at the DEM cell, rain handed over every 0.1 s.
  const auto r = run_command(std::string(RAINFLOOD_EXE) + " run --dem " + quoted(dem) + " --out " + quoted(out) +
                             " --rain-mm-h 100 --rain-hours 0.0833 --end-hours 0.3333 --output-every-s 300"
                             " --set sph.edges=closed --set sph.nodata=closed --set sph.manning_n=0.035 --set run.rain_dt_s=0.1"
                             " --set rain.birth_height_m=20");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(out / "summary.json");
  const auto summary = nlohmann::json::parse(in);
  const double held = summary["volume_m3"]["water_held"].get<double>();
  const double outflow = summary["volume_m3"]["outflow"].get<double>();
  int nx = 0, ny = 0, mx = 0, my = 0;
  const std::vector<float> z = band(dem, nx, ny);
  const std::vector<float> depth = band(out / "final_depth.tif", mx, my);
  ASSERT_EQ(nx, mx);
  ASSERT_EQ(ny, my);
  auto ds = test_support::gdal_open(dem);
  double gt[6];
  ds->GetGeoTransform(gt);
  const double area = std::fabs(gt[1] * gt[5]);
  // The same water, spread as the uniform storm spread it, to its static equilibrium.
  core::Grid<float> zg(nx, ny);
  zg.data = z;
  const core::Grid<float> water = validation::spread_evenly(zg, held, area);
  const auto ref = validation::fill_spill_merge(zg, water, area);
  // Wet: deeper than 5 cm in either.
  const double wet = 0.05;
  double sph_volume = 0;
  for (std::size_t c = 0; c < z.size(); ++c)
    if (!std::isnan(z[c]) && !std::isnan(depth[c])) sph_volume += depth[c] * area;
  const validation::WetAgreement score = validation::wet_agreement(depth, ref.depth, wet);
  std::printf("rain on the sample valley: held %.1f m3 (outflow %.1f m3), depth map %.1f m3, reference %.1f m3 in %d lakes;\n"
              "  wet > %.2f m: %d in both, %d only in the reference, %d only in rainflood: CSI %.3f; mean level error %.3f m\n",
              held, outflow, sph_volume, ref.held_m3, ref.lakes, wet, score.hits, score.misses, score.false_alarms, score.csi, score.level_error_m);
  // Beside it, not scored: the same water on the bed the particles stand on (bilinear saddles).
  const auto bed = validation::fill_spill_merge(zg, water, area, validation::Connectivity::BilinearBed);
  std::printf("  against the bilinear bed's reference (%d lakes): CSI %.3f\n", bed.lakes, validation::wet_agreement(depth, bed.depth, wet).csi);
  EXPECT_NEAR(ref.held_m3, held, 1e-4 * held) << "the reference holds the water it is given";
  std::ifstream rin(std::filesystem::path(RAINFLOOD_TESTS_DIR) / "validation/rain_on_dem/reference.json");
  const auto reference = nlohmann::json::parse(rin)["metrics"];
  EXPECT_GE(score.csi, reference["critical_success_index"]["min"].get<double>());
  EXPECT_LE(score.level_error_m, reference["mean_level_error_m"]["max"].get<double>());
  EXPECT_LE(outflow, reference["volume_error_m3"]["max"].get<double>()) << "closed edges: no water may leave";
  EXPECT_TRUE(summary["mass_balance_closes"].get<bool>());
}
