// `preview` and `render` in a build without the viewer (no OpenGL, EGL, GLFW or libpng found).
#include "app/commands.hpp"
#include "core/error.hpp"

namespace rainflood::app {

namespace {
[[noreturn]] void not_built(const char* command) {
  throw BackendUnavailable(std::string("rainflood ") + command + ": this build has no preview (viewer/); expected OpenGL, EGL, GLFW "
                           "and libpng at configure time: run scripts/setup.sh and rebuild (RAINFLOOD_WITH_VIEWER=ON)");
}
}  // namespace

int run_render(const ViewArgs&, const std::string&) { not_built("render"); }
int run_preview(const ViewArgs&) { not_built("preview"); }

}  // namespace rainflood::app
