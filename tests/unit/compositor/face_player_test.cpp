// The player delivers FBA frames to the bound Face's FAP node at their composition times
// (compositor/player/player.hpp, face_links.hpp), on MP4 files written by tests/support/face_movie
// and on the bundled sample.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/sample/sample_file.hpp"
#include "compositor/player/player.hpp"
#include "tests/support/face_movie.hpp"
#include "visual/face/fap_node.hpp"
#include "visual/fba/fba_reader.hpp"

namespace m4f::compositor {
namespace {

using visual::FapFrame;
using visual::FapState;

std::filesystem::path temp_file(const std::string& name) {
  const auto folder = std::filesystem::temp_directory_path() /
                      ("m4face-face-player-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
  std::filesystem::create_directories(folder);
  return folder / name;
}

std::vector<FapFrame> counting_frames(unsigned count, int seed) {
  std::vector<FapFrame> frames;
  for (unsigned i = 0; i < count; ++i) frames.push_back(test::counting_frame(i, seed));
  return frames;
}

// The frame the FAP node DEF'd `name` holds now.
FapFrame fap_of(const Player& player, const std::string& name) {
  const bifs::NodePtr fap = player.graph().find_by_name(name);
  if (!fap) {
    ADD_FAILURE() << "no node " << name;
    return {};
  }
  return visual::face::read_fap_node(*fap);
}

// The FAP node holds exactly `expected`'s values: the same FAPs set, with the same values.
void expect_holds(const FapFrame& held, const FapFrame& expected, const std::string& where) {
  for (int number = 1; number <= visual::kFapCount; ++number) {
    const bool set = expected.state(number) != FapState::Unset;
    EXPECT_EQ(held.state(number) != FapState::Unset, set) << where << ", FAP " << number;
    if (set && number >= visual::kFirstLowLevelFap) {
      EXPECT_EQ(held.value(number), expected.value(number)) << where << ", FAP " << number;
    }
  }
  EXPECT_EQ(held.viseme(), expected.viseme()) << where;
  EXPECT_EQ(held.expression(), expected.expression()) << where;
}

TEST(FacePlayer, TheFapNodeHoldsTheFrameDueAtEachTime) {
  const auto path = temp_file("one.mp4");
  test::FaceMovieSpec spec;
  spec.scene = "Group { children [ DEF Talker Face { fap DEF Faps FAP { open_jaw 77 } } ] }";
  test::FbaTrackSpec track;
  track.start_frame = 5;  // frame i at (5 + i) / 25 s
  track.frames = counting_frames(12, 7);
  spec.fba_tracks = {track};
  ASSERT_TRUE(test::write_face_movie(path, spec));

  auto opened = Player::open(path.string());
  ASSERT_TRUE(opened) << opened.error().describe();
  Player& player = **opened;
  EXPECT_EQ(player.fba_streams(), std::vector<std::uint32_t>{3});
  ASSERT_EQ(player.face_links().links.size(), 1u);
  EXPECT_EQ(player.face_links().links[0].reason, FaceLinkReason::OnlyFaceAndStream);

  // Before the first frame, the scene's own values stand.
  FapFrame scene_values;
  scene_values.set_value(3, 77);
  expect_holds(fap_of(player, "Faps"), scene_values, "t = 0");
  ASSERT_TRUE(player.advance_to(0.19));
  expect_holds(fap_of(player, "Faps"), scene_values, "t = 0.19");

  const auto at = [](double frame) { return (5 + frame) / 25.0; };
  const std::vector<std::pair<double, unsigned>> checks{
      {at(0), 0}, {at(0.5), 0}, {at(1) - 1e-6, 0}, {at(1), 1}, {at(3), 3}, {at(3.99), 3}, {at(4), 4}, {at(11), 11}, {at(40), 11}};
  for (const auto& [time, frame] : checks) {
    ASSERT_TRUE(player.advance_to(time));
    expect_holds(fap_of(player, "Faps"), test::counting_frame(frame, 7), "t = " + std::to_string(time));
  }
  // Back in time: the file restarts and the frames follow again.
  ASSERT_TRUE(player.advance_to(0.1));
  expect_holds(fap_of(player, "Faps"), scene_values, "t = 0.1 again");
  ASSERT_TRUE(player.advance_to(at(2)));
  expect_holds(fap_of(player, "Faps"), test::counting_frame(2, 7), "t = frame 2 again");
  EXPECT_TRUE(player.take_warnings().empty());
}

TEST(FacePlayer, FramesAfterTheFirstOfAnAccessUnitFollowAtTheStreamsRate) {
  const auto path = temp_file("grouped.mp4");
  test::FaceMovieSpec spec;
  spec.scene = "DEF Talker Face { fap DEF Faps FAP {} }";
  test::FbaTrackSpec track;
  track.frames_per_access_unit = 3;  // AUs at 0, 0.12, 0.24 s; their planes 0.04 s apart
  track.frames = counting_frames(9, 3);
  spec.fba_tracks = {track};
  ASSERT_TRUE(test::write_face_movie(path, spec));
  auto opened = Player::open(path.string());
  ASSERT_TRUE(opened) << opened.error().describe();
  for (const unsigned frame : {0u, 1u, 2u, 3u, 5u, 7u, 8u}) {
    ASSERT_TRUE((*opened)->advance_to(frame / 25.0));
    expect_holds(fap_of(**opened, "Faps"), test::counting_frame(frame, 3), "frame " + std::to_string(frame));
    ASSERT_TRUE((*opened)->advance_to((frame + 0.9) / 25.0));
    expect_holds(fap_of(**opened, "Faps"), test::counting_frame(frame, 3), "after frame " + std::to_string(frame));
  }
  EXPECT_TRUE((*opened)->take_warnings().empty());
}

TEST(FacePlayer, AFrameIsWrittenOnceSoCommandsMayChangeTheNodeBetweenFrames) {
  const auto path = temp_file("once.mp4");
  test::FaceMovieSpec spec;
  spec.scene = "DEF Talker Face { fap DEF Faps FAP {} }";
  test::FbaTrackSpec track;
  track.frames = counting_frames(4, 0);
  spec.fba_tracks = {track};
  ASSERT_TRUE(test::write_face_movie(path, spec));
  auto opened = Player::open(path.string());
  ASSERT_TRUE(opened) << opened.error().describe();
  Player& player = **opened;

  std::size_t changes = 0;
  player.graph().observe([&](bifs::Node&, std::size_t) { ++changes; });
  ASSERT_TRUE(player.advance_to(0.01));  // still frame 0: nothing is written
  EXPECT_EQ(changes, 0u);
  const bifs::NodePtr fap = player.graph().find_by_name("Faps");
  ASSERT_TRUE(player.graph().set_field(*fap, "open_jaw", std::int32_t{-1}));
  ASSERT_TRUE(player.advance_to(0.02));
  EXPECT_EQ(fap_of(player, "Faps").value(3), -1);
  ASSERT_TRUE(player.advance_to(0.04));  // frame 1
  EXPECT_EQ(fap_of(player, "Faps").value(3), 10);
}

TEST(FacePlayer, ALongStreamUpdatesTheNodesInPlace) {
  const auto path = temp_file("long.mp4");
  test::FaceMovieSpec spec;
  spec.scene = "DEF Talker Face { fap DEF Faps FAP {} }";
  test::FbaTrackSpec track;
  for (unsigned i = 0; i < 3000; ++i) track.frames.push_back(test::counting_frame(i % 150, 0));  // within FAP 3's range
  spec.fba_tracks = {track};
  const auto written = test::write_face_movie(path, spec);
  ASSERT_TRUE(written) << written.error().describe();
  auto opened = Player::open(path.string());
  ASSERT_TRUE(opened) << opened.error().describe();
  Player& player = **opened;
  const std::uint64_t nodes = player.graph().node_count();  // the Viseme node included
  const std::uint64_t created = player.graph().nodes_created();
  for (unsigned frame = 1; frame < 3000; frame += 13) {
    ASSERT_TRUE(player.advance_to(frame / 25.0));
    ASSERT_EQ(fap_of(player, "Faps").value(3), int(10 * (frame % 150)));
  }
  EXPECT_EQ(player.graph().node_count(), nodes);
  EXPECT_EQ(player.graph().nodes_created(), created);
}

TEST(FacePlayer, AFaceWithoutAFapNodeGetsOne) {
  const auto path = temp_file("bare.mp4");
  test::FaceMovieSpec spec;
  spec.scene = "DEF Talker Face {}";
  test::FbaTrackSpec track;
  track.frames = counting_frames(2, 0);
  spec.fba_tracks = {track};
  ASSERT_TRUE(test::write_face_movie(path, spec));
  auto opened = Player::open(path.string());
  ASSERT_TRUE(opened) << opened.error().describe();
  const bifs::NodePtr face = (*opened)->graph().find_by_name("Talker");
  const bifs::NodePtr fap = *face->get_if<bifs::NodePtr>("fap");
  ASSERT_TRUE(fap);
  expect_holds(visual::face::read_fap_node(*fap), test::counting_frame(0, 0), "t = 0");
}

test::FaceMovieSpec two_faces(const std::string& extra_children = {}) {
  test::FaceMovieSpec spec;
  spec.scene = "Group { children [ DEF Alice Face { fap DEF AliceFaps FAP {} } DEF Bob Face { fap DEF BobFaps FAP {} } " +
               extra_children + " ] }";
  test::FbaTrackSpec first;
  first.es_id = 3;
  first.od_id = 10;
  first.frames = counting_frames(6, 0);
  test::FbaTrackSpec second;
  second.es_id = 4;
  second.od_id = 11;
  second.frames = counting_frames(6, 1000);
  spec.fba_tracks = {first, second};
  return spec;
}

TEST(FacePlayer, TwoFacesAreAnimatedOnlyWhenLinked) {
  const auto path = temp_file("two.mp4");
  ASSERT_TRUE(test::write_face_movie(path, two_faces()));

  auto unlinked = Player::open(path.string());
  ASSERT_TRUE(unlinked) << unlinked.error().describe();
  EXPECT_TRUE((*unlinked)->face_links().links.empty());
  ASSERT_TRUE((*unlinked)->advance_to(0.1));
  EXPECT_EQ(fap_of(**unlinked, "AliceFaps").count(FapState::Unset), visual::kFapCount);
  EXPECT_EQ(fap_of(**unlinked, "BobFaps").count(FapState::Unset), visual::kFapCount);
  const auto warnings = (*unlinked)->take_warnings();
  ASSERT_EQ(warnings.size(), 2u);  // once per stream, not per AU
  EXPECT_NE(warnings[0].find("ES 3 animates no Face: the scene's 2 Faces are 'Alice', 'Bob'"), std::string::npos) << warnings[0];

  PlayerOptions options;
  options.face_links = {{"Bob", 3}, {"Alice", 4}};
  auto linked = Player::open(path.string(), options);
  ASSERT_TRUE(linked) << linked.error().describe();
  ASSERT_EQ((*linked)->face_links().links.size(), 2u);
  for (const unsigned frame : {0u, 2u, 5u}) {
    ASSERT_TRUE((*linked)->advance_to(frame / 25.0));
    expect_holds(fap_of(**linked, "BobFaps"), test::counting_frame(frame, 0), "Bob, frame " + std::to_string(frame));
    expect_holds(fap_of(**linked, "AliceFaps"), test::counting_frame(frame, 1000), "Alice, frame " + std::to_string(frame));
  }
  EXPECT_TRUE((*linked)->take_warnings().empty());
}

TEST(FacePlayer, AnAnimationStreamBindsItsOdsStream) {
  const auto path = temp_file("anim.mp4");
  ASSERT_TRUE(test::write_face_movie(
      path, two_faces(R"(Transform { children [ DEF Carol Face { fap DEF CarolFaps FAP {} } AnimationStream { url "od:11" } ] })")));
  auto opened = Player::open(path.string());
  ASSERT_TRUE(opened) << opened.error().describe();
  Player& player = **opened;
  ASSERT_EQ(player.face_links().links.size(), 1u);
  EXPECT_EQ(player.face_links().links[0].es_id, 4u);
  EXPECT_EQ(player.face_links().links[0].face->name(), "Carol");
  EXPECT_EQ(player.face_links().links[0].reason, FaceLinkReason::AnimationStream);
  ASSERT_TRUE(player.advance_to(3 / 25.0));
  expect_holds(fap_of(player, "CarolFaps"), test::counting_frame(3, 1000), "Carol");
  EXPECT_EQ(fap_of(player, "AliceFaps").count(FapState::Unset), visual::kFapCount);
}

TEST(FacePlayer, AnOverrideNamingNoFaceOrNoStreamFailsTheOpen) {
  const auto path = temp_file("bad.mp4");
  ASSERT_TRUE(test::write_face_movie(path, two_faces()));
  PlayerOptions no_face;
  no_face.face_links = {{"Dave", 3}};
  auto refused = Player::open(path.string(), no_face);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("--link Dave=3: no node has the DEF name 'Dave'"), std::string::npos)
      << refused.error().describe();
  PlayerOptions no_stream;
  no_stream.face_links = {{"Alice", 1}};
  refused = Player::open(path.string(), no_stream);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("ES 1 is not an FBA stream of the file (FBA streams: 3, 4)"), std::string::npos)
      << refused.error().describe();
}

TEST(FacePlayer, TheSampleLinksOnItsOwn) {
  const auto path = temp_file("sample.mp4");
  ASSERT_TRUE(sample::write_sample_file(path.string()));
  auto opened = Player::open(path.string());
  ASSERT_TRUE(opened) << opened.error().describe();
  Player& player = **opened;
  ASSERT_EQ(player.face_links().links.size(), 1u);
  const FaceLink& link = player.face_links().links[0];
  EXPECT_EQ(link.es_id, 3u);
  EXPECT_EQ(link.face->name(), "TalkingFace");
  EXPECT_EQ(link.reason, FaceLinkReason::OnlyFaceAndStream);

  // The node holds what the FBA track decodes to, frame by frame.
  auto reader = visual::fba::FbaFileReader::open_file(path.string(), {}, 3);
  ASSERT_TRUE(reader) << reader.error().describe();
  visual::fba::FbaFrame frame;
  unsigned checked = 0;
  while (*reader->next(frame)) {
    if (frame.faps.number % 7 != 0) continue;
    ASSERT_TRUE(player.advance_to(frame.time));
    const FapFrame held = fap_of(player, "FaceFaps");
    for (int number = visual::kFirstLowLevelFap; number <= visual::kFapCount; ++number) {
      ASSERT_EQ(held.state(number) == FapState::Unset, frame.faps.state(number) == FapState::Unset) << "FAP " << number;
      if (frame.faps.state(number) != FapState::Unset) {
        EXPECT_EQ(held.value(number), frame.faps.value(number)) << "frame " << frame.faps.number << ", FAP " << number;
      }
    }
    ++checked;
  }
  EXPECT_GE(checked, 7u);
}

}  // namespace
}  // namespace m4f::compositor
