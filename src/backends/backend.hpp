#pragma once
// The one place where a backend is chosen (`--backend cpu|cuda|auto`).
#include <memory>
#include <string>

#include "carpet/carpet.hpp"
#include "core/grid.hpp"
#include "pipeline/hand_off.hpp"
#include "rain/rain_model.hpp"
#include "shallow/shallow_solver.hpp"
#include "sph/solver.hpp"

namespace rainflood::backends {

enum class Backend { Cpu, Cuda, Auto };

/// "cpu" | "cuda" | "auto"; anything else is a ConfigError naming `key`.
Backend parse_backend(const std::string& text, const std::string& key = "--backend");

/// What this machine offers: whether the build has CUDA and a GPU is present, in words.
struct GpuStatus {
  bool built_with_cuda = false;
  bool device_present = false;
  std::string device_name;
  std::string detail;  ///< why not, when not
  std::size_t device_memory_bytes = 0;
};
GpuStatus gpu_status();

/// A rank per GPU: over several MPI ranks, rank k of a node (parallel::launcher_local_rank()) takes its
/// GPU k mod the node's GPUs. Call once after parallel::mpi_start, before anything else asks for a GPU
/// (gpu_status, a backend). On one rank, without CUDA or without a GPU: nothing.
void use_gpu_of_this_rank();

/// The rain model for `backend`. Auto takes the GPU when one is present and says which it took in
/// `chosen` (e.g. "auto: cuda (NVIDIA H100 80GB HBM3)" or "auto: no GPU (...), using cpu-openmp").
/// Cuda on a build or machine without one is a BackendUnavailable error.
std::unique_ptr<rain::RainModel> make_rain_model(Backend backend, rain::RainSetup setup, rain::Storm storm,
                                                 const core::Grid<float>& heights, float cell_dx, float cell_dy,
                                                 std::string& chosen);

/// The SPH solver for `backend`, chosen as make_rain_model chooses (auto: the GPU when present).
std::unique_ptr<sph::Solver> make_sph_solver(Backend backend, const terrain::Terrain& terrain, const sph::SphConfig& config,
                                             std::string& chosen);

/// The shallow-water engine's solver for `backend`, chosen as make_sph_solver chooses. Over several MPI
/// ranks on the GPU: the CPU solver's decomposition with its depth, force and kick-drift passes on this
/// rank's GPU (shallow/particle_passes.hpp).
std::unique_ptr<shallow::Solver> make_shallow_solver(Backend backend, const terrain::Terrain& terrain,
                                                     const shallow::ShallowConfig& config, std::string& chosen);

/// The carpet for `backend`, chosen as make_sph_solver chooses.
std::unique_ptr<carpet::Carpet> make_carpet(Backend backend, const terrain::Terrain& terrain, const carpet::CarpetConfig& config,
                                            double particle_spacing);

/// The hand-off between rain, SPH and carpet: on the device when all three are CUDA backends
/// (nothing but the births count crosses to the host), else through host copies.
std::unique_ptr<pipeline::HandOff> make_hand_off(const terrain::Terrain& terrain, rain::RainModel* rain, sph::Solver& sph,
                                                 carpet::Carpet* carpet);

}  // namespace rainflood::backends
