#include "viewer/app/view_session.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "core/error.hpp"
#include "gis/drape_reader.hpp"
#include "viewer/gl/camera_path.hpp"
#include "viewer/gl/gl.hpp"
#include "viewer/shading/environment.hpp"

namespace rainflood::app {

void check_viewer_args(const ViewArgs& a, bool preview) {
  if (a.frames < (preview ? 0 : 1))
    throw ConfigError(fmt::format("--frames {}: expected at least {}", a.frames, preview ? "0 (until the window closes)" : "1"));
  if (a.every < 1) throw ConfigError(fmt::format("--every {}: expected at least 1 coupled step per frame", a.every));
  if (a.width < 16 || a.width > 8192 || a.height < 16 || a.height > 8192)
    throw ConfigError(fmt::format("--width {} --height {}: expected 16 to 8192 pixels each", a.width, a.height));
  if (!(a.exaggeration > 0) || a.exaggeration > 100) throw ConfigError(fmt::format("--exaggeration {}: expected 0 < e <= 100", a.exaggeration));
  if (!(a.drop_scale > 0)) throw ConfigError(fmt::format("--drop-scale {}: expected > 0", a.drop_scale));
  if (!(a.elevation_deg >= 2 && a.elevation_deg <= 89)) throw ConfigError(fmt::format("--elevation {}: expected 2 to 89 degrees", a.elevation_deg));
  if (!a.environment.empty() && !std::filesystem::is_regular_file(a.environment))
    throw ConfigError("--environment " + a.environment + ": no such file; expected an equirectangular PNG");
  if (!a.drape.empty() && !std::filesystem::is_regular_file(a.drape))
    throw ConfigError("--drape " + a.drape + ": no such file; expected an image (GeoTIFF) over the DEM");
  if (a.water_colours != "shaded" && a.water_colours != "depth" && a.water_colours != "speed")
    throw ConfigError("--water-colours " + a.water_colours + ": expected shaded, depth or speed");
  if (!(a.depth_top_m >= 0) || !std::isfinite(a.depth_top_m)) throw ConfigError(fmt::format("--depth-top {}: expected >= 0 m (0 = automatic)", a.depth_top_m));
  if (!(a.speed_top_m_s >= 0) || !std::isfinite(a.speed_top_m_s))
    throw ConfigError(fmt::format("--speed-top {}: expected >= 0 m/s (0 = automatic)", a.speed_top_m_s));
  if (!(a.frames_per_hour >= 0) || a.frames_per_hour > 3.6e5)
    throw ConfigError(fmt::format("--per-hour {}: expected 0 (use --every) to 360000 frames per simulated hour", a.frames_per_hour));
  if (!std::isfinite(a.orbit_deg) || std::abs(a.orbit_deg) > 180) throw ConfigError(fmt::format("--orbit {}: expected -180 to 180 degrees per frame", a.orbit_deg));
  if (a.distance_m < 0) throw ConfigError(fmt::format("--distance {}: expected >= 0 m (0 = frame the DEM)", a.distance_m));
  if (!a.camera_path.empty()) (void)viewer::CameraPath::read(a.camera_path);  // a bad path stops the command before the run
}

}  // namespace rainflood::app

