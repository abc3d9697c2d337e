// OffscreenContext: an OpenGL context that renders into memory, with no display. The renderer
// sees only this interface, so a backend (OSMesa now; EGL surfaceless later, as Mesa 25.1 drops
// OSMesa) is chosen in create_offscreen_context and nowhere else.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "compositor/backend/gl_api.hpp"
#include "systems/core/result.hpp"

namespace m4f::compositor {

// The largest frame side the issue asks for (4096x4096 RGBA8 is 64 MiB a frame).
inline constexpr std::uint32_t kMaxOffscreenSide = 4096;

enum class Backend : std::uint8_t {
  OsMesa,  // OpenGL 3.3+ core profile through Mesa's offscreen library (llvmpipe on a server)
  Null,    // no GL at all: for tests above the driver
};

struct GlInfo {
  std::string vendor;
  std::string renderer;
  std::string version;
  std::string shading_language;
};

struct OffscreenOptions {
  Backend backend = Backend::OsMesa;
  std::uint32_t width = 640;
  std::uint32_t height = 480;
};

class OffscreenContext {
 public:
  virtual ~OffscreenContext() = default;

  // Makes this context current on the calling thread (several contexts may live in one process).
  virtual systems::Result<void> make_current() = 0;
  // New frame size, 1..kMaxOffscreenSide each side; makes the context current and sets the
  // viewport to the whole frame. The contents are undefined until the next draw.
  virtual systems::Result<void> resize(std::uint32_t width, std::uint32_t height) = 0;
  // Finishes rendering and returns the frame as RGBA8, rows top-down, width * height * 4 bytes.
  // The view stays valid until the next draw, resize or the context's end.
  virtual systems::Result<std::span<const std::uint8_t>> read_rgba() = 0;

  virtual std::uint32_t width() const = 0;
  virtual std::uint32_t height() const = 0;
  virtual const GlInfo& info() const = 0;
  // The loaded entry points; nullptr for the null backend, which has none.
  virtual const GlApi* gl() const = 0;
};

// Invalid for a zero side, LimitExceeded above kMaxOffscreenSide.
systems::Result<void> check_offscreen_size(std::uint32_t width, std::uint32_t height);

systems::Result<std::unique_ptr<OffscreenContext>> create_offscreen_context(const OffscreenOptions& options);

}  // namespace m4f::compositor
