#include "compositor/output/yuv.hpp"

#include <cmath>

#include "systems/core/precondition.hpp"

namespace m4f::compositor {

namespace {

constexpr int kShift = 16;

// Fixed-point rows of the matrix, scaled to limited range. Each Cb/Cr row sums to exactly 0 and
// the Y' row to 219/255, so greys map to Cb = Cr = 128 and white to Y' = 235 with no rounding drift.
struct Coefficients {
  int y[3], cb[3], cr[3];
};

Coefficients coefficients(YuvMatrix matrix) {
  const double kr = matrix == YuvMatrix::Bt601 ? 0.299 : 0.2126;
  const double kb = matrix == YuvMatrix::Bt601 ? 0.114 : 0.0722;
  const double one = 1 << kShift;
  const auto fixed = [&](double v) { return int(std::lround(v * one)); };
  const double ys = 219.0 / 255, cbs = 224.0 / 255 / (2 * (1 - kb)), crs = 224.0 / 255 / (2 * (1 - kr));
  Coefficients c{};
  c.y[0] = fixed(kr * ys);
  c.y[2] = fixed(kb * ys);
  c.y[1] = fixed(ys) - c.y[0] - c.y[2];
  c.cb[0] = fixed(-kr * cbs);
  c.cb[2] = fixed((1 - kb) * cbs);
  c.cb[1] = -c.cb[0] - c.cb[2];
  c.cr[0] = fixed((1 - kr) * crs);
  c.cr[2] = fixed(-kb * crs);
  c.cr[1] = -c.cr[0] - c.cr[2];
  return c;
}

// offset + row · (r, g, b) / 2^extra, rounded; r, g, b are sums of 2^extra samples.
std::uint8_t apply(const int (&row)[3], int offset, int r, int g, int b, int extra) {
  const int shift = kShift + extra;
  const int value = (offset << shift) + row[0] * r + row[1] * g + row[2] * b + (1 << (shift - 1));
  return std::uint8_t(value >> shift);
}

}  // namespace

YuvMatrix default_yuv_matrix(std::uint32_t width, std::uint32_t height) {
  return width >= 1280 || height > 576 ? YuvMatrix::Bt709 : YuvMatrix::Bt601;
}

Yuv rgb_to_yuv(YuvMatrix matrix, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  const Coefficients c = coefficients(matrix);
  return {apply(c.y, 16, r, g, b, 0), apply(c.cb, 128, r, g, b, 0), apply(c.cr, 128, r, g, b, 0)};
}

std::size_t yuv_frame_bytes(std::uint32_t width, std::uint32_t height, ChromaLayout layout) {
  const std::size_t luma = std::size_t{width} * height;
  if (layout == ChromaLayout::Yuv444) return 3 * luma;
  return luma + 2 * (std::size_t{(width + 1) / 2} * ((height + 1) / 2));
}

void rgba_to_yuv(std::uint32_t width, std::uint32_t height, std::span<const std::uint8_t> rgba,
                 ChromaLayout layout, YuvMatrix matrix, std::span<std::uint8_t> out) {
  if (rgba.size() != std::size_t{width} * height * 4 || out.size() != yuv_frame_bytes(width, height, layout))
    systems::detail::precondition_failed("rgba_to_yuv: buffer sizes do not match the frame");
  const Coefficients c = coefficients(matrix);
  const std::size_t luma = std::size_t{width} * height;
  std::uint8_t* y_plane = out.data();
  for (std::size_t i = 0; i < luma; ++i) {
    const std::uint8_t* p = rgba.data() + 4 * i;
    y_plane[i] = apply(c.y, 16, p[0], p[1], p[2], 0);
  }
  if (layout == ChromaLayout::Yuv444) {
    std::uint8_t* cb_plane = y_plane + luma;
    std::uint8_t* cr_plane = cb_plane + luma;
    for (std::size_t i = 0; i < luma; ++i) {
      const std::uint8_t* p = rgba.data() + 4 * i;
      cb_plane[i] = apply(c.cb, 128, p[0], p[1], p[2], 0);
      cr_plane[i] = apply(c.cr, 128, p[0], p[1], p[2], 0);
    }
    return;
  }
  // 4:2:0, centre-sited (Y4M's C420jpeg): each chroma sample is the mean of its block.
  const std::uint32_t cw = (width + 1) / 2, ch = (height + 1) / 2;
  std::uint8_t* cb_plane = y_plane + luma;
  std::uint8_t* cr_plane = cb_plane + std::size_t{cw} * ch;
  for (std::uint32_t cy = 0; cy < ch; ++cy) {
    const std::uint32_t rows = 2 * cy + 1 < height ? 2 : 1;
    for (std::uint32_t cx = 0; cx < cw; ++cx) {
      const std::uint32_t columns = 2 * cx + 1 < width ? 2 : 1;
      int r = 0, g = 0, b = 0;
      for (std::uint32_t dy = 0; dy < rows; ++dy) {
        const std::uint8_t* p = rgba.data() + 4 * (std::size_t{2 * cy + dy} * width + 2 * cx);
        for (std::uint32_t dx = 0; dx < columns; ++dx, p += 4) {
          r += p[0];
          g += p[1];
          b += p[2];
        }
      }
      // 1, 2 or 4 samples: a power of two, so the mean is a shift.
      const int extra = int(rows / 2 + columns / 2);
      const std::size_t at = std::size_t{cy} * cw + cx;
      cb_plane[at] = apply(c.cb, 128, r, g, b, extra);
      cr_plane[at] = apply(c.cr, 128, r, g, b, extra);
    }
  }
}

}  // namespace m4f::compositor
