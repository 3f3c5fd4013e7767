#include "raster_reader.hpp"

#include <gdal_priv.h>

#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "gdal_env.hpp"
#include "netcdf_guard.hpp"

namespace rainflood::gis {
namespace {

GDALDatasetUniquePtr open_raster(const std::string& path, const std::string& what) {
  ensure_gdal();
  const bool subdataset = path.rfind("NETCDF:", 0) == 0;
  std::error_code ec;  // a name too long or of a folder that cannot be read is no such file too
  if (!subdataset && !std::filesystem::exists(path, ec)) throw InputError(what + ": '" + path + "': no such file");
  refuse_damaged_netcdf(subdataset ? netcdf_file_of(path) : path, what);
  reset_gdal_error();
  GDALDatasetUniquePtr ds(GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  if (!ds) throw InputError(what + ": '" + path + "': not a raster GDAL can open (" + last_gdal_error() + ")");
  return ds;
}

}  // namespace

Raster read_raster(const std::string& path, const std::string& what, int band_index) {
  auto ds = open_raster(path, what);
  if (band_index < 1 || band_index > ds->GetRasterCount())
    throw InputError(what + ": '" + path + "': has no band " + std::to_string(band_index));
  Raster r;
  r.grid.nx = ds->GetRasterXSize();
  r.grid.ny = ds->GetRasterYSize();
  double gt[6];
  if (ds->GetGeoTransform(gt) != CE_None) throw InputError(what + ": '" + path + "': has no geotransform");
  for (int i = 0; i < 6; ++i) r.grid.gt[static_cast<std::size_t>(i)] = gt[i];
  const OGRSpatialReference* srs = ds->GetSpatialRef();
  if (!srs || srs->IsEmpty()) throw InputError(what + ": '" + path + "': has no CRS");
  char* wkt = nullptr;
  const char* options[] = {"FORMAT=WKT2_2019", nullptr};
  srs->exportToWkt(&wkt, options);
  r.grid.crs_wkt = wkt ? wkt : "";
  CPLFree(wkt);
  GDALRasterBand* band = ds->GetRasterBand(band_index);
  r.units = band->GetUnitType() ? band->GetUnitType() : "";
  r.values = core::Grid<float>(r.grid.nx, r.grid.ny);
  reset_gdal_error();
  if (band->RasterIO(GF_Read, 0, 0, r.grid.nx, r.grid.ny, r.values.data.data(), r.grid.nx, r.grid.ny, GDT_Float32, 0,
                     0) != CE_None)
    throw InputError(what + ": '" + path + "': cannot read its cells (" + last_gdal_error() + ")");
  int has_nodata = 0;
  const double nodata = band->GetNoDataValue(&has_nodata);
  const double scale = band->GetScale();
  const double offset = band->GetOffset();
  for (float& v : r.values.data) {
    if (has_nodata && (v == static_cast<float>(nodata) || (std::isnan(nodata) && std::isnan(v)))) {
      v = std::numeric_limits<float>::quiet_NaN();
    } else {
      v = static_cast<float>(v * scale + offset);
    }
  }
  return r;
}

std::vector<std::string> band_metadata(const std::string& path, const std::string& key, const std::string& what) {
  auto ds = open_raster(path, what);
  std::vector<std::string> out;
  for (int b = 1; b <= ds->GetRasterCount(); ++b) {
    const char* v = ds->GetRasterBand(b)->GetMetadataItem(key.c_str());
    out.emplace_back(v ? v : "");
  }
  return out;
}

std::string dataset_metadata(const std::string& path, const std::string& key, const std::string& what) {
  auto ds = open_raster(path, what);
  const char* v = ds->GetMetadataItem(key.c_str());
  return v ? v : "";
}

}  // namespace rainflood::gis
