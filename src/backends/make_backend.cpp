#include "backends/backend.hpp"

#include "core/error.hpp"
#include "parallel/comm.hpp"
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

void use_gpu_of_this_rank() {
#if RAINFLOOD_HAS_CUDA
  if (parallel::world()->size() > 1) (void)cuda::use_device_for_rank(parallel::launcher_local_rank());
#endif
}

namespace {

/// Whether `backend` runs on the GPU here; --backend cuda without one is a BackendUnavailable error.
bool runs_on_gpu(Backend backend, const GpuStatus& gpu) {
  if (backend == Backend::Cuda && !gpu.device_present)
    throw BackendUnavailable("--backend cuda: " + (gpu.built_with_cuda ? "no usable GPU (" + gpu.detail + ")" : gpu.detail));
  return RAINFLOOD_HAS_CUDA && (backend == Backend::Cuda || (backend == Backend::Auto && gpu.device_present));
}

/// What was taken, in words; `say_why_cpu`: an auto choice without a GPU says why (once per run).
std::string chosen_text(Backend backend, const GpuStatus& gpu, bool on_gpu, const std::string& name, bool say_why_cpu) {
  if (backend != Backend::Auto) return name;
  if (on_gpu) return "auto: " + name;
  return say_why_cpu ? "auto: no GPU (" + gpu.detail + "), using " + name : name;
}

}  // namespace

std::unique_ptr<rain::RainModel> make_rain_model(Backend backend, rain::RainSetup setup, rain::Storm storm,
                                                 const core::Grid<float>& heights, float cell_dx, float cell_dy,
                                                 std::string& chosen) {
  const GpuStatus gpu = gpu_status();
  const bool on_gpu = runs_on_gpu(backend, gpu);
  std::unique_ptr<rain::RainModel> model;
#if RAINFLOOD_HAS_CUDA
  if (on_gpu) model = cuda::make_cuda_rain_model(std::move(setup), std::move(storm), heights, cell_dx, cell_dy);
#endif
  if (!model) model = rain::make_cpu_rain_model(std::move(setup), std::move(storm), heights, cell_dx, cell_dy);
  chosen = chosen_text(backend, gpu, on_gpu, model->backend_name(), true);
  return model;
}

std::unique_ptr<sph::Solver> make_sph_solver(Backend backend, const terrain::Terrain& terrain, const sph::SphConfig& config,
                                             std::string& chosen) {
  const GpuStatus gpu = gpu_status();
  const bool on_gpu = runs_on_gpu(backend, gpu);
  std::unique_ptr<sph::Solver> solver;
#if RAINFLOOD_HAS_CUDA
  if (on_gpu) solver = cuda::make_cuda_sph_solver(terrain, config);
#endif
  if (!solver) solver = sph::make_cpu_solver(terrain, config);
  chosen = chosen_text(backend, gpu, on_gpu, solver->backend_name(), false);  // the rain already said why
  return solver;
}

std::unique_ptr<shallow::Solver> make_shallow_solver(Backend backend, const terrain::Terrain& terrain,
                                                     const shallow::ShallowConfig& config, std::string& chosen) {
  const GpuStatus gpu = gpu_status();
  const bool on_gpu = runs_on_gpu(backend, gpu);
  std::unique_ptr<shallow::Solver> solver;
  const std::shared_ptr<parallel::Comm> ranks = parallel::world();
#if RAINFLOOD_HAS_CUDA
  // One rank: the CUDA solver. Over several, each rank keeps its strip on the host (the halo, the
  // migration, the merge) and runs the per-particle passes on its GPU. Neither has the adaptive
  // resolution yet (docs/shallow.md): on the GPU every particle keeps shallow.resolution_m.
  shallow::ShallowConfig gpu_config = config;
  gpu_config.adaptive = false;
  if (on_gpu && ranks->size() == 1) solver = cuda::make_cuda_shallow_solver(terrain, gpu_config);
  if (on_gpu && ranks->size() > 1) solver = shallow::make_cpu_solver(terrain, gpu_config, ranks, cuda::make_cuda_particle_passes());
#endif
  if (!solver) solver = shallow::make_cpu_solver(terrain, config, ranks);
  chosen = chosen_text(backend, gpu, on_gpu, solver->backend_name(), false);  // the rain already said why
  if (config.adaptive && on_gpu) chosen += "; shallow.adaptive is CPU-only for now: the GPU keeps every particle at shallow.resolution_m";
  return solver;
}

std::unique_ptr<carpet::Carpet> make_carpet(Backend backend, const terrain::Terrain& terrain, const carpet::CarpetConfig& config,
                                            double particle_spacing) {
#if RAINFLOOD_HAS_CUDA
  if (runs_on_gpu(backend, gpu_status())) return cuda::make_cuda_carpet(terrain, config, particle_spacing);
#else
  (void)runs_on_gpu(backend, gpu_status());
#endif
  return carpet::make_cpu_carpet(terrain, config, particle_spacing);
}

std::unique_ptr<pipeline::HandOff> make_hand_off(const terrain::Terrain& terrain, rain::RainModel* rain, sph::Solver& sph,
                                                 carpet::Carpet* carpet) {
#if RAINFLOOD_HAS_CUDA
  if (auto device = cuda::make_device_hand_off(terrain, rain, sph, carpet)) return device;
#endif
  return pipeline::make_host_hand_off(terrain, rain, sph, carpet);
}

}  // namespace rainflood::backends
