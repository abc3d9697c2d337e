// The null backend: no GL, a frame of one fixed colour. Lets the player, the sinks and the
// command line be tested where no OpenGL driver exists.
#pragma once

#include <array>

#include "compositor/backend/offscreen_context.hpp"

namespace m4f::compositor {

// Every frame it reads back is `rgba` in each pixel.
systems::Result<std::unique_ptr<OffscreenContext>> create_null_context(
    std::uint32_t width, std::uint32_t height, std::array<std::uint8_t, 4> rgba = {0, 0, 0, 255});

}  // namespace m4f::compositor
