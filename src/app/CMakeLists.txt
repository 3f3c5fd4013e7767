# The rainflood command-line program.
add_executable(rainflood
  main.cpp
  dem_loading.cpp
  info_command.cpp
  export_command.cpp
  rain_command.cpp
  run_command.cpp
  scenario_file.cpp
  checkpoint.cpp
  signals.cpp
  progress.cpp
)
target_include_directories(rainflood PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_link_libraries(rainflood PRIVATE rainflood_gis rainflood_backends CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus rainflood_warnings)
set_target_properties(rainflood PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
install(TARGETS rainflood)
