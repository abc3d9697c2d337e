#include "compositor/backend/gl_api.hpp"

namespace m4f::compositor {

systems::Result<GlApi> load_gl_api(GlProcLoader loader) {
  GlApi gl;
#define M4F_GL_LOAD(type, member, name)                                                       \
  gl.member = reinterpret_cast<type>(loader(#name));                                          \
  if (gl.member == nullptr)                                                                   \
    return systems::make_error(systems::Errc::Unsupported, "the driver has no " #name, \
                               systems::Error::kNoOffset, "compositor/backend");
  M4F_GL_FUNCTIONS(M4F_GL_LOAD)
#undef M4F_GL_LOAD
  return gl;
}

}  // namespace m4f::compositor
