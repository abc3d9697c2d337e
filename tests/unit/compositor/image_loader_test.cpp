// The texture image loader: SFImage to RGBA (VRML97 §5.5), PNG/JPEG decoding with its limits,
// MFURL resolution (VRML97 §4.5.2) of file URLs from the scene's folder, "od:" URLs through the
// OD table into the scene's MP4, the first-that-loads rule, the cache and the errors.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "compositor/render/image_loader.hpp"
#include "systems/mp4/mp4_writer.hpp"
#include "systems/od/commands.hpp"

// The test's own encoder, static so that it is no second copy of what the library links.
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

namespace {

using namespace m4f::compositor;
using m4f::bifs::Url;
using m4f::systems::Errc;
using m4f::systems::demux::OdTable;
namespace fs = std::filesystem;
namespace od = m4f::systems::od;

// A fresh directory, removed at the end; several in one test get numbers.
class TempDir {
 public:
  TempDir() {
    static int count = 0;
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() / ("m4face-" + std::string(info->test_suite_name()) + "-" + info->name() + "-" +
                                         std::to_string(::getpid()) + "-" + std::to_string(++count));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void append(void* context, void* data, int size) {
  auto& out = *static_cast<std::vector<std::uint8_t>*>(context);
  const auto* bytes = static_cast<const std::uint8_t*>(data);
  out.insert(out.end(), bytes, bytes + size);
}

std::vector<std::uint8_t> png_bytes(int width, int height, int components, const std::vector<std::uint8_t>& pixels) {
  std::vector<std::uint8_t> out;
  EXPECT_NE(stbi_write_png_to_func(append, &out, width, height, components, pixels.data(), width * components), 0);
  return out;
}

std::vector<std::uint8_t> jpeg_bytes(int width, int height, int components, const std::vector<std::uint8_t>& pixels) {
  std::vector<std::uint8_t> out;
  EXPECT_NE(stbi_write_jpg_to_func(append, &out, width, height, components, pixels.data(), 100), 0);
  return out;
}

void write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

// 3x2 RGB, every pixel different: row 0 (top) red, green, blue; row 1 white, black, grey.
const std::vector<std::uint8_t> kRgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255, 0, 0, 0, 128, 128, 128};

std::vector<std::uint8_t> rgba_of(const std::vector<std::uint8_t>& rgb) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i < rgb.size(); i += 3) out.insert(out.end(), {rgb[i], rgb[i + 1], rgb[i + 2], 255});
  return out;
}

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

void put_be32(std::vector<std::uint8_t>& out, std::uint32_t value) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(std::uint8_t(value >> shift));
}

// A PNG signature and IHDR chunk (PNG §11.2.2) and nothing else: no pixels to decode.
std::vector<std::uint8_t> png_header_only(std::uint32_t width, std::uint32_t height, std::uint8_t colour_type) {
  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  put_be32(out, 13);
  const std::size_t type_at = out.size();
  out.insert(out.end(), {'I', 'H', 'D', 'R'});
  put_be32(out, width);
  put_be32(out, height);
  out.insert(out.end(), {8, colour_type, 0, 0, 0});
  put_be32(out, crc32(out.data() + type_at, out.size() - type_at));
  return out;
}

