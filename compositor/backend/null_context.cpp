#include "compositor/backend/null_context.hpp"

#include <algorithm>
#include <vector>

namespace m4f::compositor {

namespace {

using systems::Result;

class NullContext final : public OffscreenContext {
 public:
  explicit NullContext(std::array<std::uint8_t, 4> rgba) : rgba_(rgba) {}

  Result<void> make_current() override { return {}; }

  Result<void> resize(std::uint32_t width, std::uint32_t height) override {
    M4F_TRY(check_offscreen_size(width, height));
    width_ = width;
    height_ = height;
    pixels_.resize(std::size_t{width} * height * 4);
    for (std::size_t i = 0; i < pixels_.size(); i += 4) std::copy(rgba_.begin(), rgba_.end(), pixels_.begin() + std::ptrdiff_t(i));
    return {};
  }

  Result<std::span<const std::uint8_t>> read_rgba() override { return std::span<const std::uint8_t>(pixels_); }

  std::uint32_t width() const override { return width_; }
  std::uint32_t height() const override { return height_; }
  const GlInfo& info() const override { return info_; }
  const GlApi* gl() const override { return nullptr; }

 private:
  std::array<std::uint8_t, 4> rgba_;
  std::vector<std::uint8_t> pixels_;
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
  GlInfo info_{"m4face", "null", "none", "none"};
};

}  // namespace

Result<std::unique_ptr<OffscreenContext>> create_null_context(std::uint32_t width, std::uint32_t height,
                                                              std::array<std::uint8_t, 4> rgba) {
  auto context = std::make_unique<NullContext>(rgba);
  M4F_TRY(context->resize(width, height));
  return std::unique_ptr<OffscreenContext>(std::move(context));
}

}  // namespace m4f::compositor
