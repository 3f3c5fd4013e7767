#include "drape_reader.hpp"

#include <gdal_priv.h>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "gdal_env.hpp"
#include "raster_reader.hpp"
#include "resample.hpp"

namespace rainflood::gis {

std::vector<std::uint8_t> read_drape(const std::filesystem::path& path, const terrain::Terrain& terrain) {
  const std::string what = "--drape " + path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(what + ": no such file; expected an image (GeoTIFF) over the DEM");
  ensure_gdal();
  reset_gdal_error();
  GDALDatasetUniquePtr ds(GDALDataset::Open(path.string().c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  if (!ds) throw InputError(what + ": not a raster GDAL can open (" + last_gdal_error() + ")");
  const int bands = ds->GetRasterCount();
  if (bands != 1 && bands < 3)
    throw InputError(what + ": has " + std::to_string(bands) + " bands; expected 1 (grey or a colour table) or 3 or 4 (RGB, RGBA)");
  const std::size_t cells = terrain.elevation.size();
  std::vector<std::uint8_t> rgb(cells * 3, 128);
  std::size_t covered = 0;
  if (bands >= 3) {
    for (int b = 0; b < 3; ++b) {
      const Raster r = read_raster(path.string(), what, b + 1);
      const core::Grid<float> on = resample(r.values, r.grid, terrain.grid, Resampling::Bilinear);
      for (std::size_t c = 0; c < cells; ++c)
        if (std::isfinite(on.data[c])) {
          rgb[3 * c + b] = static_cast<std::uint8_t>(std::clamp(std::lround(on.data[c]), 0L, 255L));
          covered += b == 0;
        }
    }
  } else {
    const Raster r = read_raster(path.string(), what, 1);
    const GDALColorTable* table = ds->GetRasterBand(1)->GetColorTable();
    // Classes keep their colours (nearest); a grey band is stretched over its range (bilinear).
    const core::Grid<float> on = resample(r.values, r.grid, terrain.grid, table ? Resampling::Nearest : Resampling::Bilinear);
    float lo = INFINITY, hi = -INFINITY;
    for (float v : r.values.data)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    for (std::size_t c = 0; c < cells; ++c) {
      const float v = on.data[c];
      if (!std::isfinite(v)) continue;
      ++covered;
      if (table) {
        const GDALColorEntry* e = table->GetColorEntry(static_cast<int>(std::lround(v)));
        if (!e) continue;
        rgb[3 * c] = static_cast<std::uint8_t>(e->c1);
        rgb[3 * c + 1] = static_cast<std::uint8_t>(e->c2);
        rgb[3 * c + 2] = static_cast<std::uint8_t>(e->c3);
      } else {
        const auto g = static_cast<std::uint8_t>(hi > lo ? std::lround(255.0 * (v - lo) / (hi - lo)) : 128);
        rgb[3 * c] = rgb[3 * c + 1] = rgb[3 * c + 2] = g;
      }
    }
  }
  if (covered == 0) throw InputError(what + ": does not overlap the DEM; expected an image over the same area");
  return rgb;
}

}  // namespace rainflood::gis
