#pragma once
// Where the viewer's OpenGL 3.3 core context comes from: EGL without any window (headless frames: the
// GPU's EGL device where there is one, else Mesa's software renderer, llvmpipe), or a GLFW window.
#include <memory>
#include <string>

struct GLFWwindow;

namespace rainflood::viewer {

class GlContext {
public:
  virtual ~GlContext() = default;
  /// The renderer and version, e.g. "llvmpipe (LLVM 15.0.6, 256 bits), OpenGL 4.5 (Core Profile) Mesa 22.3.6".
  [[nodiscard]] std::string description() const;
};

/// A headless context with no default framebuffer (draw into an OffscreenTarget). Throws
/// rainflood::Error saying what was tried when no EGL display gives an OpenGL 3.3 core context.
std::unique_ptr<GlContext> make_headless_context();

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
