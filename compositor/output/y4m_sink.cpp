#include "compositor/output/y4m_sink.hpp"

#include <fmt/format.h>

#include <vector>

#include "compositor/output/file_output.hpp"
#include "systems/core/precondition.hpp"

namespace m4f::compositor {

namespace {

using systems::Result;

std::span<const std::uint8_t> bytes_of(const std::string& text) {
  return {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()};
}

class Y4mSink final : public FrameSink {
 public:
  Y4mSink(detail::FileOutput output, Y4mOptions options) : output_(std::move(output)), options_(options) {}

  Result<void> write(const Frame& frame) override {
    detail::check_frame(frame);
    if (frames_ == 0) {
      width_ = frame.width;
      height_ = frame.height;
      matrix_ = options_.matrix.value_or(default_yuv_matrix(width_, height_));
      planes_.resize(yuv_frame_bytes(width_, height_, options_.chroma));
      M4F_TRY(output_.write(bytes_of(y4m_header(width_, height_, options_))));
    }
    M4F_TRY(detail::check_stream_size(width_, height_, frame, frames_));
    rgba_to_yuv(width_, height_, frame.rgba, options_.chroma, matrix_, planes_);
    static const std::string kFrameHeader = "FRAME\n";
    M4F_TRY(output_.write(bytes_of(kFrameHeader)));
    M4F_TRY(output_.write(planes_));
    ++frames_;
    return {};
  }

  Result<void> finish() override { return output_.close(); }

 private:
  detail::FileOutput output_;
  Y4mOptions options_;
  std::uint32_t width_ = 0;
  std::uint32_t height_ = 0;
  YuvMatrix matrix_ = YuvMatrix::Bt601;
  std::uint64_t frames_ = 0;
  std::vector<std::uint8_t> planes_;
};

}  // namespace

std::string y4m_header(std::uint32_t width, std::uint32_t height, const Y4mOptions& options) {
  if (options.rate_numerator == 0 || options.rate_denominator == 0) systems::detail::precondition_failed("Y4M frame rate 0");
  return fmt::format("YUV4MPEG2 W{} H{} F{}:{} Ip A1:1 {} XCOLORRANGE=LIMITED\n", width, height,
                     options.rate_numerator, options.rate_denominator,
                     options.chroma == ChromaLayout::Yuv420 ? "C420jpeg" : "C444");
}

Result<std::unique_ptr<FrameSink>> open_y4m_file(const std::filesystem::path& path, Y4mOptions options) {
  M4F_TRY_ASSIGN(auto output, detail::FileOutput::create(path));
  return std::unique_ptr<FrameSink>(std::make_unique<Y4mSink>(std::move(output), options));
}

std::unique_ptr<FrameSink> open_y4m_stdout(Y4mOptions options) {
  return std::make_unique<Y4mSink>(detail::FileOutput::standard_output(), options);
}

}  // namespace m4f::compositor