// SOI, a JFIF APP0 segment, a fill byte and a baseline frame header SOF0 (ISO/IEC 10918-1
// §B.2.2) for one component, then EOI: no scan to decode.
std::vector<std::uint8_t> jpeg_header_only(std::uint16_t width, std::uint16_t height) {
  std::vector<std::uint8_t> out = {0xFF, 0xD8, 0xFF, 0xE0, 0, 16, 'J', 'F', 'I', 'F', 0, 1, 1, 0, 0, 1, 0, 1, 0, 0};
  out.insert(out.end(), {0xFF, 0xFF, 0xC0, 0, 11, 8, std::uint8_t(height >> 8), std::uint8_t(height),
                         std::uint8_t(width >> 8), std::uint8_t(width), 1, 1, 0x11, 0, 0xFF, 0xD9});
  return out;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

Url file_url(std::string text) { return Url{false, 0, std::move(text)}; }
Url od_url(std::uint16_t id) { return Url{true, id, {}}; }

// ---------------------------------------------------------------------------------------------
// SFImage

TEST(SfImage, EveryComponentCountWithRowsFlipped) {
  // 2x2, first pixel lower left: bottom row a, b; top row c, d.
  struct Case {
    std::uint8_t components;
    std::vector<std::uint8_t> pixels;  // a b c d
    std::array<std::array<std::uint8_t, 4>, 4> top_down;  // c d a b as RGBA
  };
  const std::vector<Case> cases = {
      {1, {10, 20, 30, 40}, {{{30, 30, 30, 255}, {40, 40, 40, 255}, {10, 10, 10, 255}, {20, 20, 20, 255}}}},
      {2, {10, 1, 20, 2, 30, 3, 40, 4}, {{{30, 30, 30, 3}, {40, 40, 40, 4}, {10, 10, 10, 1}, {20, 20, 20, 2}}}},
      {3, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}, {{{7, 8, 9, 255}, {10, 11, 12, 255}, {1, 2, 3, 255}, {4, 5, 6, 255}}}},
      {4, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16},
       {{{9, 10, 11, 12}, {13, 14, 15, 16}, {1, 2, 3, 4}, {5, 6, 7, 8}}}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(int(c.components));
    auto image = image_from_sfimage(m4f::bifs::Image{2, 2, c.components, c.pixels});
    ASSERT_TRUE(image) << image.error().describe();
    EXPECT_EQ(image->width, 2u);
    EXPECT_EQ(image->height, 2u);
    EXPECT_EQ(image->components, c.components);
    std::vector<std::uint8_t> want;
    for (const auto& pixel : c.top_down) want.insert(want.end(), pixel.begin(), pixel.end());
    EXPECT_EQ(image->pixels, want);
  }
}

TEST(SfImage, NonSquareRowsKeepTheirWidth) {
  // 3x2 grey: bottom row 1 2 3, top row 4 5 6.
  auto image = image_from_sfimage(m4f::bifs::Image{3, 2, 1, {1, 2, 3, 4, 5, 6}});
  ASSERT_TRUE(image);
  std::vector<std::uint8_t> first;
  for (std::size_t i = 0; i < image->pixels.size(); i += 4) first.push_back(image->pixels[i]);
  EXPECT_EQ(first, (std::vector<std::uint8_t>{4, 5, 6, 1, 2, 3}));
}

TEST(SfImage, EmptyImageAndErrors) {
  auto empty = image_from_sfimage(m4f::bifs::Image{});
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->width, 0u);
  EXPECT_EQ(empty->components, 0u);
  EXPECT_TRUE(empty->pixels.empty());

  auto short_pixels = image_from_sfimage(m4f::bifs::Image{2, 2, 3, {1, 2, 3}});
  ASSERT_FALSE(short_pixels);
  EXPECT_EQ(short_pixels.error().code, Errc::Invalid);
  EXPECT_TRUE(contains(short_pixels.error().message, "holds 3 bytes, not 12")) << short_pixels.error().message;

  auto five = image_from_sfimage(m4f::bifs::Image{1, 1, 5, {1, 2, 3, 4, 5}});
  ASSERT_FALSE(five);
  EXPECT_EQ(five.error().code, Errc::Invalid);
}

// ---------------------------------------------------------------------------------------------
// decode_image

TEST(DecodeImage, PngKeepsPixelsAndComponents) {
  auto rgb = decode_image(png_bytes(3, 2, 3, kRgb), "rgb.png");
  ASSERT_TRUE(rgb) << rgb.error().describe();
  EXPECT_EQ(rgb->width, 3u);
  EXPECT_EQ(rgb->height, 2u);
  EXPECT_EQ(rgb->components, 3u);
  EXPECT_EQ(rgb->pixels, rgba_of(kRgb));

  auto grey = decode_image(png_bytes(2, 1, 1, {100, 200}), "grey.png");
  ASSERT_TRUE(grey) << grey.error().describe();
  EXPECT_EQ(grey->components, 1u);
  EXPECT_EQ(grey->pixels, (std::vector<std::uint8_t>{100, 100, 100, 255, 200, 200, 200, 255}));

  auto grey_alpha = decode_image(png_bytes(2, 1, 2, {100, 7, 200, 9}), "ga.png");
  ASSERT_TRUE(grey_alpha) << grey_alpha.error().describe();
  EXPECT_EQ(grey_alpha->components, 2u);
  EXPECT_EQ(grey_alpha->pixels, (std::vector<std::uint8_t>{100, 100, 100, 7, 200, 200, 200, 9}));

  auto rgba = decode_image(png_bytes(1, 2, 4, {1, 2, 3, 4, 5, 6, 7, 8}), "rgba.png");
  ASSERT_TRUE(rgba);
  EXPECT_EQ(rgba->components, 4u);
  EXPECT_EQ(rgba->pixels, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8}));
}

