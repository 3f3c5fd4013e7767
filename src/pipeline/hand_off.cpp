#include "pipeline/hand_off.hpp"

#include <algorithm>
#include <cmath>

#include "sph/births.hpp"

namespace rainflood::pipeline {
namespace {

class HostHandOff final : public HandOff {
public:
  HostHandOff(const terrain::Terrain& terrain, rain::RainModel* rain, sph::Solver& sph, carpet::Carpet* carpet)
      : m_terrain(terrain),
        m_rain(rain),
        m_sph(sph),
        m_carpet(carpet),
        m_bed(sph::bed_elevations(terrain, sph.datum())),
        m_surface(terrain::dry_surface(terrain)) {}

  [[nodiscard]] std::string where() const override { return "host"; }

  std::int64_t rain_births(std::uint64_t seed, std::uint32_t birth_step) override {
    if (!m_rain) return 0;
    const core::Grid<float> top = m_sph.column_top();
    const core::Grid<std::uint32_t> births = m_rain->drain_particles(m_sph.run().particle_volume);
    const sph::ParticleBatch batch = sph::place_births(births, m_bed, top, m_sph.datum(), m_terrain.dx, m_terrain.dy,
                                                       m_sph.run().spacing_m, seed, birth_step);
    if (batch.size()) m_sph.add_particles(batch);
    return static_cast<std::int64_t>(batch.size());
  }

  void surface_to_rain(double dt, ParticleCache& particles) override {
    if (m_carpet) {
      m_carpet->update(particles.get(), m_sph.datum(), dt);
      m_surface = m_carpet->surface_on_dem();
    } else {
      if (!m_rain) return;
      const core::Grid<float> water = m_sph.column_top();
      for (std::size_t c = 0; c < m_surface.size(); ++c) {
        if (!m_terrain.valid.data[c]) continue;
        const float ground = m_terrain.elevation.data[c];
        m_surface.data[c] = std::isnan(water.data[c]) ? ground : std::max(ground, water.data[c]);
      }
    }
    if (m_rain) m_rain->set_height_field(m_surface);
  }

  [[nodiscard]] core::Grid<float> surface() override { return m_surface; }

  void restore_surface(const core::Grid<float>& surface) override {
    m_surface = surface;
    if (m_rain) m_rain->set_height_field(m_surface);
  }

private:
  const terrain::Terrain& m_terrain;
  rain::RainModel* m_rain;
  sph::Solver& m_sph;
  carpet::Carpet* m_carpet;
  core::Grid<float> m_bed;      ///< above the solver datum
  core::Grid<float> m_surface;  ///< absolute [m]
};

}  // namespace

std::unique_ptr<HandOff> make_host_hand_off(const terrain::Terrain& terrain, rain::RainModel* rain, sph::Solver& sph,
                                            carpet::Carpet* carpet) {
  return std::make_unique<HostHandOff>(terrain, rain, sph, carpet);
}

}  // namespace rainflood::pipeline
