// m4face scene FILE.wrl|FILE.bt, run as a user runs it, on scene text files the test writes: the
// scene prints back as BT or JSON, a broken file gives one error line with its line and column.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "tests/support/command_run.hpp"
#include "tests/support/corpus.hpp"

namespace m4f::test {
namespace {

namespace fs = std::filesystem;

class SceneTextCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / fmt::format("m4face-scene-text-{}-{}", ::getpid(),
                                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream((dir_ / name).string(), std::ios::binary) << text;
    return (dir_ / name).string();
  }

  CommandRun run(const std::string& arguments) const { return run_command(M4FACE_BINARY, arguments, dir_ / "stderr.txt"); }

  fs::path dir_;
};

TEST_F(SceneTextCommand, VrmlFilePrintsAsBt) {
  const std::string file = write("box.wrl",
                                 "#VRML V2.0 utf8\n"
                                 "Viewpoint { position 0 -1 10 }\n"
                                 "DEF B Transform { translation 1 2 3 children Shape { geometry Box {} } }\n");
  const CommandRun run_bt = run("scene " + file);
  EXPECT_EQ(run_bt.status, 0) << run_bt.err;
  EXPECT_EQ(run_bt.out,
            "Group {\n"
            " children [\n"
            "  Viewpoint {\n"
            "   position 0 -1 10\n"
            "  }\n"
            "  DEF B Transform {\n"
            "   translation 1 2 3\n"
            "   children [\n"
            "    Shape {\n"
            "     geometry Box {}\n"
            "\n"
            "    }\n"
            "   ]\n"
            "  }\n"
            " ]\n"
            "}\n\n");
  const CommandRun run_json = run("scene --format json " + file);
  EXPECT_EQ(run_json.status, 0) << run_json.err;
  const auto parsed = nlohmann::json::parse(run_json.out);
  EXPECT_EQ(parsed["root"]["type"], "Group");
  EXPECT_EQ(parsed["root"]["fields"]["children"][1]["def"], "B");
}

TEST_F(SceneTextCommand, BrokenFileIsOneErrorLine) {
  const std::string file = write("broken.bt", "OrderedGroup {\n children [\n  Shape { geometri Box {} }\n ]\n}\n");
  const CommandRun broken = run("scene " + file);
  EXPECT_EQ(broken.status, 1);
  EXPECT_EQ(broken.err, "m4face scene: " + file + ": line 3, column 11: OrderedGroup/children/Shape: Invalid: Shape has no field 'geometri'\n");
  const CommandRun commands = run("scene --commands " + write("ok.bt", "OrderedGroup {}"));
  EXPECT_EQ(commands.status, 1);
  EXPECT_NE(commands.err.find("need an MP4 file"), std::string::npos) << commands.err;
}

TEST_F(SceneTextCommand, Nefertiti) {
  M4F_REQUIRE_CORPUS(root);
  const CommandRun nefertiti = run("scene '" + (root / "bifs/testsuite/auxiliary_files/nefertiti.wrl").string() + "'");
  EXPECT_EQ(nefertiti.status, 0) << nefertiti.err;
  EXPECT_EQ(nefertiti.out.rfind("Group {\n children [\n  Viewpoint {\n   position 0 -1 10\n  }\n  DEF _____01-ROOT Transform {\n", 0), 0u)
      << nefertiti.out.substr(0, 200);
}

}  // namespace
}  // namespace m4f::test
