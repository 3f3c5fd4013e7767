// `rainflood run` end to end: every product exists, opens in GDAL and in xarray with the input's CRS
// and grid, and the mass balance closes; an interrupted and resumed run equals an uninterrupted one; a
// roughness raster, not the scenario's n, sets the friction; a storm too small for the particles is
// warned of and kept in the remainders;
// every bad scenario value, unknown key and missing file gets its one-line error.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>

#include "app/checkpoint.hpp"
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
const std::vector<std::string> k_maps = {"max_depth.tif", "max_speed.tif", "time_of_max_depth.tif", "arrival_time.tif",
                                         "duration.tif",  "hazard.tif",    "final_depth.tif", "infiltration.tif"};

/// Checks every output of a finished run against its input DEM.
void expect_complete_run(const std::filesystem::path& out, const std::filesystem::path& dem) {
  auto input = test_support::gdal_open(dem);
  ASSERT_TRUE(input);
  double gt_in[6];
  input->GetGeoTransform(gt_in);
  for (const auto& name : k_maps) {
    SCOPED_TRACE(name);
    auto ds = test_support::gdal_open(out / name);
    ASSERT_TRUE(ds) << "GDAL cannot open " << name;
    EXPECT_EQ(ds->GetRasterXSize(), input->GetRasterXSize());
    EXPECT_EQ(ds->GetRasterYSize(), input->GetRasterYSize());
    double gt[6];
    ds->GetGeoTransform(gt);
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(gt[i], gt_in[i], 1e-9 * std::max(1.0, std::abs(gt_in[i])));
    EXPECT_TRUE(test_support::same_srs(ds->GetSpatialRef(), input->GetSpatialRef()));
  }
  // Each map has its QGIS style beside it; the report and its quicklooks are there, the pictures readable.
  for (const auto& name : k_maps) {
    auto qml = out / name;
    EXPECT_TRUE(std::filesystem::exists(qml.replace_extension(".qml"))) << qml;
  }
  for (const char* png : {"max_depth.png", "hazard.png", "arrival_time.png"}) {
    auto ds = test_support::gdal_open(out / png);
    ASSERT_TRUE(ds) << "GDAL cannot open the quicklook " << png;
    EXPECT_GT(ds->GetRasterXSize(), 400) << png;
    EXPECT_GE(ds->GetRasterCount(), 3) << png;
  }
  const std::string report = read_text(out / "report.html");
  EXPECT_NE(report.find("Finished:"), std::string::npos);
  EXPECT_NE(report.find("The mass balance closes exactly"), std::string::npos);
  EXPECT_NE(report.find("data:image/png;base64,"), std::string::npos);
  const auto nc = test_support::gdal_open(out / "flood.nc");
  ASSERT_TRUE(nc) << "GDAL cannot open flood.nc";
  // xarray, as a GIS user's client.
  const auto wkt_file = out / "input_crs.wkt";
  {
    char* wkt = nullptr;
    input->GetSpatialRef()->exportToWkt(&wkt);
    std::ofstream(wkt_file) << wkt;
    CPLFree(wkt);
  }
  const auto py = run_command(std::string(RAINFLOOD_PYTHON) + " " + quoted(std::filesystem::path(RAINFLOOD_TESTS_DIR) / "cli/check_run_xarray.py") +
                              " " + quoted(out / "flood.nc") + " --nx " + std::to_string(input->GetRasterXSize()) + " --ny " +
                              std::to_string(input->GetRasterYSize()) + " --crs-wkt-file " + quoted(wkt_file));
  EXPECT_EQ(py.exit_code, 0) << py.output;
  // The mass balance closes, in the summary and in every row of mass_balance.csv.
  const auto summary = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_TRUE(summary["mass_balance_closes"].get<bool>());
  EXPECT_EQ(summary["volume_m3"]["error"].get<double>(), 0.0);
  std::istringstream csv(read_text(out / "mass_balance.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("time_s,rain_in_m3,inflow_in_m3,water_held_m3,outflow_m3,counter_remainder_m3,error_m3", 0), 0u);
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    std::vector<double> f;
    std::stringstream fields(line);
    std::string x;
    while (std::getline(fields, x, ',')) f.push_back(std::stod(x));
    ASSERT_GE(f.size(), 14u);
    EXPECT_EQ(f[6], 0.0) << line;
    EXPECT_NEAR(f[3] + f[4] + f[5] + f[13], f[1] + f[2], 1e-6 * std::max(1.0, f[1] + f[2]))
        << "held + outflow + remainder + infiltrated = in: " << line;
  }
  EXPECT_GE(rows, 1);
  EXPECT_TRUE(std::filesystem::exists(out / "scenario_as_run.toml"));
  EXPECT_FALSE(std::filesystem::exists(out / "checkpoint.bin")) << "a finished run leaves no checkpoint";
}

}  // namespace