TEST(DecodeImage, EmptyIdatChunksAreLegal) {
  // PNG §11.2.4 allows an IDAT of no data; here one before and one after the real one (stb writes
  // the signature and IHDR in 33 bytes, then IDAT). The CRC of "IDAT" alone is 0x35AF061E.
  const std::vector<std::uint8_t> empty_idat = {0, 0, 0, 0, 'I', 'D', 'A', 'T', 0x35, 0xAF, 0x06, 0x1E};
  auto png = png_bytes(3, 2, 3, kRgb);
  png.insert(png.end() - 12, empty_idat.begin(), empty_idat.end());
  png.insert(png.begin() + 33, empty_idat.begin(), empty_idat.end());
  auto rgb = decode_image(png, "empty-idat.png");
  ASSERT_TRUE(rgb) << rgb.error().describe();
  EXPECT_EQ(rgb->pixels, rgba_of(kRgb));
}

TEST(DecodeImage, Jpeg) {
  // Flat blocks survive JPEG nearly unchanged. (stb's writer makes every JPEG Y'CbCr, so a grey
  // picture comes back with 3 components.)
  auto grey = decode_image(jpeg_bytes(16, 16, 1, std::vector<std::uint8_t>(256, 90)), "grey.jpg");
  ASSERT_TRUE(grey) << grey.error().describe();
  EXPECT_EQ(grey->components, 3u);
  EXPECT_NEAR(grey->pixels[0], 90, 2);
  EXPECT_EQ(grey->pixels[3], 255);

  std::vector<std::uint8_t> orange;
  for (int i = 0; i < 16 * 8; ++i) orange.insert(orange.end(), {250, 120, 10});
  auto colour = decode_image(jpeg_bytes(16, 8, 3, orange), "orange.jpg");
  ASSERT_TRUE(colour) << colour.error().describe();
  EXPECT_EQ(colour->components, 3u);
  EXPECT_EQ(colour->width, 16u);
  EXPECT_EQ(colour->height, 8u);
  EXPECT_NEAR(colour->pixels[0], 250, 4);
  EXPECT_NEAR(colour->pixels[1], 120, 4);
  EXPECT_NEAR(colour->pixels[2], 10, 4);
}

TEST(DecodeImage, CorruptBytesAreInvalidAndNameTheImage) {
  const std::vector<std::uint8_t> text = {'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd'};
  auto not_image = decode_image(text, "notes.png");
  ASSERT_FALSE(not_image);
  EXPECT_EQ(not_image.error().code, Errc::Invalid);
  EXPECT_EQ(not_image.error().file, "notes.png");
  EXPECT_TRUE(contains(not_image.error().describe(), "notes.png: ")) << not_image.error().describe();
  EXPECT_TRUE(contains(not_image.error().message, "unknown image type")) << not_image.error().message;

  // A valid header whose file ends inside the IDAT chunk (the IEND chunk's 12 bytes and 8 of IDAT's).
  // stb writes the signature, IHDR (25 bytes), IDAT at byte 33 and IEND.
  auto png = png_bytes(3, 2, 3, kRgb);
  const std::size_t idat_length = png.size() - 33 - 12 - 12;
  png.resize(png.size() - 20);
  auto cut = decode_image(png, "cut.png");
  ASSERT_FALSE(cut);
  EXPECT_EQ(cut.error().code, Errc::Truncated);
  EXPECT_EQ(cut.error().file, "cut.png");
  EXPECT_EQ(cut.error().bit_offset, 33u * 8);
  EXPECT_EQ(cut.error().message, fmt::format("PNG chunk \"IDAT\" claims {} bytes of data and CRC, {} remain", idat_length + 4,
                                             idat_length - 4));

  EXPECT_FALSE(decode_image({}, "empty.png"));
}

