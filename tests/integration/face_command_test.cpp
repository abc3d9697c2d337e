// m4face face play|sheet|export, run as a user runs them, on a small .fap file the test writes (an
// open_jaw ramp): PNG folders, Y4M files and streams with the right frame count and size, the
// --json summary, the contact sheet's layout, a GLB whose header and JSON chunk are valid glTF 2.0
// binary (§4.4), and clean failures on a missing input or an unwritable output.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "tests/support/command_run.hpp"
#include "compositor/render/image_loader.hpp"
#include "tests/support/corpus.hpp"

namespace m4f::test {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr int kRampFrames = 5;

std::vector<std::uint8_t> file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::uint32_t little_endian_u32(const std::vector<std::uint8_t>& bytes, std::size_t at) {
  return std::uint32_t(bytes[at]) | std::uint32_t(bytes[at + 1]) << 8 | std::uint32_t(bytes[at + 2]) << 16 |
         std::uint32_t(bytes[at + 3]) << 24;
}

std::size_t count_lines(const std::string& text) {
  std::size_t lines = 0;
  for (char c : text) lines += c == '\n';
  return lines;
}

class FaceCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / fmt::format("m4face-face-command-{}-{}", ::getpid(),
                                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    // open_jaw (FAP 3) from 0 to 800 in kRampFrames frames at 25 Hz.
    std::string text = fmt::format("2.1 jaw_ramp 25 {}\n", kRampFrames);
    std::string mask;
    for (int fap = 1; fap <= 68; ++fap) mask += fap == 3 ? "1 " : "0 ";
    for (int t = 0; t < kRampFrames; ++t) text += fmt::format("{}\n{} {}\n", mask, t, 200 * t);
    std::ofstream(ramp(), std::ios::binary) << text;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string ramp() const { return path("jaw_ramp.fap"); }

  CommandRun run(const std::string& arguments) const { return run_command(M4FACE_BINARY, arguments, dir_ / "stderr.txt"); }

  fs::path dir_;
};

compositor::RgbaImage decode_png(const fs::path& file) {
  const auto bytes = file_bytes(file);
  auto image = compositor::decode_image(bytes, file.string());
  EXPECT_TRUE(image) << image.error().describe();
  return image ? std::move(*image) : compositor::RgbaImage{};
}

TEST_F(FaceCommand, PlayWritesOnePngPerFrame) {
  const CommandRun play = run(fmt::format("face play {} -o {} --size 96x72", ramp(), path("frames")));
  ASSERT_EQ(play.status, 0) << play.err;
  EXPECT_NE(play.err.find("5 frames of 96x72 at 25 fps"), std::string::npos) << play.err;
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(path("frames"))) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), std::size_t(kRampFrames));
  std::vector<compositor::RgbaImage> images;
  for (int i = 0; i < kRampFrames; ++i) {
    EXPECT_EQ(files[std::size_t(i)].filename(), fmt::format("frame_{:06}.png", i));
    images.push_back(decode_png(files[std::size_t(i)]));
    EXPECT_EQ(images.back().width, 96u);
    EXPECT_EQ(images.back().height, 72u);
  }
  // The jaw opens: the last frame is not the first.
  EXPECT_NE(images.front().pixels, images.back().pixels);
}

TEST_F(FaceCommand, PlayWritesTheSameY4mToAFileAndToStdout) {
  const CommandRun to_file = run(fmt::format("face play {} -o {} --size 96x72", ramp(), path("ramp.y4m")));
  ASSERT_EQ(to_file.status, 0) << to_file.err;
  const CommandRun to_stdout = run(fmt::format("face play {} -o - --size 96x72", ramp()));
  ASSERT_EQ(to_stdout.status, 0) << to_stdout.err;
  const auto bytes = file_bytes(path("ramp.y4m"));
  const std::string stream(bytes.begin(), bytes.end());
  EXPECT_EQ(to_stdout.out, stream);

  const std::size_t header_end = stream.find('\n');
  ASSERT_NE(header_end, std::string::npos);
  const std::string header = stream.substr(0, header_end);
  EXPECT_EQ(header.rfind("YUV4MPEG2 W96 H72 F25:1 ", 0), 0u) << header;
  ASSERT_NE(header.find(" C420jpeg"), std::string::npos) << header;
  // Each frame: "FRAME\n", then Y at full size and Cb, Cr at half size each way.
  const std::size_t frame_size = 6 + 96 * 72 + 2 * (48 * 36);
  ASSERT_EQ(stream.size(), header_end + 1 + kRampFrames * frame_size);
  for (int i = 0; i < kRampFrames; ++i) {
    EXPECT_EQ(stream.compare(header_end + 1 + std::size_t(i) * frame_size, 6, "FRAME\n"), 0) << "frame " << i;
  }
}

