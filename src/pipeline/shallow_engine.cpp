// The shallow-water engine's loop (../shared/SHALLOW.md): rain step; when the flow's stable step
// demands it, the rain's precipitation matrix goes into the particles as mass (a dry cell's water waits
// in the matrix until it makes a particle of the birth volume), the inflows' volume likewise, then the
// solver's sub-steps, and the surface (bed + depth map) back to the rain's collision test. The water
// balance is checked exactly after every step: rain + inflow = held + outflow + waiting.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "pipeline/flow_engine.hpp"
#include "rain/rain_over_ranks.hpp"

namespace rainflood::pipeline {

namespace {

using physics::VolumeCount;
using physics::VolumeTotal;
/// The longest the flow waits for the rain [s] (its stable step is unbounded on a dry domain).
constexpr double k_longest_wait_s = 10.0;

/// The DEM cells an inflow source delivers to: its cell (a point), or every cell the segment crosses.
std::vector<std::size_t> source_cells(const sph::InflowSource& s, const terrain::Terrain& t) {
  std::vector<std::size_t> cells;
  const double length = std::hypot(s.x1 - s.x0, s.y1 - s.y0);
  const int samples = std::max(1, static_cast<int>(std::ceil(4.0 * length / std::min(t.dx, t.dy))));
  for (int k = 0; k <= samples; ++k) {
    const double f = samples > 0 ? static_cast<double>(k) / samples : 0.0;
    const int ix = std::clamp(static_cast<int>((s.x0 + f * (s.x1 - s.x0)) / t.dx), 0, t.nx() - 1);
    const int iy = std::clamp(static_cast<int>((s.y0 + f * (s.y1 - s.y0)) / t.dy), 0, t.ny() - 1);
    const std::size_t c = t.elevation.index(ix, iy);
    if (t.valid.data[c] && std::find(cells.begin(), cells.end(), c) == cells.end()) cells.push_back(c);
  }
  if (cells.empty()) throw ConfigError("inflow '" + s.name + "': every cell it crosses is nodata; expected a source on valid cells");
  return cells;
}

class ShallowEngine final : public FlowEngine {
public:
  ShallowEngine(const terrain::Terrain& terrain, std::unique_ptr<rain::RainModel> rain, std::unique_ptr<shallow::Solver> solver,
                std::vector<sph::InflowSource> inflows, std::shared_ptr<parallel::Comm> ranks)
      : m_terrain(terrain), m_rain(std::move(rain)), m_solver(std::move(solver)), m_inflows(std::move(inflows)) {
    if (m_rain->setup().split()) {
      if (!ranks || ranks->size() < 2)
        throw Error("shallow engine: the rain steps a share of the drops, and no ranks were given to merge the shares");
      m_rain_ranks = std::make_unique<rain::RainOverRanks>(std::move(ranks), *m_rain);
    }
    for (const auto& s : m_inflows) m_inflow_cells.push_back(source_cells(s, terrain));
    m_inflow_booked.assign(m_inflows.size(), 0);
    m_surface = terrain::dry_surface(terrain);
  }

  [[nodiscard]] std::string name() const override { return "shallow"; }
  [[nodiscard]] std::string flow_backend() const override { return m_solver->backend_name(); }
  [[nodiscard]] double time() const override { return m_time; }
  [[nodiscard]] rain::RainModel& rain() override { return *m_rain; }
  [[nodiscard]] std::int64_t particle_count() const override { return m_solver->particle_count(); }
  [[nodiscard]] std::int64_t births() const override { return m_births; }
  [[nodiscard]] core::Grid<float> depth_on_dem() override { return m_solver->depth_map(); }
  [[nodiscard]] core::Grid<float> speed_on_dem() override { return m_solver->speed_map(); }
  void set_stage_timing(bool on) override { m_time_stages = on; }
  void set_soil(soil::Soil soil) override { m_soil = std::move(soil); }
  [[nodiscard]] core::Grid<float> infiltration_on_dem() override { return infiltration_map(m_soil, m_terrain); }
  [[nodiscard]] double resolution_m() const override { return m_solver->resolution_m(); }

  [[nodiscard]] std::string describe() const override {
    char line[300];
    std::snprintf(line, sizeof line,
                  "engine shallow (depth-integrated SPH): resolution %.3f m, a dry cell's rain becomes a particle at %.4g m3 "
                  "(%.2f mm over the cell)",
                  m_solver->resolution_m(), physics::to_m3(m_solver->birth_volume()),
                  1000.0 * physics::to_m3(m_solver->birth_volume()) / (m_terrain.dx * m_terrain.dy));
    return line;
  }

