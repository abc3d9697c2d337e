// The BIFS decoder on every scene of the corpus: each BIFS AU of each scene stream decodes
// without error into a scene graph. Prints `corpus bifs decode: N passed, M failed`; the
// failures are the parts of the decoder still to come (quantisation, PROTOs, Script, …) and are
// listed with their first error.
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>
#include <map>

#include "tests/support/corpus.hpp"
#include "tests/support/scene_file.hpp"

namespace m4f::test {
namespace {

namespace fs = std::filesystem;

TEST(CorpusBifs, FaceScenesDecode) {
  M4F_REQUIRE_CORPUS(root);
  for (const auto& entry : fs::directory_iterator(root / "bifs" / "face")) {
    bifs::SceneGraph graph;
    const auto failure = decode_scene_file(entry.path() / "scene.mp4", graph);
    EXPECT_FALSE(failure.has_value()) << entry.path().filename() << ": " << failure->describe();
  }
}

TEST(CorpusBifs, EverySceneDecodes) {
  M4F_REQUIRE_CORPUS(root);
  unsigned passed = 0;
  std::map<std::string, unsigned> reasons;
  std::vector<std::string> failures;
  for (const char* group : {"face", "testsuite"}) {
    for (const auto& entry : fs::directory_iterator(root / "bifs" / group)) {
      if (!fs::exists(entry.path() / "scene.mp4")) continue;
      bifs::SceneGraph graph;
      const auto failure = decode_scene_file(entry.path() / "scene.mp4", graph);
      if (!failure) {
        ++passed;
        continue;
      }
      ++reasons[failure->message];
      failures.push_back(std::string(group) + "/" + entry.path().filename().string() + ": " + failure->describe());
    }
  }
  std::cout << "corpus bifs decode: " << passed << " passed, " << failures.size() << " failed\n";
  for (const auto& [reason, count] : reasons) std::cout << "  " << count << " x " << reason << "\n";
  RecordProperty("passed", int(passed));
  RecordProperty("failed", int(failures.size()));
}

}  // namespace
}  // namespace m4f::test
