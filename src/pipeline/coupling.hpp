#pragma once
// The paper's loop (Fig. 3, DESIGN.md §1): rain step, SPH births from the precipitation matrix and
// the inflow sources, SPH sub-steps, and the water surface handed back to the rain's collision test.
// The water balance is checked after every step, exactly, in integer volume counts.
#include <cstdint>
#include <memory>

#include "carpet/carpet.hpp"
#include "pipeline/hand_off.hpp"
#include "physics/volume_units.hpp"
#include "rain/rain_model.hpp"
#include "soil/soil.hpp"
#include "sph/inflow.hpp"
#include "sph/solver.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::pipeline {

/// Every volume of the run [counts of 1e-12 m^3]; to_m3() converts.
struct WaterBalance {
  physics::VolumeTotal rain_delivered = 0;    ///< reached the ground or the water
  physics::VolumeTotal rain_in_flight = 0;
  physics::VolumeTotal rain_outside = 0;      ///< fell outside the domain
  physics::VolumeTotal inflow_delivered = 0;
  physics::VolumeTotal initial = 0;           ///< water placed before the run (add_initial_water)
  physics::VolumeTotal held = 0;              ///< particles x V
  physics::VolumeTotal matrix_remainder = 0;  ///< rain not yet a whole particle
  physics::VolumeTotal inflow_remainder = 0;
  physics::VolumeTotal outflow = 0;           ///< particles that left x V
  physics::VolumeTotal infiltrated = 0;       ///< taken by the soil (infiltration.*)
  /// (held + remainders + outflow + infiltrated) - (initial + rain delivered + inflow delivered): zero
  /// when nothing is lost.
  [[nodiscard]] double error_m3() const;
  [[nodiscard]] bool closes() const;
};

/// Fills the rain's terms of a balance (delivered, in flight, outside, waiting in the matrix) from its totals.
void add_rain_terms(WaterBalance& b, rain::RainModel& rain);
void add_rain_terms(WaterBalance& b, const rain::RainTotals& totals);

/// Wall time of one coupled step's stages [s] (paper Table I's columns). The rain's collision test is
/// part of its step (one kernel), so rain and collision are one figure.
struct StageSeconds {
  double rain = 0;    ///< drops falling and colliding with the surface
  double sph = 0;     ///< births and the SPH sub-steps
  double carpet = 0;  ///< the carpet's update and the surface handed back to the rain
};

/// What one coupled step did.
struct CoupledStep {
  int sph_substeps = 0;   ///< 0 when the SPH waits for a later rain step (paper: every m steps)
  double sph_dt = 0;      ///< [s] of each sub-step
  std::int64_t births = 0;
  int retries = 0;
  StageSeconds seconds;  ///< measured only after set_stage_timing(true)
};

class Coupling {
public:
  /// @param rain may be null (inflow only); @param sph the solver on `terrain`
  Coupling(const terrain::Terrain& terrain, std::unique_ptr<rain::RainModel> rain, std::unique_ptr<sph::Solver> sph,
           sph::InflowSet inflows, std::uint64_t seed);

  /// Advances the rain by dt [s] (dt <= rain->max_step(dt)), then brings the SPH up to the same time
  /// when its stable step demands it. Throws Error when the water balance does not close.
  CoupledStep step(double dt);
  /// Places water present at the start (a river or a lake already there) and books it in the balance
  /// as `initial`, so that the balance still closes exactly.
  void add_initial_water(const sph::ParticleBatch& batch);
  [[nodiscard]] WaterBalance balance();
  [[nodiscard]] double time() const { return m_time; }
  [[nodiscard]] sph::Solver& sph() { return *m_sph; }
  [[nodiscard]] rain::RainModel* rain() { return m_rain.get(); }
  [[nodiscard]] const sph::InflowSet& inflows() const { return m_inflows; }
  /// Uses the carpet (updated after every SPH catch-up) as the rain's collision surface instead of the
  /// highest particle per DEM cell, through host copies. The carpet must outlive the coupling.
  void set_carpet(carpet::Carpet* carpet);
  /// Replaces the hand-off (e.g. the device-resident one of a GPU run, from backends::make_hand_off).
  void set_hand_off(std::unique_ptr<HandOff> hand_off) { m_hand_off = std::move(hand_off); }
  [[nodiscard]] const HandOff& hand_off() const { return *m_hand_off; }
  /// Times each stage of every step, waiting for the rain's device work to end inside its own stage
  /// (a little slower on the GPU; for the preview's overlay and benchmarks).
  void set_stage_timing(bool on) { m_time_stages = on; }
  /// The solver's particles, copied to the host at most once per SPH catch-up (a device download on
  /// the GPU, only when a product asks).
  [[nodiscard]] const sph::ParticleBatch& particles() { return m_particles.get(); }
  /// Particles born so far (rain and inflow).
  [[nodiscard]] std::int64_t births() const { return m_born; }
  /// The collision height field last given to the rain: max(terrain, water top), NaN at nodata.
  [[nodiscard]] core::Grid<float> surface() { return m_hand_off->surface(); }

  /// Checkpoint state of the loop itself (the rain, the solver and the inflows save their own).
  struct State {
    double time = 0;
    std::uint32_t births_step = 0;
    std::int64_t born = 0;
    physics::VolumeTotal initial = 0;
    core::Grid<float> surface;
  };
  [[nodiscard]] State save_state() { return {m_time, m_births_step, m_born, m_initial, m_hand_off->surface()}; }
  void restore_state(const State& s);
  [[nodiscard]] sph::InflowSet& inflows_mutable() { return m_inflows; }
  /// The soil that takes water from the cells at every catch-up (the rain waiting in the matrix first,
  /// then whole particles touching the bed); inactive by default.
  void set_soil(soil::Soil soil) { m_soil = std::move(soil); }
  [[nodiscard]] soil::Soil& soil() { return m_soil; }

private:
  void catch_up();
  /// The soil's share of the interval dt [s] before a catch-up's births.
  void infiltrate(double dt);
  /// The inflow and particle terms of the balance (no rain terms).
  [[nodiscard]] WaterBalance sph_side_balance() const;

  const terrain::Terrain& m_terrain;
  std::unique_ptr<rain::RainModel> m_rain;
  std::unique_ptr<sph::Solver> m_sph;
  ParticleCache m_particles;
  std::unique_ptr<HandOff> m_hand_off;
  sph::InflowSet m_inflows;
  std::uint64_t m_seed;
  core::Grid<float> m_bed;  ///< above the solver datum (inflow placement, the soil's contact); empty until either needs it
  double m_time = 0;
  std::uint32_t m_births_step = 0;
  std::int64_t m_born = 0;
  physics::VolumeTotal m_initial = 0;  ///< [counts] placed by add_initial_water
  CoupledStep m_last;
  bool m_time_stages = false;
  soil::Soil m_soil;
};

}  // namespace rainflood::pipeline
