# rainflood_viewer: the optional OpenGL/GLFW preview (issue 7). It will link rainflood_core and only
# read the simulation's state; the core never links GL. Until it is written, asking for it stops the
# configure step instead of silently building nothing.
message(FATAL_ERROR "rainflood: RAINFLOOD_WITH_VIEWER=ON, but the OpenGL preview (viewer/) is not written yet "
                    "(issue 7); configure with -DRAINFLOOD_WITH_VIEWER=OFF")
