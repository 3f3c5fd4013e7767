#pragma once
// Gridded storms and rainfall-area masks, read through GDAL and resampled onto the simulation grid.
#include <filesystem>
#include <string>

#include "core/grid.hpp"
#include "rain/storm.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::gis {

/// A CF-NetCDF rain series: variable `variable` with dims (time, y, x), intensity units mm/h, mm h-1,
/// mm s-1, kg m-2 s-1 or m s-1. Frame k lasts from time k to time k+1 (the last one as long as the one
/// before); times are taken relative to the first one (the run starts with the storm).
/// @param rain_cells on the terrain grid, non-zero where it must rain; every such valid cell must be covered
rain::Storm read_storm_netcdf(const std::filesystem::path& path, const std::string& variable,
                              const terrain::Terrain& terrain, const core::Grid<std::uint8_t>& rain_cells);

/// A list of GeoTIFFs with times: a CSV with header start_s,end_s,file (files relative to the CSV),
/// each raster an intensity in mm/h.
rain::Storm read_storm_raster_list(const std::filesystem::path& csv, const terrain::Terrain& terrain,
                                   const core::Grid<std::uint8_t>& rain_cells);

/// A rainfall-area mask raster (non-zero = rain), resampled to the terrain grid by nearest neighbour.
core::Grid<std::uint8_t> read_area_mask(const std::filesystem::path& path, const terrain::Terrain& terrain);

}  // namespace rainflood::gis
