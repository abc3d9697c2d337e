// A Face scene with an FBA track, played and drawn: the face's renderedFace and the pixels follow
// the stream's timestamps (frame k due at (start + k) / rate), as the issue asks of the terminal.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "compositor/player/frame_renderer.hpp"
#include "tests/support/face_movie.hpp"
#include "tests/support/rendered_face.hpp"
#include "visual/face/default_model.hpp"
#include "visual/face/fap_interpretation.hpp"

namespace m4f::compositor {
namespace {

std::filesystem::path temp_file(const std::string& name) {
  const auto folder = std::filesystem::temp_directory_path() / "m4face-face-render";
  std::filesystem::create_directories(folder);
  return folder / name;
}

visual::FapFrame jaw(int open) {
  visual::FapFrame frame;
  frame.set_value(3, open);
  return frame;
}

TEST(FaceRender, AnFbaTrackAnimatesTheDrawnFaceInTimeWithItsStamps) {
  const auto path = temp_file("jaw.mp4");
  test::FaceMovieSpec spec;
  spec.scene = "Group { children [ Viewpoint { position 0 0.2 7 } DEF F Face { fap FAP {} } ] }";
  test::FbaTrackSpec track;
  track.frame_rate = 10;
  track.start_frame = 5;  // the first frame is due at 0.5 s
  track.frames = {jaw(0), jaw(900), jaw(0), jaw(450)};
  spec.fba_tracks.push_back(track);
  ASSERT_TRUE(test::write_face_movie(path, spec));

  FrameRendererOptions options;
  options.width = 160;
  options.height = 120;
  auto session = FrameRenderer::open(path.string(), options);
  ASSERT_TRUE(session) << session.error().describe();
  auto interpretation = visual::face::FapInterpretation::create(visual::face::default_face_model());
  ASSERT_TRUE(interpretation);
  const float mns = float(interpretation->fapu().mns);
  const glm::vec3 neutral_chin = visual::face::default_face_model().feature_point({2, 1});

  struct Moment {
    double seconds;
    int open_jaw;  // of the frame due then (0 before the first)
  };
  const std::vector<Moment> moments{{0.0, 0}, {0.45, 0}, {0.5, 0}, {0.6, 900}, {0.69, 900},
                                    {0.7, 0},  {0.8, 450}, {1.5, 450}};
  std::vector<std::vector<std::uint8_t>> images;
  for (const Moment& m : moments) {
    auto frame = (*session)->render_at(m.seconds);
    ASSERT_TRUE(frame) << frame.error().describe();
    images.emplace_back(frame->rgba.begin(), frame->rgba.end());
    // The hinge drops the chin by exactly open_jaw × MNS.
    const auto chin = test::rendered_feature_point((*session)->player().graph(), "F", {2, 1});
    ASSERT_TRUE(chin);
    EXPECT_NEAR(chin->y, neutral_chin.y - float(m.open_jaw) * mns, 1e-4f) << m.seconds << " s";
  }
  auto differing = [&](std::size_t a, std::size_t b) {
    std::size_t count = 0;
    for (std::size_t i = 0; i < images[a].size(); i += 4) count += images[a][i] != images[b][i] || images[a][i + 1] != images[b][i + 1];
    return count;
  };
  // The same FAPs draw the same pixels; an open jaw changes the picture, more for a wider one.
  EXPECT_EQ(differing(0, 1), 0u);
  EXPECT_EQ(differing(0, 2), 0u);
  EXPECT_EQ(differing(0, 5), 0u);
  EXPECT_EQ(differing(3, 4), 0u);
  EXPECT_EQ(differing(6, 7), 0u);
  EXPECT_GT(differing(0, 3), 100u);
  EXPECT_GT(differing(0, 3), differing(0, 6));
  EXPECT_GT(differing(0, 6), 20u);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace m4f::compositor
