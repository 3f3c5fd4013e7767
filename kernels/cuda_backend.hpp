#pragma once
// The CUDA backends, as seen from host code that includes no CUDA header.
#include <cstddef>
#include <memory>
#include <string>

#include "carpet/carpet.hpp"
#include "core/grid.hpp"
#include "pipeline/hand_off.hpp"
#include "rain/rain_model.hpp"
#include "shallow/shallow_solver.hpp"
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
  int index = 0, count = 0;    ///< this process's device, of the machine's
};

/// This process's device (cached after the first call): device 0, or the one use_device_for_rank chose.
DeviceInfo query_device();

/// A rank per GPU: makes device (local_rank mod the machine's device count) this process's, before any
/// other CUDA call. local_rank: the rank's number on its node (parallel::launcher_local_rank()).
/// Returns the device's index, or -1 where there is none (then nothing changes).
int use_device_for_rank(int local_rank);

/// Device-to-device copy bandwidth [bytes read + written per second], `bytes` per copy.
double measure_copy_bandwidth(std::size_t bytes, int repeats);

/// Single-precision arithmetic rate [flop/s] by a fused multiply-add loop (an FMA counts 2).
double measure_fp32_rate();

/// The CUDA backend of the rain model. Throws BackendUnavailable when no device is present.
std::unique_ptr<rain::RainModel> make_cuda_rain_model(rain::RainSetup setup, rain::Storm storm,
                                                      const core::Grid<float>& heights, float cell_dx, float cell_dy);

/// The CUDA backend of the SPH solver (the per-particle physics of physics/sph_particle.hpp).
/// Throws BackendUnavailable when no device is present.
std::unique_ptr<sph::Solver> make_cuda_sph_solver(const terrain::Terrain& terrain, const sph::SphConfig& config);

/// The CUDA backend of the shallow-water SPH engine (the per-particle physics of
/// physics/shallow_passes.hpp). Throws BackendUnavailable when no device is present.
std::unique_ptr<shallow::Solver> make_cuda_shallow_solver(const terrain::Terrain& terrain, const shallow::ShallowConfig& config);

/// The CPU solver's depth, force and kick-drift passes on this process's GPU (shallow/particle_passes.hpp),
/// for a rank per GPU. Throws BackendUnavailable when no device is present.
std::unique_ptr<shallow::ParticlePasses> make_cuda_particle_passes();

/// The CUDA carpet: the same layout and per-leaf physics as carpet::CpuCarpet, bit for bit.
std::unique_ptr<carpet::Carpet> make_cuda_carpet(const terrain::Terrain& terrain, const carpet::CarpetConfig& config,
                                                 double particle_spacing);

/// The device-resident hand-off when the rain (or none), the solver and the carpet (or none) are all
/// CUDA backends; nullptr otherwise.
std::unique_ptr<pipeline::HandOff> make_device_hand_off(const terrain::Terrain& terrain, rain::RainModel* rain, sph::Solver& sph,
                                                        carpet::Carpet* carpet);

}  // namespace rainflood::cuda
