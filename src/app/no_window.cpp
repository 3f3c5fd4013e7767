// `preview` in a build with headless frames but no GLFW window (RAINFLOOD_VIEWER_HEADLESS_ONLY).
#include "app/commands.hpp"
#include "core/error.hpp"

namespace rainflood::app {

int run_preview(const ViewArgs&) {
  throw BackendUnavailable("rainflood preview: this build has headless frames only (no GLFW at configure time); expected "
                           "libglfw3-dev: run scripts/setup.sh and rebuild, or use rainflood render");
}

}  // namespace rainflood::app
