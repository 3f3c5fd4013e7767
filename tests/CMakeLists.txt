# The GoogleTest suite (one executable per area) and the benchmarks in bench/.
find_package(GTest CONFIG QUIET)
if(NOT GTest_FOUND)
  find_package(GTest QUIET)
endif()
if(NOT GTest_FOUND AND EXISTS /usr/src/googletest/CMakeLists.txt)
  # The GPU machine ships GoogleTest as sources only.
  add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
  add_library(GTest::gtest_main ALIAS gtest_main)
  add_library(GTest::gtest ALIAS gtest)
endif()
if(NOT TARGET GTest::gtest_main)
  message(FATAL_ERROR "rainflood: RAINFLOOD_BUILD_TESTS=ON needs GoogleTest (libgtest-dev); "
                      "run scripts/setup.sh or configure with -DRAINFLOOD_BUILD_TESTS=OFF")
endif()
include(GoogleTest)

set(RAINFLOOD_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "the project's shared/ folder (real DEMs, benchmarks)")
set(RAINFLOOD_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python with Debian's xarray, for the read-back tests")
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/test_paths.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/test_paths.hpp @ONLY)

# TIMEOUT [s] per test case, default 600.
function(rainflood_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main rainflood_warnings)
  # GTEST_SKIP (a test that needs ../shared in a clone without it) shows as skipped in ctest, not passed.
  # OpenMP threads sleep at barriers instead of spinning: under ctest -j2 on 2 cores two runs of 2
  # threads each otherwise spin against each other (two 9 s runs took over 120 s together; passive: 15 s).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${T_TIMEOUT} SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
                       ENVIRONMENT "OMP_WAIT_POLICY=passive")
endfunction()

# Core and rain: no GDAL, so they build on the GPU machine too.
rainflood_test(core_tests SOURCES core/philox_test.cpp core/storm_test.cpp core/terrain_test.cpp core/text_test.cpp LIBS rainflood_core)
rainflood_test(sph_tests SOURCES sph/sph_kernel_test.cpp sph/neighbour_test.cpp sph/sph_physics_test.cpp
  sph/coupling_test.cpp sph/sph_scenes.cpp LIBS rainflood_core)
rainflood_test(sph_gpu_tests SOURCES sph/sph_gpu_parity_test.cpp sph/sph_scenes.cpp LIBS rainflood_backends)
rainflood_test(carpet_tests SOURCES carpet/carpet_test.cpp sph/sph_scenes.cpp LIBS rainflood_core)
rainflood_test(rain_tests SOURCES rain/rain_test.cpp rain/rain_parity_test.cpp rain/test_terrains.cpp LIBS rainflood_backends)

