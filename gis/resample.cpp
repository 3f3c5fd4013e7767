#include "resample.hpp"

#include <gdal_alg.h>
#include <gdal_priv.h>
#include <gdalwarper.h>

#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "crs.hpp"
#include "gdal_env.hpp"

namespace rainflood::gis {
namespace {

constexpr float k_nan = std::numeric_limits<float>::quiet_NaN();

GDALDatasetUniquePtr make_mem_dataset(const core::GeoGrid& grid) {
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDatasetUniquePtr ds(mem->Create("", grid.nx, grid.ny, 1, GDT_Float32, nullptr));
  if (!ds) throw IoError("gis::resample: cannot create an in-memory raster of " + std::to_string(grid.nx) + " x " +
                         std::to_string(grid.ny) + " (" + last_gdal_error() + ")");
  double gt[6];
  for (int i = 0; i < 6; ++i) gt[i] = grid.gt[static_cast<std::size_t>(i)];
  ds->SetGeoTransform(gt);
  ds->SetProjection(grid.crs_wkt.c_str());
  ds->GetRasterBand(1)->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
  return ds;
}

struct TransformerDeleter {
  void operator()(void* arg) const { GDALDestroyGenImgProjTransformer(arg); }
};

}  // namespace

core::Grid<float> resample(const core::Grid<float>& values, const core::GeoGrid& from, const core::GeoGrid& to,
                           Resampling method) {
  ensure_gdal();
  auto src = make_mem_dataset(from);
  auto dst = make_mem_dataset(to);
  auto& in = const_cast<core::Grid<float>&>(values);
  if (src->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, from.nx, from.ny, in.data.data(), from.nx, from.ny, GDT_Float32,
                                      0, 0) != CE_None)
    throw IoError("gis::resample: " + last_gdal_error());
  core::Grid<float> out(to.nx, to.ny, k_nan);
  if (dst->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, to.nx, to.ny, out.data.data(), to.nx, to.ny, GDT_Float32, 0, 0) !=
      CE_None)
    throw IoError("gis::resample: " + last_gdal_error());

  std::unique_ptr<void, TransformerDeleter> transformer(
      GDALCreateGenImgProjTransformer2(src.get(), dst.get(), nullptr));
  if (!transformer) throw IoError("gis::resample: no transformation between the two CRSs (" + last_gdal_error() + ")");

  GDALWarpOptions* options = GDALCreateWarpOptions();
  options->hSrcDS = src.get();
  options->hDstDS = dst.get();
  options->nBandCount = 1;
  options->panSrcBands = static_cast<int*>(CPLMalloc(sizeof(int)));
  options->panSrcBands[0] = 1;
  options->panDstBands = static_cast<int*>(CPLMalloc(sizeof(int)));
  options->panDstBands[0] = 1;
  options->padfSrcNoDataReal = static_cast<double*>(CPLMalloc(sizeof(double)));
  options->padfSrcNoDataReal[0] = std::numeric_limits<double>::quiet_NaN();
  options->padfDstNoDataReal = static_cast<double*>(CPLMalloc(sizeof(double)));
  options->padfDstNoDataReal[0] = std::numeric_limits<double>::quiet_NaN();
  options->eResampleAlg = method == Resampling::Nearest ? GRA_NearestNeighbour : GRA_Bilinear;
  options->pfnTransformer = GDALGenImgProjTransform;
  options->pTransformerArg = transformer.get();
  options->papszWarpOptions = CSLSetNameValue(options->papszWarpOptions, "INIT_DEST", "NO_DATA");

  GDALWarpOperation warp;
  CPLErr err = warp.Initialize(options);
  if (err == CE_None) err = warp.ChunkAndWarpImage(0, 0, to.nx, to.ny);
  options->pTransformerArg = nullptr;
  GDALDestroyWarpOptions(options);
  if (err != CE_None) throw IoError("gis::resample: warp failed (" + last_gdal_error() + ")");

  if (dst->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, to.nx, to.ny, out.data.data(), to.nx, to.ny, GDT_Float32, 0,
                                      0) != CE_None)
    throw IoError("gis::resample: " + last_gdal_error());
  return out;
}

core::GeoGrid utm_grid_for(const core::GeoGrid& geographic, int& utm_epsg) {
  ensure_gdal();
  double lon = 0;
  double lat = 0;
  to_lon_lat(geographic.crs_wkt, geographic.gt[0] + 0.5 * geographic.nx * geographic.gt[1],
             geographic.gt[3] + 0.5 * geographic.ny * geographic.gt[5], lon, lat);
  utm_epsg = utm_epsg_for(lon, lat);
  core::GeoGrid utm;
  utm.crs_wkt = crs_wkt_from_epsg(utm_epsg);

  auto src = make_mem_dataset(geographic);
  std::unique_ptr<void, TransformerDeleter> transformer(
      GDALCreateGenImgProjTransformer(src.get(), geographic.crs_wkt.c_str(), nullptr, utm.crs_wkt.c_str(), FALSE, 0, 1));
  if (!transformer) throw IoError("gis::resample: cannot transform to EPSG:" + std::to_string(utm_epsg));
  double gt[6];
  int nx = 0;
  int ny = 0;
  if (GDALSuggestedWarpOutput(src.get(), GDALGenImgProjTransform, transformer.get(), gt, &nx, &ny) != CE_None)
    throw IoError("gis::resample: no suggested UTM grid (" + last_gdal_error() + ")");
  utm.nx = nx;
  utm.ny = ny;
  for (int i = 0; i < 6; ++i) utm.gt[static_cast<std::size_t>(i)] = gt[i];
  return utm;
}

core::Grid<float> GridTransfer::to_metric(const core::Grid<float>& on_input, Resampling method) const {
  return m_warped ? resample(on_input, m_input, m_metric, method) : on_input;
}

core::Grid<float> GridTransfer::to_input(const core::Grid<float>& on_metric, Resampling method) const {
  return m_warped ? resample(on_metric, m_metric, m_input, method) : on_metric;
}

}  // namespace rainflood::gis
