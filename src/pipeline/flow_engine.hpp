#pragma once
// The flow-engine interface the pipeline talks to (`rainflood run`, the preview, checkpoints): rain
// falls, the engine takes the precipitation matrix's water, moves it over the terrain and hands the
// water surface back to the rain. Two engines sit behind it, side by side:
//   - ShallowEngine (shallow_engine.cpp, src/shallow/): depth-integrated SPH, rain added as mass, the
//     default of `rainflood run` (run.engine = "shallow");
//   - Sph3dEngine (sph3d_engine.cpp, src/sph/ + src/carpet/): the paper's 3D SPH with rain births and
//     the carpet (run.engine = "sph3d").
// Both keep the water balance exact in integer volume counts and check it after every step.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "parallel/comm.hpp"
#include "pipeline/coupling.hpp"
#include "rain/rain_model.hpp"
#include "shallow/shallow_solver.hpp"
#include "sph/inflow.hpp"
#include "sph/solver.hpp"

namespace rainflood::pipeline {

/// Points to draw the particles at (the preview): absolute elevations [m], local x, y [m].
struct ParticlePoints {
  std::vector<float> x, y, z;
  float radius_m = 0;
};

/// Everything an engine needs to continue bit for bit (CPU backend); an engine fills its own part.
struct EngineState {
  std::string engine;  ///< "shallow" or "sph3d"
  rain::RainState rain;
  // sph3d
  sph::SolverState sph;
  sph::InflowSet::State inflow;
  Coupling::State coupling;
  std::vector<float> carpet;
  // shallow
  shallow::SolverState shallow;
  double shallow_time = 0;
  std::int64_t shallow_births = 0;
  std::vector<std::uint64_t> shallow_inflow_booked;  ///< counts booked per inflow source
  core::Grid<float> shallow_surface;                 ///< the rain's collision surface
  // both, when a soil is set (infiltration.*)
  soil::SoilState soil;
};

class FlowEngine {
public:
  virtual ~FlowEngine() = default;
  /// "shallow" or "sph3d".
  [[nodiscard]] virtual std::string name() const = 0;
  /// The flow solver's backend, e.g. "cpu-openmp (2 threads)".
  [[nodiscard]] virtual std::string flow_backend() const = 0;
  /// Advances the rain by dt [s] (dt <= rain().max_step(dt)), then the flow as its stable step
  /// demands. Throws Error when the water balance does not close.
  virtual CoupledStep step(double dt) = 0;
  [[nodiscard]] virtual WaterBalance balance() = 0;
  [[nodiscard]] virtual double time() const = 0;
  [[nodiscard]] virtual rain::RainModel& rain() = 0;
  [[nodiscard]] virtual std::int64_t particle_count() const = 0;
  /// Particles born so far (rain, inflow; and splits for the shallow engine).
  [[nodiscard]] virtual std::int64_t births() const = 0;
  /// Water depth [m] and depth-averaged speed [m/s] per DEM cell now.
  [[nodiscard]] virtual core::Grid<float> depth_on_dem() = 0;
  [[nodiscard]] virtual core::Grid<float> speed_on_dem() = 0;
  /// The particles as points to draw (a host copy).
  [[nodiscard]] virtual ParticlePoints particle_points() = 0;
  /// The particle spacing [m] (3D) or the resolution the splitting and merging keep (shallow).
  [[nodiscard]] virtual double resolution_m() const = 0;
  /// One line on the engine's set-up for the run's log.
  [[nodiscard]] virtual std::string describe() const = 0;
  /// Times each stage of every step (the preview's overlay, benchmarks).
  virtual void set_stage_timing(bool on) = 0;
  /// Gives the engine a soil that takes water from the cells (infiltration.*), before the first step.
  virtual void set_soil(soil::Soil soil) = 0;
  /// Cumulative infiltration per DEM cell [m of water]; 0 everywhere without a soil, NaN at nodata.
  [[nodiscard]] virtual core::Grid<float> infiltration_on_dem() = 0;
  [[nodiscard]] virtual EngineState save_state() = 0;
  /// @throws ConfigError when the state is another engine's
  virtual void restore_state(const EngineState& s) = 0;
};

/// A soil's cumulative infiltration [m] per DEM cell, or 0 on every valid cell without one (NaN at nodata).
core::Grid<float> infiltration_map(const soil::Soil& soil, const terrain::Terrain& terrain);

/// The 3D engine: owns the coupling (rain, 3D SPH, inflows) and the carpet it surfaces through.
std::unique_ptr<FlowEngine> make_sph3d_engine(std::unique_ptr<Coupling> coupling, std::unique_ptr<carpet::Carpet> carpet,
                                              const terrain::Terrain& terrain);

/// The shallow-water engine: rain (any backend), the shallow-water solver, point and line inflows as mass.
/// @param ranks the ranks of a run split over MPI (the solver's): needed, with two or more, when the
///   rain steps a share of the drops (rain::share_of_drops); then balance(), save_state() and
///   restore_state() are collective
std::unique_ptr<FlowEngine> make_shallow_engine(const terrain::Terrain& terrain, std::unique_ptr<rain::RainModel> rain,
                                                std::unique_ptr<shallow::Solver> solver, std::vector<sph::InflowSource> inflows,
                                                std::shared_ptr<parallel::Comm> ranks = nullptr);

}  // namespace rainflood::pipeline
