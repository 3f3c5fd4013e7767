# The readers of the program's own files (scenario TOML, checkpoints), in a library of their own so
# that tests/fuzz can drive them without the program.
# zlib: the checkpoints' CRC-32.
find_package(ZLIB REQUIRED)
add_library(rainflood_app_files STATIC scenario_file.cpp checkpoint.cpp)
target_include_directories(rainflood_app_files PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_link_libraries(rainflood_app_files PUBLIC rainflood_gis PRIVATE fmt::fmt tomlplusplus::tomlplusplus ZLIB::ZLIB rainflood_warnings)

# The rainflood command-line program.
add_executable(rainflood
  main.cpp
  dem_loading.cpp
  info_command.cpp
  export_command.cpp
  rain_command.cpp
  run_command.cpp
  folder_lock.cpp
  signals.cpp
  progress.cpp
  run_report.cpp
)
target_include_directories(rainflood PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_link_libraries(rainflood PRIVATE rainflood_app_files rainflood_gis rainflood_report rainflood_backends CLI11::CLI11 fmt::fmt
                      nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus ZLIB::ZLIB rainflood_warnings)
set_target_properties(rainflood PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# The preview's subcommands (viewer/app) when the viewer is built; else they say it was not.
if(RAINFLOOD_HAS_VIEWER)
  target_sources(rainflood PRIVATE ${PROJECT_SOURCE_DIR}/viewer/app/frame_builder.cpp ${PROJECT_SOURCE_DIR}/viewer/app/view_session.cpp
                 ${PROJECT_SOURCE_DIR}/viewer/app/render_command.cpp)
  target_link_libraries(rainflood PRIVATE rainflood_gl)
  if(RAINFLOOD_HAS_WINDOW)
    target_sources(rainflood PRIVATE ${PROJECT_SOURCE_DIR}/viewer/app/preview_command.cpp)
    target_link_libraries(rainflood PRIVATE rainflood_window)
  else()
    target_sources(rainflood PRIVATE no_window.cpp)
  endif()
else()
  target_sources(rainflood PRIVATE no_viewer.cpp)
endif()
install(TARGETS rainflood)
