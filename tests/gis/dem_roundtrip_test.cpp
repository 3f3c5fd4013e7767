// Every real and sample DEM through both writers, read back by GDAL's API and by the netCDF C API:
// values, nodata, CRS (OSRIsSame) and geotransform (1e-9).
#include <gtest/gtest.h>
#include <netcdf.h>

#include <cmath>

#include "gis/dem_reader.hpp"
#include "gis/geotiff_writer.hpp"
#include "gis/gis_test_util.hpp"
#include "gis/netcdf_writer.hpp"
#include "gis/provenance.hpp"

using namespace rainflood;
using test_support::TempDir;

namespace {

std::vector<std::string> all_dems() {
  std::vector<std::string> out;
  for (const char* dir : {RAINFLOOD_SHARED_DEMS_DIR, RAINFLOOD_SAMPLE_DEMS_DIR}) {
    std::error_code missing;  // a plain clone has no ../shared: its DEMs are simply not listed
    if (!std::filesystem::is_directory(dir, missing)) continue;
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".tif") out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string s = std::filesystem::path(info.param).stem().string();
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return s;
}

void nc_ok(int rc, const char* what) { ASSERT_EQ(rc, NC_NOERR) << what << ": " << nc_strerror(rc); }

bool same_value(float written, float expected, float nodata) {
  if (std::isnan(expected)) return written == nodata || std::isnan(written);
  return written == expected;
}

class DemRoundTrip : public ::testing::TestWithParam<std::string> {};

}  // namespace

TEST(DemFiles, SharedAndSampleDemsArePresent) {
  RAINFLOOD_NEEDS_SHARED("dems");
  EXPECT_GE(all_dems().size(), 7u);
}

TEST_P(DemRoundTrip, GeoTiffAndNetcdfReadBackIdentically) {
  const std::filesystem::path path = GetParam();
  const gis::Dem dem = gis::read_dem(path);
  const auto original = test_support::gdal_open(path);
  ASSERT_TRUE(original);
  const auto& grid = dem.info.grid;
  const double nodata = dem.info.nodata.value_or(-9999.0);
  const auto nodata_f = static_cast<float>(nodata);
  TempDir dir("roundtrip");

  // GeoTIFF (COG), read back with the GDAL API.
  const auto tif = dir / "dem.tif";
  gis::write_geotiff(tif, dem.elevation_on_input, grid, {nodata, "elevation", "m", gis::provenance_line("test")});
  const auto back = test_support::gdal_open(tif);
  ASSERT_TRUE(back);
  ASSERT_EQ(back->GetRasterXSize(), grid.nx);
  ASSERT_EQ(back->GetRasterYSize(), grid.ny);
  double gt[6];
  double gt_in[6];
  ASSERT_EQ(back->GetGeoTransform(gt), CE_None);
  ASSERT_EQ(original->GetGeoTransform(gt_in), CE_None);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(gt[i], gt_in[i], 1e-9) << "geotransform term " << i;
  EXPECT_TRUE(test_support::same_srs(back->GetSpatialRef(), original->GetSpatialRef()));
  int has_nodata = 0;
  EXPECT_EQ(back->GetRasterBand(1)->GetNoDataValue(&has_nodata), nodata);
  EXPECT_TRUE(has_nodata);
  std::vector<float> values(static_cast<size_t>(grid.nx) * grid.ny);
  ASSERT_EQ(back->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, grid.nx, grid.ny, values.data(), grid.nx, grid.ny,
                                             GDT_Float32, 0, 0),
            CE_None);
  std::vector<float> raw(values.size());
  ASSERT_EQ(original->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, grid.nx, grid.ny, raw.data(), grid.nx, grid.ny,
                                                 GDT_Float32, 0, 0),
            CE_None);
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < values.size(); ++i) mismatches += values[i] != raw[i];
  EXPECT_EQ(mismatches, 0u) << "GeoTIFF cells differ from the input's";

  // CF-NetCDF, read back with the netCDF C API.
  const auto ncp = dir / "dem.nc";
  gis::NetcdfSeriesWriter writer(ncp, grid, {{"elevation", "terrain elevation", "m", "surface_altitude", false}},
                                 {"2026-01-01T00:00:00Z", "test", gis::provenance_line("test"), nodata_f});
  writer.write_static("elevation", dem.elevation_on_input);
  int nc = -1;
  nc_ok(nc_open(ncp.c_str(), NC_NOWRITE, &nc), "open");
  int dim_x = -1, dim_y = -1, var_x = -1, var_y = -1, var_z = -1, var_crs = -1;
  size_t nx = 0, ny = 0;
  nc_ok(nc_inq_dimid(nc, "x", &dim_x), "dim x");
  nc_ok(nc_inq_dimid(nc, "y", &dim_y), "dim y");
  nc_ok(nc_inq_dimlen(nc, dim_x, &nx), "len x");
  nc_ok(nc_inq_dimlen(nc, dim_y, &ny), "len y");
  ASSERT_EQ(nx, static_cast<size_t>(grid.nx));
  ASSERT_EQ(ny, static_cast<size_t>(grid.ny));
  nc_ok(nc_inq_varid(nc, "x", &var_x), "var x");
  nc_ok(nc_inq_varid(nc, "y", &var_y), "var y");
  nc_ok(nc_inq_varid(nc, "elevation", &var_z), "var elevation");
  nc_ok(nc_inq_varid(nc, "crs", &var_crs), "var crs");
  std::vector<double> xs(nx), ys(ny);
  nc_ok(nc_get_var_double(nc, var_x, xs.data()), "read x");
  nc_ok(nc_get_var_double(nc, var_y, ys.data()), "read y");
  const double dx = xs[1] - xs[0];
  const double dy = ys[1] - ys[0];
  EXPECT_NEAR(dx, gt_in[1], 1e-9);
  EXPECT_NEAR(dy, gt_in[5], 1e-9);
  EXPECT_NEAR(xs[0] - 0.5 * dx, gt_in[0], 1e-9 * std::max(1.0, std::abs(gt_in[0])));
  EXPECT_NEAR(ys[0] - 0.5 * dy, gt_in[3], 1e-9 * std::max(1.0, std::abs(gt_in[3])));
  size_t wkt_len = 0;
  nc_ok(nc_inq_attlen(nc, var_crs, "crs_wkt", &wkt_len), "crs_wkt length");
  std::string wkt(wkt_len, '\0');
  nc_ok(nc_get_att_text(nc, var_crs, "crs_wkt", wkt.data()), "crs_wkt");
  OGRSpatialReference from_nc;
  ASSERT_EQ(from_nc.importFromWkt(wkt.c_str()), OGRERR_NONE);
  EXPECT_TRUE(test_support::same_srs(&from_nc, original->GetSpatialRef()));
  std::vector<float> nc_values(nx * ny);
  nc_ok(nc_get_var_float(nc, var_z, nc_values.data()), "read elevation");
  float fill = 0;
  nc_ok(nc_get_att_float(nc, var_z, "_FillValue", &fill), "_FillValue");
  EXPECT_EQ(fill, nodata_f);
  mismatches = 0;
  for (std::size_t i = 0; i < nc_values.size(); ++i)
    mismatches += !same_value(nc_values[i], dem.elevation_on_input.data[i], nodata_f);
  EXPECT_EQ(mismatches, 0u) << "NetCDF cells differ from the input's";
  nc_close(nc);

  // GDAL's netCDF driver finds the same CRS and grid in our file.
  const auto via_gdal = test_support::gdal_open(ncp);
  ASSERT_TRUE(via_gdal);
  EXPECT_TRUE(test_support::same_srs(via_gdal->GetSpatialRef(), original->GetSpatialRef()));
  double gt_nc[6];
  ASSERT_EQ(via_gdal->GetGeoTransform(gt_nc), CE_None);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(gt_nc[i], gt_in[i], 1e-6 * std::max(1.0, std::abs(gt_in[i])));
}

