# rainflood_backends: picks a backend at run time; links the CPU core and, when built, the CUDA kernels.
add_library(rainflood_backends STATIC make_backend.cpp)
target_include_directories(rainflood_backends PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
target_link_libraries(rainflood_backends PUBLIC rainflood_core PRIVATE rainflood_warnings)
if(RAINFLOOD_HAS_CUDA)
  target_link_libraries(rainflood_backends PUBLIC rainflood_cuda)
endif()
