#include "compositor/output/raw_sink.hpp"

#include "compositor/output/file_output.hpp"

namespace m4f::compositor {

namespace {

using systems::Result;

class RawRgbaSink final : public FrameSink {
 public:
  explicit RawRgbaSink(detail::FileOutput output) : output_(std::move(output)) {}

  Result<void> write(const Frame& frame) override {
    detail::check_frame(frame);
    if (frames_ == 0) {
      width_ = frame.width;
      height_ = frame.height;
    }
    M4F_TRY(detail::check_stream_size(width_, height_, frame, frames_));
    M4F_TRY(output_.write(frame.rgba));
    ++frames_;
    return {};
  }

  Result<void> finish() override { return output_.close(); }

 private:
  detail::FileOutput output_;
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
  std::uint64_t frames_ = 0;
};

}  // namespace

Result<std::unique_ptr<FrameSink>> open_raw_rgba_file(const std::filesystem::path& path) {
  M4F_TRY_ASSIGN(auto output, detail::FileOutput::create(path));
  return std::unique_ptr<FrameSink>(std::make_unique<RawRgbaSink>(std::move(output)));
}

std::unique_ptr<FrameSink> open_raw_rgba_stdout() {
  return std::make_unique<RawRgbaSink>(detail::FileOutput::standard_output());
}

}  // namespace m4f::compositor
