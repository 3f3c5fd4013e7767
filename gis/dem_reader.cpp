#include "dem_reader.hpp"
#include "shallow/shallow_solver.hpp"

#include <gdal_priv.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "crs.hpp"
#include "gdal_env.hpp"
#include "netcdf_guard.hpp"

namespace rainflood::gis {
namespace {

std::string fmt_metres(double m) {
  std::ostringstream o;
  o.precision(3);
  o << m << " m";
  return o.str();
}

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& problem) {
  throw InputError("gis::read_dem: '" + path.string() + "': " + problem);
}

std::string human_bytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB"};
  int u = 0;
  while (bytes >= 1024.0 && u < 5) {
    bytes /= 1024.0;
    ++u;
  }
  std::ostringstream out;
  out.precision(bytes < 10 ? 2 : 1);
  out << std::fixed << bytes << ' ' << units[u];
  return out.str();
}

double vertical_unit_factor(const std::string& unit) {
  std::string u;
  for (char c : unit) u += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (u.empty() || u == "m" || u == "metre" || u == "meter" || u == "metres" || u == "meters") return 1.0;
  if (u == "ft" || u == "foot" || u == "feet" || u == "international foot") return 0.3048;
  if (u == "us survey foot" || u == "us_survey_foot" || u == "ftus" || u == "us-ft") return 1200.0 / 3937.0;
  if (u == "cm") return 0.01;
  if (u == "mm") return 0.001;
  return -1.0;
}

/// Ground size of a cell [m] at the grid centre (geographic grids: on the ellipsoid, approximately).
void ground_cell_size(const core::GeoGrid& grid, bool geographic, double linear_unit_m, double& w, double& h) {
  if (!geographic) {
    w = grid.gt[1] * linear_unit_m;
    h = -grid.gt[5] * linear_unit_m;
    return;
  }
  double lon = 0;
  double lat = 0;
  to_lon_lat(grid.crs_wkt, grid.gt[0] + 0.5 * grid.nx * grid.gt[1], grid.gt[3] + 0.5 * grid.ny * grid.gt[5], lon, lat);
  constexpr double k_metres_per_degree = 111319.49;  // WGS 84 equatorial, per degree of longitude
  w = grid.gt[1] * k_metres_per_degree * std::cos(lat * M_PI / 180.0);
  h = -grid.gt[5] * 111132.95;  // mean metres per degree of latitude
}

}  // namespace

