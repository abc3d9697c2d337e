// The bundled sample played and drawn frame by frame: it animates (the spinning box and the
// bouncing sphere change the picture), and 10,000 frames keep memory flat.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "apps/sample/sample_file.hpp"
#include "compositor/player/frame_renderer.hpp"

namespace {

using namespace m4f;

class SampleFile {
 public:
  SampleFile()
      : path_((std::filesystem::temp_directory_path() / ("m4face-render-" + std::to_string(::getpid()) + ".mp4")).string()) {
    EXPECT_TRUE(sample::write_sample_file(path_));
  }
  ~SampleFile() { std::filesystem::remove(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Resident memory in bytes, from /proc/self/statm.
std::uint64_t resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::uint64_t size = 0, resident = 0;
  statm >> size >> resident;
  return resident * std::uint64_t(::sysconf(_SC_PAGESIZE));
}

TEST(FrameRenderer, TheSampleMovesInAFrameOfTheDefaultSize) {
  SampleFile file;
  auto session = compositor::FrameRenderer::open(file.path(), {});
  ASSERT_TRUE(session) << session.error().describe();
  auto first = (*session)->render_at(0);
  ASSERT_TRUE(first) << first.error().describe();
  const std::vector<std::uint8_t> at_start(first->rgba.begin(), first->rgba.end());
  auto later = (*session)->render_at(0.5);
  ASSERT_TRUE(later) << later.error().describe();
  EXPECT_NE(at_start, std::vector<std::uint8_t>(later->rgba.begin(), later->rgba.end()));
  // The sample's BIFSConfig gives no size, so the frame is 640x480.
  EXPECT_FALSE((*session)->player().scene_size());
  EXPECT_EQ((*session)->width(), 640u);
  EXPECT_EQ((*session)->height(), 480u);
}

TEST(FrameRenderer, TenThousandFramesKeepMemoryFlat) {
  SampleFile file;
  compositor::FrameRendererOptions options;
  options.width = 32;
  options.height = 24;
  auto session = compositor::FrameRenderer::open(file.path(), options);
  ASSERT_TRUE(session) << session.error().describe();
  constexpr int kFrames = 10'000;
  std::uint64_t after_warm_up = 0, meshes_after_warm_up = 0, refreshes_after_warm_up = 0;
  for (int k = 0; k < kFrames; ++k) {
    auto frame = (*session)->render_at(k / 25.0);
    ASSERT_TRUE(frame) << k << ": " << frame.error().describe();
    if (k == 500) {
      after_warm_up = resident_bytes();
      meshes_after_warm_up = (*session)->renderer().stats().meshes_built;
      refreshes_after_warm_up = (*session)->renderer().stats().meshes_refreshed;
    }
  }
  const std::uint64_t at_end = resident_bytes();
  std::printf("resident after 500 frames %.1f MiB, after %d frames %.1f MiB; meshes built %llu, refreshed %llu\n",
              after_warm_up / 1048576.0, kFrames, at_end / 1048576.0,
              static_cast<unsigned long long>((*session)->renderer().stats().meshes_built),
              static_cast<unsigned long long>((*session)->renderer().stats().meshes_refreshed));
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer keeps freed memory in quarantine (up to 256 MiB), so resident memory says
  // nothing there; its leak check at exit still runs.
  std::printf("AddressSanitizer build: the resident-memory bound is not checked\n");
#else
  EXPECT_LT(at_end, after_warm_up + (4u << 20));
#endif
  // The face's meshes change with each of the FBA stream's 50 frames (2 s): built again on the
  // first change, their vertices refreshed on the others. After it, the animation moves
  // Transforms only and no mesh is built or refreshed again.
  EXPECT_EQ((*session)->renderer().stats().meshes_built, meshes_after_warm_up);
  EXPECT_EQ((*session)->renderer().stats().meshes_refreshed, refreshes_after_warm_up);
  EXPECT_GT(refreshes_after_warm_up, 50u);
}

}  // namespace
