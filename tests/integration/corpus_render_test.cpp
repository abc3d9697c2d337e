// Corpus scenes drawn by the compositor: golden images (tests/golden/scenes.csv: scene, time,
// PSNR floor, what the picture shows, checked by eye when it was made), and a first frame of every
// scene under bifs/ without error. M4FACE_UPDATE_GOLDEN=1 writes the golden images anew.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tests/support/image_compare.hpp"
#include "compositor/output/png_sink.hpp"
#include "compositor/player/frame_renderer.hpp"
#include "tests/support/corpus.hpp"

namespace {

namespace fs = std::filesystem;
using namespace m4f;

struct GoldenScene {
  std::string name;  // <group>/<scene>
  double time = 0;
  double min_psnr_db = 0;
  std::string shows;
};

fs::path source_dir() {
  const char* dir = std::getenv("M4FACE_SOURCE_DIR");
  return dir != nullptr ? fs::path(dir) : fs::path(".");
}

std::vector<GoldenScene> golden_scenes() {
  std::vector<GoldenScene> scenes;
  std::ifstream in(source_dir() / "tests/golden/scenes.csv");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream fields(line);
    GoldenScene scene;
    std::string time, psnr;
    std::getline(fields, scene.name, ',');
    std::getline(fields, time, ',');
    std::getline(fields, psnr, ',');
    std::getline(fields, scene.shows);
    scene.time = std::stod(time);
    scene.min_psnr_db = std::stod(psnr);
    scenes.push_back(scene);
  }
  return scenes;
}

std::string golden_file_name(const GoldenScene& scene) {
  std::string name = scene.name;
  std::replace(name.begin(), name.end(), '/', '_');
  return name + "@" + std::to_string(int(std::lround(scene.time * 1000))) + "ms.png";
}

std::vector<std::uint8_t> read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(CorpusRender, GoldenImages) {
  M4F_REQUIRE_CORPUS(root);
  const auto scenes = golden_scenes();
  ASSERT_GE(scenes.size(), 12u) << "tests/golden/scenes.csv";
  const bool update = std::getenv("M4FACE_UPDATE_GOLDEN") != nullptr;
  const fs::path actual_dir = fs::current_path() / "golden-actual";
  for (const auto& scene : scenes) {
    SCOPED_TRACE(scene.name + " at " + std::to_string(scene.time) + " s: " + scene.shows);
    auto session = compositor::FrameRenderer::open((root / "bifs" / scene.name / "scene.mp4").string());
    ASSERT_TRUE(session) << session.error().describe();
    auto frame = (*session)->render_at(scene.time);
    ASSERT_TRUE(frame) << frame.error().describe();
    const fs::path golden = source_dir() / "tests/golden" / golden_file_name(scene);
    if (update) {
      ASSERT_TRUE(compositor::write_png_file(golden, *frame));
      continue;
    }
    const auto bytes = read_file(golden);
    ASSERT_FALSE(bytes.empty()) << "no golden image " << golden;
    auto expected = compositor::decode_image(bytes, golden.string());
    ASSERT_TRUE(expected) << expected.error().describe();
    ASSERT_EQ(expected->width, frame->width);
    ASSERT_EQ(expected->height, frame->height);
    const double measured = test::rgb_psnr(frame->rgba, expected->pixels);
    std::printf("%-60s %8.2f dB\n", golden_file_name(scene).c_str(), measured);
    if (measured < scene.min_psnr_db) {
      fs::create_directories(actual_dir);
      static_cast<void>(compositor::write_png_file(actual_dir / golden_file_name(scene), *frame));
      ADD_FAILURE() << "PSNR " << measured << " dB < " << scene.min_psnr_db << " dB; the render is in " << actual_dir;
    }
  }
}

// Every scene draws its first frame; the ones that cannot are listed with the reason.
TEST(CorpusRender, EverySceneDrawsAFirstFrame) {
  M4F_REQUIRE_CORPUS(root);
  const auto expected_failures = test::read_scene_list(source_dir() / "tests/golden/first-frame-failures.txt");
  std::size_t drawn = 0, scenes = 0;
  for (const char* group : {"face", "testsuite"}) {
    for (const auto& entry : fs::directory_iterator(root / "bifs" / group)) {
      const fs::path file = entry.path() / "scene.mp4";
      if (!fs::exists(file)) continue;
      ++scenes;
      const std::string name = std::string(group) + "/" + entry.path().filename().string();
      compositor::FrameRendererOptions options;
      options.width = 160;
      options.height = 120;
      auto session = compositor::FrameRenderer::open(file.string(), options);
      std::string failure;
      if (!session) {
        failure = session.error().describe();
      } else if (auto frame = (*session)->render_at(0); !frame) {
        failure = frame.error().describe();
      }
      const bool listed = expected_failures.contains(name);
      if (failure.empty()) {
        ++drawn;
        EXPECT_FALSE(listed) << name << " draws now: take it off first-frame-failures.txt";
      } else {
        std::printf("%s: %s\n", name.c_str(), failure.c_str());
        EXPECT_TRUE(listed) << name << ": " << failure;
      }
    }
  }
  std::printf("first frames: %zu of %zu scenes drawn\n", drawn, scenes);
  EXPECT_EQ(scenes, 255u);
}

}  // namespace
