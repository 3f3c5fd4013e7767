# rainflood_gis: the only code that includes GDAL, PROJ or netCDF.
add_library(rainflood_gis STATIC
  gdal_env.cpp
  crs.cpp
  atomic_file.cpp
  resample.cpp
  dem_reader.cpp
  provenance.cpp
  geotiff_writer.cpp
  netcdf_writer.cpp
  raster_reader.cpp
  netcdf_guard.cpp
  storm_reader.cpp
  roughness_reader.cpp
  soil_reader.cpp
  flood_series.cpp
  drape_reader.cpp
)
target_include_directories(rainflood_gis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(rainflood_gis PUBLIC rainflood_core PRIVATE GDAL::GDAL PkgConfig::NETCDF rainflood_warnings)
