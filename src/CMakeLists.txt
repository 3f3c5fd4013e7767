# rainflood_core: terrain, rain, SPH, carpet, scenario, products. No GDAL, no GL, no CUDA runtime.
configure_file(core/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_library(rainflood_core STATIC
  ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
  core/csv.cpp
  terrain/terrain.cpp
  terrain/run_memory.cpp
  terrain/sample_dems.cpp
  rain/storm.cpp
  rain/rain_setup.cpp
  rain/rain_model.cpp
  rain/cpu_rain_model.cpp
  rain/rain_over_ranks.cpp
  sph/sph_config.cpp
  sph/neighbour_grid.cpp
  sph/cpu_solver.cpp
  sph/births.cpp
  sph/inflow.cpp
  shallow/shallow_config.cpp
  shallow/cpu_shallow_solver.cpp
  shallow/cell_take.cpp
  shallow/strips.cpp
  shallow/surface_map.cpp
  parallel/comm.cpp
  soil/soil.cpp
  pipeline/coupling.cpp
  pipeline/sph3d_engine.cpp
  pipeline/shallow_engine.cpp
  pipeline/hand_off.cpp
  carpet/carpet.cpp
  products/flood_products.cpp
  scenario/scenario.cpp
  report/colour_ramp.cpp
  report/palettes.cpp
)
if(RAINFLOOD_HAS_MPI)
  target_sources(rainflood_core PRIVATE parallel/mpi_comm.cpp)
  target_link_libraries(rainflood_core PUBLIC MPI::MPI_CXX)
endif()
target_include_directories(rainflood_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(rainflood_core PUBLIC RAINFLOOD_HAS_CUDA=$<BOOL:${RAINFLOOD_HAS_CUDA}> RAINFLOOD_HAS_MPI=$<BOOL:${RAINFLOOD_HAS_MPI}>)
target_link_libraries(rainflood_core PUBLIC OpenMP::OpenMP_CXX Eigen3::Eigen PRIVATE rainflood_warnings)
# The per-drop physics must round the same way on the CPU and the GPU (tests/rain/rain_parity_test.cpp):
# no fused multiply-add contraction in the core either.
# sqrtf and friends set no errno (nothing reads it): the compiler then emits the bare instruction instead
# of a branch to libm on every call, with the same results.
target_compile_options(rainflood_core PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off -fno-math-errno>)