  CoupledStep step(double dt) override {
    const auto t0 = std::chrono::steady_clock::now();
    m_rain->step(dt);
    if (m_time_stages) m_rain->synchronize();
    m_time += dt;
    CoupledStep out;
    const auto t1 = std::chrono::steady_clock::now();
    if (m_time_stages) out.seconds.rain = std::chrono::duration<double>(t1 - t0).count();
    const double lag = m_time - m_solver->time();
    // The flow waits at most its stable step (the soil's interval with a soil) and at most
    // k_longest_wait_s (a dry domain's or a lone film's step is a minute or more), so that rain is born
    // near the time its cell reaches the birth volume; an inflow that delivers water joins the flow at
    // once, so that a hydrograph keeps its timing.
    const double wait = std::min(k_longest_wait_s, m_soil.catch_up_within(m_solver->stable_dt()));
    if (lag + dt > wait || inflow_due()) catch_up(out);
    const WaterBalance b = balance_without_flight();
    if (!b.closes()) {
      std::ostringstream msg;
      msg << "water balance: " << b.error_m3() << " m^3 unaccounted for at t = " << m_time << " s (shallow-water engine)";
      throw Error(msg.str());
    }
    return out;
  }

  [[nodiscard]] WaterBalance balance() override {
    WaterBalance b = balance_without_flight();
    add_rain_terms(b, m_rain_ranks ? m_rain_ranks->totals(*m_rain) : m_rain->totals());
    return b;
  }

  [[nodiscard]] ParticlePoints particle_points() override {
    const shallow::Particles& p = m_solver->particles();
    ParticlePoints out;
    out.x = p.x;
    out.y = p.y;
    out.z.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      out.z[i] = m_terrain.elevation.data[terrain::cell_of(m_terrain, p.x[i], p.y[i])] + p.d[i];
    }
    out.radius_m = static_cast<float>(0.5 * m_solver->resolution_m());
    return out;
  }

  [[nodiscard]] EngineState save_state() override {
    EngineState s;
    s.engine = name();
    s.rain = m_rain_ranks ? m_rain_ranks->save_state(*m_rain) : m_rain->save_state();
    s.shallow = m_solver->save_state();
    s.shallow_time = m_time;
    s.shallow_births = m_births;
    s.shallow_inflow_booked = m_inflow_booked;
    s.shallow_surface = m_surface;
    if (m_soil.active()) s.soil = m_soil.save_state();
    return s;
  }

  void restore_state(const EngineState& s) override {
    if (s.engine != name())
      throw ConfigError("--resume: the checkpoint is of the '" + s.engine + "' engine; expected run.engine = \"" + name() + "\"");
    if (s.shallow_inflow_booked.size() != m_inflows.size())
      throw ConfigError("--resume: the checkpoint has " + std::to_string(s.shallow_inflow_booked.size()) + " inflow sources; expected " +
                        std::to_string(m_inflows.size()));
    if (m_rain_ranks) m_rain_ranks->restore_state(*m_rain, s.rain);
    else m_rain->restore_state(s.rain);
    m_solver->restore_state(s.shallow);
    m_time = s.shallow_time;
    m_births = s.shallow_births;
    m_inflow_booked = s.shallow_inflow_booked;
    m_surface = s.shallow_surface;
    m_rain->set_height_field(m_surface);
    if (m_soil.active()) m_soil.restore_state(s.soil);
  }

private:
  /// The balance with the rain's side reduced to what was drained (delivered = waiting + drained): the
  /// same exact error, without summing the matrix every step.
  [[nodiscard]] WaterBalance balance_without_flight() const {
    WaterBalance b;
    b.rain_delivered = m_rain->drained();
    b.held = m_solver->held();
    b.outflow = m_solver->outflow();
    for (auto v : m_inflow_booked) b.inflow_delivered += v;
    b.infiltrated = m_soil.total();
    return b;
  }

  /// The soil's share of the interval dt [s]: the rain waiting on a cell first, then its particles' water.
  void infiltrate(double dt) {
    core::Grid<VolumeCount> cap = m_soil.capacity(dt);
    core::Grid<VolumeCount> taken = m_rain->take_volume(cap);
    bool particles_asked = false;
    for (std::size_t c = 0; c < cap.size(); ++c) {
      cap.data[c] -= taken.data[c];
      particles_asked = particles_asked || cap.data[c] > 0;
    }
    if (particles_asked && m_solver->particle_count() > 0) {
      // Through the saved state, so that both backends take the same shares (a host round trip on the GPU);
      // the depth map says where the particles' water stands.
      const core::Grid<float> depth = m_solver->depth_map();
      shallow::SolverState st = m_solver->save_state();
      const core::Grid<VolumeCount> from_particles =
          shallow::take_from_cells(st, cap, depth, static_cast<float>(m_terrain.dx), static_cast<float>(m_terrain.dy));
      bool any = false;
      for (std::size_t c = 0; c < cap.size(); ++c) {
        taken.data[c] += from_particles.data[c];
        any = any || from_particles.data[c] > 0;
      }
      if (any) m_solver->restore_state(st);
    }
    m_soil.book(taken);
  }