TEST(DecodeImage, OversizeHeaderIsLimitExceededWithoutDecoding) {
  // The files hold no pixel data at all: decoding them would fail as Invalid.
  auto huge = decode_image(png_header_only(100000, 100000, 6), "huge.png");
  ASSERT_FALSE(huge);
  EXPECT_EQ(huge.error().code, Errc::LimitExceeded);
  EXPECT_EQ(huge.error().file, "huge.png");
  EXPECT_TRUE(contains(huge.error().message, "100000x100000")) << huge.error().message;

  auto wide = decode_image(png_header_only(8193, 16, 2), "wide.png");
  ASSERT_FALSE(wide);
  EXPECT_EQ(wide.error().code, Errc::LimitExceeded);
  EXPECT_TRUE(contains(wide.error().message, "8193x16")) << wide.error().message;

  auto jpeg = decode_image(jpeg_header_only(65535, 65535), "huge.jpg");
  ASSERT_FALSE(jpeg);
  EXPECT_EQ(jpeg.error().code, Errc::LimitExceeded);
  EXPECT_TRUE(contains(jpeg.error().message, "JPEG of 65535x65535")) << jpeg.error().message;
  auto tall = decode_image(jpeg_header_only(16, 9000), "tall.jpg");
  ASSERT_FALSE(tall);
  EXPECT_EQ(tall.error().code, Errc::LimitExceeded);
  EXPECT_TRUE(contains(tall.error().message, "16x9000")) << tall.error().message;

  // Sides allowed, too many pixels.
  m4f::systems::Limits large_sides;
  large_sides.max_texture_side = 100000;
  auto many = decode_image(png_header_only(10000, 7000, 0), "many.png", large_sides);
  ASSERT_FALSE(many);
  EXPECT_EQ(many.error().code, Errc::LimitExceeded);

  // Below every limit, the same kind of file goes on to decoding and fails there.
  auto small = decode_image(png_header_only(16, 16, 2), "small.png");
  ASSERT_FALSE(small);
  EXPECT_EQ(small.error().code, Errc::Invalid);
  auto small_jpeg = decode_image(jpeg_header_only(16, 16), "small.jpg");
  ASSERT_FALSE(small_jpeg);
  EXPECT_EQ(small_jpeg.error().code, Errc::Invalid);
  EXPECT_TRUE(contains(small_jpeg.error().message, "JPEG frame header without a scan")) << small_jpeg.error().message;
}

// ---------------------------------------------------------------------------------------------
// ImageLoader: files

// A scene folder with the images its URLs name, as in the corpus: scene/scene.mp4 and
// auxiliary_files/ beside it.
struct SceneFolder {
  TempDir dir;
  fs::path scene = dir.path() / "scene" / "scene.mp4";
  fs::path logo = dir.path() / "scene" / "logo.png";
  fs::path aux_jpeg = dir.path() / "auxiliary_files" / "logo.jpg";
  OdTable no_objects;

  SceneFolder() {
    write_bytes(logo, png_bytes(3, 2, 3, kRgb));
    std::vector<std::uint8_t> grey(64, 50);
    write_bytes(aux_jpeg, jpeg_bytes(8, 8, 1, grey));
  }
};

TEST(ImageLoader, RelativeAbsoluteAndFileUrls) {
  SceneFolder folder;
  ImageLoader loader(folder.scene.string());
  const auto loads = [&](const std::string& url) {
    const std::vector<Url> urls = {file_url(url)};
    auto image = loader.load(urls, folder.no_objects);
    EXPECT_TRUE(image) << url << ": " << image.error().describe();
    return image ? *image : nullptr;
  };
  const auto logo = loads("logo.png");
  ASSERT_NE(logo, nullptr);
  EXPECT_EQ(logo->pixels, rgba_of(kRgb));
  const auto jpeg = loads("../auxiliary_files/logo.jpg");
  ASSERT_NE(jpeg, nullptr);
  EXPECT_EQ(jpeg->width, 8u);
  EXPECT_EQ(loads("./../auxiliary_files/logo.jpg"), jpeg);
  EXPECT_EQ(loads("./logo.png"), logo);
  EXPECT_EQ(loads("file:logo.png"), logo);
  EXPECT_EQ(loads("file://" + folder.logo.string()), logo);
  EXPECT_EQ(loads("file://localhost" + folder.logo.string()), logo);
  EXPECT_EQ(loads("file:" + folder.logo.string()), logo);
  EXPECT_EQ(loads(folder.logo.string()), logo);
  EXPECT_EQ(loads("logo.png#fragment"), logo);
  EXPECT_EQ(loads("%6Cogo.png"), logo);
}

