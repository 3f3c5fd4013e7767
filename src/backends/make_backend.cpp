#include "backends/backend.hpp"

#include "core/error.hpp"
#if RAINFLOOD_HAS_CUDA
#include "kernels/cuda_backend.hpp"
#endif

namespace rainflood::backends {

Backend parse_backend(const std::string& text, const std::string& key) {
  if (text == "cpu") return Backend::Cpu;
  if (text == "cuda") return Backend::Cuda;
  if (text == "auto") return Backend::Auto;
  throw ConfigError(key + " = '" + text + "': expected cpu, cuda or auto");
}

GpuStatus gpu_status() {
  GpuStatus s;
#if RAINFLOOD_HAS_CUDA
  s.built_with_cuda = true;
  const cuda::DeviceInfo d = cuda::query_device();
  s.device_present = d.available;
  s.device_name = d.name;
  s.device_memory_bytes = d.memory_bytes;
  s.detail = d.available ? "" : d.why_unavailable;
#else
  s.detail = "rainflood was built without CUDA (RAINFLOOD_WITH_CUDA=OFF or no nvcc)";
#endif
  return s;
}

std::unique_ptr<rain::RainModel> make_rain_model(Backend backend, rain::RainSetup setup, rain::Storm storm,
                                                 const core::Grid<float>& heights, float cell_dx, float cell_dy,
                                                 std::string& chosen) {
  const GpuStatus gpu = gpu_status();
  if (backend == Backend::Cuda && !gpu.device_present)
    throw BackendUnavailable("--backend cuda: " + (gpu.built_with_cuda ? "no usable GPU (" + gpu.detail + ")" : gpu.detail));
  if (backend == Backend::Cuda || (backend == Backend::Auto && gpu.device_present)) {
#if RAINFLOOD_HAS_CUDA
    auto model = cuda::make_cuda_rain_model(std::move(setup), std::move(storm), heights, cell_dx, cell_dy);
    chosen = (backend == Backend::Auto ? "auto: " : "") + model->backend_name();
    return model;
#endif
  }
  auto model = rain::make_cpu_rain_model(std::move(setup), std::move(storm), heights, cell_dx, cell_dy);
  chosen = backend == Backend::Auto ? "auto: no GPU (" + gpu.detail + "), using " + model->backend_name()
                                    : model->backend_name();
  return model;
}

std::unique_ptr<sph::Solver> make_sph_solver(Backend backend, const terrain::Terrain& terrain, const sph::SphConfig& config,
                                             std::string& chosen) {
  const GpuStatus gpu = gpu_status();
  if (backend == Backend::Cuda && !gpu.device_present)
    throw BackendUnavailable("--backend cuda: " + (gpu.built_with_cuda ? "no usable GPU (" + gpu.detail + ")" : gpu.detail));
  if (backend == Backend::Cuda || (backend == Backend::Auto && gpu.device_present)) {
#if RAINFLOOD_HAS_CUDA
    auto solver = cuda::make_cuda_sph_solver(terrain, config);
    chosen = (backend == Backend::Auto ? "auto: " : "") + solver->backend_name();
    return solver;
#endif
  }
  auto solver = sph::make_cpu_solver(terrain, config);
  chosen = solver->backend_name();
  return solver;
}

}  // namespace rainflood::backends
