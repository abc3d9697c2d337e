// Comparing rendered RGBA images with golden ones.
#pragma once

#include <cstdint>
#include <span>

namespace m4f::test {

// PSNR over the RGB channels of two RGBA8 images of one size, in dB (infinity when equal).
double rgb_psnr(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b);

}  // namespace m4f::test