TEST(ImageLoader, SceneInTheWorkingFolder) {
  SceneFolder folder;
  const auto before = fs::current_path();
  fs::current_path(folder.logo.parent_path());
  ImageLoader loader("scene.mp4");
  const std::vector<Url> urls = {file_url("logo.png")};
  auto image = loader.load(urls, folder.no_objects);
  fs::current_path(before);
  EXPECT_TRUE(image) << image.error().describe();
}

TEST(ImageLoader, RemoteUrlsAreUnsupported) {
  SceneFolder folder;
  ImageLoader loader(folder.scene.string());
  for (const std::string url : {"http://example.com/logo.png", "https://example.com/logo.png", "rtsp://host/a.mp4",
                                "HTTP://example.com/x.png", "file://elsewhere/logo.png"}) {
    const std::vector<Url> urls = {file_url(url)};
    auto image = loader.load(urls, folder.no_objects);
    ASSERT_FALSE(image) << url;
    EXPECT_EQ(image.error().code, Errc::Unsupported) << url;
    EXPECT_EQ(image.error().context, "url \"" + url + "\"");
    EXPECT_TRUE(contains(image.error().describe(), url)) << image.error().describe();
  }
}

TEST(ImageLoader, FirstUrlThatLoadsWins) {
  SceneFolder folder;
  write_bytes(folder.logo.parent_path() / "broken.png", {1, 2, 3});
  ImageLoader loader(folder.scene.string());
  const std::vector<Url> urls = {file_url("missing.png"), file_url("http://example.com/logo.png"),
                                 file_url("broken.png"), file_url("../auxiliary_files/logo.jpg"), file_url("logo.png")};
  auto image = loader.load(urls, folder.no_objects);
  ASSERT_TRUE(image) << image.error().describe();
  EXPECT_EQ((*image)->width, 8u) << "the JPEG comes before the PNG";
}

TEST(ImageLoader, NoUrlLoadsNamesEachWithItsReason) {
  SceneFolder folder;
  write_bytes(folder.logo.parent_path() / "broken.png", {1, 2, 3});
  ImageLoader loader(folder.scene.string());
  const std::vector<Url> urls = {file_url("missing.png"), file_url("http://example.com/a.png"), file_url("broken.png"),
                                 file_url(""), od_url(7)};
  auto image = loader.load(urls, folder.no_objects);
  ASSERT_FALSE(image);
  const auto& error = image.error();
  EXPECT_EQ(error.code, Errc::Io) << "the first URL's code";
  const std::string text = error.describe();
  EXPECT_TRUE(contains(text, "none of 5 URLs loads: ")) << text;
  EXPECT_EQ(error.context, "MFURL");
  EXPECT_TRUE(contains(text, "\"missing.png\": ")) << text;
  EXPECT_TRUE(contains(text, (folder.logo.parent_path() / "missing.png").string())) << text;
  EXPECT_TRUE(contains(text, "\"http://example.com/a.png\": Unsupported: \"http:\" URLs are not fetched")) << text;
  EXPECT_TRUE(contains(text, (folder.logo.parent_path() / "broken.png").string() + ": Invalid")) << text;
  EXPECT_TRUE(contains(text, "\"\": Invalid: the URL is empty")) << text;
  EXPECT_TRUE(contains(text, "\"od:7\": " + folder.scene.string() + ": Invalid: OD 7 is not in the object descriptor table"))
      << text;

  EXPECT_FALSE(loader.load({}, folder.no_objects));
}

TEST(ImageLoader, CutFileIsTruncatedWithItsName) {
  SceneFolder folder;
  const fs::path broken = folder.logo.parent_path() / "broken.png";
  auto bytes = png_bytes(3, 2, 3, kRgb);
  bytes.resize(bytes.size() / 2);
  write_bytes(broken, bytes);
  ImageLoader loader(folder.scene.string());
  const std::vector<Url> urls = {file_url("broken.png")};
  auto image = loader.load(urls, folder.no_objects);
  ASSERT_FALSE(image);
  EXPECT_EQ(image.error().code, Errc::Truncated);
  EXPECT_EQ(image.error().file, broken.string());
  EXPECT_EQ(image.error().context, "url \"broken.png\"");
  // Half of the file ends inside the header of IDAT, the chunk after the signature and IHDR.
  EXPECT_EQ(image.error().describe(), fmt::format("{}: byte 33: url \"broken.png\": Truncated: PNG chunk header cut short: "
                                                  "{} of 8 bytes",
                                                  broken.string(), bytes.size() - 33))
      << image.error().describe();
}

