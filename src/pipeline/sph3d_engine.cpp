// The paper's 3D SPH behind the flow-engine interface: the coupling (rain births, SPH sub-steps,
// inflows) and the carpet, unchanged; this only owns them and answers for them.
#include <cstdio>

#include "pipeline/flow_engine.hpp"
#include "products/flood_products.hpp"

namespace rainflood::pipeline {

namespace {

class Sph3dEngine final : public FlowEngine {
public:
  Sph3dEngine(std::unique_ptr<Coupling> coupling, std::unique_ptr<carpet::Carpet> carpet, const terrain::Terrain& terrain)
      : m_carpet(std::move(carpet)), m_run(std::move(coupling)), m_terrain(terrain) {}

  [[nodiscard]] std::string name() const override { return "sph3d"; }
  [[nodiscard]] std::string flow_backend() const override { return m_run->sph().backend_name(); }
  CoupledStep step(double dt) override { return m_run->step(dt); }
  [[nodiscard]] WaterBalance balance() override { return m_run->balance(); }
  [[nodiscard]] double time() const override { return m_run->time(); }
  [[nodiscard]] rain::RainModel& rain() override { return *m_run->rain(); }
  [[nodiscard]] std::int64_t particle_count() const override { return m_run->sph().particle_count(); }
  [[nodiscard]] std::int64_t births() const override { return m_run->births(); }
  [[nodiscard]] core::Grid<float> depth_on_dem() override { return m_carpet->depth_on_dem(); }
  [[nodiscard]] core::Grid<float> speed_on_dem() override { return products::cell_speed(m_terrain, m_run->particles()); }
  [[nodiscard]] double resolution_m() const override { return m_run->sph().run().spacing_m; }
  void set_stage_timing(bool on) override { m_run->set_stage_timing(on); }
  void set_soil(soil::Soil soil) override { m_run->set_soil(std::move(soil)); }
  [[nodiscard]] core::Grid<float> infiltration_on_dem() override { return infiltration_map(m_run->soil(), m_terrain); }

  [[nodiscard]] ParticlePoints particle_points() override {
    const sph::ParticleBatch& p = m_run->particles();
    ParticlePoints out;
    out.x = p.x;
    out.y = p.y;
    out.z = p.z;
    const auto datum = static_cast<float>(m_run->sph().datum());
    for (float& z : out.z) z += datum;
    out.radius_m = static_cast<float>(0.5 * m_run->sph().run().spacing_m);
    return out;
  }

  [[nodiscard]] std::string describe() const override {
    const sph::SphRun& r = m_run->sph().run();
    char line[400];
    std::snprintf(line, sizeof line,
                  "engine sph3d (3D SPH): particle spacing s = %.3f m (V = %.4g m3), h = %.3f m, c = %.1f m/s, "
                  "carpet %d x %d cells of %.3f m; hand-off on the %s",
                  r.spacing_m, physics::to_m3(r.particle_volume), static_cast<double>(r.params.kernel.h), r.sound_speed_m_s,
                  m_carpet->nx(), m_carpet->ny(), m_carpet->cell_dx(), m_run->hand_off().where().c_str());
    return line;
  }

  [[nodiscard]] EngineState save_state() override {
    EngineState s;
    s.engine = name();
    s.rain = m_run->rain()->save_state();
    s.sph = m_run->sph().save_state();
    s.inflow = m_run->inflows().save_state();
    s.coupling = m_run->save_state();
    s.carpet = m_carpet->save_state();
    if (m_run->soil().active()) s.soil = m_run->soil().save_state();
    return s;
  }

  void restore_state(const EngineState& s) override {
    if (s.engine != name())
      throw ConfigError("--resume: the checkpoint is of the '" + s.engine + "' engine; expected run.engine = \"" + name() + "\"");
    m_run->rain()->restore_state(s.rain);
    m_run->sph().restore_state(s.sph);
    m_run->inflows_mutable().restore_state(s.inflow);
    m_run->restore_state(s.coupling);
    m_carpet->restore_state(s.carpet);
    if (m_run->soil().active()) m_run->soil().restore_state(s.soil);
  }

private:
  std::unique_ptr<carpet::Carpet> m_carpet;  ///< before m_run: the coupling refers to it, so it goes last
  std::unique_ptr<Coupling> m_run;
  const terrain::Terrain& m_terrain;
};

}  // namespace

std::unique_ptr<FlowEngine> make_sph3d_engine(std::unique_ptr<Coupling> coupling, std::unique_ptr<carpet::Carpet> carpet,
                                              const terrain::Terrain& terrain) {
  return std::make_unique<Sph3dEngine>(std::move(coupling), std::move(carpet), terrain);
}

}  // namespace rainflood::pipeline
