// `rainflood preview SCENARIO.toml`: a window that simulates live and draws each frame.
// Controls (also in `rainflood preview --help`): left mouse drag orbits, the wheel zooms, arrow keys
// orbit, +/- zoom, P toggles SPH particles against carpet water, C shaded water against depth colours,
// R rain, S splashes, O the overlay, ] and [ twice or half the simulated time per frame, a right click
// prints the depth and speed under the pointer, Space pauses, Esc or Q quits.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include <iostream>

#include "app/commands.hpp"
#include "app/signals.hpp"
#include "core/error.hpp"
#include "viewer/app/view_session.hpp"
#include "viewer/gl/gl.hpp"
#include "viewer/gl/window.hpp"
#include "viewer/gl/png_writer.hpp"

#include <algorithm>
#include <vector>

namespace rainflood::app {

namespace {

struct Input {
  viewer::ViewSession* session = nullptr;
  int every = 1;  ///< coupled steps per frame (] doubles, [ halves)
  bool paused = false;
  bool dragging = false;
  double last_x = 0, last_y = 0;
};

void on_key(GLFWwindow* w, int key, int, int action, int) {
  if (action == GLFW_RELEASE) return;
  auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
  viewer::OrbitCamera& cam = in->session->camera();
  viewer::RenderOptions& opt = in->session->renderer().options();
  switch (key) {
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_Q: glfwSetWindowShouldClose(w, GLFW_TRUE); break;
    case GLFW_KEY_LEFT: cam.orbit(-5, 0); break;
    case GLFW_KEY_RIGHT: cam.orbit(5, 0); break;
    case GLFW_KEY_UP: cam.orbit(0, 3); break;
    case GLFW_KEY_DOWN: cam.orbit(0, -3); break;
    case GLFW_KEY_EQUAL:
    case GLFW_KEY_KP_ADD: cam.orbit(0, 0, 0.9); break;
    case GLFW_KEY_MINUS:
    case GLFW_KEY_KP_SUBTRACT: cam.orbit(0, 0, 1.1); break;
    case GLFW_KEY_P: if (action == GLFW_PRESS) opt.show_particles = !opt.show_particles; break;
    case GLFW_KEY_R: if (action == GLFW_PRESS) opt.rain = !opt.rain; break;
    case GLFW_KEY_S: if (action == GLFW_PRESS) opt.splashes = !opt.splashes; break;
    case GLFW_KEY_O: if (action == GLFW_PRESS) in->session->show_overlay = !in->session->show_overlay; break;
    case GLFW_KEY_SPACE: if (action == GLFW_PRESS) in->paused = !in->paused; break;
    case GLFW_KEY_C:  // shaded, depth colours, speed colours, shaded again
      if (action == GLFW_PRESS)
        opt.water_colours = opt.water_colours == viewer::WaterColours::Shaded ? viewer::WaterColours::Depth
                            : opt.water_colours == viewer::WaterColours::Depth ? viewer::WaterColours::Speed : viewer::WaterColours::Shaded;
      break;
    case GLFW_KEY_RIGHT_BRACKET:
      in->every = std::min(in->every * 2, 1 << 16);
      std::cout << fmt::format("preview: {} coupled steps per frame\n", in->every) << std::flush;
      break;
    case GLFW_KEY_LEFT_BRACKET:
      in->every = std::max(in->every / 2, 1);
      std::cout << fmt::format("preview: {} coupled steps per frame\n", in->every) << std::flush;
      break;
    default: break;
  }
}

void on_button(GLFWwindow* w, int button, int action, int) {
  auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
  if (button == GLFW_MOUSE_BUTTON_RIGHT && action == GLFW_PRESS) {
    double x = 0, y = 0;
    glfwGetCursorPos(w, &x, &y);
    int ww = 1, wh = 1;
    glfwGetWindowSize(w, &ww, &wh);
    std::cout << in->session->probe(x, y, std::max(ww, 1), std::max(wh, 1)) << "\n" << std::flush;
    return;
  }
  if (button != GLFW_MOUSE_BUTTON_LEFT) return;
  in->dragging = action == GLFW_PRESS;
  glfwGetCursorPos(w, &in->last_x, &in->last_y);
}

void on_cursor(GLFWwindow* w, double x, double y) {
  auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
  if (!in->dragging) return;
  in->session->camera().orbit(-0.3 * (x - in->last_x), 0.2 * (y - in->last_y));
  in->last_x = x;
  in->last_y = y;
}

void on_scroll(GLFWwindow* w, double, double dy) {
  auto* in = static_cast<Input*>(glfwGetWindowUserPointer(w));
  in->session->camera().orbit(0, 0, dy > 0 ? 0.9 : 1.1);
}

}  // namespace

int run_preview(const ViewArgs& args) {
  check_viewer_args(args, true);
  if (!args.screenshot.empty() && args.frames < 1)
    throw ConfigError("--screenshot " + args.screenshot + ": expected --frames N as well (the frame it shows)");
  viewer::Window window(args.width, args.height, "rainflood preview");
  std::cerr << "rainflood: preview on " << window.description() << "\n";
  viewer::ViewSession session(args);
  Input input;
  input.session = &session;
  input.every = args.every;
  glfwSetWindowUserPointer(window.handle(), &input);
  glfwSetKeyCallback(window.handle(), on_key);
  glfwSetMouseButtonCallback(window.handle(), on_button);
  glfwSetCursorPosCallback(window.handle(), on_cursor);
  glfwSetScrollCallback(window.handle(), on_scroll);
  install_stop_handlers();
  int frame = 0;
  while (!window.should_close() && !stop_requested()) {
    if (!input.paused) session.advance(input.every);
    int w = 0, h = 0;
    window.framebuffer_size(w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    session.draw(frame++, std::max(w, 1), std::max(h, 1));
    if (!args.screenshot.empty() && frame == args.frames) {
      std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h * 4);
      glReadBuffer(GL_BACK);
      glPixelStorei(GL_PACK_ALIGNMENT, 1);
      glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, px.data());
      viewer::flip_rows(px, w, h);
      viewer::write_png(args.screenshot, px, w, h);
    }
    window.swap_and_poll();
    if (args.frames > 0 && frame >= args.frames) break;
  }
  std::cout << fmt::format("preview: {} frames, t = {:.1f} s simulated\n", frame, session.time());
  return 0;
}

}  // namespace rainflood::app
