#pragma once
// What `preview` and `render` share: the run of the scenario, the renderer and the frame builder,
// stepped K coupled steps at a time and drawn with the overlay of paper Table I's stages.
#include <chrono>
#include <memory>
#include <string>

#include "app/commands.hpp"
#include "app/run_setup.hpp"
#include "viewer/app/frame_builder.hpp"
#include "viewer/gl/scene_renderer.hpp"

namespace rainflood::app {

/// Throws ConfigError (one line naming the option) for options out of range; preview allows
/// --frames 0 (until the window closes).
void check_viewer_args(const ViewArgs& a, bool preview);

}  // namespace rainflood::app

namespace rainflood::viewer {

/// Simulated time as hh:mm:ss (the overlay's clock).
std::string clock_text(double seconds);

/// The renderer's options from the command's.
RenderOptions render_options(const app::ViewArgs& args);
/// The renderer of `terrain` as the command's options ask: options, environment map and drape.
std::unique_ptr<SceneRenderer> make_renderer(const app::ViewArgs& args, const terrain::Terrain& terrain, const RenderOptions& options);
/// The orbit camera of the command's options: unless --distance is given, at the nearest distance that
/// holds the terrain's box in the frame of this width / height.
OrbitCamera view_camera(const app::ViewArgs& args, const SceneRenderer& renderer, double aspect);
/// The nearest distance [m] from c's target, looking as c looks, at which the whole terrain is in the frame.
double framing_distance(const SceneRenderer& renderer, OrbitCamera c, double aspect);

class ViewSession {
public:
  /// Needs a current GL context.
  explicit ViewSession(const app::ViewArgs& args);
  /// Up to `steps` coupled steps (fewer at the scenario's end); false when the run has ended.
  bool advance(int steps);
  /// Reads the state for frame number `frame` and draws it into the bound framebuffer.
  void draw(int frame, int width, int height);
  [[nodiscard]] double time() const { return m_setup.engine->time(); }
  [[nodiscard]] double end_time() const { return m_end; }
  /// [s] of one coupled step (run.rain_dt_s).
  [[nodiscard]] double coupled_step_s() const { return m_setup.scenario.rain_dt_s; }
  [[nodiscard]] pipeline::FlowEngine& run() { return *m_setup.engine; }
  [[nodiscard]] SceneRenderer& renderer() { return *m_renderer; }
  [[nodiscard]] OrbitCamera& camera() { return m_camera; }
  [[nodiscard]] std::size_t drops() const { return m_builder->drop_count(); }
  /// What lies under pixel (px, py) of a width x height frame (pixels from the top left): one line with
  /// the DEM cell, its CRS coordinates, bed, depth and speed now and the simulated time, or a line that
  /// says the pixel shows no terrain.
  [[nodiscard]] std::string probe(double px, double py, int width, int height);
  bool show_overlay = true;

private:
  app::RunSetup m_setup;
  std::unique_ptr<SceneRenderer> m_renderer;
  std::unique_ptr<FrameBuilder> m_builder;
  OrbitCamera m_camera;
  double m_end = 0;
  pipeline::StageSeconds m_stages;  ///< summed since the last frame
  double m_splash_s = 0, m_draw_s = 0;
  std::chrono::steady_clock::time_point m_last_frame;
  double m_fps = 0;
};

}  // namespace rainflood::viewer
