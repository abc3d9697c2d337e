// Where rendered frames go, as `m4face render` and `m4face face play` take it from their options.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "compositor/output/frame_sink.hpp"
#include "systems/core/result.hpp"

namespace m4f::app {

// "640x480" -> 640, 480; false when malformed.
bool parse_size(const std::string& text, std::uint32_t& width, std::uint32_t& height);

// The format a destination implies: "-" is a Y4M stream, *.y4m a Y4M file, *.rgba raw, else a folder of PNGs.
std::string implied_format(const std::string& output);

// A sink of `format` (png, y4m, rgba) writing to `output` ("-" is stdout) at `fps`.
systems::Result<std::unique_ptr<compositor::FrameSink>> open_sink(const std::string& format, const std::string& output,
                                                                 double fps);

}  // namespace m4f::app
