#pragma once
// The shallow-water (depth-integrated) SPH engine's solver (../shared/SHALLOW.md, docs/shallow.md):
// one interface, the CPU (OpenMP) backend in cpu_shallow_solver.cpp; the CUDA backend comes later
// (kernels/). The per-particle physics is physics/shallow_particle.hpp, shared by both.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/grid.hpp"
#include "physics/shallow_particle.hpp"
#include "physics/shallow_passes.hpp"
#include "physics/volume_units.hpp"
#include "scenario/scenario.hpp"
#include "shallow/particle_passes.hpp"
#include "sph/solver.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::parallel {
class Comm;
}

namespace rainflood::shallow {

/// Scenario parameters of the engine (units in the names).
struct ShallowConfig {
  double gravity_m_s2 = 9.81;
  double smoothing_ratio = 1.3;       ///< eta: h = eta sqrt(V / d)
  double viscosity_alpha = 1.0;       ///< Monaghan's artificial viscosity (the stabilising term)
  double viscosity_separating_share = 0.3;  ///< of alpha for pairs moving apart (damps a lake's noise)
  double manning_n = 0.03;            ///< [s/m^(1/3)] where the terrain has no per-cell raster
  double cfl = 0.3;                   ///< dt <= cfl h / (|u| + sqrt(g d))
  double resolution_m = 0.0;          ///< particle spacing the splitting and merging aim at; 0 = the DEM cell
  double birth_depth_m = 0.001;       ///< a dry cell's rain becomes a particle at this depth over the cell
  double friction_depth_min_m = 1e-4; ///< the friction's depth is at least this
  double split_area = 3.0;            ///< split a particle whose area V/d exceeds this x resolution^2
  double merge_area = 0.2;            ///< merge a particle whose area falls below this x resolution^2
  bool edges_open = true;             ///< domain edges: outflow (true) or walls
  bool nodata_open = true;            ///< nodata cells: outflow (true) or walls
  /// Adaptive resolution (docs/shallow.md): each particle's target size follows the flow, between
  /// resolution_m (the finest) and coarsest_m; false: every particle aims at resolution_m. Off by default
  /// until a lake at rest stays at rest with mixed sizes (docs/shallow.md, "Adaptive resolution").
  bool adaptive = false;
  double coarsest_m = 0.0;            ///< [m] 0 = k_default_coarsening x the finest
};
/// shallow.coarsest_m's default, as a multiple of the finest size: 8 cells, so that a lake's inside
/// carries about 1/64 of the particles it would at the DEM's resolution, while the depth map still draws
/// it cell by cell (its surface less the bed).
inline constexpr double k_default_coarsening = 8.0;
// The target size's constants (physics::ShallowAdaptParams; docs/shallow.md says why these values).
inline constexpr float k_adapt_depth_scale_m = 0.1f;  ///< [m] water shallower than this stays at the finest size
inline constexpr float k_adapt_froude_scale = 0.2f;   ///< Froude numbers above this stay at the finest size
inline constexpr float k_adapt_bed_share = 1.0f;      ///< the bed varies by at most the depth across a particle
inline constexpr float k_adapt_edge_ratio = 2.0f;     ///< sizes grow by at most half the distance from a dry cell or a finer particle
inline constexpr float k_adapt_split_froude_factor = 3.0f;  ///< a particle splits for its speed above 3 x froude_scale
inline constexpr float k_adapt_wall_ratio = 1.0f;     ///< a particle is at most its distance to a wall, nodata or the domain's edge

/// Particles on the host, structure of arrays, in the solver's order.
struct Particles {
  std::vector<float> x, y;    ///< [m] local frame
  std::vector<float> u, v;    ///< [m/s]
  std::vector<float> d, h;    ///< depth and smoothing length [m] of the last step (0 for new ones)
  std::vector<physics::VolumeCount> volume;  ///< [counts of 1e-12 m^3]
  [[nodiscard]] std::size_t size() const { return x.size(); }
  void push(float px, float py, physics::VolumeCount vol, float pu = 0, float pv = 0);
  /// Appends particle i of `from`, every field.
  void push_copy(const Particles& from, std::size_t i);
  void clear();
  [[nodiscard]] physics::VolumeTotal total_volume() const;
};

/// Everything the solver needs to continue bit for bit (checkpoints).
struct SolverState {
  Particles particles;
  std::vector<float> ax, ay;  ///< the last step's accelerations [m/s^2]: they bound the next step
  physics::VolumeTotal outflow = 0;
  double time = 0;
  std::uint64_t steps = 0;
  std::int64_t splits = 0, merges = 0;
};

/// What one step did.
struct StepReport {
  double dt = 0;              ///< [s]
  int splits = 0, merges = 0;
  std::int64_t left = 0;      ///< particles that left through open boundaries
  float max_speed = 0;        ///< [m/s] after the step
  float max_depth = 0;        ///< [m] of a particle
};

/// A NaN or Inf in the state after a step: the same error as the 3D engine's.
using NumericalError = sph::NumericalError;

class Solver {
public:
  virtual ~Solver() = default;
  [[nodiscard]] virtual std::string backend_name() const = 0;
  /// Appends particles (depth and h are estimated from the DEM cell when 0).
  virtual void add_particles(const Particles& p) = 0;
  /// Advances by dt [s] (at most stable_dt()).
  virtual StepReport step(double dt) = 0;
  /// The largest stable step [s] of the present state (CFL on the wave speed, acceleration bound).
  [[nodiscard]] virtual double stable_dt() = 0;
  /// 1 for every DEM cell that holds a particle centre now, or lies under a particle's footprint (the
  /// disc of its area V / d, where the bed is below its surface): the cells whose rain goes to particles.
  [[nodiscard]] virtual core::Grid<std::uint8_t> wet_cells() = 0;
  /// Rain as mass: each cell's volume goes to the particles whose centres lie in it, in equal integer
  /// shares (the first takes the remainder; momentum is kept, so they slow); else to the nearest
  /// particle whose footprint covers it; a cell with neither gives birth to a particle at its centre
  /// holding the whole volume.
  virtual void add_cell_volume(const core::Grid<physics::VolumeCount>& volume) = 0;
  /// Water depth [m] per DEM cell: each particle's volume spread over the cells by a kernel normalised
  /// to it, so the volume under the map equals the particles' (to rounding).
  [[nodiscard]] virtual core::Grid<float> depth_map() = 0;
  /// Depth-averaged speed [m/s] per DEM cell, volume-weighted by the same kernel (0 where dry).
  [[nodiscard]] virtual core::Grid<float> speed_map() = 0;
  [[nodiscard]] virtual const Particles& particles() = 0;
  [[nodiscard]] virtual std::int64_t particle_count() const = 0;
  [[nodiscard]] virtual physics::VolumeTotal held() const = 0;
  [[nodiscard]] virtual physics::VolumeTotal outflow() const = 0;
  [[nodiscard]] virtual SolverState save_state() const = 0;
  virtual void restore_state(const SolverState& s) = 0;
  [[nodiscard]] virtual double time() const = 0;
  [[nodiscard]] virtual std::int64_t splits() const = 0;
  [[nodiscard]] virtual std::int64_t merges() const = 0;
  /// The resolution the splitting and merging keep [m].
  [[nodiscard]] virtual double resolution_m() const = 0;
  /// The smallest particle a dry cell gives birth to [counts].
  [[nodiscard]] virtual physics::VolumeCount birth_volume() const = 0;
};

/// The most a run can need: every DEM cell wet, one particle per resolution cell and a half again for
/// splits, plus the per-cell grids.
struct MemoryEstimate {
  double resolution_m = 0;
  double particles = 0;
  double bytes = 0;
};
/// @param resolution_m 0 = the DEM cell
MemoryEstimate estimate_memory(int nx, int ny, double dx, double dy, double resolution_m);

/// @throws ConfigError naming the shallow.* key of a value out of range
void validate(const ShallowConfig& c);

/// The engine's settings from a scenario's shallow.*, sph.manning_n, sph.edges and sph.nodata keys.
ShallowConfig config_of(const scenario::Scenario& sc);

/// The constants both backends derive from the terrain and the configuration (lengths in m).
struct SolverConstants {
  physics::ShallowParams params{};
  float separating_share = 0;  ///< of alpha, for pairs moving apart
  float cell_area = 1;         ///< [m^2] of a DEM cell
  float resolution = 1;        ///< the finest spacing the splitting and merging keep [m]
  float coarsest = 1;          ///< the coarsest target size [m] (= resolution without adaptivity)
  physics::ShallowAdaptParams adapt{};  ///< the target size's criteria
  float h_max = 1;             ///< the largest smoothing length (2 eta coarsest)
  float cell_max = 1;          ///< the neighbour grid's largest cell (2 eta resolution): coarse particles search more cells
  float splat_h = 1;           ///< the depth map's smallest smoothing length (0.6 of the larger cell side)
  float width = 1, height = 1; ///< of the domain
  float lattice_norm = 1;      ///< 1 / sum of W over the square lattice: a lattice has its depth exactly
  float h_birth = 1;           ///< the smoothing length a new particle starts with: eta sqrt(cell area), within [h_min, h_max]
  physics::VolumeCount birth_volume = 1;  ///< the smallest particle a dry cell gives birth to [counts]
};
SolverConstants solver_constants(const terrain::Terrain& t, const ShallowConfig& c);
/// The neighbour grid's square cells for a largest smoothing length h_top [m]: at least 1.25 h_top (so
/// 2h fits two cells, and h may grow to the cell size in the depth pass) and the splat's h, at most
/// h_max (or the splat's h). Cells of half that size searched fewer particles but more cells, and ran
/// the kettle slower (docs/PERFORMANCE.md).
struct NeighbourCells {
  float size = 1;  ///< [m]
  int nx = 1, ny = 1;
};
NeighbourCells neighbour_cells_for(float h_top, const SolverConstants& k);

/// Particles as the solvers take them in: d = V / cell area and h = h_birth where the input has none
/// (0), h within [h_min, h_max].
Particles prepared_particles(const Particles& in, const SolverConstants& k);
/// The one-line error of a particle that would pass the volume cap (physics::k_particle_volume_cap).
std::string particle_cap_message(double time_s, double resolution_m);
/// The one-line error of a non-finite velocity or position after a step of dt_s.
std::string non_finite_message(double time_s, double dt_s);
/// 1 for every DEM cell within a kernel's reach (2 h_max) of a closed nodata cell; all 0 when nodata is open.
core::Grid<std::uint8_t> near_nodata_walls(const core::Grid<std::uint8_t>& valid, bool nodata_open, float h_max, float dx, float dy);
/// Infiltration from the particles, on a solver's saved state (both backends: save, take, restore):
/// each DEM cell gives up to limit[c] [counts] of the water the depth map `depth` [m] puts on it, from
/// the particles whose centres lie in it (in shares of their volumes), or else from the nearest particle
/// within 3 cells (whose kernel spread the water there); emptied particles are removed. dx, dy: the DEM
/// cell [m]. @return what each cell gave [counts]
core::Grid<physics::VolumeCount> take_from_cells(SolverState& s, const core::Grid<physics::VolumeCount>& limit,
                                                 const core::Grid<float>& depth, float dx, float dy);
/// Bytes per particle of the CPU backend (arrays, sort buffers, neighbour grid share).
double cpu_bytes_per_particle();
/// comm: the ranks the domain is split over (nullptr: one rank). With several, every call is collective;
/// particles() is this rank's, the maps, the counts and the volumes are every rank's, and a saved state
/// holds every rank's particles (so it restores on any number of ranks).
/// passes: where the depth, force and kick-drift passes run (shallow/particle_passes.hpp: a GPU); null =
/// this process's OpenMP threads. The results are the same functions' on the same particles.
std::unique_ptr<Solver> make_cpu_solver(const terrain::Terrain& terrain, const ShallowConfig& config,
                                        std::shared_ptr<parallel::Comm> comm = nullptr,
                                        std::unique_ptr<ParticlePasses> passes = nullptr);

}  // namespace rainflood::shallow
