// A contact sheet: frames laid out in a grid with a caption under each and a title above, as
// one RGBA image (for `m4face face sheet` and other overviews people look at rather than parse).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "compositor/output/frame_sink.hpp"

namespace m4f::compositor {

class ContactSheet {
 public:
  // Cells of cell_width × cell_height in `columns` columns.
  ContactSheet(std::uint32_t cell_width, std::uint32_t cell_height, std::uint32_t columns, std::string title);

  // precondition: the frame is cell_width × cell_height
  void add(const Frame& frame, const std::string& caption);

  // The sheet so far; valid until the next add().
  Frame frame() const;

 private:
  void ensure_rows(std::uint32_t rows);
  void draw_text(const std::string& text, std::uint32_t left, std::uint32_t top, std::uint32_t scale);

  std::uint32_t cell_width_, cell_height_, columns_;
  std::uint32_t caption_height_, title_height_, margin_;
  std::uint32_t width_ = 0, height_ = 0, count_ = 0;
  std::string title_;
  std::vector<std::uint8_t> rgba_;
};

}  // namespace m4f::compositor
