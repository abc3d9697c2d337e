// The corpus .fap files played on the default face as `m4face face play` plays them (FapSource →
// FaceAnimator → FaceStage): every file under fap/ animates to its frame count without error, and
// golden images (tests/golden/face/frames.csv: file, frame, PSNR floor, what the picture shows,
// checked by eye when it was made) pin a few apex frames of the xface expressions.
// M4FACE_UPDATE_GOLDEN=1 writes the golden images anew.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "compositor/output/png_sink.hpp"
#include "compositor/player/face_stage.hpp"
#include "compositor/player/frame_renderer.hpp"
#include "compositor/render/image_loader.hpp"
#include "tests/support/corpus.hpp"
#include "tests/support/image_compare.hpp"
#include "tests/support/rendered_face.hpp"
#include "visual/face/default_model.hpp"
#include "visual/face/fap_source.hpp"

namespace {

namespace fs = std::filesystem;
using namespace m4f;

// Every frame is animated; only every kDrawEvery-th is drawn (and the last), which keeps the
// ~1,100 corpus frames within CI time in a Debug build while every deformation still runs.
constexpr std::uint64_t kDrawEvery = 8;

struct GoldenFrame {
  std::string file;  // under $M4FACE_CORPUS/fap
  std::uint64_t frame = 0;
  double min_psnr_db = 0;
  std::string shows;
};

fs::path source_dir() {
  const char* dir = std::getenv("M4FACE_SOURCE_DIR");
  return dir != nullptr ? fs::path(dir) : fs::path(".");
}

std::vector<GoldenFrame> golden_frames() {
  std::vector<GoldenFrame> frames;
  std::ifstream in(source_dir() / "tests/golden/face/frames.csv");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream fields(line);
    GoldenFrame golden;
    std::string frame, psnr;
    std::getline(fields, golden.file, ',');
    std::getline(fields, frame, ',');
    std::getline(fields, psnr, ',');
    std::getline(fields, golden.shows);
    golden.frame = std::stoull(frame);
    golden.min_psnr_db = std::stod(psnr);
    frames.push_back(golden);
  }
  return frames;
}

std::string golden_file_name(const GoldenFrame& golden) {
  std::string name = fs::path(golden.file).replace_extension().string();
  std::replace(name.begin(), name.end(), '/', '_');
  return name + "@" + std::to_string(golden.frame) + ".png";
}

// The share of pixels unlike the top-left one (the stage's plain background).
double covered_share(const compositor::Frame& frame) {
  std::size_t covered = 0;
  const auto& px = frame.rgba;
  for (std::size_t i = 0; i < px.size(); i += 4) {
    if (std::abs(int(px[i]) - int(px[0])) + std::abs(int(px[i + 1]) - int(px[1])) + std::abs(int(px[i + 2]) - int(px[2])) > 12) {
      ++covered;
    }
  }
  return double(covered) / double(px.size() / 4);
}

std::vector<std::uint8_t> read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::unique_ptr<compositor::FaceStage> open_stage(std::uint32_t width, std::uint32_t height) {
  compositor::FaceStageOptions options;
  options.width = width;
  options.height = height;
  auto stage = compositor::FaceStage::create(visual::face::default_face_model(), options);
  EXPECT_TRUE(stage) << stage.error().describe();
  return stage ? std::move(*stage) : nullptr;
}

TEST(CorpusFacePlay, EveryFapFilePlaysToItsFrameCount) {
  M4F_REQUIRE_CORPUS(root);
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(root / "fap")) {
    if (entry.is_regular_file() && entry.path().extension() == ".fap") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 15u);
  auto stage = open_stage(160, 120);
  ASSERT_TRUE(stage);
  const auto started = std::chrono::steady_clock::now();
  std::uint64_t animated = 0, drawn = 0;
  for (const auto& path : files) {
    const std::string name = fs::relative(path, root / "fap").string();
    SCOPED_TRACE(name);
    auto whole = visual::read_fap_file(path.string());
    ASSERT_TRUE(whole) << whole.error().describe();
    auto source = visual::face::FapSource::open_file(path.string());
    ASSERT_TRUE(source) << source.error().describe();
    if (const auto declared = source->declared_frames()) {
      EXPECT_EQ(*declared, whole->frames.size());
    }
    const std::uint64_t expected = whole->frames.size();
    std::uint64_t frames = 0;
    double last_time = -1;
    visual::face::TimedFapFrame frame;
    for (;;) {
      auto more = source->next(frame);
      ASSERT_TRUE(more) << "frame " << frames << ": " << more.error().describe();
      if (!*more) break;
      EXPECT_GT(frame.time, last_time) << "frame " << frames;
      last_time = frame.time;
      if (frames % kDrawEvery == 0 || frames + 1 == expected) {
        auto image = stage->render(frame.faps, frame.time);
        ASSERT_TRUE(image) << "frame " << frames << ": " << image.error().describe();
        ASSERT_EQ(image->width, 160u);
        ASSERT_EQ(image->height, 120u);
        // The head fills a good part of the frame whatever the FAPs do.
        EXPECT_GT(covered_share(*image), 0.2) << "frame " << frames;
        ++drawn;
      } else {
        const auto& face = stage->animator().animate(frame.faps);
        ASSERT_FALSE(face.meshes.empty()) << "frame " << frames;
      }
      ++frames;
    }
    EXPECT_EQ(frames, expected);
    std::printf("  %-36s %4llu frames\n", name.c_str(), static_cast<unsigned long long>(frames));
    animated += frames;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::printf("corpus face play: %zu files, %llu frames animated, %llu drawn at 160x120, in %.1f s\n", files.size(),
              static_cast<unsigned long long>(animated), static_cast<unsigned long long>(drawn), seconds);
}

