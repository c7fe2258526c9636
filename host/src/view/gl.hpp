// The one place that includes OpenGL: the 3.3 core prototypes, which the
// system libGL exports (glvnd/Mesa), so no loader is needed; GLFW is told not
// to include its own GL header.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