INSTANTIATE_TEST_SUITE_P(Dems, DemRoundTrip, ::testing::ValuesIn(all_dems()), test_name);

TEST(DemFormats, AsciiGridVrtAndScaledIntegersReadAlike) {
  RAINFLOOD_NEEDS_SHARED("dems/mongon_peru_aster_30m.tif");
  TempDir dir("formats");
  const auto src = std::filesystem::path(RAINFLOOD_SHARED_DEMS_DIR) / "mongon_peru_aster_30m.tif";
  const gis::Dem reference = gis::read_dem(src);
  const auto original = test_support::gdal_open(src);
  // ESRI ASCII grid (with the CRS in its .prj) and a VRT over the GeoTIFF.
  for (const char* driver : {"AAIGrid", "VRT"}) {
    SCOPED_TRACE(driver);
    const auto out = dir / (std::string("dem.") + (std::string(driver) == "VRT" ? "vrt" : "asc"));
    GDALDatasetUniquePtr copy(GetGDALDriverManager()->GetDriverByName(driver)->CreateCopy(
        out.c_str(), original.get(), FALSE, nullptr, nullptr, nullptr));
    ASSERT_TRUE(copy);
    copy.reset();
    const gis::Dem dem = gis::read_dem(out);
    EXPECT_EQ(dem.info.grid.nx, reference.info.grid.nx);
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(dem.info.grid.gt[i], reference.info.grid.gt[i], 1e-6);
    double worst = 0;
    for (std::size_t i = 0; i < dem.elevation_on_input.size(); ++i)
      worst = std::max(worst, std::abs(static_cast<double>(dem.elevation_on_input.data[i]) - reference.elevation_on_input.data[i]));
    EXPECT_LT(worst, 1e-3);
  }
  // Int16 decimetres with scale 0.1 and offset 200 m: the reader applies both.
  GDALDatasetUniquePtr scaled(GetGDALDriverManager()->GetDriverByName("GTiff")->Create(
      (dir / "scaled.tif").c_str(), 4, 3, 1, GDT_Int16, nullptr));
  double gt[6] = {500000.0, 5.0, 0.0, 5200000.0, 0.0, -5.0};
  scaled->SetGeoTransform(gt);
  OGRSpatialReference utm;
  utm.importFromEPSG(32633);
  scaled->SetSpatialRef(&utm);
  std::vector<std::int16_t> dm = {0, 10, 25, -32768, 100, 200, 300, 400, 1, 2, 3, 4};
  GDALRasterBand* band = scaled->GetRasterBand(1);
  band->SetNoDataValue(-32768);
  band->SetScale(0.1);
  band->SetOffset(200.0);
  ASSERT_EQ(band->RasterIO(GF_Write, 0, 0, 4, 3, dm.data(), 4, 3, GDT_Int16, 0, 0), CE_None);
  scaled.reset();
  const gis::Dem dem = gis::read_dem(dir / "scaled.tif");
  EXPECT_FLOAT_EQ(dem.elevation_on_input.at(2, 0), 202.5f);
  EXPECT_FLOAT_EQ(dem.elevation_on_input.at(3, 1), 240.0f);
  EXPECT_TRUE(std::isnan(dem.elevation_on_input.at(3, 0)));
  EXPECT_EQ(dem.terrain.valid.at(3, 0), 0);
}
