#include "compositor/output/contact_sheet.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "systems/core/precondition.hpp"

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#endif
#include <stb/stb_easy_font.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace m4f::compositor {

namespace {

constexpr std::uint8_t kBackground[3] = {24, 26, 30};
constexpr std::uint8_t kText[3] = {235, 235, 235};
constexpr std::uint32_t kCaptionScale = 2;
constexpr std::uint32_t kTitleScale = 3;
constexpr std::uint32_t kGlyphHeight = 12;  // stb_easy_font's line height at scale 1

}  // namespace

ContactSheet::ContactSheet(std::uint32_t cell_width, std::uint32_t cell_height, std::uint32_t columns, std::string title)
    : cell_width_(cell_width),
      cell_height_(cell_height),
      columns_(std::max<std::uint32_t>(columns, 1)),
      caption_height_(kGlyphHeight * kCaptionScale + 10),
      title_height_(kGlyphHeight * kTitleScale + 16),
      margin_(8),
      title_(std::move(title)) {
  width_ = margin_ + columns_ * (cell_width_ + margin_);
  ensure_rows(1);
}

void ContactSheet::ensure_rows(std::uint32_t rows) {
  const std::uint32_t height = title_height_ + rows * (cell_height_ + caption_height_ + margin_);
  if (height <= height_) return;
  const std::size_t old_size = rgba_.size();
  rgba_.resize(std::size_t(width_) * height * 4);
  for (std::size_t i = old_size; i < rgba_.size(); i += 4) {
    std::memcpy(&rgba_[i], kBackground, 3);
    rgba_[i + 3] = 255;
  }
  height_ = height;
  if (old_size == 0) draw_text(title_, margin_, 8, kTitleScale);
}

void ContactSheet::add(const Frame& frame, const std::string& caption) {
  if (frame.width != cell_width_ || frame.height != cell_height_) {
    systems::detail::precondition_failed("ContactSheet::add: the frame is not the cell size");
  }
  const std::uint32_t row = count_ / columns_, column = count_ % columns_;
  ensure_rows(row + 1);
  const std::uint32_t left = margin_ + column * (cell_width_ + margin_);
  const std::uint32_t top = title_height_ + row * (cell_height_ + caption_height_ + margin_);
  for (std::uint32_t y = 0; y < cell_height_; ++y) {
    std::memcpy(&rgba_[(std::size_t(top + y) * width_ + left) * 4], &frame.rgba[std::size_t(y) * cell_width_ * 4],
                std::size_t(cell_width_) * 4);
  }
  draw_text(caption, left + 4, top + cell_height_ + 5, kCaptionScale);
  ++count_;
}

void ContactSheet::draw_text(const std::string& text, std::uint32_t left, std::uint32_t top, std::uint32_t scale) {
  std::vector<char> characters(text.begin(), text.end());
  characters.push_back('\0');
  std::vector<char> quads(characters.size() * 300 + 1024);
  const int count = stb_easy_font_print(0, 0, characters.data(), nullptr, quads.data(), int(quads.size()));
  // Each quad is four vertices of x, y, z (floats) and a colour (4 bytes); its corners bound it.
  constexpr std::size_t kVertexBytes = 16;
  for (int q = 0; q < count; ++q) {
    float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
    for (int k = 0; k < 4; ++k) {
      float xy[2];
      std::memcpy(xy, &quads[(std::size_t(q) * 4 + std::size_t(k)) * kVertexBytes], sizeof xy);
      x0 = std::min(x0, xy[0]);
      x1 = std::max(x1, xy[0]);
      y0 = std::min(y0, xy[1]);
      y1 = std::max(y1, xy[1]);
    }
    const auto px0 = std::int64_t(left) + std::int64_t(std::lround(x0 * float(scale)));
    const auto px1 = std::int64_t(left) + std::int64_t(std::lround(x1 * float(scale)));
    const auto py0 = std::int64_t(top) + std::int64_t(std::lround(y0 * float(scale)));
    const auto py1 = std::int64_t(top) + std::int64_t(std::lround(y1 * float(scale)));
    for (std::int64_t y = std::max<std::int64_t>(py0, 0); y < std::min<std::int64_t>(py1, height_); ++y) {
      for (std::int64_t x = std::max<std::int64_t>(px0, 0); x < std::min<std::int64_t>(px1, width_); ++x) {
        std::memcpy(&rgba_[(std::size_t(y) * width_ + std::size_t(x)) * 4], kText, 3);
      }
    }
  }
}

Frame ContactSheet::frame() const { return Frame{width_, height_, rgba_, 0}; }

}  // namespace m4f::compositor
