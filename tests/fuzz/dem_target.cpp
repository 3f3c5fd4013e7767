// The DEM reader over bytes held in GDAL's in-memory file system: GeoTIFF, ESRI ASCII grid, NetCDF or
// whatever GDAL makes of them. A DEM it accepts must keep read_dem's promise: finite elevations within
// the limits on valid cells, grids of one size.
#include <cpl_vsi.h>

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "core/error.hpp"
#include "fuzz_targets.hpp"
#include "gis/dem_reader.hpp"
#include "gis/gdal_env.hpp"

namespace rainflood::fuzz {

int dem(const std::uint8_t* data, std::size_t size) {
  gis::ensure_gdal();
  // GDAL's netCDF driver opens no /vsimem/ file with this netCDF library: a NetCDF (classic "CDF" or
  // HDF5-based) goes through a file instead.
  const bool netcdf = size >= 4 && (std::memcmp(data, "CDF", 3) == 0 || std::memcmp(data, "\x89HDF", 4) == 0);
  const std::string file = netcdf ? scratch_file("dem.nc", data, size).string() : std::string();
  const char* path = netcdf ? file.c_str() : "/vsimem/rainflood_fuzz_dem";
  // GDAL reads the buffer in place; it is not ours to free (bTakeOwnership = FALSE).
  if (!netcdf) {
    VSILFILE* f = VSIFileFromMemBuffer(path, const_cast<GByte*>(data), static_cast<vsi_l_offset>(size), FALSE);
    if (!f) throw std::runtime_error("fuzz harness: VSIFileFromMemBuffer failed");
    VSIFCloseL(f);
  }
  struct Unlink {
    const char* p;
    bool in_memory;
    ~Unlink() {
      if (in_memory) VSIUnlink(p);
    }
  } unlink{path, !netcdf};
  for (const bool metadata_only : {true, false}) {
    gis::DemReadOptions options;
    options.memory_limit_bytes = std::uint64_t{256} << 20;  // a header may claim any size: refuse past 256 MiB
    options.metadata_only = metadata_only;
    options.crs_override = "EPSG:32633";  // an ESRI ASCII grid without its .prj is read deeper
    try {
      const gis::Dem d = gis::read_dem(path, options);
      if (metadata_only) continue;
      const auto& t = d.terrain;
      if (t.valid.nx != t.nx() || t.valid.ny != t.ny() || t.elevation.data.size() != std::size_t(t.nx()) * std::size_t(t.ny()))
        throw std::logic_error("read_dem returned grids of different sizes");
      if (!(t.dx > 0) || !(t.dy > 0) || !std::isfinite(t.dx) || !std::isfinite(t.dy))
        throw std::logic_error("read_dem returned a cell size that is not finite and positive");
      for (std::size_t k = 0; k < t.elevation.data.size(); ++k) {
        const float z = t.elevation.data[k];
        if (!std::isfinite(z)) throw std::logic_error("read_dem returned a non-finite elevation");
        if (t.valid.data[k] && (z < gis::k_min_elevation_m || z > gis::k_max_elevation_m))
          throw std::logic_error("read_dem returned a valid elevation outside its limits");
      }
    } catch (const Error& e) {
      require_one_line(e.what());
      return 0;
    }
  }
  return 0;
}

}  // namespace rainflood::fuzz