Dem read_dem(const std::filesystem::path& path, const DemReadOptions& options) {
  ensure_gdal();
  // GDAL's virtual file systems (/vsimem/, /vsizip/, /vsicurl/ ...) are GDAL's to find.
  const bool virtual_path = path.string().rfind("/vsi", 0) == 0;
  std::error_code ec;
  if (!virtual_path) {
    if (!std::filesystem::exists(path, ec)) fail(path, "no such file");
    if (std::filesystem::is_directory(path, ec)) fail(path, "is a folder, not a raster file");
    if (!std::ifstream(path, std::ios::binary)) fail(path, "cannot be read (permission denied?)");
    refuse_damaged_netcdf(path.string(), "gis::read_dem");
  }

  reset_gdal_error();
  GDALDatasetUniquePtr ds(GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  if (!ds) fail(path, "not a raster GDAL can open (" + last_gdal_error() + ")");

  Dem dem;
  DemInfo& info = dem.info;
  info.path = path;
  info.driver = ds->GetDriver() ? ds->GetDriver()->GetDescription() : "unknown";
  const int bands = ds->GetRasterCount();
  if (bands != 1) fail(path, "has " + std::to_string(bands) + " bands; expected a single-band elevation raster");
  info.grid.nx = ds->GetRasterXSize();
  info.grid.ny = ds->GetRasterYSize();

  double gt[6];
  if (ds->GetGeoTransform(gt) != CE_None) fail(path, "has no geotransform; expected a georeferenced raster");
  for (int i = 0; i < 6; ++i) info.grid.gt[static_cast<std::size_t>(i)] = gt[i];
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(gt[i])) fail(path, "geotransform term " + std::to_string(i) + " is " + std::to_string(gt[i]) + "; expected finite numbers");
  if (gt[2] != 0.0 || gt[4] != 0.0) {
    std::ostringstream msg;
    msg << "rotated or sheared geotransform (rotation terms " << gt[2] << ", " << gt[4]
        << "); expected a north-up grid (warp it first, e.g. gdalwarp)";
    fail(path, msg.str());
  }
  if (!(gt[1] > 0.0) || !(gt[5] < 0.0)) {
    std::ostringstream msg;
    msg << "pixel size " << gt[1] << " x " << gt[5] << "; expected positive width and negative height (north-up)";
    fail(path, msg.str());
  }

  const OGRSpatialReference* srs = ds->GetSpatialRef();
  if (srs && !srs->IsEmpty()) {
    char* wkt = nullptr;
    const char* wkt_options[] = {"FORMAT=WKT2_2019", nullptr};
    srs->exportToWkt(&wkt, wkt_options);
    info.grid.crs_wkt = wkt ? wkt : "";
    CPLFree(wkt);
  } else if (!options.crs_override.empty()) {
    info.grid.crs_wkt = crs_wkt_from_user(options.crs_override, "--crs");
  } else {
    fail(path, "has no CRS; give one with --crs (e.g. --crs EPSG:32633)");
  }
  const CrsInfo crs = describe_crs(info.grid.crs_wkt);
  info.crs_name = crs.name;
  info.epsg = crs.epsg;
  info.geographic = crs.geographic;
  if (!crs.geographic && !crs.projected)
    fail(path, "CRS '" + crs.name + "' is neither projected nor geographic; expected a map projection or lat/lon");
  info.linear_unit_m = crs.geographic ? 1.0 : crs.linear_unit_m;

  GDALRasterBand* band = ds->GetRasterBand(1);
  int has_nodata = 0;
  const double nodata = band->GetNoDataValue(&has_nodata);
  if (has_nodata) info.nodata = nodata;
  info.scale = band->GetScale();
  info.offset = band->GetOffset();
  const std::string unit = band->GetUnitType() ? band->GetUnitType() : "";
  info.vertical_unit_m = vertical_unit_factor(unit);
  if (info.vertical_unit_m < 0) fail(path, "elevation unit '" + unit + "' is not one rainflood knows; expected m or ft");

  ground_cell_size(info.grid, info.geographic, info.linear_unit_m, info.cell_width_m, info.cell_height_m);
  // 1 mm to 100 km: past either end the geotransform is in other units than the CRS says, or damaged.
  constexpr double k_min_cell_m = 1e-3, k_max_cell_m = 1e5;
  for (const double c : {info.cell_width_m, info.cell_height_m})
    if (!(c >= k_min_cell_m && c <= k_max_cell_m))
      fail(path, "cells of " + fmt_metres(info.cell_width_m) + " x " + fmt_metres(info.cell_height_m) +
                     " on the ground; expected 1 mm to 100 km (is the geotransform in the CRS's units?)");
  info.memory = terrain::estimate_run_memory(info.grid.nx, info.grid.ny, info.cell_width_m, info.cell_height_m);
  const std::uint64_t limit = options.memory_limit_bytes.value_or(terrain::available_memory_bytes());
  const auto available = static_cast<double>(limit);
  const std::string cells = std::to_string(info.grid.nx) + " x " + std::to_string(info.grid.ny) + " cells need about ";
  if (options.shallow_engine) {
    const shallow::MemoryEstimate e = shallow::estimate_memory(info.grid.nx, info.grid.ny, info.cell_width_m, info.cell_height_m,
                                                               options.shallow_resolution_m);
    if (limit > 0 && e.bytes > available)
      fail(path, cells + human_bytes(e.bytes) + " for a shallow-water run with every cell wet (shallow.resolution_m = " +
                     (options.shallow_resolution_m > 0 ? fmt_metres(e.resolution_m) : std::string("the DEM cell")) +
                     "), but only " + human_bytes(available) + " of memory is available; expected a coarser shallow.resolution_m " +
                     "(at least about " + fmt_metres(e.resolution_m * std::sqrt(e.bytes / available)) +
                     "), or crop or coarsen the DEM");
  } else if (limit > 0 && info.memory.bytes > available) {
    fail(path, cells + human_bytes(info.memory.bytes) + " for a run at the default particle spacing, but only " + human_bytes(available) +
                   " of memory is available; crop or coarsen the DEM");
  }
  if (options.metadata_only) return dem;

  const int nx = info.grid.nx;
  const int ny = info.grid.ny;
  core::Grid<float> raw(nx, ny);
  reset_gdal_error();
  if (band->RasterIO(GF_Read, 0, 0, nx, ny, raw.data.data(), nx, ny, GDT_Float32, 0, 0) != CE_None)
    fail(path, "cannot read its cells, the file is truncated or corrupt (" + last_gdal_error() + ")");

  const float nodata_f = has_nodata ? static_cast<float>(nodata) : 0.0f;
  const bool nodata_is_nan = has_nodata && std::isnan(nodata);
  dem.elevation_on_input = core::Grid<float>(nx, ny, std::numeric_limits<float>::quiet_NaN());
  std::int64_t valid = 0;
  std::int64_t non_finite = 0;
  std::size_t first_bad = 0;
  std::size_t out_of_range = raw.size();
  double bad_value = 0;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const float v = raw.data[i];
    if (has_nodata && ((nodata_is_nan && std::isnan(v)) || v == nodata_f)) continue;
    if (!std::isfinite(v)) {
      if (non_finite++ == 0) first_bad = i;
      continue;
    }
    const double z = (v * info.scale + info.offset) * info.vertical_unit_m;
    if ((z < k_min_elevation_m || z > k_max_elevation_m) && out_of_range == raw.size()) {
      out_of_range = i;
      bad_value = z;
    }
    dem.elevation_on_input.data[i] = static_cast<float>(z);
    ++valid;
  }
  auto where = [nx](std::size_t i) {
    return "column " + std::to_string(i % static_cast<std::size_t>(nx)) + ", row " +
           std::to_string(i / static_cast<std::size_t>(nx));
  };
  if (non_finite > 0)
    fail(path, std::to_string(non_finite) + " cells hold NaN or infinite elevations (first at " + where(first_bad) +
                   "); expected finite values, or set them to the nodata value");
  if (valid == 0) fail(path, "every cell is nodata; expected at least one elevation");
  if (out_of_range != raw.size()) {
    std::ostringstream msg;
    msg << "elevation " << bad_value << " m at " << where(out_of_range) << " is outside " << k_min_elevation_m << ".."
        << k_max_elevation_m << " m (wrong units, or a nodata value that is not declared?)";
    fail(path, msg.str());
  }

  // The metric simulation grid.
  core::GeoGrid metric = info.grid;
  bool warped = false;
  if (info.geographic) {
    metric = utm_grid_for(info.grid, dem.metric_epsg);
    warped = true;
  } else {
    dem.metric_epsg = info.epsg;  // same cells; only dx, dy below are converted to metres
  }
  dem.transfer = GridTransfer(info.grid, metric, warped);
  const core::Grid<float> on_metric = dem.transfer.to_metric(dem.elevation_on_input, Resampling::Bilinear);

  terrain::Terrain& t = dem.terrain;
  t.grid = metric;
  const double unit_m = warped ? 1.0 : info.linear_unit_m;
  t.dx = metric.gt[1] * unit_m;
  t.dy = -metric.gt[5] * unit_m;
  t.elevation = core::Grid<float>(metric.nx, metric.ny, 0.0f);
  t.valid = core::Grid<std::uint8_t>(metric.nx, metric.ny, 0);
  for (std::size_t i = 0; i < on_metric.size(); ++i) {
    if (std::isfinite(on_metric.data[i])) {
      t.elevation.data[i] = on_metric.data[i];
      t.valid.data[i] = 1;
    }
  }
  return dem;
}

}  // namespace rainflood::gis
