// Compiles and links a GLSL program of a vertex and a fragment shader.
#pragma once

#include <string_view>

#include "compositor/backend/gl_api.hpp"

namespace m4f::compositor {

// The program's name, or Unsupported with the driver's log when a stage does not compile or link.
systems::Result<GLuint> link_program(const GlApi& gl, std::string_view vertex_source, std::string_view fragment_source);

}  // namespace m4f::compositor
