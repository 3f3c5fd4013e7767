#include "viewer/gl/gl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <vector>

#include "core/error.hpp"
#include "viewer/gl/gl.hpp"

namespace rainflood::viewer {

std::string GlContext::description() const {
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  return std::string(renderer ? renderer : "?") + ", OpenGL " + (version ? version : "?");
}

namespace {

class EglContext : public GlContext {
public:
  EglContext(EGLDisplay display, EGLContext context) : m_display(display), m_context(context) {}
  ~EglContext() override {
    eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(m_display, m_context);
    eglTerminate(m_display);
  }
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

private:
  EGLDisplay m_display;
  EGLContext m_context;
};

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = std::strstr(list, name); p; p = std::strstr(p + 1, name))
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  return false;
}

/// An OpenGL 3.3 core context on the display, current without a surface; nullptr if it cannot.
std::unique_ptr<GlContext> try_display(EGLDisplay display, std::string& why) {
  if (display == EGL_NO_DISPLAY) return nullptr;
  EGLint major = 0, minor = 0;
  if (!eglInitialize(display, &major, &minor)) {
    why += " (eglInitialize failed)";
    return nullptr;
  }
  if (!eglBindAPI(EGL_OPENGL_API)) {
    why += " (no desktop OpenGL)";
    eglTerminate(display);
    return nullptr;
  }
  const EGLint config_attrs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint count = 0;
  eglChooseConfig(display, config_attrs, &config, 1, &count);
  const EGLint context_attrs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3, EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                  EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext context = eglCreateContext(display, count > 0 ? config : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, context_attrs);
  if (context == EGL_NO_CONTEXT || !eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    why += " (no OpenGL 3.3 core context without a surface)";
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    eglTerminate(display);
    return nullptr;
  }
  return std::make_unique<EglContext>(display, context);
}

}  // namespace

std::unique_ptr<GlContext> make_headless_context() {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  std::string tried;
  // 1. A GPU's EGL device (NVIDIA's driver), skipping Mesa's software device.
  if (get_platform_display && has_extension(client, "EGL_EXT_platform_device")) {
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_device_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    EGLint n = 0;
    std::vector<EGLDeviceEXT> devices(8);
    if (query_devices && query_devices(8, devices.data(), &n)) {
      for (EGLint k = 0; k < n; ++k) {
        const char* ext = query_device_string ? query_device_string(devices[static_cast<std::size_t>(k)], EGL_EXTENSIONS) : nullptr;
        if (has_extension(ext, "EGL_MESA_device_software")) continue;
        tried += " EGL device " + std::to_string(k);
        if (auto c = try_display(get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[static_cast<std::size_t>(k)], nullptr), tried))
          return c;
      }
    }
  }
  // 2. Mesa without a window system (llvmpipe on a machine without a GPU).
  if (get_platform_display && has_extension(client, "EGL_MESA_platform_surfaceless")) {
    tried += " Mesa surfaceless";
    if (auto c = try_display(get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr), tried)) return c;
  }
  // 3. Whatever the default display is.
  tried += " default display";
  if (auto c = try_display(eglGetDisplay(EGL_DEFAULT_DISPLAY), tried)) return c;
  throw Error("headless rendering: no EGL display gave an OpenGL 3.3 core context (tried:" + tried +
              "); expected Mesa's EGL (libegl-mesa0) or a GPU driver's EGL");
}

}  // namespace rainflood::viewer
