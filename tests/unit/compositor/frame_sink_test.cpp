// The frame sinks: the Y4M header and Y'CbCr values of known pixels, PNG files that read back
// through stb_image as they were written, raw RGBA, and the errors of each.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "compositor/backend/null_context.hpp"
#include "compositor/output/png_sink.hpp"
#include "compositor/output/raw_sink.hpp"
#include "compositor/output/y4m_sink.hpp"

// The test's own reader, static so that it is no second copy of anything the library links.
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

namespace {

using namespace m4f::compositor;
using m4f::systems::Errc;
namespace fs = std::filesystem;

// A fresh directory per test, removed at the end.
class TempDir {
 public:
  TempDir() {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() / ("m4face-" + std::string(info->test_suite_name()) + "-" + info->name() + "-" +
                                         std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::vector<std::uint8_t> read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A frame in which every byte differs from its neighbours, alpha included.
std::vector<std::uint8_t> pattern(std::uint32_t width, std::uint32_t height, unsigned seed) {
  std::vector<std::uint8_t> rgba(std::size_t{width} * height * 4);
  for (std::size_t i = 0; i < rgba.size(); ++i) rgba[i] = std::uint8_t(i * 37 + seed * 101 + i / 7);
  return rgba;
}

// Pixels of one colour each.
std::vector<std::uint8_t> pixels(std::initializer_list<std::array<std::uint8_t, 3>> colours) {
  std::vector<std::uint8_t> rgba;
  for (const auto& c : colours) rgba.insert(rgba.end(), {c[0], c[1], c[2], 255});
  return rgba;
}

TEST(Yuv, KnownColoursInBothMatrices) {
  // BT.601 and BT.709 limited range, as the standards' colour-bar tables give them.
  EXPECT_EQ(rgb_to_yuv(YuvMatrix::Bt601, 255, 0, 0), (Yuv{81, 90, 240}));
  EXPECT_EQ(rgb_to_yuv(YuvMatrix::Bt601, 0, 255, 0), (Yuv{145, 54, 34}));
  EXPECT_EQ(rgb_to_yuv(YuvMatrix::Bt601, 0, 0, 255), (Yuv{41, 240, 110}));
  EXPECT_EQ(rgb_to_yuv(YuvMatrix::Bt709, 255, 0, 0), (Yuv{63, 102, 240}));
  EXPECT_EQ(rgb_to_yuv(YuvMatrix::Bt709, 0, 255, 0), (Yuv{173, 42, 26}));
  EXPECT_EQ(rgb_to_yuv(YuvMatrix::Bt709, 0, 0, 255), (Yuv{32, 240, 118}));
  for (const auto matrix : {YuvMatrix::Bt601, YuvMatrix::Bt709}) {
    EXPECT_EQ(rgb_to_yuv(matrix, 0, 0, 0), (Yuv{16, 128, 128}));
    EXPECT_EQ(rgb_to_yuv(matrix, 255, 255, 255), (Yuv{235, 128, 128}));
    for (int grey = 0; grey < 256; ++grey) {
      const auto yuv = rgb_to_yuv(matrix, std::uint8_t(grey), std::uint8_t(grey), std::uint8_t(grey));
      EXPECT_EQ(yuv.cb, 128);
      EXPECT_EQ(yuv.cr, 128);
    }
  }
}

TEST(Yuv, TheMatrixPlayersGuessForTheFrameSize) {
  EXPECT_EQ(default_yuv_matrix(640, 480), YuvMatrix::Bt601);
  EXPECT_EQ(default_yuv_matrix(720, 576), YuvMatrix::Bt601);
  EXPECT_EQ(default_yuv_matrix(1024, 768), YuvMatrix::Bt709);
  EXPECT_EQ(default_yuv_matrix(1280, 720), YuvMatrix::Bt709);
  EXPECT_EQ(default_yuv_matrix(1920, 1080), YuvMatrix::Bt709);
}

TEST(Yuv, ChromaOf420IsTheMeanOfEachBlockAndOddEdgesKeepTheirOwn) {
  // 3x3: the top-left 2x2 block red and white, the right column green, the bottom row blue.
  const auto rgba = pixels({{255, 0, 0}, {255, 255, 255}, {0, 255, 0},
                            {255, 255, 255}, {255, 0, 0}, {0, 255, 0},
                            {0, 0, 255}, {0, 0, 255}, {0, 0, 255}});
  std::vector<std::uint8_t> out(yuv_frame_bytes(3, 3, ChromaLayout::Yuv420));
  ASSERT_EQ(out.size(), 9u + 2 * 4);
  rgba_to_yuv(3, 3, rgba, ChromaLayout::Yuv420, YuvMatrix::Bt601, out);
  EXPECT_EQ(out[0], 81);
  EXPECT_EQ(out[1], 235);
  EXPECT_EQ(out[8], 41);
  const auto mean = rgb_to_yuv(YuvMatrix::Bt601, 255, 128, 128);  // (255+255, 0+255) / 2 per channel, rounded up
  EXPECT_NEAR(out[9], mean.cb, 1);
  EXPECT_NEAR(out[13], mean.cr, 1);
  const auto green = rgb_to_yuv(YuvMatrix::Bt601, 0, 255, 0), blue = rgb_to_yuv(YuvMatrix::Bt601, 0, 0, 255);
  EXPECT_EQ(out[10], green.cb);  // the right column: 1x2 of green
  EXPECT_EQ(out[14], green.cr);
  EXPECT_EQ(out[11], blue.cb);   // the bottom row: 2x1 of blue
  EXPECT_EQ(out[12], blue.cb);   // the corner: 1x1 of blue
  EXPECT_EQ(out[16], blue.cr);
}

TEST(Y4mSink, HeaderSaysSizeRateLayoutAndRange) {
  EXPECT_EQ(y4m_header(640, 480, {}), "YUV4MPEG2 W640 H480 F25:1 Ip A1:1 C420jpeg XCOLORRANGE=LIMITED\n");
  Y4mOptions options;
  options.rate_numerator = 30000;
  options.rate_denominator = 1001;
  options.chroma = ChromaLayout::Yuv444;
  EXPECT_EQ(y4m_header(1, 1, options), "YUV4MPEG2 W1 H1 F30000:1001 Ip A1:1 C444 XCOLORRANGE=LIMITED\n");
}

TEST(Y4mSink, FramesHoldTheYuvOfKnownPixels) {
  TempDir dir;
  const auto path = dir.path() / "out.y4m";
  auto sink = open_y4m_file(path);
  ASSERT_TRUE(sink) << sink.error().describe();
  // 4x2: a red 2x2 block, then a white one.
  const auto first = pixels({{255, 0, 0}, {255, 0, 0}, {255, 255, 255}, {255, 255, 255},
                             {255, 0, 0}, {255, 0, 0}, {255, 255, 255}, {255, 255, 255}});
  const auto second = pixels({{0, 0, 255}, {0, 0, 255}, {0, 0, 0}, {0, 0, 0},
                              {0, 0, 255}, {0, 0, 255}, {0, 0, 0}, {0, 0, 0}});
  ASSERT_TRUE((*sink)->write({4, 2, first, 0.0}));
  ASSERT_TRUE((*sink)->write({4, 2, second, 0.04}));
  ASSERT_TRUE((*sink)->finish());
  const std::string header = "YUV4MPEG2 W4 H2 F25:1 Ip A1:1 C420jpeg XCOLORRANGE=LIMITED\n";
  std::string expected = header + "FRAME\n";
  for (const int v : {81, 81, 235, 235, 81, 81, 235, 235, 90, 128, 240, 128}) expected += char(v);
  expected += "FRAME\n";
  for (const int v : {41, 41, 16, 16, 41, 41, 16, 16, 240, 128, 110, 128}) expected += char(v);
  const auto bytes = read_file(path);
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), expected);
}

TEST(Y4mSink, C444AndBt709WhenAsked) {
  TempDir dir;
  Y4mOptions options;
  options.chroma = ChromaLayout::Yuv444;
  options.matrix = YuvMatrix::Bt709;
  auto sink = open_y4m_file(dir.path() / "out.y4m", options);
  ASSERT_TRUE(sink);
  ASSERT_TRUE((*sink)->write({2, 1, pixels({{255, 0, 0}, {0, 255, 0}}), 0.0}));
  ASSERT_TRUE((*sink)->finish());
  const auto bytes = read_file(dir.path() / "out.y4m");
  const std::string expected = y4m_header(2, 1, options) + "FRAME\n" + std::string{char(63), char(173), char(102), char(42), char(240), char(26)};
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), expected);
}

