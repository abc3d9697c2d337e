// FrameSink: where rendered frames go (numbered PNG files, a Y4M stream, raw RGBA).
#pragma once

#include <cstdint>
#include <span>

#include "systems/core/result.hpp"

namespace m4f::compositor {

// One rendered frame: RGBA8, rows top-down, as OffscreenContext::read_rgba gives it.
struct Frame {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::span<const std::uint8_t> rgba;  // width * height * 4 bytes
  double time_seconds = 0;             // scene time; the sinks here number frames in order instead
};

class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual systems::Result<void> write(const Frame& frame) = 0;
  // Flushes and closes what the sink writes to; nothing may be written after it.
  virtual systems::Result<void> finish() = 0;
};

namespace detail {
// Aborts when the frame's bytes do not match its size: frames come from our own contexts.
void check_frame(const Frame& frame);
// A stream without per-frame headers needs every frame at the size of its first.
systems::Result<void> check_stream_size(std::uint32_t width, std::uint32_t height, const Frame& frame,
                                        std::uint64_t number);
}  // namespace detail

}  // namespace m4f::compositor
