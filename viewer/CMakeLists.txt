# viewer/: the optional preview. Two layers, so that the architecture shows in the folders:
# - shading/ (rainflood_shading): the PRT engine, the environment map and the procedural sprites:
#   Eigen and libpng, no GL, tested on any machine;
# - gl/ (rainflood_gl): the OpenGL 3.3 renderer and the EGL headless context; rainflood_window: the
#   GLFW window (only the preview needs GLFW);
# - app/: the `preview` and `render` subcommands, compiled into the rainflood program.
# The core (src/) never includes any of it; the viewer only reads the simulation's state.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PNG REQUIRED)
add_library(rainflood_shading STATIC
  shading/spherical_harmonics.cpp
  shading/drop_transfer.cpp
  shading/environment.cpp
  shading/sprites.cpp)
target_include_directories(rainflood_shading PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(rainflood_shading PUBLIC Eigen3::Eigen PNG::PNG PRIVATE rainflood_warnings)

add_library(rainflood_gl STATIC
  gl/gl_context.cpp
  gl/scene_renderer.cpp
  gl/overlay_font.cpp
  gl/png_writer.cpp
  gl/camera.cpp
  gl/camera_path.cpp)
target_link_libraries(rainflood_gl PUBLIC rainflood_shading rainflood_core OpenGL::OpenGL OpenGL::EGL PRIVATE rainflood_warnings)
if(RAINFLOOD_HAS_WINDOW)
  add_library(rainflood_window STATIC gl/window.cpp)
  target_link_libraries(rainflood_window PUBLIC rainflood_gl glfw PRIVATE rainflood_warnings)
endif()
