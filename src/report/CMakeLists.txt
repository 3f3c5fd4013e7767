# rainflood_report: the run's report.html, its quicklook PNGs (cairo) and the QGIS styles of the
# products. Core-side code (no GDAL, no GL); built with the rainflood program. The colour ramps
# (colour_ramp.cpp, palettes.cpp) are in rainflood_core, so that the preview has them without cairo.
add_library(rainflood_report STATIC
  quicklook.cpp
  html_report.cpp
  qgis_style.cpp
)
target_include_directories(rainflood_report PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(rainflood_report PUBLIC rainflood_core PRIVATE PkgConfig::CAIRO rainflood_warnings)
