#include "viewer/gl/window.hpp"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "core/error.hpp"

namespace rainflood::viewer {

Window::Window(int width, int height, const std::string& title) {
  glfwSetErrorCallback(nullptr);
  if (!glfwInit())
    throw Error("preview window: GLFW could not start (no display? DISPLAY or WAYLAND_DISPLAY unset); expected a desktop session, "
                "or use `rainflood render` for headless frames");
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  m_window = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!m_window) {
    glfwTerminate();
    throw Error("preview window: no window with an OpenGL 3.3 core context could be opened; expected a display with OpenGL 3.3");
  }
  glfwMakeContextCurrent(m_window);
  glfwSwapInterval(0);
}

Window::~Window() {
  glfwDestroyWindow(m_window);
  glfwTerminate();
}

bool Window::should_close() const { return glfwWindowShouldClose(m_window) != 0; }

void Window::swap_and_poll() {
  glfwSwapBuffers(m_window);
  glfwPollEvents();
}

void Window::framebuffer_size(int& width, int& height) const { glfwGetFramebufferSize(m_window, &width, &height); }

}  // namespace rainflood::viewer