TEST(ImageLoader, FileLargerThanTheLimit) {
  SceneFolder folder;
  m4f::systems::Limits limits;
  limits.max_image_file_bytes = 16;
  ImageLoader loader(folder.scene.string(), limits);
  const std::vector<Url> urls = {file_url("logo.png")};
  auto image = loader.load(urls, folder.no_objects);
  ASSERT_FALSE(image);
  EXPECT_EQ(image.error().code, Errc::LimitExceeded);
}

TEST(ImageLoader, CacheDecodesOnce) {
  SceneFolder folder;
  ImageLoader loader(folder.scene.string());
  const std::vector<Url> urls = {file_url("logo.png")};
  auto first = loader.load(urls, folder.no_objects);
  ASSERT_TRUE(first);
  // The file changes on disk; the cached image is what was decoded.
  write_bytes(folder.logo, png_bytes(1, 1, 3, {0, 0, 0}));
  auto second = loader.load(urls, folder.no_objects);
  ASSERT_TRUE(second);
  EXPECT_EQ(*first, *second);
  EXPECT_EQ((*second)->width, 3u);
  // A fresh loader reads the file again.
  ImageLoader fresh(folder.scene.string());
  auto third = fresh.load(urls, folder.no_objects);
  ASSERT_TRUE(third);
  EXPECT_EQ((*third)->width, 1u);
}

// ---------------------------------------------------------------------------------------------
// ImageLoader: "od:" URLs into the scene's MP4

od::EsDescriptor stream_config(std::uint8_t stream_type, std::uint8_t object_type) {
  od::EsDescriptor esd;
  esd.decoder_config.stream_type = stream_type;
  esd.decoder_config.object_type_indication = object_type;
  return esd;
}

od::EsDescriptor es_named(std::uint16_t es_id) {
  od::EsDescriptor esd;
  esd.es_id = es_id;
  return esd;
}

// An MP4 with image tracks 20 (PNG), 21 (JPEG), 23 (a PNG header without pixels), and 22 (MPEG-4
// video), and the OD table a scene would have built for it.
struct ImageTracks {
  TempDir dir;
  fs::path scene = dir.path() / "images.mp4";
  OdTable objects;

  ImageTracks() {
    auto writer = m4f::systems::mp4::Mp4Writer::create(scene.string());
    EXPECT_TRUE(writer) << writer.error().describe();
    const auto track = [&](std::uint32_t id, std::uint8_t stream_type, std::uint8_t object_type) {
      m4f::systems::mp4::TrackConfig config;
      config.track_id = id;
      config.esd = stream_config(stream_type, object_type);
      config.width = 3;
      config.height = 2;
      return writer->add_track(std::move(config));
    };
    const auto png = track(20, 0x04, 0x6D);
    const auto jpeg = track(21, 0x04, 0x6C);
    const auto video = track(22, 0x04, 0x20);
    const auto broken = track(23, 0x04, 0x6D);
    EXPECT_TRUE(writer->write_sample(png, png_bytes(3, 2, 3, kRgb), 1000, true));
    // A second AU that must not be the one decoded.
    EXPECT_TRUE(writer->write_sample(png, png_bytes(1, 1, 3, {0, 0, 0}), 1000, true));
    EXPECT_TRUE(writer->write_sample(jpeg, jpeg_bytes(8, 8, 1, std::vector<std::uint8_t>(64, 50)), 1000, true));
    EXPECT_TRUE(writer->write_sample(video, std::vector<std::uint8_t>{0, 0, 1, 0xB0}, 1000, true));
    EXPECT_TRUE(writer->write_sample(broken, png_header_only(4, 4, 2), 1000, true));
    EXPECT_TRUE(writer->finish());

    const auto object = [](std::uint16_t od_id, std::vector<std::uint16_t> es_ids) {
      od::ObjectDescriptor descriptor;
      descriptor.od_id = od_id;
      for (const auto es_id : es_ids) descriptor.es_descriptors.push_back(es_named(es_id));
      return descriptor;
    };
    od::ObjectDescriptor remote;
    remote.od_id = 15;
    remote.url = "http://example.com/od";
    const std::vector<od::Command> update = {od::ObjectDescriptorUpdate{
        {object(10, {20}), object(11, {22, 21}), object(12, {22}), object(13, {99}), object(14, {23}), remote,
         object(16, {})}}};
    objects.apply(update);
  }
};

