#pragma once
// An image draped over the terrain in the preview (`--drape`): an orthophoto (3 or 4 bands of 0..255)
// or a land-cover raster (one band with a colour table, or plain grey), on any grid GDAL can read and
// transform, resampled onto the terrain's grid.
#include <cstdint>
#include <filesystem>
#include <vector>

#include "terrain/terrain.hpp"

namespace rainflood::gis {

/// RGB bytes per terrain cell (nx * ny * 3, rows from the north); cells the image does not cover are
/// mid grey. Throws InputError naming `--drape` and the file: missing, not a raster, 2 bands, no
/// overlap with the terrain.
std::vector<std::uint8_t> read_drape(const std::filesystem::path& path, const terrain::Terrain& terrain);

}  // namespace rainflood::gis
