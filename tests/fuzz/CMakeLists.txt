# Fuzz targets for the readers of users' files (fuzz_targets.hpp). Always: the saved inputs under
# corpus/ replayed as ctest cases (Fuzz.*). With RAINFLOOD_FUZZ (the "fuzz" preset, Clang only): one
# libFuzzer program per target, fuzz_<name>, that scripts/fuzz.sh runs.
add_library(rainflood_fuzz_targets STATIC
  fuzz_support.cpp dem_target.cpp scenario_target.cpp set_value_target.cpp csv_target.cpp
  storm_netcdf_target.cpp checkpoint_target.cpp)
target_include_directories(rainflood_fuzz_targets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_link_libraries(rainflood_fuzz_targets PUBLIC rainflood_app_files rainflood_gis GDAL::GDAL PRIVATE rainflood_warnings)

rainflood_test(fuzz_tests SOURCES corpus_replay_test.cpp LIBS rainflood_fuzz_targets)
target_compile_definitions(fuzz_tests PRIVATE RAINFLOOD_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus")

if(RAINFLOOD_FUZZ)
  foreach(name dem scenario set_value csv storm_netcdf checkpoint)
    add_executable(fuzz_${name} libfuzzer_entry.cpp)
    target_compile_definitions(fuzz_${name} PRIVATE RAINFLOOD_FUZZ_TARGET=${name})
    target_link_libraries(fuzz_${name} PRIVATE rainflood_fuzz_targets)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  endforeach()
endif()
