// `rainflood render SCENARIO.toml --frames N --every K --out DIR`: headless PNG frames of the run
// (EGL: the GPU's where there is one, Mesa's llvmpipe elsewhere), optionally assembled with ffmpeg.
#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "app/signals.hpp"
#include "core/error.hpp"
#include "viewer/app/view_session.hpp"
#include "viewer/gl/gl_context.hpp"
#include "viewer/gl/png_writer.hpp"

namespace rainflood::app {

void ensure_output_dir(const std::filesystem::path& dir);

int run_render(const ViewArgs& args, const std::string& /*command_line*/) {
  check_viewer_args(args, false);
  if (args.video && std::system("command -v ffmpeg > /dev/null 2>&1") != 0)
    throw ConfigError("--video: ffmpeg is not on PATH; expected ffmpeg installed (apt-get install ffmpeg), or leave out --video");
  const auto context = viewer::make_headless_context();
  std::cerr << "rainflood: headless rendering on " << context->description() << "\n";
  viewer::ViewSession session(args);
  const std::filesystem::path out(args.out_dir);
  ensure_output_dir(out);
  viewer::OffscreenTarget target(args.width, args.height);
  install_stop_handlers();
  Progress progress(session.end_time());
  int written = 0;
  for (int f = 0; f < args.frames && !stop_requested(); ++f) {
    const bool more = f == 0 || session.advance(args.every);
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
  if (stop_requested()) {
    std::cerr << fmt::format("rainflood: interrupted by signal {} after {} frames; they are in {}\n", stop_signal(), written, out.string());
    return 130;
  }
  std::cout << fmt::format("render: {} frames of {} x {} in {}, t = {:.1f} s simulated\n", written, args.width, args.height, out.string(),
                           session.time());
  if (args.video) {
    const std::string tmp = (out / "preview.part.mp4").string(), video = (out / "preview.mp4").string();
    const std::string cmd = fmt::format("ffmpeg -y -loglevel error -framerate 25 -i '{}' -pix_fmt yuv420p -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' '{}'",
                                        (out / "frame_%05d.png").string(), tmp);
    if (std::system(cmd.c_str()) != 0) throw Error("--video: ffmpeg failed to assemble " + video + " from the frames in " + out.string());
    std::filesystem::rename(tmp, video);
    std::cout << "render: video " << video << "\n";
  }
  return 0;
}

}  // namespace rainflood::app
