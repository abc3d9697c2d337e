// `--link FACE=ES_ID` on m4face info, render and snapshot, and the binding `m4face info` reports
// (text and --json), on files written by tests/support/face_movie.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "tests/support/command_run.hpp"
#include "tests/support/face_movie.hpp"

namespace m4f::test {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

class FaceLinkCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / fmt::format("m4face-face-link-{}-{}", ::getpid(),
                                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    FaceMovieSpec spec;
    spec.scene = "Group { children [ DEF Alice Face { fap FAP {} } DEF Bob Face { fap FAP {} } ] }";
    FbaTrackSpec first;
    first.frames = {counting_frame(0), counting_frame(1)};
    FbaTrackSpec second = first;
    second.es_id = 4;
    second.od_id = 11;
    spec.fba_tracks = {first, second};
    ASSERT_TRUE(write_face_movie(movie(), spec));
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string movie() const { return path("two_faces.mp4"); }

  CommandRun run(const std::string& arguments) const { return run_command(M4FACE_BINARY, arguments, dir_ / "stderr.txt"); }

  fs::path dir_;
};

TEST_F(FaceLinkCommand, InfoSaysWhyNothingIsBoundAndWhatLinkChooses) {
  const CommandRun text = run("info " + movie());
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("Face binding: FBA stream ES 3 animates no Face: the scene's 2 Faces are 'Alice', 'Bob'"),
            std::string::npos) << text.out;

  const CommandRun linked = run("info --json --link Bob=3 --link Alice=4 " + movie());
  ASSERT_EQ(linked.status, 0) << linked.err;
  const json binding = json::parse(linked.out)["face_binding"];
  EXPECT_EQ(binding["fba_streams"], json::parse("[3, 4]"));
  ASSERT_EQ(binding["links"].size(), 2u);
  EXPECT_EQ(binding["links"][0]["es_id"], 3);
  EXPECT_EQ(binding["links"][0]["face"], "Bob");
  EXPECT_EQ(binding["links"][0]["reason"], "override");
  EXPECT_EQ(binding["links"][0]["why"], "--link Bob=3");
  EXPECT_EQ(binding["links"][1]["face"], "Alice");
  EXPECT_TRUE(binding["warnings"].empty());
  EXPECT_TRUE(binding["error"].is_null());
}

TEST_F(FaceLinkCommand, BadLinksFailEveryCommand) {
  for (const std::string& command : std::vector<std::string>{"info", "snapshot -o " + path("x.png"), "render -o " + path("x.y4m")}) {
    const CommandRun no_face = run(fmt::format("{} {} --link Dave=3", command, movie()));
    EXPECT_EQ(no_face.status, 1) << command;
    EXPECT_NE(no_face.err.find("--link Dave=3: no node has the DEF name 'Dave'"), std::string::npos) << command << ": " << no_face.err;
    const CommandRun malformed = run(fmt::format("{} {} --link Alice", command, movie()));
    EXPECT_EQ(malformed.status, 1) << command;
    EXPECT_NE(malformed.err.find("expected FACE=ES_ID"), std::string::npos) << command << ": " << malformed.err;
  }
}

TEST_F(FaceLinkCommand, SnapshotTakesLinks) {
  const CommandRun snapshot = run(fmt::format("snapshot {} --at 0.04 --link Bob=3 --link Alice=4 -o {}", movie(), path("face.png")));
  ASSERT_EQ(snapshot.status, 0) << snapshot.err;
  EXPECT_EQ(snapshot.err.find("animates no Face"), std::string::npos) << snapshot.err;
  EXPECT_TRUE(fs::exists(path("face.png")));
}

}  // namespace
}  // namespace m4f::test