TEST(ImageLoader, ObjectDescriptorUrlsReadTheFirstAccessUnit) {
  ImageTracks file;
  ImageLoader loader(file.scene.string());
  const std::vector<Url> png = {od_url(10)};
  auto image = loader.load(png, file.objects);
  ASSERT_TRUE(image) << image.error().describe();
  EXPECT_EQ((*image)->width, 3u);
  EXPECT_EQ((*image)->pixels, rgba_of(kRgb));
  // The string form and a fragment resolve the same, and hit the cache.
  const std::vector<Url> text = {file_url("od:10#Begin")};
  auto again = loader.load(text, file.objects);
  ASSERT_TRUE(again) << again.error().describe();
  EXPECT_EQ(*again, *image);

  // The image stream among others of the OD.
  const std::vector<Url> mixed = {od_url(11)};
  auto jpeg = loader.load(mixed, file.objects);
  ASSERT_TRUE(jpeg) << jpeg.error().describe();
  EXPECT_EQ((*jpeg)->width, 8u);
}

TEST(ImageLoader, ObjectDescriptorErrors) {
  ImageTracks file;
  ImageLoader loader(file.scene.string());
  const auto error_of = [&](std::uint16_t od_id) {
    const std::vector<Url> urls = {od_url(od_id)};
    auto image = loader.load(urls, file.objects);
    EXPECT_FALSE(image) << od_id;
    return image ? m4f::systems::Error{} : image.error();
  };
  const auto video = error_of(12);
  EXPECT_EQ(video.code, Errc::Unsupported);
  EXPECT_TRUE(contains(video.message, "ES 22 has objectTypeIndication 0x20")) << video.message;
  const auto missing = error_of(13);
  EXPECT_TRUE(contains(missing.message, "ES 99 is not a track of the file")) << missing.message;
  const auto broken = error_of(14);
  EXPECT_EQ(broken.code, Errc::Invalid);
  EXPECT_EQ(broken.file, file.scene.string());
  EXPECT_EQ(broken.context, "url \"od:14\" / od:14 ES 23 AU 1");
  EXPECT_NE(broken.bit_offset, m4f::systems::Error::kNoOffset) << "the AU's place in the file";
  EXPECT_TRUE(contains(broken.message, "cannot decode the PNG")) << broken.message;
  EXPECT_EQ(error_of(15).code, Errc::Unsupported);
  EXPECT_TRUE(contains(error_of(16).message, "OD 16 names no elementary stream"));
  const auto unknown = error_of(17);
  EXPECT_TRUE(contains(unknown.message, "OD 17 is not in the object descriptor table"));
  EXPECT_EQ(unknown.file, file.scene.string()) << "the OD's errors name the scene";

  const std::vector<Url> bad_number = {file_url("od:x"), file_url("od:2000")};
  auto bad = loader.load(bad_number, file.objects);
  ASSERT_FALSE(bad);
  EXPECT_TRUE(contains(bad.error().message, "\"od:x\" has no OD number")) << bad.error().message;
  EXPECT_TRUE(contains(bad.error().message, "OD 2000 is outside 1..1023")) << bad.error().message;
}

TEST(ImageLoader, ObjectDescriptorUrlOfASceneThatIsNoMp4) {
  SceneFolder folder;
  write_bytes(folder.scene.parent_path() / "scene.bt", {'#', '\n'});
  ImageLoader loader((folder.scene.parent_path() / "scene.bt").string());
  ImageTracks file;
  const std::vector<Url> urls = {od_url(10)};
  auto image = loader.load(urls, file.objects);
  ASSERT_FALSE(image);
  EXPECT_EQ(image.error().file, (folder.scene.parent_path() / "scene.bt").string()) << image.error().describe();
}

}  // namespace