if(RAINFLOOD_WITH_GIS)
  rainflood_test(gis_tests
    SOURCES gis/dem_roundtrip_test.cpp gis/geographic_test.cpp gis/writers_test.cpp gis/sample_dems_test.cpp
            gis/storm_grid_test.cpp gis/roughness_test.cpp
    LIBS rainflood_gis GDAL::GDAL PkgConfig::NETCDF nlohmann_json::nlohmann_json)
  # The rain-on-DEM validation runs 20 min of a storm: 514 s alone on 2 cores, more under ctest -j.
  rainflood_test(cli_tests SOURCES cli/bad_input_test.cpp cli/cli_test.cpp cli/run_test.cpp cli/progress_test.cpp
    cli/infiltration_cli_test.cpp cli/geographic_cli_test.cpp
    ${PROJECT_SOURCE_DIR}/src/app/progress.cpp
    validation/rain_on_dem_test.cpp validation/fill_spill.cpp $<$<BOOL:${RAINFLOOD_HAS_VIEWER}>:cli/render_cli_test.cpp>
    LIBS rainflood_app_files rainflood_gis GDAL::GDAL nlohmann_json::nlohmann_json fmt::fmt TIMEOUT 1500)
  # The run report's parts (src/report), read back through GDAL.
  rainflood_test(report_tests SOURCES report/report_test.cpp LIBS rainflood_report GDAL::GDAL)
  # The demo (README command 1's scenario) once; then its report in headless Chromium and its QGIS styles.
  add_test(NAME Demo.run COMMAND ${CMAKE_COMMAND} -E env OMP_NUM_THREADS=2 OMP_WAIT_POLICY=passive $<TARGET_FILE:rainflood> run
           ${PROJECT_SOURCE_DIR}/sample_dems/demo.toml --out ${CMAKE_CURRENT_BINARY_DIR}/demo_run)
  set_tests_properties(Demo.run PROPERTIES FIXTURES_SETUP demo_run TIMEOUT 900)
  add_test(NAME Demo.report_in_browser COMMAND ${RAINFLOOD_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/report/check_report_in_browser.py
           ${CMAKE_CURRENT_BINARY_DIR}/demo_run ${CMAKE_CURRENT_BINARY_DIR}/demo_browser)
  add_test(NAME Demo.qgis_styles COMMAND ${RAINFLOOD_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/report/check_styles.py
           ${CMAKE_CURRENT_BINARY_DIR}/demo_run)
  set_tests_properties(Demo.report_in_browser Demo.qgis_styles PROPERTIES FIXTURES_REQUIRED demo_run TIMEOUT 300)
  if(RAINFLOOD_HAS_MPI)
    # `mpirun -np 1, 2, 4 rainflood run` on the sample DEM: the same products bit for bit (GDAL reads them
    # back), and a rank killed mid-run resumes to the uninterrupted run's products.
    add_test(NAME Decomposition.RunOnRanksAsUsersDo COMMAND ${RAINFLOOD_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/parallel/ranks_run_test.py
             $<TARGET_FILE:rainflood> ${MPIEXEC_EXECUTABLE} ${PROJECT_SOURCE_DIR}/sample_dems/demo.toml ${CMAKE_CURRENT_BINARY_DIR}/ranks_run)
    set_tests_properties(Decomposition.RunOnRanksAsUsersDo PROPERTIES TIMEOUT 900 ENVIRONMENT "OMP_WAIT_POLICY=passive")
  endif()
  # The fuzz targets' saved inputs (tests/fuzz); the fuzzers themselves with RAINFLOOD_FUZZ.
  add_subdirectory(fuzz)
  foreach(t cli_tests gis_tests)
    add_dependencies(${t} rainflood)
    target_compile_definitions(${t} PRIVATE RAINFLOOD_EXE="$<TARGET_FILE:rainflood>")
  endforeach()
endif()

add_subdirectory(bench)

rainflood_test(validation_tests SOURCES validation/fill_spill.cpp validation/fill_spill_test.cpp LIBS rainflood_core)

# Validation (tests/validation/, docs/VALIDATION.md): each case's reduced run and its comparison
# against the analytic answer and the committed reference metrics.
add_executable(validate_sph validation/validate_sph.cpp validation/macdonald_case.cpp validation/ea2d_test3_case.cpp
  validation/merewether_case.cpp validation/rain_on_dem_case.cpp validation/fill_spill.cpp validation/esri_ascii.cpp
  validation/shallow_case.cpp
  sph/sph_scenes.cpp)
target_include_directories(validate_sph PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_link_libraries(validate_sph PRIVATE rainflood_backends rainflood_warnings)
target_compile_definitions(validate_sph PRIVATE RAINFLOOD_BENCHMARKS_DIR="${RAINFLOOD_SHARED_DIR}/benchmarks")
# One thread each: CI runs ctest -j2 on 2 cores, and two OpenMP threads per case oversubscribed them
# (Validation.ea2d_test3: 113 s alone on 2 threads, 413 s beside Validation.merewether).
foreach(case lake_at_rest dam_break_dry dam_break_wet macdonald macdonald_rain ea2d_test3 merewether ea2d_test3_shallow merewether_shallow)
  add_test(NAME Validation.${case}
           COMMAND ${CMAKE_COMMAND} -E env OMP_NUM_THREADS=1
                   bash ${CMAKE_CURRENT_SOURCE_DIR}/validation/run_case.sh ${case} ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/validation)
  set_tests_properties(Validation.${case} PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)
endforeach()

# The preview: the PRT engine on any machine, headless frames through EGL (Mesa's llvmpipe in CI).
if(RAINFLOOD_HAS_VIEWER)
  rainflood_test(viewer_tests SOURCES viewer/prt_test.cpp viewer/render_test.cpp LIBS rainflood_gl)
endif()

# The shallow-water engine (src/shallow/): analytic cases, conservation, checkpoints.
rainflood_test(shallow_tests SOURCES shallow/shallow_physics_test.cpp shallow/shallow_adaptive_test.cpp shallow/shallow_macdonald_test.cpp shallow/shallow_scenes.cpp
               shallow/particle_passes_test.cpp shallow/mirror_passes.cpp
               sph/sph_scenes.cpp validation/esri_ascii.cpp LIBS rainflood_core)
# Its CUDA backend against the CPU backend (skipped without a GPU).
rainflood_test(shallow_gpu_tests SOURCES shallow/shallow_gpu_parity_test.cpp shallow/shallow_scenes.cpp shallow/mirror_passes.cpp sph/sph_scenes.cpp
               LIBS rainflood_backends)

# The shallow-water engine over MPI ranks (issue 22): the same scenes on 1, 2 and 4 ranks against one
# rank, bit for bit. Its own main (MPI_Init); under mpirun when the build has MPI, else on one rank.
add_executable(parallel_tests parallel/decomposition_test.cpp shallow/shallow_scenes.cpp shallow/mirror_passes.cpp sph/sph_scenes.cpp)
target_include_directories(parallel_tests PRIVATE ${CMAKE_CURRENT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
# rainflood_backends: the CUDA passes of a rank per GPU, where the build has CUDA (skipped without a GPU).
target_link_libraries(parallel_tests PRIVATE rainflood_core rainflood_backends GTest::gtest rainflood_warnings)
if(RAINFLOOD_HAS_MPI)
  foreach(ranks 1 2 4)
    # --oversubscribe: more ranks than CI's 2 cores; one OpenMP thread each. CI runs as root.
    add_test(NAME Decomposition.OnRanks${ranks}
             COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe ${MPIEXEC_NUMPROC_FLAG} ${ranks} $<TARGET_FILE:parallel_tests>)
    set_tests_properties(Decomposition.OnRanks${ranks} PROPERTIES TIMEOUT 600
                         ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=passive;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
  endforeach()
else()
  add_test(NAME Decomposition.OnOneRankWithoutMpi COMMAND parallel_tests)
  set_tests_properties(Decomposition.OnOneRankWithoutMpi PROPERTIES TIMEOUT 600 ENVIRONMENT "OMP_WAIT_POLICY=passive")
endif()

# Infiltration (src/soil/): Green-Ampt and the constant loss against their analytic answers, on both engines.
rainflood_test(soil_tests SOURCES soil/infiltration_test.cpp shallow/shallow_scenes.cpp sph/sph_scenes.cpp LIBS rainflood_core)