TEST(Run, SampleDemEndToEnd) {
  TempDir dir("run_sample");
  const auto& dem = k_valley;
  const auto r = run_command(k_exe + " run --dem " + quoted(dem) + " --out " + quoted(dir / "out") +
                             " --rain-mm-h 200 --rain-hours 0.01 --end-hours 0.0167 --output-every-s 20 --spacing-m 0.5"
                             " --set sph.expected_depth_m=0.3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_complete_run(dir / "out", dem);
  const auto summary = nlohmann::json::parse(read_text(dir / "out" / "summary.json"));
  EXPECT_GT(summary["particles"]["now"].get<long long>(), 100) << "the storm must make water";
  EXPECT_GT(summary["max_depth_m"].get<double>(), 0.0);
}

class RunOnSharedDem : public ::testing::TestWithParam<std::string> {};

TEST_P(RunOnSharedDem, EndToEnd) {
  // Coarse and short: the products, their grid and CRS, and the balance are what is checked here.
  RAINFLOOD_NEEDS_SHARED("dems/" + GetParam());
  TempDir dir("run_shared");
  const auto dem = std::filesystem::path(RAINFLOOD_SHARED_DEMS_DIR) / GetParam();
  const auto r = run_command(k_exe + " run --dem " + quoted(dem) + " --out " + quoted(dir / "out") +
                             " --rain-mm-h 400 --rain-hours 0.003 --end-hours 0.005 --output-every-s 6 --spacing-m 1"
                             " --set sph.expected_depth_m=0.2 --set carpet.cells_per_dem_cell=1 --set run.rain_dt_s=0.5");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_complete_run(dir / "out", dem);
}

INSTANTIATE_TEST_SUITE_P(Dems, RunOnSharedDem,
                         ::testing::Values("fredericton_floodplain_lidar_2m.tif", "eno_river_nc_ned_10m.tif"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param.substr(0, p.param.find('_')); });

class ResumeEngine : public ::testing::TestWithParam<std::string> {};

TEST_P(ResumeEngine, InterruptedAndResumedEqualsUninterrupted) {
  TempDir dir("run_resume");
  const auto& dem = k_valley;
  // "<engine>" or "<engine>_infiltrating": the soil's state (F per cell) goes through the checkpoint too.
  const std::string engine = GetParam().substr(0, GetParam().find('_'));
  const std::string soil = GetParam().find("_infiltrating") == std::string::npos ? ""
                           : engine == "sph3d" ? " --set infiltration.model=constant --set infiltration.rate_mm_h=20"
                                               : " --set infiltration.model=green_ampt --set infiltration.ks_mm_h=5";
  // Each interrupted at a simulated time (--stop-at-s), about a third of the way, whatever the machine's speed.
  const std::string args = " --dem " + quoted(dem) + " --set run.engine=" + engine + soil +
                           (engine == "sph3d" ? std::string(soil.empty() ? " --rain-mm-h 200" : " --rain-mm-h 400") + " --rain-hours 0.01 --end-hours 0.05 --output-every-s 20 --spacing-m 0.5"
                                                    " --set sph.expected_depth_m=0.3"
                                                  : soil.empty() ? " --rain-mm-h 100 --rain-hours 0.1 --end-hours 0.4 --output-every-s 60"
                                                                 : " --rain-mm-h 150 --rain-hours 0.2 --end-hours 0.5 --output-every-s 60");
  const auto whole = run_command(k_exe + " run" + args + " --out " + quoted(dir / "whole"));
  ASSERT_EQ(whole.exit_code, 0) << whole.output;
  // Stopped part-way at a simulated time, as SIGTERM stops it, then --resume.
  const std::string stop_at = engine == "sph3d" ? "60" : soil.empty() ? "500" : "600";
  const auto cut = run_command(k_exe + " run" + args + " --stop-at-s " + stop_at + " --out " + quoted(dir / "cut"));
  ASSERT_EQ(cut.exit_code, 130) << "the run must have been interrupted: " << cut.output;
  EXPECT_NE(cut.output.find("--resume"), std::string::npos) << cut.output;
  EXPECT_NE(cut.output.find("by --stop-at-s " + stop_at), std::string::npos) << cut.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "cut" / "checkpoint.bin"));
  for (const auto& name : k_maps) EXPECT_TRUE(std::filesystem::exists(dir / "cut" / name)) << "products so far: " << name;
  // The report of what it has says it was interrupted, and how to go on.
  const std::string cut_report = read_text(dir / "cut" / "report.html");
  EXPECT_NE(cut_report.find("Interrupted at"), std::string::npos);
  EXPECT_NE(cut_report.find("rainflood run --resume"), std::string::npos);
  const auto resumed = run_command(k_exe + " run --resume " + quoted(dir / "cut"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(read_text(dir / "cut" / "mass_balance.csv"), read_text(dir / "whole" / "mass_balance.csv"));
  for (const auto& name : k_maps) EXPECT_EQ(band_values(dir / "cut" / name), band_values(dir / "whole" / name)) << name;
  auto a = test_support::gdal_open("NETCDF:\"" + (dir / "cut" / "flood.nc").string() + "\":depth");
  auto b = test_support::gdal_open("NETCDF:\"" + (dir / "whole" / "flood.nc").string() + "\":depth");
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->GetRasterCount(), b->GetRasterCount());
  const auto sa = nlohmann::json::parse(read_text(dir / "cut" / "summary.json"));
  const auto sb = nlohmann::json::parse(read_text(dir / "whole" / "summary.json"));
  EXPECT_EQ(sa["volume_m3"], sb["volume_m3"]);
  EXPECT_EQ(sa["particles"], sb["particles"]);
  if (!soil.empty()) {
    EXPECT_GT(sa["volume_m3"]["infiltrated"].get<double>(), 0.0) << "the soil took water";
  }
}

