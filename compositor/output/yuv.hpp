// RGB to Y'CbCr for video outputs: 8 bits, limited ("studio") range, Y' 16..235 and Cb/Cr
// 16..240, which is what encoders and players assume when a stream does not say otherwise.
#pragma once

#include <cstdint>
#include <span>

namespace m4f::compositor {

enum class YuvMatrix : std::uint8_t { Bt601, Bt709 };
enum class ChromaLayout : std::uint8_t {
  Yuv420,  // one Cb and one Cr for each 2x2 block (a block cut by an odd edge is averaged as it is)
  Yuv444,  // one of each per pixel
};

// Y4M cannot say which matrix it holds, so a stream gets the one that players (mpv, VLC) guess
// for untagged video of its size: BT.709 from 1280 wide or more than 576 high, else BT.601.
YuvMatrix default_yuv_matrix(std::uint32_t width, std::uint32_t height);

struct Yuv {
  std::uint8_t y, cb, cr;
  bool operator==(const Yuv&) const = default;
};

Yuv rgb_to_yuv(YuvMatrix matrix, std::uint8_t r, std::uint8_t g, std::uint8_t b);

// Bytes of the three planes (Y', then Cb, then Cr) of a frame.
std::size_t yuv_frame_bytes(std::uint32_t width, std::uint32_t height, ChromaLayout layout);

// Planar Y'CbCr of an RGBA8 frame (rows top-down); alpha is dropped. `out` holds yuv_frame_bytes.
void rgba_to_yuv(std::uint32_t width, std::uint32_t height, std::span<const std::uint8_t> rgba,
                 ChromaLayout layout, YuvMatrix matrix, std::span<std::uint8_t> out);

}  // namespace m4f::compositor
