// The rainflood program end to end: --version, info on every real DEM, export read back by gdalinfo,
// a rain-only run whose volume balance closes, and an interrupted run that writes what it has.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "gis/gis_test_util.hpp"

using namespace rainflood;
using test_support::TempDir;

namespace {
const std::string k_exe = RAINFLOOD_EXE;
const std::filesystem::path k_sample = std::filesystem::path(RAINFLOOD_SAMPLE_DEMS_DIR) / "valley_utm33n_8m_small.tif";
}  // namespace

TEST(Cli, VersionNamesCommitAndBackends) {
  const auto r = test_support::run_command(k_exe + " --version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("rainflood 0.1.0 (commit "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("backends: cpu-openmp"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("gpu: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ranks: "), std::string::npos) << r.output;
}

TEST(Cli, InfoOnEveryRealDem) {
  RAINFLOOD_NEEDS_SHARED("dems");
  for (const auto& e : std::filesystem::directory_iterator(RAINFLOOD_SHARED_DEMS_DIR)) {
    if (e.path().extension() != ".tif") continue;
    SCOPED_TRACE(e.path().filename().string());
    const auto r = test_support::run_command(k_exe + " info --json " + test_support::quoted(e.path()));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto j = nlohmann::json::parse(r.output);
    EXPECT_GT(j["size"]["columns"].get<int>(), 100);
    EXPECT_GT(j["cell_size_m"][0].get<double>(), 0.5);
    EXPECT_LT(j["elevation_m"]["min"].get<double>(), j["elevation_m"]["max"].get<double>());
    EXPECT_GT(j["run_memory"]["bytes"].get<double>(), 1e6);
    EXPECT_FALSE(j["crs"]["name"].get<std::string>().empty());
  }
  const auto text = test_support::run_command(k_exe + " info " + test_support::quoted(std::filesystem::path(RAINFLOOD_SHARED_DEMS_DIR) /
                                                                           "merewether_urban_lidar_1m.tif"));
  EXPECT_NE(text.output.find("WGS 84 / UTM zone 56S (EPSG:32756)"), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("nodata      0.05 % of cells (value -9999)"), std::string::npos) << text.output;
}

TEST(Cli, ExportWritesBothFormatsOnTheInputCrs) {
  RAINFLOOD_NEEDS_SHARED("dems");
  for (const char* name : {"eno_river_nc_ned_10m.tif", "fredericton_floodplain_lidar_2m.tif"}) {
    SCOPED_TRACE(name);
    TempDir out("export");
    const auto dem = std::filesystem::path(RAINFLOOD_SHARED_DEMS_DIR) / name;
    const auto r = test_support::run_command(k_exe + " export " + test_support::quoted(dem) + " --out " + test_support::quoted(out.path()));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto input = test_support::gdal_open(dem);
    for (const char* product : {"elevation.tif", "elevation.nc"}) {
      const auto info = test_support::run_command("gdalinfo -json " + test_support::quoted(out / product));
      ASSERT_EQ(info.exit_code, 0) << info.output;
      const auto j = nlohmann::json::parse(info.output);
      OGRSpatialReference srs;
      ASSERT_EQ(srs.importFromWkt(j["coordinateSystem"]["wkt"].get<std::string>().c_str()), OGRERR_NONE);
      EXPECT_TRUE(test_support::same_srs(&srs, input->GetSpatialRef())) << product;
      EXPECT_EQ(j["size"][0].get<int>(), input->GetRasterXSize());
      EXPECT_EQ(j["size"][1].get<int>(), input->GetRasterYSize());
    }
  }
}

TEST(Cli, RainRunClosesTheVolumeBalance) {
  TempDir out("rain");
  const auto r = test_support::run_command(k_exe + " rain " + test_support::quoted(k_sample) +
                                      " --backend cpu --rain-mm-h 40 --rain-hours 0.1 --end-hours 0.12 --out " +
                                      test_support::quoted(out.path()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("rain backend cpu-openmp"), std::string::npos) << r.output;
  std::ifstream in(out / "rain_balance.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_LT(std::abs(j["volume_relative_error"].get<double>()), 1e-6);
  const double area = 48 * 8.0 * 36 * 8.0;
  EXPECT_NEAR(j["volume_m3"]["storm_i_a_t"].get<double>(), 40.0 / 3.6e6 * area * 360.0, 1e-6);
  // The depth raster opens in GDAL on the input grid, and holds about the storm depth (4 mm).
  const auto ds = test_support::gdal_open(out / "rain_depth.tif");
  ASSERT_TRUE(ds);
  double mean = 0;
  double ignored[3];
  ASSERT_EQ(ds->GetRasterBand(1)->ComputeStatistics(false, ignored, ignored + 1, &mean, ignored + 2, nullptr, nullptr), CE_None);
  EXPECT_NEAR(mean, 0.004, 0.0008);
}

TEST(Cli, AutoBackendSaysWhatItTook) {
  TempDir out("auto");
  const auto r = test_support::run_command(k_exe + " rain " + test_support::quoted(k_sample) +
                                      " --rain-hours 0.01 --end-hours 0.01 --out " + test_support::quoted(out.path()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("rain backend auto: "), std::string::npos) << r.output;
}

TEST(Cli, InterruptedRainRunWritesWhatItHas) {
  TempDir out("sigint");
  const std::string cmd = k_exe + " rain " + test_support::quoted(k_sample) + " --backend cpu --dt-s 0.01 --end-hours 50 --out " +
                          test_support::quoted(out.path()) + " > " + test_support::quoted(out / "log.txt") + " 2>&1 & echo $!";
  const auto started = test_support::run_command(cmd);
  const int pid = std::stoi(started.output);
  auto running = [pid] {  // a zombie has ended too (its parent shell is gone; whoever adopted it reaps it)
    if (::kill(pid, 0) != 0) return false;
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    const std::string line((std::istreambuf_iterator<char>(stat)), {});
    const auto close = line.rfind(')');
    return close == std::string::npos || close + 2 >= line.size() || line[close + 2] != 'Z';
  };
  auto log_text = [&] {
    std::ifstream in(out / "log.txt");
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  // The signal goes once the run says how many drops it has, which it prints after it has taken over
  // SIGINT: on a fast machine or a loaded one alike (ctest's timeout bounds a run that never says it).
  while (running() && log_text().find(" drops, terminal velocity ") == std::string::npos)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(::kill(pid, SIGINT), 0) << "the run ended before it was interrupted: " << log_text();
  while (running()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const std::string log = log_text();
  EXPECT_NE(log.find("interrupted by signal 2"), std::string::npos) << log;
  std::ifstream in(out / "rain_balance.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_TRUE(j["interrupted"].get<bool>());
  EXPECT_LT(std::abs(j["volume_relative_error"].get<double>()), 1e-6);
  EXPECT_TRUE(test_support::gdal_open(out / "rain_depth.tif"));
}
