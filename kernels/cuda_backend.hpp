#pragma once
// The CUDA backends, as seen from host code that includes no CUDA header.
#include <cstddef>
#include <memory>
#include <string>

#include "core/grid.hpp"
#include "rain/rain_model.hpp"
#include "sph/solver.hpp"

namespace rainflood::cuda {

struct DeviceInfo {
  bool available = false;
  std::string name;            ///< e.g. "NVIDIA H100 80GB HBM3"
  std::string why_unavailable; ///< e.g. "no CUDA-capable device is detected"
  int compute_major = 0, compute_minor = 0;
  int multiprocessors = 0;
  std::size_t memory_bytes = 0;
  std::size_t free_bytes = 0;
};

/// Device 0 of this machine (cached after the first call).
DeviceInfo query_device();

/// Device-to-device copy bandwidth [bytes read + written per second], `bytes` per copy.
double measure_copy_bandwidth(std::size_t bytes, int repeats);

/// The CUDA backend of the rain model. Throws BackendUnavailable when no device is present.
std::unique_ptr<rain::RainModel> make_cuda_rain_model(rain::RainSetup setup, rain::Storm storm,
                                                      const core::Grid<float>& heights, float cell_dx, float cell_dy);

/// The CUDA backend of the SPH solver (the per-particle physics of physics/sph_particle.hpp).
/// Throws BackendUnavailable when no device is present.
std::unique_ptr<sph::Solver> make_cuda_sph_solver(const terrain::Terrain& terrain, const sph::SphConfig& config);

}  // namespace rainflood::cuda
