#pragma once
// One rain interface, two backends behind it (cpu_rain_model.cpp, kernels/rain_cuda_model.cu),
// chosen at run time by src/backends/make_backend.cpp.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "physics/rain_drop.hpp"
#include "physics/volume_units.hpp"
#include "rain/rain_setup.hpp"
#include "rain/storm.hpp"

namespace rainflood::rain {

/// Water volume bookkeeping in exact counts (physics::k_volume_unit_m3 each).
struct RainTotals {
  physics::VolumeTotal delivered = 0;   ///< hits so far (in the matrix now, or drained from it)
  physics::VolumeTotal drained = 0;     ///< the part of `delivered` taken out as SPH particles
  physics::VolumeTotal in_flight = 0;   ///< carried by drops still falling
  physics::VolumeTotal outside = 0;     ///< fell outside the domain (sideways, or onto nodata)
  std::uint64_t hits = 0;
  [[nodiscard]] double delivered_m3() const { return physics::to_m3(delivered); }
  [[nodiscard]] double in_flight_m3() const { return physics::to_m3(in_flight); }
  [[nodiscard]] double outside_m3() const { return physics::to_m3(outside); }
  [[nodiscard]] double released_m3() const { return physics::to_m3(delivered + in_flight + outside); }
};

/// A host copy of the precipitation matrix (on the terrain grid).
struct PrecipitationMatrix {
  core::Grid<std::uint32_t> hits;
  core::Grid<physics::VolumeCount> volume;
};

/// A host copy of the drops, for tests and the preview.
struct DropSnapshot {
  std::vector<float> x, y, z, vx, vy, vz;
  std::vector<physics::VolumeCount> carried;
};

/// Everything a rain model needs to continue exactly where it stopped (checkpoints).
struct RainState {
  DropSnapshot drops;
  PrecipitationMatrix matrix;
  physics::VolumeTotal outside = 0;
  physics::VolumeTotal drained = 0;
  std::uint64_t hits = 0;
  double time = 0;
  std::uint32_t step = 0;
};

class RainModel {
public:
  /// @param heights the collision height field (carpet) on the terrain grid [m], NaN = nodata
  RainModel(RainSetup setup, Storm storm, float cell_dx, float cell_dy);
  virtual ~RainModel();
  RainModel(const RainModel&) = delete;
  RainModel& operator=(const RainModel&) = delete;

  /// "cpu-openmp (2 threads)", "cuda (NVIDIA H100 80GB HBM3)".
  [[nodiscard]] virtual std::string backend_name() const = 0;
  /// Replaces the collision height field (the carpet of the last SPH step; terrain where dry).
  virtual void set_height_field(const core::Grid<float>& heights) = 0;
  [[nodiscard]] virtual PrecipitationMatrix read_matrix() = 0;
  /// Replaces the precipitation matrix (the ranks' merge, rain/rain_over_ranks.hpp); same grid.
  virtual void write_matrix(const PrecipitationMatrix& matrix) = 0;
  [[nodiscard]] virtual DropSnapshot read_drops() = 0;
  [[nodiscard]] virtual RainTotals totals() = 0;
  /// Takes whole SPH particles out of the matrix (paper eq. 22 with K = particle_volume / volume per
  /// hit, DESIGN.md §6): per cell floor(volume / particle_volume) births; the remainder stays.
  /// @return births per cell on the terrain grid
  [[nodiscard]] virtual core::Grid<std::uint32_t> drain_particles(physics::VolumeCount particle_volume) = 0;
  /// Rain as mass (the shallow-water engine): takes the whole volume of every cell where take[c] is 1
  /// (it holds water to add it to), and of every other cell holding at least min_volume (a birth).
  /// @return the volume taken per cell [counts]; drained() grows by its sum
  [[nodiscard]] virtual core::Grid<physics::VolumeCount> drain_volume(const core::Grid<std::uint8_t>& take,
                                                                      physics::VolumeCount min_volume) = 0;
  /// Infiltration: takes up to limit[c] from each cell's waiting volume (the soil takes the rain that
  /// stands on it before it becomes a particle or joins one).
  /// @return the volume taken per cell [counts]; drained() grows by its sum
  [[nodiscard]] virtual core::Grid<physics::VolumeCount> take_volume(const core::Grid<physics::VolumeCount>& limit) = 0;
  /// The whole state, and back (a checkpoint and its resume continue bit for bit on the CPU).
  [[nodiscard]] RainState save_state();
  void restore_state(const RainState& state);
  /// Waits until every step issued so far is done (GPU backends run asynchronously).
  virtual void synchronize() {}

  /// Advances every drop by dt [s] from the current time. dt must not cross a storm breakpoint:
  /// use max_step(dt) first. Volume gathered in [t, t+dt] is exactly the storm's, in counts.
  void step(double dt);
  /// dt clipped so that the step ends at the next storm breakpoint at the latest.
  [[nodiscard]] double max_step(double dt) const;
  [[nodiscard]] double time() const { return m_time; }
  [[nodiscard]] const RainSetup& setup() const { return m_setup; }
  [[nodiscard]] const Storm& storm() const { return m_storm; }
  [[nodiscard]] std::uint32_t steps_taken() const { return m_step; }
  /// Volume taken out of the matrix so far (as particles, as mass, into the soil) [counts]; kept on the
  /// host by every backend.
  [[nodiscard]] physics::VolumeTotal drained() const { return m_drained; }

protected:
  /// Initial fill of the atmosphere; backends call it once their buffers exist.
  [[nodiscard]] physics::RainStepParams initial_params() const;
  virtual void advance(const physics::RainStepParams& params) = 0;
  /// Replaces the per-site gain rates [counts/s] (gridded storms; empty = uniform).
  virtual void upload_site_rates(const std::vector<double>& rates) = 0;
  /// Backend part of save_state / restore_state: drops, matrix and the backend's own counters.
  virtual void save_arrays(RainState& state) = 0;
  virtual void restore_arrays(const RainState& state) = 0;
  [[nodiscard]] const std::vector<double>& site_rates() const { return m_site_rates; }

  RainSetup m_setup;
  Storm m_storm;
  physics::VolumeTotal m_drained = 0;  ///< drain_particles adds to it
  float m_cell_dx;
  float m_cell_dy;

private:
  [[nodiscard]] physics::RainStepParams base_params() const;
  void update_site_rates(double t);

  double m_time = 0;
  std::uint32_t m_step = 0;
  int m_frame = -2;  ///< frame whose rates are uploaded (-2: none yet)
  std::vector<double> m_site_rates;
};

/// The CPU (OpenMP) backend.
std::unique_ptr<RainModel> make_cpu_rain_model(RainSetup setup, Storm storm, const core::Grid<float>& heights,
                                               float cell_dx, float cell_dy);

}  // namespace rainflood::rain