TEST_F(FaceCommand, PlayJsonSummary) {
  const CommandRun play = run(fmt::format("face play {} -o {} --size 64x48 --json", ramp(), path("ramp.y4m")));
  ASSERT_EQ(play.status, 0) << play.err;
  const json summary = json::parse(play.out);
  EXPECT_EQ(summary["schema"], "m4face-face-play/1");
  EXPECT_EQ(summary["file"], ramp());
  EXPECT_EQ(summary["output"], path("ramp.y4m"));
  EXPECT_EQ(summary["format"], "y4m");
  EXPECT_EQ(summary["width"], 64);
  EXPECT_EQ(summary["height"], 48);
  EXPECT_EQ(summary["frame_rate"], 25.0);
  EXPECT_EQ(summary["frames"], kRampFrames);
  EXPECT_GT(summary["seconds"].get<double>(), 0);
  EXPECT_GT(summary["frames_per_second"].get<double>(), 0);
}

TEST_F(FaceCommand, PlayOfAMissingFileFailsWithOneMessage) {
  const std::string missing = path("no-such.fap");
  const CommandRun play = run(fmt::format("face play {} -o {}", missing, path("frames")));
  EXPECT_EQ(play.status, 1);
  EXPECT_TRUE(play.out.empty());
  EXPECT_EQ(count_lines(play.err), 1u) << play.err;
  EXPECT_EQ(play.err.rfind("m4face face play: ", 0), 0u) << play.err;
  EXPECT_NE(play.err.find(missing), std::string::npos) << play.err;
  EXPECT_FALSE(fs::exists(path("frames")));
}

TEST_F(FaceCommand, SheetHoldsTwentyEightCells) {
  const CommandRun sheet = run(fmt::format("face sheet -o {} --cell 100x120", path("sheet.png")));
  ASSERT_EQ(sheet.status, 0) << sheet.err;
  EXPECT_NE(sheet.err.find("28 cells of 100x120"), std::string::npos) << sheet.err;
  const auto image = decode_png(path("sheet.png"));
  // Seven columns of cells with an 8-pixel margin around each; four rows under a 52-pixel title,
  // each cell with a 34-pixel caption under it (compositor/output/contact_sheet.cpp).
  EXPECT_EQ(image.width, 8u + 7 * (100 + 8));
  EXPECT_EQ(image.height, 52u + 4 * (120 + 34 + 8));
}

TEST_F(FaceCommand, ExportWritesAGlb) {
  const CommandRun exported = run(fmt::format("face export {} -o {}", ramp(), path("ramp.glb")));
  ASSERT_EQ(exported.status, 0) << exported.err;
  EXPECT_NE(exported.err.find("5 frames at 25 fps"), std::string::npos) << exported.err;
  const auto bytes = file_bytes(path("ramp.glb"));
  ASSERT_GE(bytes.size(), 28u);
  // glTF 2.0 §4.4.3: magic "glTF", version 2, the whole length; then the JSON chunk, then BIN.
  EXPECT_EQ(std::memcmp(bytes.data(), "glTF", 4), 0);
  EXPECT_EQ(little_endian_u32(bytes, 4), 2u);
  EXPECT_EQ(little_endian_u32(bytes, 8), bytes.size());
  const std::uint32_t json_length = little_endian_u32(bytes, 12);
  EXPECT_EQ(std::memcmp(&bytes[16], "JSON", 4), 0);
  EXPECT_EQ(json_length % 4, 0u);
  ASSERT_LE(20 + std::size_t(json_length) + 8, bytes.size());
  const std::size_t bin_at = 20 + json_length;
  EXPECT_EQ(std::memcmp(&bytes[bin_at + 4], "BIN\0", 4), 0);
  EXPECT_EQ(bin_at + 8 + little_endian_u32(bytes, bin_at), bytes.size());

  const json gltf = json::parse(bytes.begin() + 20, bytes.begin() + std::ptrdiff_t(bin_at));
  EXPECT_EQ(gltf["asset"]["version"], "2.0");
  ASSERT_TRUE(gltf["animations"].is_array());
  EXPECT_EQ(gltf["animations"].size(), 1u);
  ASSERT_TRUE(gltf["meshes"].is_array());
  EXPECT_EQ(gltf["meshes"].size(), 8u);
  EXPECT_EQ(gltf["buffers"][0]["byteLength"], little_endian_u32(bytes, bin_at));
}

TEST_F(FaceCommand, ExportToAnUnwritablePathFailsCleanly) {
  const std::string unwritable = path("no-such-folder/ramp.glb");
  const CommandRun exported = run(fmt::format("face export {} -o {}", ramp(), unwritable));
  EXPECT_EQ(exported.status, 1);
  EXPECT_EQ(count_lines(exported.err), 1u) << exported.err;
  EXPECT_EQ(exported.err.rfind("m4face face export: ", 0), 0u) << exported.err;
  EXPECT_NE(exported.err.find("no-such-folder"), std::string::npos) << exported.err;
  EXPECT_FALSE(fs::exists(path("no-such-folder")));
  // Nothing else is left behind: the ramp and the captured stderr only.
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_)) ++entries;
  EXPECT_EQ(entries, 2u);
}

}  // namespace
}  // namespace m4f::test
