#include "geotiff_writer.hpp"

#include <gdal_priv.h>

#include <cmath>

#include "atomic_file.hpp"
#include "core/error.hpp"
#include "core/version.hpp"
#include "gdal_env.hpp"

namespace rainflood::gis {

void write_geotiff(const std::filesystem::path& path, const core::Grid<float>& values, const core::GeoGrid& grid,
                   const GeoTiffOptions& options) {
  ensure_gdal();
  if (values.nx != grid.nx || values.ny != grid.ny)
    throw IoError("gis::write_geotiff: '" + path.string() + "': values are " + std::to_string(values.nx) + " x " +
                  std::to_string(values.ny) + " but the grid is " + std::to_string(grid.nx) + " x " +
                  std::to_string(grid.ny));
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDriver* cog = GetGDALDriverManager()->GetDriverByName("COG");
  if (!cog) throw IoError("gis::write_geotiff: this GDAL has no COG driver (GDAL >= 3.1 needed)");

  GDALDatasetUniquePtr staging(mem->Create("", grid.nx, grid.ny, 1, GDT_Float32, nullptr));
  double gt[6];
  for (int i = 0; i < 6; ++i) gt[i] = grid.gt[static_cast<std::size_t>(i)];
  staging->SetGeoTransform(gt);
  staging->SetProjection(grid.crs_wkt.c_str());
  GDALRasterBand* band = staging->GetRasterBand(1);
  band->SetNoDataValue(options.nodata);
  if (!options.description.empty()) band->SetDescription(options.description.c_str());
  if (!options.units.empty()) band->SetUnitType(options.units.c_str());
  std::vector<float> buffer(values.data);
  const auto nodata_f = static_cast<float>(options.nodata);
  for (float& v : buffer)
    if (!std::isfinite(v)) v = nodata_f;
  if (band->RasterIO(GF_Write, 0, 0, grid.nx, grid.ny, buffer.data(), grid.nx, grid.ny, GDT_Float32, 0, 0) != CE_None)
    throw IoError("gis::write_geotiff: " + last_gdal_error());
  staging->SetMetadataItem("TIFFTAG_SOFTWARE", core::version_line().c_str());
  if (!options.provenance.empty()) staging->SetMetadataItem("RAINFLOOD_HISTORY", options.provenance.c_str());

  AtomicFile out(path);
  const char* create_options[] = {"COMPRESS=DEFLATE", "PREDICTOR=YES", "BIGTIFF=IF_SAFER", "NUM_THREADS=ALL_CPUS",
                                  nullptr};
  reset_gdal_error();
  GDALDatasetUniquePtr written(
      cog->CreateCopy(out.temp_path().c_str(), staging.get(), FALSE, const_cast<char**>(create_options), nullptr, nullptr));
  if (!written) throw IoError("gis::write_geotiff: cannot write '" + path.string() + "' (" + last_gdal_error() + ")");
  written.reset();  // flush and close before the rename
  if (CPLGetLastErrorType() >= CE_Failure) throw IoError("gis::write_geotiff: cannot write '" + path.string() + "' (" + last_gdal_error() + system_reason() + ")");
  out.commit();
}

}  // namespace rainflood::gis
