// The writers as a GIS user's tools see them: gdalinfo for the COG, the netCDF C API after every
// append, and python3-xarray for the time series.
#include <gtest/gtest.h>
#include <netcdf.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "gis/crs.hpp"
#include "gis/geotiff_writer.hpp"
#include "gis/gis_test_util.hpp"
#include "gis/netcdf_writer.hpp"
#include "gis/provenance.hpp"

using namespace rainflood;
using test_support::TempDir;

namespace {

core::GeoGrid utm_grid(int nx, int ny) {
  core::GeoGrid g;
  g.nx = nx;
  g.ny = ny;
  g.gt = {500000.0, 2.0, 0.0, 5200000.0, 0.0, -2.0};
  g.crs_wkt = gis::crs_wkt_from_epsg(32633);
  return g;
}

core::Grid<float> ramp(int nx, int ny, float scale) {
  core::Grid<float> z(nx, ny);
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) z.at(ix, iy) = scale * static_cast<float>(ix + 2 * iy);
  z.at(0, 0) = std::nanf("");
  return z;
}

bool has_partial_files(const std::filesystem::path& dir) {
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().filename().string().find(".part-") != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(GeoTiffWriter, IsACloudOptimizedGeoTiffWithProvenance) {
  TempDir dir("cog");
  const auto g = utm_grid(300, 200);
  const auto path = dir / "max_depth.tif";
  gis::write_geotiff(path, ramp(300, 200, 0.01f), g, {-9999.0, "maximum depth", "m", gis::provenance_line("rainflood test")});
  EXPECT_FALSE(has_partial_files(dir.path()));
  const auto r = test_support::run_command("gdalinfo -json -mdd all " + test_support::quoted(path));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  const auto& image = j["metadata"]["IMAGE_STRUCTURE"];
  EXPECT_EQ(image.value("LAYOUT", ""), "COG");
  EXPECT_EQ(image.value("COMPRESSION", ""), "DEFLATE");
  EXPECT_EQ(image.value("PREDICTOR", ""), "3") << "floating-point predictor";
  EXPECT_NE(j["metadata"][""].value("RAINFLOOD_HISTORY", "").find("rainflood test"), std::string::npos);
  EXPECT_EQ(j["bands"][0]["noDataValue"].get<double>(), -9999.0);
  EXPECT_EQ(j["bands"][0].value("unit", ""), "m");
  EXPECT_NE(j["coordinateSystem"]["wkt"].get<std::string>().find("UTM zone 33N"), std::string::npos);
  // The NaN cell became nodata.
  const auto ds = test_support::gdal_open(path);
  float corner = 0;
  ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, 1, 1, &corner, 1, 1, GDT_Float32, 0, 0), CE_None);
  EXPECT_EQ(corner, -9999.0f);
}

TEST(GeoTiffWriter, FailureLeavesNoFile) {
  TempDir dir("cogfail");
  const auto g = utm_grid(10, 10);
  EXPECT_THROW(gis::write_geotiff(dir / "a.tif", ramp(5, 5, 1.0f), g, {}), IoError);
  EXPECT_THROW(gis::write_geotiff(dir / "missing_folder" / "a.tif", ramp(10, 10, 1.0f), g, {}), IoError);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(NetcdfWriter, ValidCfAfterEveryAppend) {
  TempDir dir("nc");
  const auto g = utm_grid(40, 30);
  const auto path = dir / "flood.nc";
  gis::NetcdfSeriesWriter w(path, g,
                            {{"depth", "water depth", "m", "", true}, {"speed", "flow speed", "m s-1", "", true}},
                            {"2026-12-13T00:00:00Z", "test run", gis::provenance_line("rainflood run x.toml"), -9999.0f});
  for (int k = 0; k < 3; ++k) {
    const auto depth = ramp(40, 30, 0.001f * static_cast<float>(k + 1));
    const auto speed = ramp(40, 30, 0.01f);
    w.append(600.0 * (k + 1), {&depth, &speed});
    int nc = -1;
    ASSERT_EQ(nc_open(path.c_str(), NC_NOWRITE, &nc), NC_NOERR) << "unreadable after append " << k;
    int dim_t = -1;
    size_t nt = 0;
    nc_inq_dimid(nc, "time", &dim_t);
    nc_inq_dimlen(nc, dim_t, &nt);
    EXPECT_EQ(nt, static_cast<size_t>(k + 1));
    int var = -1;
    ASSERT_EQ(nc_inq_varid(nc, "depth", &var), NC_NOERR);
    int shuffle = 0, deflate = 0, level = 0;
    nc_inq_var_deflate(nc, var, &shuffle, &deflate, &level);
    EXPECT_TRUE(deflate);
    int storage = 0;
    size_t chunks[3] = {0, 0, 0};
    nc_inq_var_chunking(nc, var, &storage, chunks);
    EXPECT_EQ(chunks[0], 1u);
    EXPECT_EQ(chunks[1], 30u);
    EXPECT_EQ(chunks[2], 40u);
    char text[256] = {};
    nc_get_att_text(nc, var, "grid_mapping", text);
    EXPECT_STREQ(text, "crs");
    int crs = -1;
    ASSERT_EQ(nc_inq_varid(nc, "crs", &crs), NC_NOERR);
    char mapping[64] = {};
    nc_get_att_text(nc, crs, "grid_mapping_name", mapping);
    EXPECT_STREQ(mapping, "transverse_mercator");
    double cm = 0;
    nc_get_att_double(nc, crs, "longitude_of_central_meridian", &cm);
    EXPECT_DOUBLE_EQ(cm, 15.0);
    char conventions[32] = {};
    nc_get_att_text(nc, NC_GLOBAL, "Conventions", conventions);
    EXPECT_STREQ(conventions, "CF-1.8");
    nc_close(nc);
  }
  EXPECT_THROW(w.append(600.0, {}), IoError) << "time must increase";
  EXPECT_FALSE(has_partial_files(dir.path()));

  // xarray, as a GIS user's client opens it.
  const auto r = test_support::run_command(std::string(RAINFLOOD_PYTHON) + " " + RAINFLOOD_TESTS_DIR +
                                      "/gis/check_netcdf_xarray.py " + test_support::quoted(path) +
                                      " --times 600,1200,1800 --start 2026-12-13T00:00:00 --vars depth,speed --epsg 32633");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(NetcdfWriter, GeographicGridUsesLatitudeLongitude) {
  TempDir dir("ncgeo");
  core::GeoGrid g;
  g.nx = 20;
  g.ny = 10;
  g.gt = {-79.0, 0.001, 0.0, 36.0, 0.0, -0.001};
  g.crs_wkt = gis::crs_wkt_from_epsg(4326);
  const auto path = dir / "geo.nc";
  gis::NetcdfSeriesWriter w(path, g, {{"depth", "water depth", "m", "", true}}, {"2026-12-13T00:00:00Z", "t", "h", -9999.0f});
  const auto depth = ramp(20, 10, 1.0f);
  w.append(60.0, {&depth});
  const auto r = test_support::run_command(std::string(RAINFLOOD_PYTHON) + " " + RAINFLOOD_TESTS_DIR +
                                      "/gis/check_netcdf_xarray.py " + test_support::quoted(path) +
                                      " --times 60 --start 2026-12-13T00:00:00 --vars depth --epsg 4326");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}
