// `rainflood render SCENARIO.toml --frames N --every K --out DIR`: headless PNG frames of the run
// (EGL: the GPU's where there is one, Mesa's llvmpipe elsewhere), optionally assembled with ffmpeg.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "app/signals.hpp"
#include "core/error.hpp"
#include "gis/flood_series.hpp"
#include "viewer/app/view_session.hpp"
#include "viewer/gl/camera_path.hpp"
#include "viewer/gl/gl_context.hpp"
#include "viewer/gl/png_writer.hpp"

namespace rainflood::app {

void ensure_output_dir(const std::filesystem::path& dir);

namespace {

/// Assembles DIR/frame_%05d.png into DIR/preview.mp4 with ffmpeg (under a temporary name first).
void assemble_video(const std::filesystem::path& out) {
  const std::string tmp = (out / "preview.part.mp4").string(), video = (out / "preview.mp4").string();
  const std::string cmd = fmt::format("ffmpeg -y -loglevel error -framerate 25 -i '{}' -pix_fmt yuv420p -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' '{}'",
                                      (out / "frame_%05d.png").string(), tmp);
  if (std::system(cmd.c_str()) != 0) throw Error("--video: ffmpeg failed to assemble " + video + " from the frames in " + out.string());
  std::filesystem::rename(tmp, video);
  std::cout << "render: video " << video << "\n";
}

/// Says that a stop signal ended the frames after `written` of them; the exit code of an interrupt.
int report_interrupted(int written, const std::filesystem::path& out) {
  std::cerr << fmt::format("rainflood: interrupted by signal {} after {} frames; they are in {}\n", stop_signal(), written, out.string());
  return 130;
}

/// Steps (coupled steps or slices of `step_s` each) between frames: --every, or what --per-hour asks.
int frame_stride(const ViewArgs& args, double step_s) {
  if (args.frames_per_hour <= 0 || !(step_s > 0)) return args.every;
  return std::max(1, static_cast<int>(std::lround(3600.0 / args.frames_per_hour / step_s)));
}

/// The camera path of --camera-path, if given.
std::optional<viewer::CameraPath> camera_path_of(const ViewArgs& args) {
  if (args.camera_path.empty()) return std::nullopt;
  return viewer::CameraPath::read(args.camera_path);
}

/// Frame f's camera at simulated time t_s [s]: the path's (or the framed default view), turned by the orbit.
viewer::OrbitCamera frame_camera(const viewer::OrbitCamera& framed, const std::optional<viewer::CameraPath>& path, double t_s, int f,
                                 const ViewArgs& args, const viewer::SceneRenderer& renderer) {
  const double aspect = static_cast<double>(args.width) / args.height;
  viewer::OrbitCamera c =
      path ? path->at(t_s, framed, [&](const viewer::OrbitCamera& k) { return viewer::framing_distance(renderer, k, aspect); }) : framed;
  c.azimuth_deg += f * args.orbit_deg;
  return c;
}

/// `render --replay RUN/flood.nc`: the frames drawn from a finished run's depth slices on the file's
/// own grid, with no simulation (so no rain and no splashes); frame f is slice f x --every.
int run_replay(const ViewArgs& args) {
  const gis::FloodSeries series = gis::open_flood_series(args.replay);
  const auto context = viewer::make_headless_context();
  std::cerr << "rainflood: replaying " << series.path.string() << " (" << series.times_s.size() << " slices) on " << context->description() << "\n";
  viewer::RenderOptions opt = viewer::render_options(args);
  opt.rain = opt.splashes = false;
  opt.show_particles = false;
  const std::unique_ptr<viewer::SceneRenderer> owned = viewer::make_renderer(args, series.terrain, opt);
  viewer::SceneRenderer& renderer = *owned;
  const viewer::OrbitCamera framed = viewer::view_camera(args, renderer, static_cast<double>(args.width) / args.height);
  const std::optional<viewer::CameraPath> path = camera_path_of(args);
  const std::filesystem::path out(args.out_dir);
  ensure_output_dir(out);
  viewer::OffscreenTarget target(args.width, args.height);
  install_stop_handlers();
  const double slice_s = series.times_s.size() > 1 ? series.times_s[1] - series.times_s[0] : 0.0;
  const int every = frame_stride(args, slice_s);
  int written = 0;
  for (int f = 0; f < args.frames && !stop_requested(); ++f) {
    const std::size_t slice = static_cast<std::size_t>(f) * static_cast<std::size_t>(every);
    if (slice >= series.times_s.size()) break;
    const core::Grid<float> depth = gis::read_flood_depth(series, slice);
    const core::Grid<float> speed =
        opt.water_colours == viewer::WaterColours::Speed ? gis::read_flood_speed(series, slice) : core::Grid<float>();
    viewer::FrameData frame;
    frame.depth = &depth;
    if (!speed.data.empty()) frame.speed = &speed;
    if (!args.no_overlay) frame.overlay = fmt::format("t = {}  replay of {}\nslice {} of {}", viewer::clock_text(series.times_s[slice]),
                                                      series.path.filename().string(), slice + 1, series.times_s.size());
    target.bind();
    renderer.draw(frame, frame_camera(framed, path, series.times_s[slice], f, args, renderer), args.width, args.height);
    viewer::write_png((out / fmt::format("frame_{:05d}.png", f)).string(), target.read_rgba(), args.width, args.height);
    ++written;
  }
  if (stop_requested()) return report_interrupted(written, out);
  std::cout << fmt::format("render: {} frames of {} x {} in {}, replayed from {}\n", written, args.width, args.height, out.string(),
                           series.path.string());
  if (args.video) assemble_video(out);
  return 0;
}

}  // namespace

int run_render(const ViewArgs& args, const std::string& /*command_line*/) {
  check_viewer_args(args, false);
  if (args.video && std::system("command -v ffmpeg > /dev/null 2>&1") != 0)
    throw ConfigError("--video: ffmpeg is not on PATH; expected ffmpeg installed (apt-get install ffmpeg), or leave out --video");
  if (!args.replay.empty()) {
    if (!args.run.scenario_file.empty())
      throw ConfigError("render: " + args.run.scenario_file + " and --replay " + args.replay + ": expected one of them, a scenario to simulate or a flood.nc to replay");
    return run_replay(args);
  }
  if (args.run.scenario_file.empty()) throw ConfigError("render: no scenario; expected a scenario TOML file (as for run) or --replay RUN/flood.nc");
  const auto context = viewer::make_headless_context();
  std::cerr << "rainflood: headless rendering on " << context->description() << "\n";
  viewer::ViewSession session(args);
  const std::filesystem::path out(args.out_dir);
  ensure_output_dir(out);
  viewer::OffscreenTarget target(args.width, args.height);
  install_stop_handlers();
  Progress progress(session.end_time());
  const int every = frame_stride(args, session.coupled_step_s());
  const viewer::OrbitCamera framed = session.camera();
  const std::optional<viewer::CameraPath> path = camera_path_of(args);
  int written = 0;
  for (int f = 0; f < args.frames && !stop_requested(); ++f) {
    const bool more = f == 0 || session.advance(every);
    session.camera() = frame_camera(framed, path, session.time(), f, args, session.renderer());
    target.bind();
    session.draw(f, args.width, args.height);
    viewer::write_png((out / fmt::format("frame_{:05d}.png", f)).string(), target.read_rgba(), args.width, args.height);
    ++written;
    progress.update(session.time(), [&] {
      return fmt::format("frame {}/{} | {} particles | {} drops", written, args.frames, session.run().particle_count(), session.drops());
    });
    if (!more) break;
  }
  progress.update(session.time(), [&] { return fmt::format("frame {}/{}", written, args.frames); }, true);
  progress.finish();
  if (stop_requested()) return report_interrupted(written, out);
  std::cout << fmt::format("render: {} frames of {} x {} in {}, t = {:.1f} s simulated\n", written, args.width, args.height, out.string(),
                           session.time());
  if (args.video) assemble_video(out);
  return 0;
}

}  // namespace rainflood::app
