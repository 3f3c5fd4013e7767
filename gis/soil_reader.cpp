#include "soil_reader.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "raster_reader.hpp"
#include "resample.hpp"

namespace rainflood::gis {

namespace {

/// The raster on the terrain's grid by nearest neighbour (NaN where it has no data or does not reach).
core::Grid<float> on_terrain(const std::string& path, const std::string& key, const terrain::Terrain& terrain) {
  const Raster r = read_raster(path, key);  // names the key and the file
  try {
    return resample(r.values, r.grid, terrain.grid, Resampling::Nearest);
  } catch (const Error& e) {
    throw InputError(key + ": '" + path + "': cannot be transformed to the DEM's CRS (" + std::string(e.what()) + ")");
  }
}

std::string cell_text(std::size_t c, int nx) {
  return "column " + std::to_string(c % static_cast<std::size_t>(nx)) + ", row " + std::to_string(c / static_cast<std::size_t>(nx));
}

}  // namespace

soil::SoilParameters read_soil(const soil::SoilSettings& settings, const terrain::Terrain& terrain) {
  soil::SoilParameters p = soil::uniform_parameters(settings, terrain.nx(), terrain.ny());
  if (!settings.landcover_raster.empty()) {
    const std::string key = "infiltration.landcover_raster";
    const soil::LandCoverTable table = soil::read_land_cover_table(settings.landcover_table, "infiltration.landcover_table");
    for (const auto& src : settings.parameters)
      if (!table.has_column(src.column))
        throw InputError("infiltration.landcover_table: '" + settings.landcover_table + "' has no column '" + src.column +
                         "'; expected the columns of infiltration.model = " + soil::name_of(settings.model));
    const core::Grid<float> classes = on_terrain(settings.landcover_raster, key, terrain);
    for (std::size_t c = 0; c < classes.size(); ++c) {
      const float code = classes.data[c];
      if (!std::isfinite(code) || !terrain.valid.data[c]) continue;
      if (code != std::floor(code)) {
        std::ostringstream m;
        m << key << ": '" << settings.landcover_raster << "': class " << code << " at " << cell_text(c, terrain.nx())
          << " of the DEM grid; expected integer class codes";
        throw InputError(m.str());
      }
      for (const auto& src : settings.parameters) {
        const double v = table.value(static_cast<std::int64_t>(code), src.column, settings.landcover_table);
        if (v > src.max)
          throw InputError("infiltration.landcover_table: '" + settings.landcover_table + "': class " +
                           std::to_string(static_cast<std::int64_t>(code)) + " " + src.column + " = " + std::to_string(v) +
                           "; expected at most " + std::to_string(src.max));
        (p.*(src.grid)).data[c] = static_cast<float>(v * src.to_si);
      }
    }
  }
  for (const auto& src : settings.parameters) {
    if (src.raster.empty()) continue;
    const core::Grid<float> values = on_terrain(src.raster, src.raster_key, terrain);
    for (std::size_t c = 0; c < values.size(); ++c) {
      const float v = values.data[c];
      if (!std::isfinite(v) || !terrain.valid.data[c]) continue;
      if (v < 0 || v > src.max) {
        std::ostringstream m;
        m << src.raster_key << ": '" << src.raster << "': " << src.column << " = " << v << " at " << cell_text(c, terrain.nx())
          << " of the DEM grid; expected 0.." << src.max;
        throw InputError(m.str());
      }
      (p.*(src.grid)).data[c] = static_cast<float>(v * src.to_si);
    }
  }
  return p;
}

}  // namespace rainflood::gis