INSTANTIATE_TEST_SUITE_P(Engines, ResumeEngine, ::testing::Values("shallow", "sph3d", "shallow_infiltrating", "sph3d_infiltrating"));

TEST(Run, ADamagedOrForeignCheckpointIsRefusedAndTheFolderKept) {
  // A run cut at a simulated time, on a copy of the DEM; then each copy of its folder spoiled in one way.
  // Every --resume is refused with a one-line error that says which, and leaves the folder as it was.
  TempDir dir("run_checkpoint_check");
  const auto dem = dir / "dem.tif";
  std::filesystem::copy_file(k_valley, dem);
  const auto cut = run_command(k_exe + " run --dem " + quoted(dem) + " --rain-mm-h 100 --rain-hours 0.1 --end-hours 0.4 --output-every-s 60"
                               " --stop-at-s 300 --out " + quoted(dir / "cut"));
  ASSERT_EQ(cut.exit_code, 130) << cut.output;
  const std::string intact = read_text(dir / "cut" / "checkpoint.bin");
  ASSERT_GT(intact.size(), 20000u);
  auto spoiled = [&](const std::string& name, const std::function<void(const std::filesystem::path&)>& spoil) {
    const auto folder = dir / name;
    std::filesystem::copy(dir / "cut", folder, std::filesystem::copy_options::recursive);
    spoil(folder);
    return folder;
  };
  auto write_bytes = [](const std::filesystem::path& p, const std::string& bytes) {
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f << bytes;
  };
  auto expect_refused = [&](const std::filesystem::path& folder, const std::string& says) {
    SCOPED_TRACE(folder.filename().string());
    const std::string checkpoint = read_text(folder / "checkpoint.bin"), balance = read_text(folder / "mass_balance.csv");
    const auto r = run_command(k_exe + " run --resume " + quoted(folder));
    EXPECT_NE(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("checkpoint.bin"), std::string::npos) << "the error names the file: " << r.output;
    EXPECT_EQ(read_text(folder / "checkpoint.bin"), checkpoint) << "the checkpoint is left as it was";
    EXPECT_EQ(read_text(folder / "mass_balance.csv"), balance) << "the products are left as they were";
  };
  // Seven bytes overwritten, at the start of the state, in its middle and near its end.
  for (const std::size_t offset : {std::size_t{16}, intact.size() / 2, intact.size() - 12}) {
    const auto folder = spoiled("bytes_" + std::to_string(offset), [&](const std::filesystem::path& f) {
      std::string bytes = intact;
      for (std::size_t k = 0; k < 7; ++k) bytes[offset + k] = static_cast<char>(bytes[offset + k] ^ 0x5a);
      write_bytes(f / "checkpoint.bin", bytes);
    });
    expect_refused(folder, "checkpoint is damaged");
  }
  expect_refused(spoiled("truncated", [&](const std::filesystem::path& f) { write_bytes(f / "checkpoint.bin", intact.substr(0, intact.size() / 3)); }),
                 "damaged or truncated");
  expect_refused(spoiled("old_version", [&](const std::filesystem::path& f) {
                   std::string bytes = intact;
                   bytes.replace(4, 4, "0004");
                   write_bytes(f / "checkpoint.bin", bytes);
                 }),
                 "another rainflood version");
  // A body whose CRC matches but that holds more than its fields: written wrongly, not damaged on disk.
  expect_refused(spoiled("bytes_after_the_fields", [&](const std::filesystem::path& f) {
                   std::string body = intact.substr(8, intact.size() - 12) + std::string(16, '\0');
                   const std::uint32_t crc = app::crc32_of(body.data(), body.size());
                   write_bytes(f / "checkpoint.bin", intact.substr(0, 8) + body + std::string(reinterpret_cast<const char*>(&crc), 4));
                 }),
                 "bytes after its last field");
  expect_refused(spoiled("edited_scenario", [&](const std::filesystem::path& f) {
                   write_bytes(f / "scenario_as_run.toml", read_text(f / "scenario_as_run.toml") + "\n# edited\n");
                 }),
                 "another scenario");
  // The DEM changed under the folder: the same grid, every elevation 1 m higher.
  const auto other_dem = spoiled("other_dem", [&](const std::filesystem::path&) {});
  gis::DemReadOptions header_only;
  header_only.metadata_only = true;
  const core::GeoGrid g = gis::read_dem(dem, header_only).info.grid;
  core::Grid<float> raised(g.nx, g.ny);
  raised.data = band_values(dem);
  for (float& z : raised.data) z += 1.0f;
  std::filesystem::remove(dem);
  gis::write_geotiff(dem, raised, g, {});
  expect_refused(other_dem, "another DEM");
}

