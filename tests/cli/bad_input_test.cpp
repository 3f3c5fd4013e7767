// Every bad DEM and bad value gets one clear line naming the file or key, a non-zero exit code,
// and no output file.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "gis/gis_test_util.hpp"

using namespace rainflood;
using test_support::TempDir;

namespace {

const std::filesystem::path k_mongon = std::filesystem::path(RAINFLOOD_SHARED_DEMS_DIR) / "mongon_peru_aster_30m.tif";

/// Writes a GeoTIFF through the GDAL API with the given geotransform, CRS and fill.
void write_tif(const std::filesystem::path& p, int nx, int ny, const double gt[6], int epsg, float fill,
               int bands = 1, bool with_nodata = true) {
  GDALAllRegister();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDatasetUniquePtr ds(drv->Create(p.c_str(), nx, ny, bands, GDT_Float32, nullptr));
  ds->SetGeoTransform(const_cast<double*>(gt));
  if (epsg) {
    OGRSpatialReference srs;
    srs.importFromEPSG(epsg);
    ds->SetSpatialRef(&srs);
  }
  std::vector<float> v(static_cast<size_t>(nx) * ny, fill);
  for (int b = 1; b <= bands; ++b) {
    if (with_nodata) ds->GetRasterBand(b)->SetNoDataValue(-9999.0);
    if (ds->GetRasterBand(b)->RasterIO(GF_Write, 0, 0, nx, ny, v.data(), nx, ny, GDT_Float32, 0, 0) != CE_None) std::abort();
  }
}

void set_cell(const std::filesystem::path& p, int ix, int iy, float value) {
  GDALDatasetUniquePtr ds(GDALDataset::Open(p.c_str(), GDAL_OF_RASTER | GDAL_OF_UPDATE));
  if (ds->GetRasterBand(1)->RasterIO(GF_Write, ix, iy, 1, 1, &value, 1, 1, GDT_Float32, 0, 0) != CE_None) std::abort();
}

const double k_gt[6] = {500000.0, 10.0, 0.0, 5200000.0, 0.0, -10.0};

struct Expect {
  int exit_code;
  std::string text;
};

/// Runs `rainflood export DEM --out OUT` and checks the message, the code and that OUT stays empty.
void expect_refused(const std::filesystem::path& dem, const Expect& e, const std::string& extra = "") {
  TempDir out("refused");
  const auto r = test_support::run_command(std::string(RAINFLOOD_EXE) + " export " + test_support::quoted(dem) + " --out " +
                                      test_support::quoted(out.path() / "o") + " " + extra);
  EXPECT_EQ(r.exit_code, e.exit_code) << r.output;
  EXPECT_NE(r.output.find(e.text), std::string::npos) << "expected '" << e.text << "' in: " << r.output;
  EXPECT_NE(r.output.find(dem.filename().string()), std::string::npos) << "the message must name the file: " << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
  EXPECT_FALSE(std::filesystem::exists(out.path() / "o")) << "no output for a refused input";
}

}  // namespace

TEST(BadDem, MissingFile) { expect_refused("/nonexistent/folder/dem.tif", {2, "no such file"}); }

TEST(BadDem, NotARaster) {
  TempDir d("bad");
  std::ofstream(d / "notes.tif") << "this is not a raster\n";
  expect_refused(d / "notes.tif", {2, "not a raster GDAL can open"});
}

TEST(BadDem, TruncatedFile) {
  TempDir d("bad");
  // An uncompressed GeoTIFF cut in half: the header opens, the cells cannot be read.
  double gt[6] = {500000.0, 10.0, 0.0, 5200000.0, 0.0, -10.0};
  write_tif(d / "full.tif", 256, 256, gt, 32633, 100.0f);
  const auto size = std::filesystem::file_size(d / "full.tif");
  std::filesystem::copy_file(d / "full.tif", d / "truncated.tif");
  std::filesystem::resize_file(d / "truncated.tif", size / 2);
  expect_refused(d / "truncated.tif", {2, "truncated or corrupt"});
}

TEST(BadDem, RotatedGeotransform) {
  TempDir d("bad");
  const double gt[6] = {500000.0, 10.0, 0.5, 5200000.0, 0.3, -10.0};
  write_tif(d / "rotated.tif", 20, 20, gt, 32633, 100.0f);
  expect_refused(d / "rotated.tif", {2, "rotated or sheared"});
}

TEST(BadDem, NoCrsUnlessGiven) {
  TempDir d("bad");
  write_tif(d / "nocrs.tif", 20, 20, k_gt, 0, 100.0f);
  expect_refused(d / "nocrs.tif", {2, "has no CRS; give one with --crs"});
  TempDir out("nocrs_ok");
  const auto r = test_support::run_command(std::string(RAINFLOOD_EXE) + " info " + test_support::quoted(d / "nocrs.tif") +
                                      " --crs EPSG:32633");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("EPSG:32633"), std::string::npos) << r.output;
  const auto bad = test_support::run_command(std::string(RAINFLOOD_EXE) + " info " + test_support::quoted(d / "nocrs.tif") +
                                        " --crs EPSG:99999999");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--crs"), std::string::npos) << bad.output;
}