  /// What inflow source k has delivered from the start to now, in counts: its hydrograph's exact integral.
  [[nodiscard]] std::uint64_t inflow_due_counts(std::size_t k) const {
    return static_cast<std::uint64_t>(std::llround(m_inflows[k].hydrograph.cumulative_volume_m3(m_time) / physics::k_volume_unit_m3));
  }

  /// True when a hydrograph has delivered water since the last catch-up.
  [[nodiscard]] bool inflow_due() const {
    for (std::size_t k = 0; k < m_inflows.size(); ++k)
      if (inflow_due_counts(k) > m_inflow_booked[k]) return true;
    return false;
  }

  void catch_up(CoupledStep& out) {
    const auto t0 = std::chrono::steady_clock::now();
    // Over ranks each rank's matrix first gathers every rank's hits, so that all drain the same matrix.
    if (m_rain_ranks) m_rain_ranks->merge(*m_rain);
    if (m_soil.active()) infiltrate(m_time - m_solver->time());
    // Rain as mass: the cells holding a particle take their whole volume; a dry cell gives birth once it
    // holds the birth volume.
    core::Grid<VolumeCount> volume = m_rain->drain_volume(m_solver->wet_cells(), m_solver->birth_volume());
    if (m_rain_ranks) m_rain_ranks->settle(*m_rain);
    // Inflows: the hydrograph's exact integral to now, spread over the source's cells.
    for (std::size_t k = 0; k < m_inflows.size(); ++k) {
      const std::uint64_t booked = inflow_due_counts(k);
      const std::uint64_t add = booked > m_inflow_booked[k] ? booked - m_inflow_booked[k] : 0;
      m_inflow_booked[k] += add;
      const auto& cells = m_inflow_cells[k];
      const std::uint64_t share = add / cells.size();
      for (std::size_t c = 0; c < cells.size(); ++c) volume.data[cells[c]] += share + (c == 0 ? add - share * cells.size() : 0);
    }
    const std::int64_t before = m_solver->particle_count();
    m_solver->add_cell_volume(volume);
    out.births = m_solver->particle_count() - before;
    const double lag = m_time - m_solver->time();
    const double stable = m_solver->stable_dt();
    const int n = std::max(1, static_cast<int>(std::ceil(lag / stable - 1e-9)));
    const double sub = lag / n;
    for (int k = 0; k < n; ++k) (void)m_solver->step(sub);
    m_births += out.births;
    out.sph_substeps = n;
    out.sph_dt = sub;
    const auto t1 = std::chrono::steady_clock::now();
    // The surface the rain falls on: the bed plus the depth map.
    const core::Grid<float> depth = m_solver->depth_map();
    m_surface = terrain::dry_surface(m_terrain);
    for (std::size_t c = 0; c < m_surface.size(); ++c)
      if (std::isfinite(m_surface.data[c])) m_surface.data[c] += depth.data[c];
    m_rain->set_height_field(m_surface);
    if (m_time_stages) {
      m_rain->synchronize();
      const auto t2 = std::chrono::steady_clock::now();
      out.seconds.sph = std::chrono::duration<double>(t1 - t0).count();
      out.seconds.carpet = std::chrono::duration<double>(t2 - t1).count();
    }
  }

  const terrain::Terrain& m_terrain;
  std::unique_ptr<rain::RainModel> m_rain;
  std::unique_ptr<rain::RainOverRanks> m_rain_ranks;  ///< null on one rank
  std::unique_ptr<shallow::Solver> m_solver;
  std::vector<sph::InflowSource> m_inflows;
  std::vector<std::vector<std::size_t>> m_inflow_cells;
  std::vector<std::uint64_t> m_inflow_booked;
  core::Grid<float> m_surface;
  double m_time = 0;
  std::int64_t m_births = 0;
  bool m_time_stages = false;
  soil::Soil m_soil;
};

}  // namespace

core::Grid<float> infiltration_map(const soil::Soil& soil, const terrain::Terrain& terrain) {
  if (soil.active()) return soil.infiltrated_depth_m();
  core::Grid<float> out(terrain.nx(), terrain.ny(), 0.0f);
  for (std::size_t c = 0; c < out.size(); ++c)
    if (!terrain.valid.data[c]) out.data[c] = std::numeric_limits<float>::quiet_NaN();
  return out;
}

std::unique_ptr<FlowEngine> make_shallow_engine(const terrain::Terrain& terrain, std::unique_ptr<rain::RainModel> rain,
                                                std::unique_ptr<shallow::Solver> solver, std::vector<sph::InflowSource> inflows,
                                                std::shared_ptr<parallel::Comm> ranks) {
  auto engine = std::make_unique<ShallowEngine>(terrain, std::move(rain), std::move(solver), std::move(inflows), std::move(ranks));
  return engine;
}

}  // namespace rainflood::pipeline
