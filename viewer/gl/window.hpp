#pragma once
// The preview's window: GLFW with an OpenGL 3.3 core context (rainflood_window; headless frames need
// no GLFW).
#include <string>

#include "viewer/gl/gl_context.hpp"

struct GLFWwindow;

namespace rainflood::viewer {

/// A window with an OpenGL 3.3 core context, current on this thread. Throws rainflood::Error when
/// there is no display (for example no DISPLAY under X11).
class Window : public GlContext {
public:
  Window(int width, int height, const std::string& title);
  ~Window() override;
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;
  [[nodiscard]] GLFWwindow* handle() const { return m_window; }
  [[nodiscard]] bool should_close() const;
  void swap_and_poll();
  void framebuffer_size(int& width, int& height) const;

private:
  GLFWwindow* m_window = nullptr;
};

}  // namespace rainflood::viewer