TEST(BadDem, AllNodata) {
  TempDir d("bad");
  write_tif(d / "empty.tif", 20, 20, k_gt, 32633, -9999.0f);
  expect_refused(d / "empty.tif", {2, "every cell is nodata"});
}

TEST(BadDem, NanAndInfElevations) {
  TempDir d("bad");
  write_tif(d / "nan.tif", 20, 20, k_gt, 32633, 100.0f);
  set_cell(d / "nan.tif", 3, 4, std::nanf(""));
  expect_refused(d / "nan.tif", {2, "NaN or infinite elevations (first at column 3, row 4)"});
  write_tif(d / "inf.tif", 20, 20, k_gt, 32633, 100.0f);
  set_cell(d / "inf.tif", 7, 1, INFINITY);
  expect_refused(d / "inf.tif", {2, "NaN or infinite"});
}

TEST(BadDem, ElevationOutOfRange) {
  TempDir d("bad");
  write_tif(d / "high.tif", 20, 20, k_gt, 32633, 100.0f);
  set_cell(d / "high.tif", 2, 9, 12000.0f);
  expect_refused(d / "high.tif", {2, "elevation 12000 m at column 2, row 9 is outside -500..9000 m"});
  write_tif(d / "undeclared_nodata.tif", 20, 20, k_gt, 32633, 100.0f, 1, false);
  set_cell(d / "undeclared_nodata.tif", 0, 0, -32768.0f);
  expect_refused(d / "undeclared_nodata.tif", {2, "outside -500..9000 m"});
}

TEST(BadDem, TooLargeForMemory) {
  RAINFLOOD_NEEDS_SHARED("dems/mongon_peru_aster_30m.tif");
  TempDir d("bad");
  // A VRT that declares 300000 x 300000 cells over a small real file: only the header is read.
  std::ofstream(d / "huge.vrt") << "<VRTDataset rasterXSize=\"300000\" rasterYSize=\"300000\">\n"
                                << "<SRS>EPSG:32717</SRS><GeoTransform>794599.1, 1.0, 0, 8935384.3, 0, -1.0</GeoTransform>\n"
                                << "<VRTRasterBand dataType=\"Float32\" band=\"1\"><SimpleSource><SourceFilename>"
                                << k_mongon.string() << "</SourceFilename><SourceBand>1</SourceBand></SimpleSource>"
                                << "</VRTRasterBand></VRTDataset>\n";
  expect_refused(d / "huge.vrt", {2, "of memory is available"});
  expect_refused(k_mongon, {2, "of memory is available"}, "--memory-limit-gib 0.01");
}

TEST(BadDem, SeveralBands) {
  TempDir d("bad");
  write_tif(d / "rgb.tif", 20, 20, k_gt, 32633, 100.0f, 3);
  expect_refused(d / "rgb.tif", {2, "has 3 bands; expected a single-band"});
}

TEST(BadValue, BackendAndRainValues) {
  TempDir out("badvalue");
  const std::string exe = RAINFLOOD_EXE;
  const std::string dem = test_support::quoted(std::filesystem::path(RAINFLOOD_SAMPLE_DEMS_DIR) / "valley_utm33n_8m_small.tif");
  auto r = test_support::run_command(exe + " rain " + dem + " --backend gpu --out " + test_support::quoted(out / "a"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--backend = 'gpu': expected cpu, cuda or auto"), std::string::npos) << r.output;
  r = test_support::run_command(exe + " rain " + dem + " --rain-mm-h -5 --out " + test_support::quoted(out / "b"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--rain-mm-h = -5: expected 0..500 mm/h"), std::string::npos) << r.output;
  std::ofstream(out / "h.csv") << "time_s,intensity_mm_h\n0,10\n600,20\n300,0\n";
  r = test_support::run_command(exe + " rain " + dem + " --hyetograph " + test_support::quoted(out / "h.csv") + " --out " +
                           test_support::quoted(out / "c"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("h.csv"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("strictly increasing"), std::string::npos) << r.output;
  for (const char* sub : {"a", "b", "c"}) EXPECT_FALSE(std::filesystem::exists(out / sub)) << sub;
}

TEST(BadValue, CudaWhereThereIsNone) {
  const auto version = test_support::run_command(std::string(RAINFLOOD_EXE) + " --version");
  if (version.output.find("gpu: none") == std::string::npos) GTEST_SKIP() << "this machine has a GPU";
  TempDir out("nocuda");
  const std::string dem = test_support::quoted(std::filesystem::path(RAINFLOOD_SAMPLE_DEMS_DIR) / "valley_utm33n_8m_small.tif");
  const auto r = test_support::run_command(std::string(RAINFLOOD_EXE) + " rain " + dem + " --backend cuda --out " +
                                      test_support::quoted(out / "a"));
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("--backend cuda"), std::string::npos) << r.output;
}
