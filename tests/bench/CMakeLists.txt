# Benchmarks: plain programs that print throughput and ratios against a baseline run in the same
# process. They are built with the tests but are not part of ctest (speed is never asserted).
add_executable(rain_bench rain_bench.cpp)
target_include_directories(rain_bench PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_link_libraries(rain_bench PRIVATE rainflood_backends rainflood_warnings)

add_executable(sph_bench sph_bench.cpp)
target_include_directories(sph_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(sph_bench PRIVATE rainflood_backends rainflood_warnings)

if(RAINFLOOD_HAS_VIEWER)
  add_executable(render_bench render_bench.cpp ${PROJECT_SOURCE_DIR}/viewer/app/frame_builder.cpp)
  target_include_directories(render_bench PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
  target_link_libraries(render_bench PRIVATE rainflood_gl rainflood_backends rainflood_warnings)
endif()

add_executable(shallow_bench shallow_bench.cpp ${PROJECT_SOURCE_DIR}/tests/shallow/shallow_scenes.cpp ${PROJECT_SOURCE_DIR}/tests/sph/sph_scenes.cpp)
target_include_directories(shallow_bench PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR})
target_link_libraries(shallow_bench PRIVATE rainflood_backends rainflood_warnings)

# The depth map's cost against the DEM's size, the water held fixed (the splat and the surface map).
add_executable(map_bench map_bench.cpp ${PROJECT_SOURCE_DIR}/tests/shallow/shallow_scenes.cpp ${PROJECT_SOURCE_DIR}/tests/sph/sph_scenes.cpp)
target_include_directories(map_bench PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR})
target_link_libraries(map_bench PRIVATE rainflood_backends rainflood_warnings)

# The peers' storm on an ESRI ASCII DEM with the shallow-water engine, on either backend (the GPU
# machine's driver: it has no GDAL).
add_executable(shallow_dem_run shallow_dem_run.cpp ${PROJECT_SOURCE_DIR}/tests/validation/esri_ascii.cpp)
target_include_directories(shallow_dem_run PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(shallow_dem_run PRIVATE rainflood_backends rainflood_warnings)

# The shallow-water engine over MPI ranks: strong and weak scaling and the halo's cost per step
# (`mpirun -np N parallel_bench`; without MPI it runs one rank).
add_executable(parallel_bench parallel_bench.cpp ${PROJECT_SOURCE_DIR}/tests/shallow/shallow_scenes.cpp ${PROJECT_SOURCE_DIR}/tests/sph/sph_scenes.cpp)
target_include_directories(parallel_bench PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR})
target_link_libraries(parallel_bench PRIVATE rainflood_core rainflood_backends rainflood_warnings)