TEST(Y4mSink, AFrameOfAnotherSizeIsAnError) {
  TempDir dir;
  auto sink = open_y4m_file(dir.path() / "out.y4m");
  ASSERT_TRUE(sink);
  ASSERT_TRUE((*sink)->write({2, 2, pattern(2, 2, 0), 0.0}));
  auto written = (*sink)->write({4, 2, pattern(4, 2, 0), 0.04});
  ASSERT_FALSE(written);
  EXPECT_EQ(written.error().code, Errc::Invalid);
  EXPECT_EQ(written.error().message, "frame 1 is 4x2, the stream is 2x2");
}

TEST(Y4mSink, AnUncreatableFileIsAnIoErrorNamingIt) {
  auto sink = open_y4m_file("/nonexistent-dir/out.y4m");
  ASSERT_FALSE(sink);
  EXPECT_EQ(sink.error().code, Errc::Io);
  EXPECT_EQ(sink.error().file, "/nonexistent-dir/out.y4m");
}

TEST(PngSequenceSink, FramesReadBackThroughStbImageAsWritten) {
  TempDir dir;
  const auto out = dir.path() / "frames";  // created by the sink
  auto sink = open_png_sequence(out);
  ASSERT_TRUE(sink) << sink.error().describe();
  const auto a = pattern(37, 23, 1), b = pattern(37, 23, 2);
  ASSERT_TRUE((*sink)->write({37, 23, a, 0.0}));
  ASSERT_TRUE((*sink)->write({37, 23, b, 0.04}));
  ASSERT_TRUE((*sink)->finish());
  EXPECT_EQ(png_sequence_path(out, {}, 1), out / "frame_000001.png");
  for (const auto& [number, expected] : {std::pair{0, &a}, std::pair{1, &b}}) {
    const auto path = png_sequence_path(out, {}, std::uint64_t(number));
    int width = 0, height = 0, channels = 0;
    stbi_uc* decoded = stbi_load(path.c_str(), &width, &height, &channels, 4);
    ASSERT_NE(decoded, nullptr) << path << ": " << stbi_failure_reason();
    EXPECT_EQ(width, 37);
    EXPECT_EQ(height, 23);
    EXPECT_EQ(channels, 4);
    EXPECT_EQ(std::vector<std::uint8_t>(decoded, decoded + 37 * 23 * 4), *expected);
    stbi_image_free(decoded);
  }
  EXPECT_FALSE(fs::exists(png_sequence_path(out, {}, 2)));
}

