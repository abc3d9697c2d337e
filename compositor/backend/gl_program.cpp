#include "compositor/backend/gl_program.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <string>

namespace m4f::compositor {

namespace {

using systems::Result;

systems::Error program_error(std::string message) {
  return systems::make_error(systems::Errc::Unsupported, std::move(message), systems::Error::kNoOffset,
                             "compositor/backend/glsl");
}

Result<GLuint> compile(const GlApi& gl, GLenum stage, std::string_view source) {
  const GLuint shader = gl.CreateShader(stage);
  const GLchar* text = source.data();
  const auto length = GLint(source.size());
  gl.ShaderSource(shader, 1, &text, &length);
  gl.CompileShader(shader);
  GLint status = GL_FALSE;
  gl.GetShaderiv(shader, GL_COMPILE_STATUS, &status);
  if (status == GL_TRUE) return shader;
  GLint size = 0;
  gl.GetShaderiv(shader, GL_INFO_LOG_LENGTH, &size);
  std::string log(std::size_t(std::max(size, 1)), '\0');
  gl.GetShaderInfoLog(shader, GLsizei(log.size()), nullptr, log.data());
  gl.DeleteShader(shader);
  return program_error(fmt::format("the {} shader does not compile: {}",
                                   stage == GL_VERTEX_SHADER ? "vertex" : "fragment", log.c_str()));
}

}  // namespace

Result<GLuint> link_program(const GlApi& gl, std::string_view vertex_source, std::string_view fragment_source) {
  M4F_TRY_ASSIGN(const GLuint vertex, compile(gl, GL_VERTEX_SHADER, vertex_source));
  auto fragment = compile(gl, GL_FRAGMENT_SHADER, fragment_source);
  if (!fragment) {
    gl.DeleteShader(vertex);
    return std::move(fragment).error();
  }
  const GLuint program = gl.CreateProgram();
  gl.AttachShader(program, vertex);
  gl.AttachShader(program, *fragment);
  gl.LinkProgram(program);
  // The program keeps its shaders alive as long as it needs them.
  gl.DeleteShader(vertex);
  gl.DeleteShader(*fragment);
  GLint status = GL_FALSE;
  gl.GetProgramiv(program, GL_LINK_STATUS, &status);
  if (status == GL_TRUE) return program;
  GLint size = 0;
  gl.GetProgramiv(program, GL_INFO_LOG_LENGTH, &size);
  std::string log(std::size_t(std::max(size, 1)), '\0');
  gl.GetProgramInfoLog(program, GLsizei(log.size()), nullptr, log.data());
  gl.DeleteProgram(program);
  return program_error(fmt::format("the program does not link: {}", log.c_str()));
}

}  // namespace m4f::compositor