TEST(Run, AManningRasterDecidesTheRoughnessOverTheScenarioN) {
  // Two runs of the same storm: smooth raster (n = 0.01) under a rough key (0.3), and the reverse. If
  // the raster decides, the first is the fast one; if the key did, it would be the slow one.
  TempDir dir("run_roughness");
  const auto& dem = k_valley;
  gis::DemReadOptions header_only;
  header_only.metadata_only = true;
  const core::GeoGrid g = gis::read_dem(dem, header_only).info.grid;
  gis::write_geotiff(dir / "smooth.tif", core::Grid<float>(g.nx, g.ny, 0.01f), g, {});
  gis::write_geotiff(dir / "rough.tif", core::Grid<float>(g.nx, g.ny, 0.3f), g, {});
  const std::string args = " --dem " + quoted(dem) +
                           " --rain-mm-h 400 --rain-hours 0.01 --end-hours 0.0167 --output-every-s 20 --spacing-m 0.5"
                           " --set sph.expected_depth_m=0.3";
  const auto smooth = run_command(k_exe + " run" + args + " --set sph.manning_n=0.3 --set sph.manning_raster=" +
                                  quoted(dir / "smooth.tif") + " --out " + quoted(dir / "smooth"));
  ASSERT_EQ(smooth.exit_code, 0) << smooth.output;
  const auto rough = run_command(k_exe + " run" + args + " --set sph.manning_n=0.01 --set sph.manning_raster=" +
                                 quoted(dir / "rough.tif") + " --out " + quoted(dir / "rough"));
  ASSERT_EQ(rough.exit_code, 0) << rough.output;
  // Mean of the maximum speed over the cells that were wet in both runs [m/s].
  const auto v_smooth = band_values(dir / "smooth" / "max_speed.tif");
  const auto v_rough = band_values(dir / "rough" / "max_speed.tif");
  ASSERT_EQ(v_smooth.size(), v_rough.size());
  double sum_smooth = 0, sum_rough = 0;
  int wet = 0;
  for (std::size_t i = 0; i < v_smooth.size(); ++i)
    if (v_smooth[i] > 0 && v_rough[i] > 0) {  // wet in both; nodata (-9999) and dry (0) left out
      sum_smooth += v_smooth[i];
      sum_rough += v_rough[i];
      ++wet;
    }
  ASSERT_GT(wet, 20) << "the storm must wet the valley in both runs";
  std::cout << "mean max speed over " << wet << " cells: smooth raster " << sum_smooth / wet << " m/s, rough raster "
            << sum_rough / wet << " m/s\n";
  EXPECT_GT(sum_smooth, 1.5 * sum_rough) << "n = 0.01 against n = 0.3, from the raster";
  // Both runs balance their water exactly.
  for (const char* run : {"smooth", "rough"}) {
    const auto summary = nlohmann::json::parse(read_text(dir / run / "summary.json"));
    EXPECT_EQ(summary["volume_m3"]["error"].get<double>(), 0.0) << run;
  }
}

