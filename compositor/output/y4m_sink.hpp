// A YUV4MPEG2 stream to a file or to stdout, so `m4face render in.mp4 -o - | ffmpeg -i - out.mp4`
// works. Frames keep the stream's constant rate; Frame::time_seconds is not written.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "compositor/output/frame_sink.hpp"
#include "compositor/output/yuv.hpp"

namespace m4f::compositor {

struct Y4mOptions {
  std::uint32_t rate_numerator = 25;
  std::uint32_t rate_denominator = 1;
  // 4:2:0 by default: ffmpeg keeps the input's layout, and only yuv420p H.264/VP9 plays in
  // browsers and most players; 4:4:4 (C444) keeps sharp colour edges of a render for lossless work.
  ChromaLayout chroma = ChromaLayout::Yuv420;
  std::optional<YuvMatrix> matrix;  // default_yuv_matrix of the frame size when empty
};

// "YUV4MPEG2 W640 H480 F25:1 Ip A1:1 C420jpeg XCOLORRANGE=LIMITED\n": C420jpeg is centre-sited
// 4:2:0, as our 2x2 means are; XCOLORRANGE (read by ffmpeg) says the range, as Y4M cannot say the matrix.
std::string y4m_header(std::uint32_t width, std::uint32_t height, const Y4mOptions& options);

systems::Result<std::unique_ptr<FrameSink>> open_y4m_file(const std::filesystem::path& path, Y4mOptions options = {});
std::unique_ptr<FrameSink> open_y4m_stdout(Y4mOptions options = {});

}  // namespace m4f::compositor
