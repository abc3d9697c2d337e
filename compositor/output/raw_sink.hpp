// Raw RGBA8 frames back to back, rows top-down, no header
// (ffmpeg -f rawvideo -pix_fmt rgba -s WxH -r F -i -).
#pragma once

#include <filesystem>
#include <memory>

#include "compositor/output/frame_sink.hpp"

namespace m4f::compositor {

systems::Result<std::unique_ptr<FrameSink>> open_raw_rgba_file(const std::filesystem::path& path);
std::unique_ptr<FrameSink> open_raw_rgba_stdout();

}  // namespace m4f::compositor
