// The OpenGL core-profile entry points m4face uses, loaded through the backend's
// GetProcAddress: there is no system loader library on Debian, and linking libGL would tie the
// functions to GLX/glvnd instead of the offscreen driver that made the context.
#pragma once

#include <GL/glcorearb.h>

#include "systems/core/result.hpp"

namespace m4f::compositor {

// X(type, member, GL name): every function of the table, loaded and checked in one place.
#define M4F_GL_FUNCTIONS(X)                                                   \
  X(PFNGLGETSTRINGPROC, GetString, glGetString)                               \
  X(PFNGLGETINTEGERVPROC, GetIntegerv, glGetIntegerv)                         \
  X(PFNGLGETERRORPROC, GetError, glGetError)                                  \
  X(PFNGLFINISHPROC, Finish, glFinish)                                        \
  X(PFNGLVIEWPORTPROC, Viewport, glViewport)                                  \
  X(PFNGLCLEARCOLORPROC, ClearColor, glClearColor)                            \
  X(PFNGLCLEARDEPTHPROC, ClearDepth, glClearDepth)                            \
  X(PFNGLCLEARPROC, Clear, glClear)                                           \
  X(PFNGLENABLEPROC, Enable, glEnable)                                        \
  X(PFNGLDISABLEPROC, Disable, glDisable)                                     \
  X(PFNGLDEPTHFUNCPROC, DepthFunc, glDepthFunc)                               \
  X(PFNGLCULLFACEPROC, CullFace, glCullFace)                                  \
  X(PFNGLREADPIXELSPROC, ReadPixels, glReadPixels)                            \
  X(PFNGLPIXELSTOREIPROC, PixelStorei, glPixelStorei)                         \
  X(PFNGLCREATESHADERPROC, CreateShader, glCreateShader)                      \
  X(PFNGLSHADERSOURCEPROC, ShaderSource, glShaderSource)                      \
  X(PFNGLCOMPILESHADERPROC, CompileShader, glCompileShader)                   \
  X(PFNGLGETSHADERIVPROC, GetShaderiv, glGetShaderiv)                         \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog, glGetShaderInfoLog)          \
  X(PFNGLDELETESHADERPROC, DeleteShader, glDeleteShader)                      \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram, glCreateProgram)                   \
  X(PFNGLATTACHSHADERPROC, AttachShader, glAttachShader)                      \
  X(PFNGLLINKPROGRAMPROC, LinkProgram, glLinkProgram)                         \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv, glGetProgramiv)                      \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog, glGetProgramInfoLog)       \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram, glDeleteProgram)                   \
  X(PFNGLUSEPROGRAMPROC, UseProgram, glUseProgram)                            \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation, glGetUniformLocation)    \
  X(PFNGLUNIFORM1FPROC, Uniform1f, glUniform1f)                               \
  X(PFNGLUNIFORM3FPROC, Uniform3f, glUniform3f)                               \
  X(PFNGLUNIFORM4FPROC, Uniform4f, glUniform4f)                               \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv, glUniformMatrix4fv)          \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays, glGenVertexArrays)             \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray, glBindVertexArray)             \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays, glDeleteVertexArrays)    \
  X(PFNGLGENBUFFERSPROC, GenBuffers, glGenBuffers)                            \
  X(PFNGLBINDBUFFERPROC, BindBuffer, glBindBuffer)                            \
  X(PFNGLBUFFERDATAPROC, BufferData, glBufferData)                            \
  X(PFNGLBUFFERSUBDATAPROC, BufferSubData, glBufferSubData)                   \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers, glDeleteBuffers)                   \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer, glVertexAttribPointer) \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray, glEnableVertexAttribArray) \
  X(PFNGLDRAWARRAYSPROC, DrawArrays, glDrawArrays)                            \
  X(PFNGLDRAWELEMENTSPROC, DrawElements, glDrawElements)                      \
  X(PFNGLUNIFORM1IPROC, Uniform1i, glUniform1i)                               \
  X(PFNGLUNIFORM2FPROC, Uniform2f, glUniform2f)                               \
  X(PFNGLUNIFORM1IVPROC, Uniform1iv, glUniform1iv)                            \
  X(PFNGLUNIFORM1FVPROC, Uniform1fv, glUniform1fv)                            \
  X(PFNGLUNIFORM3FVPROC, Uniform3fv, glUniform3fv)                            \
  X(PFNGLUNIFORMMATRIX3FVPROC, UniformMatrix3fv, glUniformMatrix3fv)          \
  X(PFNGLGENTEXTURESPROC, GenTextures, glGenTextures)                         \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures, glDeleteTextures)                \
  X(PFNGLBINDTEXTUREPROC, BindTexture, glBindTexture)                         \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture, glActiveTexture)                   \
  X(PFNGLTEXIMAGE2DPROC, TexImage2D, glTexImage2D)                            \
  X(PFNGLTEXPARAMETERIPROC, TexParameteri, glTexParameteri)                   \
  X(PFNGLGENERATEMIPMAPPROC, GenerateMipmap, glGenerateMipmap)                \
  X(PFNGLBLENDFUNCSEPARATEPROC, BlendFuncSeparate, glBlendFuncSeparate)       \
  X(PFNGLDEPTHMASKPROC, DepthMask, glDepthMask)                               \
  X(PFNGLSCISSORPROC, Scissor, glScissor)                                     \
  X(PFNGLLINEWIDTHPROC, LineWidth, glLineWidth)                               \
  X(PFNGLFRONTFACEPROC, FrontFace, glFrontFace)                               \
  X(PFNGLGETFLOATVPROC, GetFloatv, glGetFloatv)                              \
  X(PFNGLVERTEXATTRIB4FPROC, VertexAttrib4f, glVertexAttrib4f)                \
  X(PFNGLDISABLEVERTEXATTRIBARRAYPROC, DisableVertexAttribArray, glDisableVertexAttribArray)

struct GlApi {
#define M4F_GL_MEMBER(type, member, name) type member = nullptr;
  M4F_GL_FUNCTIONS(M4F_GL_MEMBER)
#undef M4F_GL_MEMBER
};

using GlProc = void (*)();
using GlProcLoader = GlProc (*)(const char* name);

// Every function of the table, or Unsupported naming the first one the driver lacks.
systems::Result<GlApi> load_gl_api(GlProcLoader loader);

}  // namespace m4f::compositor
