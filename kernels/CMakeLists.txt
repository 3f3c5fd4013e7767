# rainflood_cuda: CUDA implementations of the GPU backends, behind host-only headers.
add_library(rainflood_cuda STATIC
  rain_cuda_model.cu
  sph_cuda_solver.cu
  shallow_cuda_solver.cu
  shallow_cuda_passes.cu
  carpet_cuda.cu
  device_hand_off.cu
  device_rates.cu
)
target_include_directories(rainflood_cuda PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(rainflood_cuda PUBLIC rainflood_core CUDA::cudart PRIVATE rainflood_warnings)
# The per-drop physics must round exactly as on the CPU: no fused multiply-add, IEEE division.
target_compile_options(rainflood_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false --prec-div=true --expt-relaxed-constexpr>)
set_target_properties(rainflood_cuda PROPERTIES CUDA_SEPARABLE_COMPILATION OFF CUDA_RUNTIME_LIBRARY Shared)
