#pragma once
// OpenGL 3.3 core entry points, linked through GLVND's libOpenGL (the same for EGL and GLX contexts).
#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>