namespace rainflood::viewer {

std::string clock_text(double seconds) {
  const auto s = static_cast<long long>(std::floor(std::max(0.0, seconds) + 1e-6));
  return fmt::format("{:02d}:{:02d}:{:02d}", s / 3600, (s / 60) % 60, s % 60);
}

RenderOptions render_options(const app::ViewArgs& a) {
  RenderOptions opt;
  opt.vertical_exaggeration = a.exaggeration;
  opt.drop_scale = a.drop_scale;
  opt.show_particles = a.particles;
  opt.rain = !a.no_rain;
  opt.splashes = !a.no_splashes;
  opt.water_colours = a.water_colours == "depth" ? WaterColours::Depth : (a.water_colours == "speed" ? WaterColours::Speed : WaterColours::Shaded);
  opt.depth_top_m = a.depth_top_m;
  opt.speed_top_m_s = a.speed_top_m_s;
  return opt;
}

std::unique_ptr<SceneRenderer> make_renderer(const app::ViewArgs& a, const terrain::Terrain& terrain, const RenderOptions& options) {
  const EnvironmentMap env = a.environment.empty() ? default_environment() : read_environment_png(a.environment);
  auto renderer = std::make_unique<SceneRenderer>(terrain, env, options);
  if (!a.drape.empty()) renderer->set_drape(gis::read_drape(a.drape, terrain));
  return renderer;
}

OrbitCamera view_camera(const app::ViewArgs& a, const SceneRenderer& renderer, double aspect) {
  OrbitCamera c;
  c.target = renderer.centre();
  c.azimuth_deg = a.azimuth_deg;
  c.elevation_deg = a.elevation_deg;
  c.distance = a.distance_m > 0 ? a.distance_m : framing_distance(renderer, c, aspect);
  return c;
}

double framing_distance(const SceneRenderer& renderer, OrbitCamera c, double aspect) {
  // The nearest distance (in steps of 4 %) at which the terrain's box lies within 94 % of the frame.
  const Eigen::Vector3d half = renderer.half_extent();
  for (c.distance = 0.8 * renderer.radius(); c.distance < 8 * renderer.radius(); c.distance *= 1.04) {
    const Eigen::Matrix4f vp = c.view_projection(aspect);
    bool inside = true;
    for (int k = 0; k < 8 && inside; ++k) {
      // The box's floor, and its roof drawn in to half its width (terrain rises away from its edges).
      const double in = (k & 4) ? 0.5 : 1.0;
      const Eigen::Vector3d corner =
          c.target + Eigen::Vector3d((k & 1) ? in * half.x() : -in * half.x(), (k & 2) ? in * half.y() : -in * half.y(), (k & 4) ? half.z() : -half.z());
      const Eigen::Vector4f p = vp * Eigen::Vector4f(static_cast<float>(corner.x()), static_cast<float>(corner.y()), static_cast<float>(corner.z()), 1.0f);
      inside = p.w() > 0 && std::abs(p.x() / p.w()) < 0.94f && std::abs(p.y() / p.w()) < 0.94f;
    }
    if (inside) break;
  }
  return c.distance;
}

ViewSession::ViewSession(const app::ViewArgs& a) : m_setup(app::set_up_run(a.run)) {
  const terrain::Terrain& t = m_setup.dem->terrain;
  m_renderer = make_renderer(a, t, render_options(a));
  m_builder = std::make_unique<FrameBuilder>(t, *m_renderer, m_setup.scenario.drop_diameter_mm * 1e-3);
  m_camera = view_camera(a, *m_renderer, static_cast<double>(a.width) / a.height);
  m_end = m_setup.scenario.end_hours * 3600.0;
  show_overlay = !a.no_overlay;
  m_setup.engine->set_stage_timing(true);
  m_last_frame = std::chrono::steady_clock::now();
  // A drop lives one rain step at least: with a step longer than its whole fall, every drop is born and
  // lands within the step, and a frame (drawn between steps) shows no rain in flight.
  const rain::RainSetup& rs = m_setup.engine->rain().setup();
  const double fall_s = (rs.birth_z - rs.fill_low_z) / rs.terminal_velocity_m_s;
  if (!a.no_rain && m_setup.scenario.rain_dt_s > fall_s)
    std::cerr << fmt::format("rainflood: the rain step (run.rain_dt_s = {:g} s) is longer than a drop's fall (about {:.1f} s): no drop is "
                             "in flight when a frame is drawn, so only the splashes show the rain; --set run.rain_dt_s={:g} draws it\n",
                             m_setup.scenario.rain_dt_s, fall_s, std::max(0.1, std::floor(10 * fall_s / 4) / 10));
}

std::string ViewSession::probe(double px, double py, int width, int height) {
  const double ndc_x = 2.0 * px / width - 1.0, ndc_y = 1.0 - 2.0 * py / height;
  int ix = 0, iy = 0;
  if (!m_renderer->pick_cell(m_camera, ndc_x, ndc_y, static_cast<double>(width) / height, ix, iy))
    return fmt::format("probe: no terrain under pixel ({:.0f}, {:.0f})", px, py);
  const terrain::Terrain& t = m_setup.dem->terrain;
  const core::Grid<float> depth = m_setup.engine->depth_on_dem();
  const core::Grid<float> speed = m_setup.engine->speed_on_dem();
  return fmt::format("probe: t = {}, cell ({}, {}) at x = {:.2f}, y = {:.2f}: bed {:.2f} m, depth {:.3f} m, speed {:.3f} m/s",
                     clock_text(m_setup.engine->time()), ix, iy, t.grid.x_centre(ix), t.grid.y_centre(iy), t.elevation.at(ix, iy),
                     depth.at(ix, iy), speed.at(ix, iy));
}

bool ViewSession::advance(int steps) {
  pipeline::FlowEngine& run = *m_setup.engine;
  for (int k = 0; k < steps; ++k) {
    if (run.time() >= m_end - 1e-9) return false;
    const double dt = run.rain().max_step(std::min(m_setup.scenario.rain_dt_s, m_end - run.time()));
    const pipeline::CoupledStep s = run.step(dt);
    m_stages.rain += s.seconds.rain;
    m_stages.sph += s.seconds.sph;
    m_stages.carpet += s.seconds.carpet;
  }
  return run.time() < m_end - 1e-9;
}

void ViewSession::draw(int frame, int width, int height) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool particles = m_renderer->options().show_particles;
  m_builder->capture(*m_setup.engine, particles, frame);
  const auto t1 = std::chrono::steady_clock::now();
  m_splash_s = std::chrono::duration<double>(t1 - t0).count();
  const double since = std::chrono::duration<double>(t1 - m_last_frame).count();
  m_fps = since > 0 ? 1.0 / since : 0.0;
  m_last_frame = t1;
  std::string overlay;
  if (show_overlay)
    overlay = fmt::format("t = {}  FPS {:.1f}\nSPH particles {}  drops {}  splashes {}\n"
                          "rain+CD {:.1f} ms  SPH {:.1f} ms  carpet {:.1f} ms\nsplashes+read {:.1f} ms  draw {:.1f} ms",
                          clock_text(m_setup.engine->time()), m_fps, m_setup.engine->particle_count(), m_builder->drop_count(),
                          m_builder->live_splashes(), 1e3 * m_stages.rain, 1e3 * m_stages.sph, 1e3 * m_stages.carpet,
                          1e3 * m_splash_s, 1e3 * m_draw_s);
  m_renderer->draw(m_builder->frame_data(overlay), m_camera, width, height);
  glFinish();
  m_draw_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  m_stages = {};
}

}  // namespace rainflood::viewer
