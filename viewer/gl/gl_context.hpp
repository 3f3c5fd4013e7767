#pragma once
// Where the viewer's OpenGL 3.3 core context comes from: EGL without any window (headless frames: the
// GPU's EGL device where there is one, else Mesa's software renderer, llvmpipe); the GLFW window is
// in window.hpp.
#include <memory>
#include <string>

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

}  // namespace rainflood::viewer
