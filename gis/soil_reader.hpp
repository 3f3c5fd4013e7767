#pragma once
// The soil's parameters per DEM cell (infiltration.*): uniform values, a land-cover raster mapped by a
// CSV table, and per-parameter rasters on top, each read through GDAL and resampled by nearest
// neighbour onto the simulation grid, as the roughness raster is.
#include "soil/soil.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::gis {

/// Order per cell: the uniform value; the land-cover class's row where the land-cover raster has data;
/// a parameter raster's value where it has data. @throws InputError naming the key, the file, the value
/// or class and what was expected (a raster with no CRS, a value < 0 or above its range, a class the
/// table lacks, a table without the model's column)
soil::SoilParameters read_soil(const soil::SoilSettings& settings, const terrain::Terrain& terrain);

}  // namespace rainflood::gis
