// Gridded storms through gis/: a CF-NetCDF series in another CRS and a GeoTIFF list, resampled to
// the DEM's grid; and the errors for grids that cannot be used.
#include <gtest/gtest.h>
#include <netcdf.h>

#include <cmath>
#include <fstream>

#include "core/error.hpp"
#include "gis/crs.hpp"
#include "gis/dem_reader.hpp"
#include "gis/geotiff_writer.hpp"
#include "gis/gis_test_util.hpp"
#include "gis/netcdf_guard.hpp"
#include "gis/netcdf_writer.hpp"
#include "gis/storm_reader.hpp"

using namespace rainflood;
using test_support::TempDir;

namespace {

const std::filesystem::path k_valley = std::filesystem::path(RAINFLOOD_SAMPLE_DEMS_DIR) / "valley_utm33n_8m_small.tif";

/// A lon/lat grid [degrees] that covers the valley sample (UTM 33N near 15 E, 46.9 N) with a margin.
core::GeoGrid lonlat_cover(double fraction_east = 1.0) {
  core::GeoGrid g;
  g.crs_wkt = gis::crs_wkt_from_epsg(4326);
  double lon0 = 0, lat0 = 0, lon1 = 0, lat1 = 0;
  gis::to_lon_lat(gis::crs_wkt_from_epsg(32633), 500000.0 - 50, 5200000.0 + 50, lon0, lat1);
  gis::to_lon_lat(gis::crs_wkt_from_epsg(32633), 500000.0 + 48 * 8 + 50, 5200000.0 - 36 * 8 - 50, lon1, lat0);
  const double cell = 0.0005;
  g.nx = static_cast<int>(std::ceil((lon1 - lon0) * fraction_east / cell));
  g.ny = static_cast<int>(std::ceil((lat1 - lat0) / cell));
  g.gt = {lon0, cell, 0.0, lat1, 0.0, -cell};
  return g;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(StormGrid, NetcdfSeriesInLonLatIsResampledToTheDem) {
  TempDir dir("stormnc");
  const gis::Dem dem = gis::read_dem(k_valley);
  const core::Grid<std::uint8_t> all(dem.terrain.nx(), dem.terrain.ny(), 1);
  const auto g = lonlat_cover();
  const auto path = dir / "rain.nc";
  gis::NetcdfSeriesWriter w(path, g, {{"rain", "rain intensity", "mm h-1", "", true}}, {"2026-06-01T00:00:00Z", "storm", "", -9999.0f});
  core::Grid<float> f(g.nx, g.ny, 12.0f);
  core::Grid<float> f2(g.nx, g.ny, 30.0f);
  w.append(0.0, {&f});
  w.append(900.0, {&f2});
  const rain::Storm storm = gis::read_storm_netcdf(path, "rain", dem.terrain, all);
  ASSERT_EQ(storm.frames.size(), 2u);
  EXPECT_DOUBLE_EQ(storm.frames[0].start_s, 0.0);
  EXPECT_DOUBLE_EQ(storm.frames[0].end_s, 900.0);
  EXPECT_DOUBLE_EQ(storm.frames[1].end_s, 1800.0) << "the last frame lasts as long as the one before";
  for (float v : storm.frames[1].intensity_m_s.data) ASSERT_NEAR(v, 30.0 / 3.6e6, 1e-12);
}

TEST(StormGrid, GridThatDoesNotCoverTheDomainIsRefused) {
  TempDir dir("stormcover");
  const gis::Dem dem = gis::read_dem(k_valley);
  const core::Grid<std::uint8_t> all(dem.terrain.nx(), dem.terrain.ny(), 1);
  const auto g = lonlat_cover(0.5);
  const auto path = dir / "half.nc";
  gis::NetcdfSeriesWriter w(path, g, {{"rain", "rain", "mm/h", "", true}}, {"2026-06-01T00:00:00Z", "storm", "", -9999.0f});
  core::Grid<float> f(g.nx, g.ny, 10.0f);
  w.append(0.0, {&f});
  w.append(600.0, {&f});
  const std::string m = error_of([&] { gis::read_storm_netcdf(path, "rain", dem.terrain, all); });
  EXPECT_NE(m.find("half.nc"), std::string::npos) << m;
  EXPECT_NE(m.find("covers"), std::string::npos) << m;
}

TEST(StormGrid, RasterListWithTimes) {
  TempDir dir("stormlist");
  const gis::Dem dem = gis::read_dem(k_valley);
  const core::Grid<std::uint8_t> all(dem.terrain.nx(), dem.terrain.ny(), 1);
  const auto g = lonlat_cover();
  gis::write_geotiff(dir / "a.tif", core::Grid<float>(g.nx, g.ny, 5.0f), g, {});
  gis::write_geotiff(dir / "b.tif", core::Grid<float>(g.nx, g.ny, 15.0f), g, {});
  std::ofstream(dir / "storm.csv") << "start_s,end_s,file\n0,600,a.tif\n600,1500,b.tif\n";
  const rain::Storm storm = gis::read_storm_raster_list(dir / "storm.csv", dem.terrain, all);
  ASSERT_EQ(storm.frames.size(), 2u);
  EXPECT_DOUBLE_EQ(storm.frames[1].end_s, 1500.0);
  EXPECT_NEAR(storm.frames[0].intensity_m_s.at(3, 3), 5.0 / 3.6e6, 1e-12);

  std::ofstream(dir / "bad_order.csv") << "start_s,end_s,file\n600,1200,a.tif\n0,600,b.tif\n";
  const std::string m = error_of([&] { gis::read_storm_raster_list(dir / "bad_order.csv", dem.terrain, all); });
  EXPECT_NE(m.find("bad_order.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("in order"), std::string::npos) << m;

  gis::write_geotiff(dir / "neg.tif", core::Grid<float>(g.nx, g.ny, -3.0f), g, {});
  std::ofstream(dir / "neg.csv") << "start_s,end_s,file\n0,600,neg.tif\n";
  EXPECT_NE(error_of([&] { gis::read_storm_raster_list(dir / "neg.csv", dem.terrain, all); }).find("negative"),
            std::string::npos);
}

TEST(StormGrid, CrsThatCannotBeTransformedIsRefused) {
  TempDir dir("stormcrs");
  const gis::Dem dem = gis::read_dem(k_valley);
  const core::Grid<std::uint8_t> all(dem.terrain.nx(), dem.terrain.ny(), 1);
  core::GeoGrid g;
  g.nx = 10;
  g.ny = 10;
  g.gt = {0.0, 100.0, 0.0, 1000.0, 0.0, -100.0};
  g.crs_wkt = R"(ENGCRS["site grid",EDATUM["site"],CS[Cartesian,2],AXIS["x",east,LENGTHUNIT["metre",1]],AXIS["y",north,LENGTHUNIT["metre",1]]])";
  gis::write_geotiff(dir / "local.tif", core::Grid<float>(10, 10, 5.0f), g, {});
  std::ofstream(dir / "local.csv") << "start_s,end_s,file\n0,600,local.tif\n";
  const std::string m = error_of([&] { gis::read_storm_raster_list(dir / "local.csv", dem.terrain, all); });
  EXPECT_NE(m.find("local.tif"), std::string::npos) << m;
  EXPECT_NE(m.find("cannot be transformed"), std::string::npos) << m;
}

TEST(StormGrid, AClassicNetcdfWhoseHeaderClaimsMoreThanTheFileHoldsIsRefusedBeforeNetcdfReadsIt) {
  // The valley DEM as a classic NetCDF (CDF-1) reads as a DEM; with its dimension count raised to 2^30
  // (the netCDF library would allocate for that many), it is refused in one line naming the file.
  TempDir dir("netcdf_guard");
  const auto nc = dir / "valley.nc";
  GDALAllRegister();  // ctest runs this test alone: no reader has registered GDAL's drivers yet
  {
    GDALDatasetUniquePtr src(GDALDataset::Open(k_valley.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
    ASSERT_TRUE(src);
    const char* options[] = {"FORMAT=NC", nullptr};
    GDALDatasetUniquePtr out(GetGDALDriverManager()->GetDriverByName("netCDF")->CreateCopy(nc.c_str(), src.get(), FALSE,
                                                                                            const_cast<char**>(options), nullptr, nullptr));
    ASSERT_TRUE(out);
  }
  const gis::Dem intact = gis::read_dem(nc);
  EXPECT_EQ(intact.terrain.nx(), 48);
  std::string bytes;
  {
    std::ifstream f(nc, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), {});
  }
  ASSERT_EQ(bytes.substr(0, 4), std::string("CDF\x01", 4));
  ASSERT_EQ(bytes.substr(8, 4), std::string("\0\0\0\x0a", 4)) << "the dimension list's tag";
  bytes.replace(12, 4, std::string("\x40\0\0\0", 4));
  std::ofstream(dir / "damaged.nc", std::ios::binary) << bytes;
  const std::string m = error_of([&] { gis::read_dem(dir / "damaged.nc"); });
  EXPECT_NE(m.find("damaged.nc"), std::string::npos) << m;
  EXPECT_NE(m.find("damaged NetCDF header (a list of 1073741824 entries"), std::string::npos) << m;
}

TEST(StormGrid, TheNetcdfHeaderCheckTakesEveryClassicFormatThatNetcdfWrites) {
  // CDF-1, CDF-2 (64-bit offsets) and CDF-5 (64-bit data), each with dimensions, global and variable
  // attributes of several types and a record dimension, pass the check; each with one name's length
  // raised past the file's end is refused.
  TempDir dir("netcdf_formats");
  for (const auto& [name, mode] : {std::pair{"cdf1", NC_CLASSIC_MODEL}, std::pair{"cdf2", NC_64BIT_OFFSET}, std::pair{"cdf5", NC_64BIT_DATA}}) {
    SCOPED_TRACE(name);
    const auto path = dir / (std::string(name) + ".nc");
    int nc = 0, t = 0, y = 0, x = 0, v = 0;
    ASSERT_EQ(nc_create(path.c_str(), NC_CLOBBER | (mode == NC_CLASSIC_MODEL ? 0 : mode), &nc), NC_NOERR);
    ASSERT_EQ(nc_def_dim(nc, "time", NC_UNLIMITED, &t), NC_NOERR);
    ASSERT_EQ(nc_def_dim(nc, "y", 3, &y), NC_NOERR);
    ASSERT_EQ(nc_def_dim(nc, "x", 5, &x), NC_NOERR);
    const int dims[] = {t, y, x};
    ASSERT_EQ(nc_def_var(nc, "rain", NC_FLOAT, 3, dims, &v), NC_NOERR);
    ASSERT_EQ(nc_put_att_text(nc, v, "units", 6, "mm h-1"), NC_NOERR);
    const double fill = -9999.0;
    ASSERT_EQ(nc_put_att_double(nc, v, "scale", NC_DOUBLE, 1, &fill), NC_NOERR);
    const short flags[] = {1, 2, 3};
    ASSERT_EQ(nc_put_att_short(nc, NC_GLOBAL, "flags", NC_SHORT, 3, flags), NC_NOERR);
    ASSERT_EQ(nc_put_att_text(nc, NC_GLOBAL, "title", 5, "storm"), NC_NOERR);
    ASSERT_EQ(nc_enddef(nc), NC_NOERR);
    std::vector<float> frame(15, 2.5f);
    const std::size_t start[] = {0, 0, 0}, count[] = {1, 3, 5};
    ASSERT_EQ(nc_put_vara_float(nc, v, start, count, frame.data()), NC_NOERR);
    ASSERT_EQ(nc_close(nc), NC_NOERR);
    EXPECT_NO_THROW(gis::refuse_damaged_netcdf(path.string(), "rain.grid"));

    std::string bytes;
    {
      std::ifstream f(path, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(f), {});
    }
    const std::size_t at = bytes.find("time");  // the first dimension's name; its length comes just before
    ASSERT_NE(at, std::string::npos);
    const std::size_t width = mode == NC_64BIT_DATA ? 8 : 4;
    bytes.replace(at - width, width, std::string(width - 2, '\0') + "\x7f\xff");
    const auto damaged = dir / (std::string(name) + "_damaged.nc");
    std::ofstream(damaged, std::ios::binary) << bytes;
    const std::string m = error_of([&] { gis::refuse_damaged_netcdf(damaged.string(), "rain.grid"); });
    EXPECT_NE(m.find("damaged NetCDF header (a name or value of 32767 bytes, past the file's end)"), std::string::npos) << m;
  }
}