TEST(PngSequenceSink, ANullBackendFrameWithAPrefixAndFirstNumber) {
  TempDir dir;
  auto context = create_null_context(5, 3, {200, 100, 50, 255});
  ASSERT_TRUE(context);
  auto rgba = (*context)->read_rgba();
  ASSERT_TRUE(rgba);
  PngSequenceOptions options;
  options.prefix = "shot-";
  options.digits = 3;
  options.first_number = 7;
  auto sink = open_png_sequence(dir.path(), options);
  ASSERT_TRUE(sink);
  ASSERT_TRUE((*sink)->write({5, 3, *rgba, 0.0}));
  int width = 0, height = 0, channels = 0;
  stbi_uc* decoded = stbi_load((dir.path() / "shot-007.png").c_str(), &width, &height, &channels, 4);
  ASSERT_NE(decoded, nullptr);
  EXPECT_EQ(std::vector<std::uint8_t>(decoded, decoded + 5 * 3 * 4), std::vector<std::uint8_t>(rgba->begin(), rgba->end()));
  stbi_image_free(decoded);
}

TEST(PngSequenceSink, ADirectoryThatCannotBeMadeIsAnIoError) {
  TempDir dir;
  std::ofstream(dir.path() / "file") << "x";
  auto sink = open_png_sequence(dir.path() / "file" / "frames");
  ASSERT_FALSE(sink);
  EXPECT_EQ(sink.error().code, Errc::Io);
  EXPECT_EQ(sink.error().file, (dir.path() / "file" / "frames").string());
}

TEST(RawRgbaSink, FramesBackToBack) {
  TempDir dir;
  auto sink = open_raw_rgba_file(dir.path() / "out.rgba");
  ASSERT_TRUE(sink);
  const auto a = pattern(3, 2, 1), b = pattern(3, 2, 2);
  ASSERT_TRUE((*sink)->write({3, 2, a, 0.0}));
  ASSERT_TRUE((*sink)->write({3, 2, b, 0.04}));
  auto other = (*sink)->write({2, 3, a, 0.08});
  ASSERT_FALSE(other);
  EXPECT_EQ(other.error().message, "frame 2 is 2x3, the stream is 3x2");
  ASSERT_TRUE((*sink)->finish());
  auto expected = a;
  expected.insert(expected.end(), b.begin(), b.end());
  EXPECT_EQ(read_file(dir.path() / "out.rgba"), expected);
}

TEST(RawRgbaSink, AFullDeviceIsAnIoErrorAtTheLatestOnFinish) {
  auto sink = open_raw_rgba_file("/dev/full");
  ASSERT_TRUE(sink);
  const auto frame = pattern(64, 64, 0);
  auto written = (*sink)->write({64, 64, frame, 0.0});
  auto finished = (*sink)->finish();
  ASSERT_FALSE(written && finished);
  const auto& error = written ? finished.error() : written.error();
  EXPECT_EQ(error.code, Errc::Io);
  EXPECT_EQ(error.file, "/dev/full");
  EXPECT_NE(error.message.find("No space left on device"), std::string::npos) << error.message;
}

}  // namespace
