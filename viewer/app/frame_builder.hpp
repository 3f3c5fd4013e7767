#pragma once
// Reads the simulation's state after a step into what the renderer draws: the drops, the SPH
// particles (only when shown), the carpet's depth per DEM cell, and new splashes at the cells the
// precipitation matrix says were hit since the last frame. Read-only towards the simulation.
#include <string>
#include <vector>

#include "pipeline/flow_engine.hpp"
#include "viewer/gl/scene_renderer.hpp"

namespace rainflood::viewer {

class FrameBuilder {
public:
  /// max_new_splashes: splashes started per frame at most (the hit cells are thinned evenly).
  FrameBuilder(const terrain::Terrain& terrain, const SceneRenderer& renderer, double drop_diameter_m, int max_new_splashes = 20000);
  /// After the simulation's steps for `frame`.
  void capture(pipeline::FlowEngine& run, bool want_particles, int frame);
  /// The frame to draw, valid until the next capture.
  [[nodiscard]] FrameData frame_data(const std::string& overlay) const;
  [[nodiscard]] std::size_t drop_count() const { return m_drop_xyz.size() / 3; }
  [[nodiscard]] std::size_t live_splashes() const { return m_splashes.size(); }

private:
  const terrain::Terrain& m_terrain;
  const SceneRenderer& m_renderer;
  double m_drop_diameter;
  int m_max_new_splashes;
  int m_frame = 0;
  core::Grid<float> m_depth, m_speed;  ///< [m], [m/s] per DEM cell
  core::Grid<std::uint32_t> m_last_hits;
  std::vector<float> m_drop_xyz, m_drop_velocity, m_particle_xyz;
  float m_particle_radius = 0;
  std::vector<Splash> m_splashes;
};

}  // namespace rainflood::viewer
