cmake_minimum_required(VERSION 3.25)
project(rainflood VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Rain and SPH surface flow over real terrain, with GIS-grade flood maps")

include(CheckLanguage)
include(FeatureSummary)

# ---- Options: each one that is asked for and cannot be met stops the configure step.
set(RAINFLOOD_WITH_CUDA "AUTO" CACHE STRING "CUDA backend: AUTO (if nvcc is found), ON (required), OFF")
set_property(CACHE RAINFLOOD_WITH_CUDA PROPERTY STRINGS AUTO ON OFF)
option(RAINFLOOD_WITH_GIS "Build gis/ (GDAL, PROJ, netCDF) and the rainflood program" ON)
set(RAINFLOOD_WITH_VIEWER "AUTO" CACHE STRING "OpenGL preview in viewer/: AUTO (if OpenGL, EGL, GLFW and libpng are found), ON (required), OFF")
set_property(CACHE RAINFLOOD_WITH_VIEWER PROPERTY STRINGS AUTO ON OFF)
option(RAINFLOOD_BUILD_TESTS "Build the GoogleTest suite and the benchmarks" ON)
option(RAINFLOOD_FUZZ "Build the libFuzzer programs in tests/fuzz (Clang; the \"fuzz\" preset, scripts/fuzz.sh)" OFF)
option(RAINFLOOD_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (CI sets this)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_BINARY_DIR)
  message(FATAL_ERROR "rainflood: build outside the source tree, e.g. cmake -S . -B build")
endif()

if(RAINFLOOD_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "rainflood: RAINFLOOD_FUZZ=ON needs Clang's libFuzzer (compiler here: ${CMAKE_CXX_COMPILER_ID}); "
                      "configure with the \"fuzz\" preset (cmake --preset fuzz), which sets clang++")
endif()
if(RAINFLOOD_FUZZ AND (NOT RAINFLOOD_WITH_GIS OR NOT RAINFLOOD_BUILD_TESTS))
  message(FATAL_ERROR "rainflood: RAINFLOOD_FUZZ=ON needs RAINFLOOD_WITH_GIS and RAINFLOOD_BUILD_TESTS: the readers it fuzzes are in gis/ and src/app")
endif()

# ---- CUDA: a first-class language, found or refused explicitly.
set(RAINFLOOD_HAS_CUDA OFF)
if(NOT RAINFLOOD_WITH_CUDA STREQUAL "OFF")
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      # sm_90 machine code for Hopper (H100/H200) plus compute_75 PTX that any newer GPU can JIT.
      set(CMAKE_CUDA_ARCHITECTURES "90-real;75-virtual")
    endif()
    enable_language(CUDA)
    set(CMAKE_CUDA_STANDARD 17)  # CMake 3.25 knows no C++20 flags for nvcc; headers shared with .cu stay C++17
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    find_package(CUDAToolkit REQUIRED)
    set(RAINFLOOD_HAS_CUDA ON)
  elseif(RAINFLOOD_WITH_CUDA STREQUAL "ON")
    message(FATAL_ERROR "rainflood: RAINFLOOD_WITH_CUDA=ON but no CUDA compiler (nvcc) was found; "
                        "install the CUDA toolkit in /usr/local/cuda or configure with -DRAINFLOOD_WITH_CUDA=OFF")
  else()
    message(STATUS "rainflood: no CUDA compiler found: building without the CUDA backend (CPU backends only)")
  endif()
endif()
add_feature_info(CUDA RAINFLOOD_HAS_CUDA "GPU backends in kernels/ (RAINFLOOD_WITH_CUDA=${RAINFLOOD_WITH_CUDA})")

find_package(OpenMP REQUIRED COMPONENTS CXX)

# ---- MPI (issue 22): one flood over many ranks; found or refused explicitly, like CUDA.
set(RAINFLOOD_WITH_MPI "AUTO" CACHE STRING "MPI domain decomposition: AUTO (if MPI is found), ON (required), OFF")
set_property(CACHE RAINFLOOD_WITH_MPI PROPERTY STRINGS AUTO ON OFF)
set(RAINFLOOD_HAS_MPI OFF)
if(NOT RAINFLOOD_WITH_MPI STREQUAL "OFF")
  set(MPI_CXX_SKIP_MPICXX ON)  # the C API only; MPI-2 C++ bindings are deprecated
  find_package(MPI QUIET COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(RAINFLOOD_HAS_MPI ON)
  elseif(RAINFLOOD_WITH_MPI STREQUAL "ON")
    message(FATAL_ERROR "rainflood: RAINFLOOD_WITH_MPI=ON but no MPI was found; install libopenmpi-dev (scripts/setup.sh) "
                        "or configure with -DRAINFLOOD_WITH_MPI=OFF")
  else()
    message(STATUS "rainflood: no MPI found: building for one rank (mpirun -np N runs N copies; the program says so)")
  endif()
endif()
add_feature_info(Ranks RAINFLOOD_HAS_MPI "one flood over many ranks (mpirun -np N rainflood run; RAINFLOOD_WITH_MPI=${RAINFLOOD_WITH_MPI})")

# ---- Warnings, on every target of ours.
add_library(rainflood_warnings INTERFACE)
target_compile_options(rainflood_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>
  $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<BOOL:${RAINFLOOD_WARNINGS_AS_ERRORS}>>:-Werror>
  # GCC 12's -Wrestrict fires falsely inside libstdc++'s string concatenation at -O2 (GCC bug 105651).
  $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>
  $<$<COMPILE_LANGUAGE:CUDA>:-Xcompiler=-Wall,-Wextra>
  $<$<AND:$<COMPILE_LANGUAGE:CUDA>,$<BOOL:${RAINFLOOD_WARNINGS_AS_ERRORS}>>:-Werror=all-warnings -Xcompiler=-Werror>)

# ---- Version and commit, baked in at configure time.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE RAINFLOOD_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
execute_process(COMMAND git status --porcelain --untracked-files=no WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE RAINFLOOD_GIT_DIRTY OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT RAINFLOOD_GIT_COMMIT)
  set(RAINFLOOD_GIT_COMMIT "unknown")
elseif(RAINFLOOD_GIT_DIRTY)
  string(APPEND RAINFLOOD_GIT_COMMIT "-dirty")
endif()

if(RAINFLOOD_WITH_GIS)
  # Found here so that gis/, src/app and tests/ all see the imported targets.
  find_package(GDAL 3.4 CONFIG QUIET)
  if(NOT GDAL_FOUND)
    find_package(GDAL 3.4 MODULE)
  endif()
  find_package(PkgConfig)
  if(PkgConfig_FOUND)
    pkg_check_modules(NETCDF IMPORTED_TARGET GLOBAL netcdf)
    pkg_check_modules(CAIRO IMPORTED_TARGET GLOBAL cairo)  # the run report's quicklooks (src/report)
  endif()
  find_package(CLI11 CONFIG QUIET)
  find_package(fmt QUIET)
  find_package(nlohmann_json 3.10 QUIET)
  find_package(tomlplusplus 3 CONFIG QUIET)
  if(NOT GDAL_FOUND OR NOT NETCDF_FOUND OR NOT CLI11_FOUND OR NOT fmt_FOUND OR NOT nlohmann_json_FOUND
     OR NOT tomlplusplus_FOUND OR NOT CAIRO_FOUND)
    message(FATAL_ERROR "rainflood: RAINFLOOD_WITH_GIS=ON needs GDAL >= 3.4 (found: ${GDAL_FOUND}), netCDF-C "
                        "(${NETCDF_FOUND}), CLI11 (${CLI11_FOUND}), fmt (${fmt_FOUND}), nlohmann-json "
                        "(${nlohmann_json_FOUND}), toml++ (${tomlplusplus_FOUND}) and cairo (${CAIRO_FOUND}); run scripts/setup.sh, "
                        "or configure with -DRAINFLOOD_WITH_GIS=OFF")
  endif()
endif()

# ---- The viewer: found or refused explicitly, like CUDA.
set(RAINFLOOD_HAS_VIEWER OFF)
set(RAINFLOOD_HAS_WINDOW OFF)
option(RAINFLOOD_VIEWER_HEADLESS_ONLY "Build the viewer without GLFW (headless frames only; the preview window stops with a message)" OFF)
if(NOT RAINFLOOD_WITH_VIEWER STREQUAL "OFF")
  set(OpenGL_GL_PREFERENCE GLVND)
  find_package(OpenGL QUIET COMPONENTS OpenGL EGL)
  find_package(glfw3 3.3 QUIET)
  find_package(PNG QUIET)
  # The window needs GLFW as well; headless frames (and the GPU machine's render benchmark) do not.
  if(OpenGL_OpenGL_FOUND AND OpenGL_EGL_FOUND AND PNG_FOUND AND (glfw3_FOUND OR RAINFLOOD_VIEWER_HEADLESS_ONLY))
    set(RAINFLOOD_HAS_VIEWER ON)
    if(glfw3_FOUND AND NOT RAINFLOOD_VIEWER_HEADLESS_ONLY)
      set(RAINFLOOD_HAS_WINDOW ON)
    endif()
  elseif(RAINFLOOD_WITH_VIEWER STREQUAL "ON")
    message(FATAL_ERROR "rainflood: RAINFLOOD_WITH_VIEWER=ON needs OpenGL (${OpenGL_OpenGL_FOUND}), EGL (${OpenGL_EGL_FOUND}), "
                        "GLFW 3.3 (${glfw3_FOUND}) and libpng (${PNG_FOUND}); run scripts/setup.sh or configure with "
                        "-DRAINFLOOD_WITH_VIEWER=OFF")
  else()
    message(STATUS "rainflood: OpenGL, EGL, GLFW or libpng not found: building without the preview (viewer/)")
  endif()
endif()

add_subdirectory(src)
if(RAINFLOOD_HAS_VIEWER)
  add_subdirectory(viewer)
endif()
if(RAINFLOOD_HAS_CUDA)
  add_subdirectory(kernels)
endif()
add_subdirectory(src/backends)
if(RAINFLOOD_WITH_GIS)
  add_subdirectory(gis)
  add_subdirectory(src/report)
  add_subdirectory(src/app)
endif()
add_feature_info(GIS RAINFLOOD_WITH_GIS "gis/ (GDAL ${GDAL_VERSION}, PROJ, netCDF), src/report (cairo) and the rainflood program")
add_feature_info(Viewer RAINFLOOD_HAS_VIEWER "OpenGL preview in viewer/ (RAINFLOOD_WITH_VIEWER=${RAINFLOOD_WITH_VIEWER})")
if(RAINFLOOD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_feature_info(Tests RAINFLOOD_BUILD_TESTS "GoogleTest suite and benchmarks")

feature_summary(WHAT ALL)
