#include "compositor/backend/osmesa_context.hpp"

#include <GL/osmesa.h>
#include <fmt/format.h>

#include <vector>

namespace m4f::compositor {

namespace {

using systems::Errc;
using systems::Error;
using systems::Result;

Error osmesa_error(Errc code, std::string message) {
  return systems::make_error(code, std::move(message), Error::kNoOffset, "compositor/backend/osmesa");
}

std::string gl_string(const GlApi& gl, GLenum name) {
  const auto* text = reinterpret_cast<const char*>(gl.GetString(name));
  return text != nullptr ? text : "";
}

class OsMesaContext final : public OffscreenContext {
 public:
  explicit OsMesaContext(OSMesaContext context) : context_(context) {}
  OsMesaContext(const OsMesaContext&) = delete;
  OsMesaContext& operator=(const OsMesaContext&) = delete;
  ~OsMesaContext() override {
    if (OSMesaGetCurrentContext() == context_) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(context_);
  }

  Result<void> start(std::uint32_t width, std::uint32_t height) {
    M4F_TRY_ASSIGN(gl_, load_gl_api(OSMesaGetProcAddress));
    M4F_TRY(resize(width, height));
    info_ = {gl_string(gl_, GL_VENDOR), gl_string(gl_, GL_RENDERER), gl_string(gl_, GL_VERSION),
             gl_string(gl_, GL_SHADING_LANGUAGE_VERSION)};
    return {};
  }

  Result<void> make_current() override {
    if (OSMesaGetCurrentContext() == context_) return {};
    return bind();
  }

  Result<void> resize(std::uint32_t width, std::uint32_t height) override {
    M4F_TRY(check_offscreen_size(width, height));
    if (width == width_ && height == height_) return make_current();
    pixels_.assign(std::size_t{width} * height * 4, 0);
    width_ = width;
    height_ = height;
    M4F_TRY(bind());
    // Mesa sets the viewport only the first time a context is bound.
    gl_.Viewport(0, 0, GLsizei(width_), GLsizei(height_));
    return {};
  }

  Result<std::span<const std::uint8_t>> read_rgba() override {
    M4F_TRY(make_current());
    // OSMesa copies the rendered frame into pixels_ when the context is flushed.
    gl_.Finish();
    return std::span<const std::uint8_t>(pixels_);
  }

  std::uint32_t width() const override { return width_; }
  std::uint32_t height() const override { return height_; }
  const GlInfo& info() const override { return info_; }
  const GlApi* gl() const override { return &gl_; }

 private:
  Result<void> bind() {
    if (!OSMesaMakeCurrent(context_, pixels_.data(), GL_UNSIGNED_BYTE, GLsizei(width_), GLsizei(height_)))
      return osmesa_error(Errc::Unsupported, fmt::format("OSMesaMakeCurrent failed at {}x{}", width_, height_));
    // Rows top-down in memory, as image files and video frames want them: no flip on read-back.
    OSMesaPixelStore(OSMESA_Y_UP, 0);
    return {};
  }

  OSMesaContext context_;
  std::vector<std::uint8_t> pixels_;
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
  GlApi gl_;
  GlInfo info_;
};

}  // namespace

Result<std::unique_ptr<OffscreenContext>> create_osmesa_context(std::uint32_t width, std::uint32_t height) {
  M4F_TRY(check_offscreen_size(width, height));
  // Mesa returns the highest core version it has that is at least the one asked for.
  const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA,
                            OSMESA_DEPTH_BITS, 24,
                            OSMESA_STENCIL_BITS, 8,
                            OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                            OSMESA_CONTEXT_MAJOR_VERSION, 3,
                            OSMESA_CONTEXT_MINOR_VERSION, 3,
                            0};
  OSMesaContext raw = OSMesaCreateContextAttribs(attributes, nullptr);
  if (raw == nullptr) return osmesa_error(Errc::Unsupported, "OSMesa cannot create an OpenGL 3.3 core-profile context");
  auto context = std::make_unique<OsMesaContext>(raw);
  M4F_TRY(context->start(width, height));
  return std::unique_ptr<OffscreenContext>(std::move(context));
}

}  // namespace m4f::compositor
