#include "compositor/output/frame_sink.hpp"

#include <fmt/format.h>

#include "systems/core/precondition.hpp"

namespace m4f::compositor::detail {

void check_frame(const Frame& frame) {
  if (frame.width == 0 || frame.height == 0 || frame.rgba.size() != std::size_t{frame.width} * frame.height * 4)
    systems::detail::precondition_failed(fmt::format("a {}x{} frame with {} bytes of RGBA", frame.width, frame.height, frame.rgba.size()));
}

systems::Result<void> check_stream_size(std::uint32_t width, std::uint32_t height, const Frame& frame,
                                        std::uint64_t number) {
  if (frame.width == width && frame.height == height) return {};
  return systems::make_error(systems::Errc::Invalid,
                             fmt::format("frame {} is {}x{}, the stream is {}x{}", number, frame.width,
                                         frame.height, width, height),
                             systems::Error::kNoOffset, "compositor/output");
}

}  // namespace m4f::compositor::detail