TEST(CorpusFacePlay, GoldenFrames) {
  M4F_REQUIRE_CORPUS(root);
  const auto goldens = golden_frames();
  ASSERT_GE(goldens.size(), 6u) << "tests/golden/face/frames.csv";
  const bool update = std::getenv("M4FACE_UPDATE_GOLDEN") != nullptr;
  const fs::path actual_dir = fs::current_path() / "golden-actual" / "face";
  std::map<std::string, std::vector<GoldenFrame>> by_file;
  for (const auto& golden : goldens) by_file[golden.file].push_back(golden);
  for (const auto& [file, wanted] : by_file) {
    // A fresh stage per file, so a golden frame does not depend on the files played before.
    auto stage = open_stage(320, 240);
    ASSERT_TRUE(stage);
    auto source = visual::face::FapSource::open_file((root / "fap" / file).string());
    ASSERT_TRUE(source) << file << ": " << source.error().describe();
    std::map<std::uint64_t, const GoldenFrame*> at;
    for (const auto& golden : wanted) at[golden.frame] = &golden;
    const std::uint64_t last = at.rbegin()->first;
    visual::face::TimedFapFrame frame;
    for (std::uint64_t index = 0; index <= last; ++index) {
      auto more = source->next(frame);
      ASSERT_TRUE(more) << file << " frame " << index << ": " << more.error().describe();
      ASSERT_TRUE(*more) << file << " ends before frame " << last;
      const auto found = at.find(index);
      if (found == at.end()) {
        stage->animator().animate(frame.faps);
        continue;
      }
      const GoldenFrame& golden = *found->second;
      SCOPED_TRACE(file + " frame " + std::to_string(index) + ": " + golden.shows);
      auto image = stage->render(frame.faps, frame.time);
      ASSERT_TRUE(image) << image.error().describe();
      const fs::path golden_path = source_dir() / "tests/golden/face" / golden_file_name(golden);
      if (update) {
        ASSERT_TRUE(compositor::write_png_file(golden_path, *image));
        continue;
      }
      const auto bytes = read_file(golden_path);
      ASSERT_FALSE(bytes.empty()) << "no golden image " << golden_path;
      auto expected = compositor::decode_image(bytes, golden_path.string());
      ASSERT_TRUE(expected) << expected.error().describe();
      ASSERT_EQ(expected->width, image->width);
      ASSERT_EQ(expected->height, image->height);
      const double measured = test::rgb_psnr(image->rgba, expected->pixels);
      std::printf("%-24s %8.2f dB\n", golden_file_name(golden).c_str(), measured);
      if (measured < golden.min_psnr_db) {
        fs::create_directories(actual_dir);
        static_cast<void>(compositor::write_png_file(actual_dir / golden_file_name(golden), *image));
        ADD_FAILURE() << "PSNR " << measured << " dB < " << golden.min_psnr_db << " dB; the render is in " << actual_dir;
      }
    }
  }
}

}  // namespace

namespace {

// BIFS commands on a FAP node animate the drawn face: GPAC's face5_cmds scene sets open_jaw 10,
// replaces it by 200 at 500 ms and sends an expression (fear) at 1000 ms.
TEST(CorpusFaceScene, BifsCommandsOnTheFapNodeAnimateTheFace) {
  M4F_REQUIRE_CORPUS(root);
  compositor::FrameRendererOptions options;
  options.width = 160;
  options.height = 120;
  auto session = compositor::FrameRenderer::open((root / "bifs/face/face5_cmds/scene.mp4").string(), options);
  ASSERT_TRUE(session) << session.error().describe();
  const auto& model = visual::face::default_face_model();
  auto animator = visual::face::FaceAnimator::create(model);
  ASSERT_TRUE(animator);
  const float mns = float(animator->interpretation().fapu().mns);
  auto point_at = [&](double seconds, visual::FeaturePointId point) {
    auto frame = (*session)->render_at(seconds);
    EXPECT_TRUE(frame) << frame.error().describe();
    return test::rendered_feature_point((*session)->player().graph(), "FACE5", point).value_or(glm::vec3(0));
  };
  EXPECT_NEAR(point_at(0.2, {2, 1}).y, model.feature_point({2, 1}).y - 10 * mns, 1e-4f);
  const float brow_before = point_at(0.6, {4, 1}).y;
  EXPECT_NEAR(point_at(0.7, {2, 1}).y, model.feature_point({2, 1}).y - 200 * mns, 1e-4f);
  // Fear raises the inner brows; open_jaw, set by the scene, keeps its value.
  EXPECT_GT(point_at(1.2, {4, 1}).y, brow_before + 0.01f);
  EXPECT_NEAR(point_at(1.2, {2, 1}).y, model.feature_point({2, 1}).y - 200 * mns, 1e-4f);
}

}  // namespace
