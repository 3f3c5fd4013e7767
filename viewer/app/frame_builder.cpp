#include "viewer/app/frame_builder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "physics/philox.hpp"
#include "viewer/shading/sprites.hpp"

namespace rainflood::viewer {

FrameBuilder::FrameBuilder(const terrain::Terrain& terrain, const SceneRenderer& renderer, double drop_diameter_m, int max_new_splashes)
    : m_terrain(terrain), m_renderer(renderer), m_drop_diameter(drop_diameter_m), m_max_new_splashes(max_new_splashes) {}

void FrameBuilder::capture(pipeline::FlowEngine& run, bool want_particles, int frame) {
  m_frame = frame;
  m_depth = run.depth_on_dem();
  m_speed = run.speed_on_dem();
  const terrain::Terrain& t = m_terrain;
  // Drops: local (x east, y south, z elevation) -> world; velocity north = -south.
  m_drop_xyz.clear();
  m_drop_velocity.clear();
  if (rain::RainModel* rain = &run.rain()) {
    const rain::DropSnapshot d = rain->read_drops();
    m_drop_xyz.reserve(d.x.size() * 3);
    m_drop_velocity.reserve(d.x.size() * 3);
    for (std::size_t i = 0; i < d.x.size(); ++i) {
      if (i < d.carried.size() && d.carried[i] == 0) continue;  // a drop that carries no water (no storm now) is not rain
      const Eigen::Vector3f w = m_renderer.world(d.x[i], d.y[i], d.z[i]);
      m_drop_xyz.insert(m_drop_xyz.end(), {w.x(), w.y(), w.z()});
      m_drop_velocity.insert(m_drop_velocity.end(),
                             {d.vx[i], -d.vy[i], static_cast<float>(d.vz[i] * m_renderer.options().vertical_exaggeration)});
    }
    // Splashes where the matrix counted new hits.
    const rain::PrecipitationMatrix m = rain->read_matrix();
    if (m_last_hits.nx != m.hits.nx || m_last_hits.ny != m.hits.ny) m_last_hits = core::Grid<std::uint32_t>(m.hits.nx, m.hits.ny, 0);
    std::vector<std::size_t> hit_cells;
    for (std::size_t c = 0; c < m.hits.data.size(); ++c)
      if (m.hits.data[c] > m_last_hits.data[c]) hit_cells.push_back(c);
    m_last_hits = m.hits;
    std::erase_if(m_splashes, [&](const Splash& s) { return frame - s.born_frame >= k_splash_frames; });
    const std::size_t step = std::max<std::size_t>(1, hit_cells.size() / static_cast<std::size_t>(std::max(1, m_max_new_splashes)));
    const double hx = t.dx * t.nx() / m.hits.nx, hy = t.dy * t.ny() / m.hits.ny;  // the matrix cell [m]
    for (std::size_t k = 0; k < hit_cells.size(); k += step) {
      const std::size_t c = hit_cells[k];
      const int ix = static_cast<int>(c % static_cast<std::size_t>(m.hits.nx)), iy = static_cast<int>(c / static_cast<std::size_t>(m.hits.nx));
      // A deterministic point in the cell.
      const physics::Philox4 r = physics::philox4x32(physics::Philox4{{static_cast<std::uint32_t>(c), static_cast<std::uint32_t>(frame), 0u, 0u}},
                                                     0x51A5u, 0x7E57u);
      const double x = (ix + static_cast<double>(physics::uniform01(r.v[0]))) * hx, y = (iy + static_cast<double>(physics::uniform01(r.v[1]))) * hy;
      const int cx = std::clamp(static_cast<int>(x / t.dx), 0, t.nx() - 1), cy = std::clamp(static_cast<int>(y / t.dy), 0, t.ny() - 1);
      if (!t.valid.at(cx, cy)) continue;
      auto surface = [&](int i, int j) {
        i = std::clamp(i, 0, t.nx() - 1);
        j = std::clamp(j, 0, t.ny() - 1);
        const float depth = m_depth.at(i, j);
        return t.elevation.at(i, j) + (std::isfinite(depth) && depth > 0 ? depth : 0.0f);
      };
      const double ex = m_renderer.options().vertical_exaggeration;
      const Eigen::Vector3d n = height_field_normal(surface, cx, cy, ex / t.dx, ex / t.dy);
      const double slope_deg = std::acos(n.z()) * 180 / std::numbers::pi;
      m_splashes.push_back({m_renderer.world(x, y, surface(cx, cy)), n.cast<float>(), splash_category(slope_deg), frame});
    }
  }
  m_particle_xyz.clear();
  if (want_particles) {
    const pipeline::ParticlePoints p = run.particle_points();
    m_particle_xyz.reserve(p.x.size() * 3);
    for (std::size_t i = 0; i < p.x.size(); ++i) {
      const Eigen::Vector3f w = m_renderer.world(p.x[i], p.y[i], p.z[i]);
      m_particle_xyz.insert(m_particle_xyz.end(), {w.x(), w.y(), w.z()});
    }
    m_particle_radius = p.radius_m;
  }
}

FrameData FrameBuilder::frame_data(const std::string& overlay) const {
  FrameData f;
  f.depth = &m_depth;
  f.speed = &m_speed;
  f.particle_xyz = &m_particle_xyz;
  f.particle_radius_m = m_particle_radius;
  f.drop_xyz = &m_drop_xyz;
  f.drop_velocity = &m_drop_velocity;
  f.drop_diameter_m = static_cast<float>(m_drop_diameter);
  f.splashes = &m_splashes;
  f.frame = m_frame;
  f.overlay = overlay;
  return f;
}

}  // namespace rainflood::viewer
