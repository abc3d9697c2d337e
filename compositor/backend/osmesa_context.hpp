// The OSMesa backend: an OpenGL 3.3+ core-profile context (Debian 12's llvmpipe gives 4.5)
// rendering into a buffer in memory.
#pragma once

#include "compositor/backend/offscreen_context.hpp"

namespace m4f::compositor {

// Unsupported when the driver cannot make a 3.3 core context or lacks an entry point of GlApi.
systems::Result<std::unique_ptr<OffscreenContext>> create_osmesa_context(std::uint32_t width, std::uint32_t height);

}  // namespace m4f::compositor
