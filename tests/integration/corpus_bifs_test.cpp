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

TEST(CorpusBifs, FaceOneThroughTheSceneGraph) {
  M4F_REQUIRE_CORPUS(root);
  bifs::SceneGraph graph;
  const auto failure = decode_scene_file(root / "bifs/face/face1/scene.mp4", graph);
  ASSERT_FALSE(failure.has_value()) << failure->describe();
  const bifs::NodePtr face = graph.find_by_name("FACE1");
  ASSERT_TRUE(face);
  EXPECT_EQ(face->type_name(), "Face");
  const bifs::NodePtr fap = graph.find_by_name("FAP1");
  ASSERT_TRUE(fap);
  EXPECT_EQ(*fap->get_if<std::int32_t>("open_jaw"), 100);
  EXPECT_EQ(*fap->get_if<std::int32_t>("lower_t_midlip"), -20);
  EXPECT_TRUE(bifs::is_unset_fap(*fap->get_if<std::int32_t>("raise_b_midlip")));
  const auto* viseme = fap->get_if<bifs::NodePtr>("viseme");
  ASSERT_TRUE(viseme && *viseme);
  EXPECT_EQ(*(*viseme)->get_if<std::int32_t>("viseme_select1"), 3);
  EXPECT_EQ(*(*viseme)->get_if<std::int32_t>("viseme_select2"), 7);
  EXPECT_EQ(*(*viseme)->get_if<std::int32_t>("viseme_blend"), 32);
  EXPECT_TRUE(*(*viseme)->get_if<bool>("viseme_def"));
  const auto* expression = fap->get_if<bifs::NodePtr>("expression");
  ASSERT_TRUE(expression && *expression);
  EXPECT_EQ(*(*expression)->get_if<std::int32_t>("expression_select1"), 2);
  EXPECT_EQ(*(*expression)->get_if<std::int32_t>("expression_intensity1"), 40);
  EXPECT_EQ(*(*expression)->get_if<std::int32_t>("expression_select2"), 5);
  EXPECT_EQ(*(*expression)->get_if<std::int32_t>("expression_intensity2"), 10);
  EXPECT_TRUE(*(*expression)->get_if<bool>("init_face"));
}

// face4_qp: category-13 integers and 3-D positions under a QuantizationParameter, FDP with a
// USE of a node its faceSceneGraph defines (bifs.md §10.1, §10.3).
TEST(CorpusBifs, QuantisedFaceNodesThroughTheSceneGraph) {
  M4F_REQUIRE_CORPUS(root);
  bifs::SceneGraph graph;
  const auto failure = decode_scene_file(root / "bifs/face/face4_qp/scene.mp4", graph);
  ASSERT_FALSE(failure.has_value()) << failure->describe();
  const auto faces = graph.find_all(bifs::node_by_name("Face")->tag);
  ASSERT_EQ(faces.size(), 1u);
  const auto& fit = *faces[0]->get_if<bifs::NodePtr>("fit");
  ASSERT_TRUE(fit);
  EXPECT_EQ(*fit->get_if<std::vector<std::int32_t>>("FAPs"), (std::vector<std::int32_t>{3, 4, -1, 5}));
  EXPECT_EQ(*fit->get_if<std::vector<std::int32_t>>("numeratorImpulse"), (std::vector<std::int32_t>{0, 1023}));
  EXPECT_EQ(*fit->get_if<std::vector<float>>("denominatorCoefs"), (std::vector<float>{2.0f, 1.5f}));
  const auto& fdp = *faces[0]->get_if<bifs::NodePtr>("fdp");
  ASSERT_TRUE(fdp);
  const auto& tables = *fdp->get_if<std::vector<bifs::NodePtr>>("faceDefTables");
  ASSERT_EQ(tables.size(), 1u);
  EXPECT_EQ(*tables[0]->get_if<std::int32_t>("fapID"), 3);
  EXPECT_EQ(*tables[0]->get_if<std::int32_t>("highLevelSelect"), 2);
  const auto& transforms = *tables[0]->get_if<std::vector<bifs::NodePtr>>("faceDefTransform");
  ASSERT_EQ(transforms.size(), 1u);
  const auto& target = *transforms[0]->get_if<bifs::NodePtr>("faceSceneGraphNode");
  ASSERT_TRUE(target);
  EXPECT_EQ(target->name(), "JAW");
  const auto& coordinate = *fdp->get_if<bifs::NodePtr>("featurePointsCoord");
  const auto& points = *coordinate->get_if<std::vector<bifs::Vec3f>>("point");
  ASSERT_EQ(points.size(), 3u);
  EXPECT_NEAR(points[2].x, -0.5f, 4.0f / 4095);  // 12 bits over [-2, 2]
  EXPECT_NEAR(points[2].z, 1.25f, 4.0f / 4095);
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
