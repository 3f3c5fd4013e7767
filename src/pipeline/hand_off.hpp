#pragma once
// The hand-offs of one coupled step (paper Fig. 3): whole particles out of the rain's precipitation
// matrix into the SPH, and after the SPH sub-steps the water surface (carpet, or highest particle
// per cell) back into the rain's collision test. HostHandOff (hand_off.cpp) goes through host copies
// and works with any backends; the CUDA hand-off (kernels/device_hand_off.cu) keeps the particles,
// the matrix, the births and the carpet on the device. src/backends/ chooses.
#include <cstdint>
#include <memory>
#include <string>

#include "carpet/carpet.hpp"
#include "core/grid.hpp"
#include "rain/rain_model.hpp"
#include "sph/solver.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::pipeline {

/// The particles as the solver holds them, copied to the host only when somebody asks, once per
/// solver state.
class ParticleCache {
public:
  explicit ParticleCache(sph::Solver& solver) : m_solver(solver) {}
  [[nodiscard]] const sph::ParticleBatch& get() {
    if (!m_fresh) {
      m_batch = m_solver.read_particles().particles;
      m_fresh = true;
    }
    return m_batch;
  }
  /// The solver moved: the next get() copies again.
  void invalidate() { m_fresh = false; }

private:
  sph::Solver& m_solver;
  sph::ParticleBatch m_batch;
  bool m_fresh = false;
};

class HandOff {
public:
  virtual ~HandOff() = default;
  /// "host" or "device (CUDA)".
  [[nodiscard]] virtual std::string where() const = 0;
  /// Drains whole particles from the rain's matrix (paper eq. 22) and adds them to the solver, placed
  /// as sph::place_births places them (seed and birth step key the draws). @return particles born
  virtual std::int64_t rain_births(std::uint64_t seed, std::uint32_t birth_step) = 0;
  /// After the SPH has caught up by dt [s]: the carpet (when there is one) from the particles, and the
  /// water surface as the rain's collision height field.
  virtual void surface_to_rain(double dt, ParticleCache& particles) = 0;
  /// The collision height field last given to the rain [m, absolute], NaN at nodata (a host copy).
  [[nodiscard]] virtual core::Grid<float> surface() = 0;
  /// Resumes from a checkpoint's surface.
  virtual void restore_surface(const core::Grid<float>& surface) = 0;
};

/// Through host copies: births placed by sph::place_births, the carpet updated from read_particles().
/// @param rain may be null; @param carpet may be null (then the highest particle per DEM cell)
std::unique_ptr<HandOff> make_host_hand_off(const terrain::Terrain& terrain, rain::RainModel* rain, sph::Solver& sph,
                                            carpet::Carpet* carpet);

}  // namespace rainflood::pipeline