TEST(Run, AStormSmallerThanAParticlePerCellIsWarnedAndHeldInTheRemainders) {
  // The 3D engine: 10 mm of rain on 8 m cells at s = 2 m (one particle = 125 mm over a cell): no cell
  // makes a particle.
  TempDir dir("run_small_storm");
  const auto& dem = k_valley;
  const auto r = run_command(k_exe + " run --dem " + quoted(dem) + " --out " + quoted(dir / "out") +
                             " --set run.engine=sph3d --rain-mm-h 100 --rain-hours 0.1 --end-hours 0.11 --output-every-s 120 --spacing-m 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("make less than one particle per DEM cell"), std::string::npos) << r.output;
  const auto summary = nlohmann::json::parse(read_text(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["particles"]["born"].get<long long>(), 0);
  const auto& v = summary["volume_m3"];
  EXPECT_GT(v["rain_in"].get<double>(), 100.0) << "the storm fell";
  EXPECT_EQ(v["counter_remainder"].get<double>(), v["rain_in"].get<double>()) << "all of it waits in the remainders";
  EXPECT_EQ(v["error"].get<double>(), 0.0);
}

TEST(Run, TheShallowEngineTakesASmallStormAsMass) {
  // The same 10 mm with the shallow-water engine: rain is mass, so it all flows but for at most one birth
  // volume (1 mm over a cell) per dry cell, and the depth map holds the particles' water.
  TempDir dir("run_small_storm_shallow");
  const auto& dem = k_valley;
  const auto r = run_command(k_exe + " run --dem " + quoted(dem) + " --out " + quoted(dir / "out") +
                             " --rain-mm-h 100 --rain-hours 0.1 --end-hours 0.11");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("run.output_every_s not set"), std::string::npos) << "the output interval was fitted to the run: " << r.output;
  const auto summary = nlohmann::json::parse(read_text(dir / "out" / "summary.json"));
  EXPECT_EQ(summary["engine"].get<std::string>(), "shallow");
  EXPECT_GT(summary["particles"]["born"].get<long long>(), 100);
  const auto& v = summary["volume_m3"];
  const double cells = 48 * 36, birth_m3 = 0.001 * 8 * 8;
  EXPECT_LT(v["counter_remainder"].get<double>(), cells * birth_m3);
  EXPECT_GT(v["water_held"].get<double>() + v["outflow"].get<double>(), 0.9 * v["rain_in"].get<double>());
  EXPECT_EQ(v["error"].get<double>(), 0.0);
  EXPECT_NEAR(summary["depth_to_sph_volume_ratio"].get<double>(), 1.0, 0.02);
}

TEST(Run, TheScenarioAsRunRunsAgainFromAnotherFolder) {
  // A scenario with a path relative to its own folder, run from that folder's parent; the run's
  // scenario_as_run.toml, in the output folder, then runs again from elsewhere and gives the same water.
  TempDir dir("run_as_run_again");
  std::filesystem::create_directories(dir / "study");
  std::filesystem::copy_file(k_valley, dir / "study" / "valley.tif");
  {
    std::ofstream f(dir / "study" / "storm.toml");
    f << "[dem]\npath = \"valley.tif\"\n[rain]\nintensity_mm_h = 100\nhours = 0.05\n[run]\nend_hours = 0.06\nout = \"first\"\n";
  }
  const auto first = run_command("cd " + quoted(dir.path()) + " && " + k_exe + " run study/storm.toml");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const std::filesystem::path as_run = dir / "first" / "scenario_as_run.toml";
  ASSERT_TRUE(std::filesystem::exists(as_run)) << first.output;
  EXPECT_NE(read_text(as_run).find((dir / "study" / "valley.tif").lexically_normal().string()), std::string::npos)
      << "the DEM's path as run, absolute:\n" << read_text(as_run);
  const auto again = run_command("cd " + quoted(dir / "study") + " && " + k_exe + " run " + quoted(as_run) + " --out " + quoted(dir / "again"));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const auto a = nlohmann::json::parse(read_text(dir / "first" / "summary.json"));
  const auto b = nlohmann::json::parse(read_text(dir / "again" / "summary.json"));
  EXPECT_EQ(a["volume_m3"]["water_held"].get<double>(), b["volume_m3"]["water_held"].get<double>()) << "deterministic, same scenario";
  EXPECT_GT(a["volume_m3"]["water_held"].get<double>(), 0.0);
}

TEST(Run, ARunStartedWithARelativeDemPathResumesFromAnotherFolder) {
  // --dem relative to the folder the command runs in; cut at a simulated time; --resume from elsewhere.
  TempDir dir("run_relative_resume");
  std::filesystem::create_directories(dir / "study");
  std::filesystem::copy_file(k_valley, dir / "study" / "valley.tif");
  const auto cut = run_command("cd " + quoted(dir.path()) + " && " + k_exe +
                               " run --dem study/valley.tif --rain-mm-h 100 --rain-hours 0.05 --end-hours 0.1 --stop-at-s 120 --out cut");
  ASSERT_EQ(cut.exit_code, 130) << cut.output;
  EXPECT_NE(read_text(dir / "cut" / "scenario_as_run.toml").find((dir / "study" / "valley.tif").lexically_normal().string()), std::string::npos)
      << "the DEM's path as run, absolute:\n" << read_text(dir / "cut" / "scenario_as_run.toml");
  const auto resumed = run_command("cd " + quoted(dir / "study") + " && " + k_exe + " run --resume " + quoted(dir / "cut"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  const auto summary = nlohmann::json::parse(read_text(dir / "cut" / "summary.json"));
  EXPECT_GT(summary["volume_m3"]["water_held"].get<double>(), 0.0);
}

TEST(Run, AFolderThatALiveRunHoldsIsRefusedAndAStaleLockTakenOver) {
  // The lock a run keeps in its output folder: "pid start_ticks host" (0: start unknown). No run is
  // raced here: a live holder is this test's own process, a dead one a shell that has exited.
  TempDir dir("run_folder_lock");
  char host[256] = {};
  ASSERT_EQ(gethostname(host, sizeof host - 1), 0);
  const std::string args = " run --dem " + quoted(k_valley) + " --rain-mm-h 100 --rain-hours 0.05 --end-hours 0.1";
  auto write_lock = [](const std::filesystem::path& folder, const std::string& record) {
    std::filesystem::create_directories(folder);
    std::ofstream(folder / ".rainflood.lock") << record;
  };
  // Held by a live process on this host, and by a process on another host: refused, nothing written.
  const std::string live = std::to_string(getpid()) + " 0 " + host + "\n";
  write_lock(dir / "live", live);
  const auto refused = run_command(k_exe + args + " --out " + quoted(dir / "live"));
  EXPECT_NE(refused.exit_code, 0) << refused.output;
  EXPECT_NE(refused.output.find("a live rainflood run (process " + std::to_string(getpid()) + ") writes into it"), std::string::npos)
      << refused.output;
  EXPECT_EQ(read_text(dir / "live" / ".rainflood.lock"), live) << "the holder's lock is left as it was";
  EXPECT_FALSE(std::filesystem::exists(dir / "live" / "scenario_as_run.toml"));
  write_lock(dir / "elsewhere", "4242 0 some-other-host\n");
  const auto remote = run_command(k_exe + args + " --out " + quoted(dir / "elsewhere"));
  EXPECT_NE(remote.exit_code, 0) << remote.output;
  EXPECT_NE(remote.output.find("process 4242 on host some-other-host holds it"), std::string::npos) << remote.output;
  // Left by a process that has ended: taken over with a note; the lock goes when the run is cut and
  // when the resumed run ends.
  const auto shell = run_command("echo $$");
  ASSERT_EQ(shell.exit_code, 0);
  const std::string dead_pid = shell.output.substr(0, shell.output.find_first_of("\r\n"));
  write_lock(dir / "stale", dead_pid + " 0 " + host + "\n");
  const auto cut = run_command(k_exe + args + " --stop-at-s 120 --out " + quoted(dir / "stale"));
  ASSERT_EQ(cut.exit_code, 130) << cut.output;
  EXPECT_NE(cut.output.find("was left by process " + dead_pid + ", which no longer runs; taking it over"), std::string::npos) << cut.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "stale" / ".rainflood.lock")) << "a cut run lets its folder go";
  const auto resumed = run_command(k_exe + " run --resume " + quoted(dir / "stale"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(resumed.output.find("taking it over"), std::string::npos) << resumed.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "stale" / ".rainflood.lock"));
}

TEST(Run, AFullDiskEndsWithAOneLineErrorAndNoHalfWrittenProduct) {
  // The disk fills at some point of the run: a file size limit (ulimit -f, in KiB) with SIGXFSZ ignored
  // makes every write past it fail with EFBIG, as a full disk's fail with ENOSPC. Limits from below the
  // first file to above the largest: the run either finishes or ends with one error line that gives
  // the system's reason, never a crash, and every file under a product's name reads back whole.
  TempDir dir("run_full_disk");
  int failed = 0;
  for (const int limit_kib : {20, 40, 60, 140, 4000}) {
    SCOPED_TRACE("ulimit -f " + std::to_string(limit_kib));
    const auto out = dir / ("limit_" + std::to_string(limit_kib));
    const auto r = run_command("bash -c \"trap '' XFSZ; ulimit -f " + std::to_string(limit_kib) + "; exec " + k_exe + " run --dem " +
                               quoted(k_valley) + " --rain-mm-h 100 --rain-hours 0.05 --end-hours 0.1 --out " + quoted(out) + "\"");
    ASSERT_GE(r.exit_code, 0) << r.output;
    EXPECT_LE(r.exit_code, 3) << "an error, not a crash:\n" << r.output;
    if (r.exit_code != 0) {
      ++failed;
      std::size_t lines = 0;
      for (std::size_t at = r.output.find("rainflood: error: "); at != std::string::npos; at = r.output.find("rainflood: error: ", at + 1)) ++lines;
      EXPECT_EQ(lines, 1u) << r.output;
      EXPECT_NE(r.output.find("(File too large)"), std::string::npos) << "the system's reason:\n" << r.output;
    }
    for (const auto& entry : std::filesystem::directory_iterator(out)) {
      const std::string name = entry.path().filename().string();
      SCOPED_TRACE(name);
      EXPECT_EQ(name.find(".part-"), std::string::npos) << "no temporary file left";
      const std::string ext = entry.path().extension().string();
      if (ext == ".tif") {
        EXPECT_FALSE(band_values(entry.path()).empty()) << "GDAL reads it whole";
      } else if (ext == ".nc") {
        EXPECT_FALSE(band_values("NETCDF:\"" + entry.path().string() + "\":elevation").empty()) << "GDAL reads flood.nc";
      } else if (ext == ".json") {
        EXPECT_TRUE(nlohmann::json::accept(read_text(entry.path())));
      }
    }
    if (r.exit_code == 0) {
      EXPECT_TRUE(std::filesystem::exists(out / "summary.json")) << r.output;
    }
  }
  EXPECT_GE(failed, 3) << "the small limits stop the run";
}

TEST(Run, ARegionalDemOf1KmCellsRunsOnTheShallowEngine) {
  // 100 x 100 cells of 1 km (a regional DEM the 3D engine refuses: it would need about 97 GiB at its
  // default spacing): the shallow-water engine runs the peers' storm for 3 h.
  TempDir dir("run_1km");
  {
    std::ofstream asc(dir / "regional.asc");
    asc << "ncols 100\nnrows 100\nxllcorner 400000\nyllcorner 4900000\ncellsize 1000\nNODATA_value -9999\n";
    for (int iy = 0; iy < 100; ++iy) {
      for (int ix = 0; ix < 100; ++ix)
        asc << 300 + 2.0 * ix - 1.0 * iy + 40 * std::sin(ix / 9.0) * std::cos(iy / 7.0) - 60 * std::exp(-(iy - 50) * (iy - 50) / 128.0)
            << (ix + 1 < 100 ? " " : "\n");
    }
  }
  const std::string dem = quoted(dir / "regional.asc") + " --crs EPSG:32633";
  const auto refused = run_command(k_exe + " run --dem " + dem + " --set run.engine=sph3d --out " + quoted(dir / "sph3d"));
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("for a run at the default particle spacing"), std::string::npos) << refused.output;
  const auto r = run_command(k_exe + " run --dem " + dem + " --rain-mm-h 50 --rain-hours 1 --end-hours 3 --set sph.edges=closed"
                             " --set sph.nodata=closed --set sph.manning_n=0.035 --set run.rain_dt_s=5 --out " + quoted(dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto summary = nlohmann::json::parse(read_text(dir / "out" / "summary.json"));
  const auto& v = summary["volume_m3"];
  EXPECT_NEAR(v["rain_in"].get<double>(), 0.05 * 1e4 * 1e6, 0.001 * 0.05 * 1e10) << "50 mm over 1e4 cells of 1 km2";
  EXPECT_EQ(v["error"].get<double>(), 0.0);
  EXPECT_EQ(v["outflow"].get<double>(), 0.0) << "closed";
  std::printf("1 km DEM: %.0f s simulated in %.1f s wall, %lld particles at the end\n", summary["simulated_time_s"].get<double>(),
              summary["wall_time_s"].get<double>(), summary["particles"]["now"].get<long long>());
}

TEST(Run, TheDemSizeCheckUsesTheScenariosShallowResolution) {
  // The town (512 x 512 cells of 2 m) with every cell wet: about 58 MiB at the DEM cell, about 20 MiB
  // with particles 20 m apart. A 32 MiB limit refuses the first and lets the second through.
  TempDir dir("run_size_check");
  const auto town = std::filesystem::path(RAINFLOOD_SAMPLE_DEMS_DIR) / "town_utm33n_2m.tif";
  const std::string common = " --dem " + quoted(town) + " --rain-mm-h 10 --rain-hours 0.01 --end-hours 0.01 --set run.rain_dt_s=10"
                             " --set run.memory_limit_gib=0.03125";
  const auto refused = run_command(k_exe + " run" + common + " --out " + quoted(dir / "fine"));
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("every cell wet (shallow.resolution_m = the DEM cell)"), std::string::npos) << refused.output;
  const auto coarse = run_command(k_exe + " run" + common + " --set shallow.resolution_m=20 --out " + quoted(dir / "coarse"));
  EXPECT_EQ(coarse.exit_code, 0) << coarse.output;
}

TEST(Run, WithNoArgumentsPrintsAShortUsage) {
  const auto r = run_command(k_exe + " run");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("usage: rainflood run SCENARIO.toml"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("example: rainflood run sample_dems/demo.toml"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("error"), std::string::npos) << "a usage, not an error about a missing key: " << r.output;
}

TEST(Run, BadScenariosGetOneLineErrors) {
  TempDir dir("run_bad");
  const auto& dem = k_valley;
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {" --dem " + quoted(dem) + " --end-hours -1", "run.end_hours = -1: expected > 0 and <= 720 [h]"},
      {" --dem " + quoted(dem) + " --set sph.manning_n=3", "sph.manning_n = 3: expected >= 0 and <= 1"},
      {" --dem " + quoted(dem) + " --set run.backend=gpu", "run.backend = \"gpu\": expected auto | cpu | cuda"},
      {" --dem " + quoted(dem) + " --set rain.intensity_mm_h=lots", "rain.intensity_mm_h = 'lots': expected a number"},
      {" --dem " + quoted(dem) + " --set run.end_hourz=1", "unknown parameter 'run.end_hourz'"},
      {" " + quoted(write("unknown.toml", "[run]\nend_hour = 1\n")) + " --dem " + quoted(dem), "unknown key 'run.end_hour'"},
      {" " + quoted(write("section.toml", "[runs]\nend_hours = 1\n")), "unknown key 'runs.end_hours'"},
      {" " + quoted(write("type.toml", "[run]\nend_hours = \"two\"\n")) + " --dem " + quoted(dem), "run.end_hours = \"two\": expected a number"},
      {" " + quoted(write("syntax.toml", "[run\nend_hours = 1\n")), "syntax.toml line 1"},
      {" " + quoted(dir / "missing.toml"), "missing.toml: no such scenario file"},
      {" --end-hours 1", "dem.path is not set"},
      {" --dem " + quoted(dir / "nowhere.tif"), "nowhere.tif"},
      {" --dem " + quoted(dem) + " --hyetograph " + quoted(dir / "none.csv"), "none.csv': cannot open the file"},
      {" --dem " + quoted(dem) + " --set sph.manning_raster=" + quoted(dir / "no_roughness.tif"), "sph.manning_raster: '"},
      {" " + quoted(write("inflow.toml", "[[inflow]]\nname = \"creek\"\nx = 500100\ny = 5199900\nhydrograph = \"q.csv\"\n")) +
           " --dem " + quoted(dem),
       "q.csv': cannot open the file"},
      {" " + quoted(write("outside.toml", "[[inflow]]\nname = \"creek\"\nx = 1\ny = 2\nhydrograph = \"q.csv\"\n")) + " --dem " + quoted(dem),
       "inflow 'creek': (1, 2) lies outside the DEM"},
      {" --resume " + quoted(dir / "never_ran"), "scenario_as_run.toml: no such scenario file"},
      {" --dem " + quoted(dem) + " --set run.engine=sph3d --spacing-m 0.002 --rain-mm-h 500 --rain-hours 10 --set run.memory_limit_gib=1",
       "sph.spacing_m = 0.002 m: the storm's"},
      {" --dem " + quoted(dem) + " --set run.engine=swe", "run.engine = \"swe\": expected shallow | sph3d"},
      {" --dem " + quoted(dem) + " --set sph.manning_n=-0.1", "sph.manning_n = -0.1: expected >= 0 and <= 1"},
      {" --dem " + quoted(dem) + " --set shallow.resolution_m=0.001 --set run.memory_limit_gib=1",
       "every cell wet (shallow.resolution_m = 0.001 m), but only 1.00 GiB of memory is available; expected a coarser "
       "shallow.resolution_m"},
      {" --dem " + quoted(dem) + " --set shallow.cfl=0", "shallow.cfl = 0: expected >= 0.01 and <= 1"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const auto r = run_command(k_exe + " run" + c.args + " --out " + quoted(dir / "out"));
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "out" / "summary.json"));
  }
}

TEST(Run, HelpListsEveryRegistryParameter) {
  const auto r = run_command(k_exe + " run --help");
  ASSERT_EQ(r.exit_code, 0);
  for (const char* key : {"run.end_hours", "rain.intensity_mm_h", "sph.spacing_m", "sph.manning_n", "carpet.cells_per_dem_cell",
                          "products.arrival_threshold_m"})
    EXPECT_NE(r.output.find(key), std::string::npos) << key;
}

TEST(Run, ScenarioReferenceInDocsMatchesTheRegistry) {
  const auto r = run_command(k_exe + " scenario-doc");
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(read_text(std::filesystem::path(RAINFLOOD_TESTS_DIR) / "../docs/scenario.md"), r.output)
      << "regenerate it: rainflood scenario-doc > docs/scenario.md";
}
