// The FBA stream → Face binding rule (compositor/player/face_links.hpp, docs/DECISIONS.md P8)
// on scenes read from text and OD tables built here.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "bifs/text/bt_parser.hpp"
#include "compositor/player/face_links.hpp"

namespace m4f::compositor {
namespace {

namespace od = systems::od;

struct Scene {
  bifs::SceneGraph graph;
  systems::demux::OdTable objects;
};

void load(Scene& scene, const std::string& text) {
  auto content = bifs::parse_text_scene(text, scene.graph, "test.bt");
  ASSERT_TRUE(content) << content.error().describe();
  ASSERT_TRUE(scene.graph.replace_scene(std::move(*content)));
}

// OD `od_id` lists the streams `es_ids`.
void declare(Scene& scene, std::uint16_t od_id, std::vector<std::uint16_t> es_ids) {
  od::ObjectDescriptor descriptor;
  descriptor.od_id = od_id;
  for (const std::uint16_t es_id : es_ids) {
    od::EsDescriptor esd;
    esd.es_id = es_id;
    descriptor.es_descriptors.push_back(esd);
  }
  const std::vector<od::Command> commands{od::ObjectDescriptorUpdate{{descriptor}}};
  scene.objects.apply(commands);
}

FaceLinks resolve(const Scene& scene, std::vector<std::uint32_t> streams, std::vector<FaceLinkOverride> overrides = {}) {
  auto links = resolve_face_links(scene.graph, scene.objects, streams, overrides);
  EXPECT_TRUE(links) << links.error().describe();
  return links ? *links : FaceLinks{};
}

const char* const kTwoFaces = R"(Group { children [
  Transform { children [ DEF Alice Face { fap FAP {} } ] }
  DEF Bob Face {}
] })";

TEST(FaceLinks, OneFaceAndOneStreamLinkOnTheirOwn) {
  Scene scene;
  load(scene, "Group { children [ Transform { children [ DEF Talker Face { fap FAP {} } ] } ] }");
  const FaceLinks links = resolve(scene, {3});
  ASSERT_EQ(links.links.size(), 1u);
  EXPECT_EQ(links.links[0].es_id, 3u);
  EXPECT_EQ(links.links[0].face->name(), "Talker");
  EXPECT_EQ(links.links[0].reason, FaceLinkReason::OnlyFaceAndStream);
  EXPECT_NE(links.links[0].why.find("only Face 'Talker'"), std::string::npos) << links.links[0].why;
  EXPECT_TRUE(links.warnings.empty());
}

TEST(FaceLinks, NoStreamOrNoFaceLinksNothing) {
  Scene scene;
  load(scene, "DEF Talker Face {}");
  EXPECT_TRUE(resolve(scene, {}).links.empty());
  EXPECT_TRUE(resolve(scene, {}).warnings.empty());

  Scene empty;
  load(empty, "Group {}");
  const FaceLinks links = resolve(empty, {3});
  EXPECT_TRUE(links.links.empty());
  ASSERT_EQ(links.warnings.size(), 1u);
  EXPECT_NE(links.warnings[0].find("the scene has no Face"), std::string::npos) << links.warnings[0];
}

TEST(FaceLinks, TwoFacesAreNotGuessedAndTheWarningListsTheCandidates) {
  Scene scene;
  load(scene, kTwoFaces);
  const FaceLinks links = resolve(scene, {3});
  EXPECT_TRUE(links.links.empty());
  ASSERT_EQ(links.warnings.size(), 1u);
  EXPECT_NE(links.warnings[0].find("ES 3 animates no Face"), std::string::npos) << links.warnings[0];
  EXPECT_NE(links.warnings[0].find("'Alice', 'Bob'"), std::string::npos) << links.warnings[0];
  EXPECT_NE(links.warnings[0].find("--link FACE=3"), std::string::npos) << links.warnings[0];
}

TEST(FaceLinks, OneFaceAndTwoStreamsAreNotGuessed) {
  Scene scene;
  load(scene, "DEF Talker Face {}");
  const FaceLinks links = resolve(scene, {3, 4});
  EXPECT_TRUE(links.links.empty());
  EXPECT_EQ(links.warnings.size(), 2u);
}

TEST(FaceLinks, AnAnimationStreamNamingTheOdBindsTheNearestFace) {
  Scene scene;
  load(scene, R"(Group { children [
    Transform { children [ DEF Alice Face {} DEF ForAlice AnimationStream { url "od:10" } ] }
    Transform { children [ Transform { children [ DEF Bob Face {} ] } AnimationStream { url [ "od:11" ] } ] }
  ] })");
  declare(scene, 10, {3});
  declare(scene, 11, {4});
  const FaceLinks links = resolve(scene, {3, 4});
  ASSERT_EQ(links.links.size(), 2u);
  EXPECT_EQ(links.links[0].es_id, 3u);
  EXPECT_EQ(links.links[0].face->name(), "Alice");
  EXPECT_EQ(links.links[0].reason, FaceLinkReason::AnimationStream);
  EXPECT_NE(links.links[0].why.find("AnimationStream 'ForAlice' has url od:10"), std::string::npos) << links.links[0].why;
  EXPECT_EQ(links.links[1].es_id, 4u);
  EXPECT_EQ(links.links[1].face->name(), "Bob");  // a Face below the AnimationStream's parent
  EXPECT_TRUE(links.warnings.empty());
}

TEST(FaceLinks, AnAnimationStreamLooksUpTheTreeForAFace) {
  Scene scene;
  load(scene, R"(Group { children [
    DEF Far Face {}
    Transform { children [ Transform { children [ AnimationStream { url "od:10" } ] } ] }
  ] })");
  declare(scene, 10, {3});
  const FaceLinks links = resolve(scene, {3, 4});  // two streams: only the AnimationStream binds
  ASSERT_EQ(links.links.size(), 1u);
  EXPECT_EQ(links.links[0].face->name(), "Far");
  EXPECT_EQ(links.links[0].reason, FaceLinkReason::AnimationStream);
  ASSERT_EQ(links.warnings.size(), 1u);  // ES 4
  EXPECT_NE(links.warnings[0].find("ES 4"), std::string::npos);
}

TEST(FaceLinks, AnAnimationStreamOfAnOdNotYetReceivedBindsNothing) {
  Scene scene;
  load(scene, std::string(kTwoFaces).replace(std::string(kTwoFaces).find("DEF Bob"), 0, "AnimationStream { url \"od:10\" } "));
  EXPECT_TRUE(resolve(scene, {3}).links.empty());
  declare(scene, 10, {3});
  const FaceLinks links = resolve(scene, {3});
  ASSERT_EQ(links.links.size(), 1u);
  EXPECT_EQ(links.links[0].face->name(), "Alice");  // the first Face below the AnimationStream's parent
}

TEST(FaceLinks, OverridesComeFirst) {
  Scene scene;
  load(scene, kTwoFaces);
  const FaceLinks by_name = resolve(scene, {3, 4}, {{"Bob", 3}, {"Alice", 4}});
  ASSERT_EQ(by_name.links.size(), 2u);
  EXPECT_EQ(by_name.links[0].face->name(), "Bob");
  EXPECT_EQ(by_name.links[0].es_id, 3u);
  EXPECT_EQ(by_name.links[0].reason, FaceLinkReason::Override);
  EXPECT_EQ(by_name.links[0].why, "--link Bob=3");
  EXPECT_EQ(by_name.links[1].face->name(), "Alice");
  EXPECT_TRUE(by_name.warnings.empty());

  // By node ID, and over the rule that would otherwise bind the only Face.
  Scene single;
  load(single, "Group { children [ DEF Other Transform {} DEF Talker Face {} ] }");
  const std::string id = std::to_string(single.graph.find_by_name("Talker")->id());
  const FaceLinks by_id = resolve(single, {5}, {{id, 5}});
  ASSERT_EQ(by_id.links.size(), 1u);
  EXPECT_EQ(by_id.links[0].face->name(), "Talker");
  EXPECT_EQ(by_id.links[0].reason, FaceLinkReason::Override);
}

TEST(FaceLinks, AnOverrideWinsOverAnAnimationStream) {
  Scene scene;
  load(scene, R"(Group { children [ DEF Alice Face {} AnimationStream { url "od:10" } DEF Bob Face {} ] })");
  declare(scene, 10, {3});
  const FaceLinks links = resolve(scene, {3}, {{"Bob", 3}});
  ASSERT_EQ(links.links.size(), 1u);
  EXPECT_EQ(links.links[0].face->name(), "Bob");
}

TEST(FaceLinks, BadOverridesAreClearErrors) {
  Scene scene;
  load(scene, "Group { children [ DEF Talker Face {} DEF Box Transform {} ] }");
  const auto error = [&](FaceLinkOverride o) {
    const std::vector<std::uint32_t> streams{3};
    const std::vector<FaceLinkOverride> overrides{std::move(o)};
    auto links = resolve_face_links(scene.graph, scene.objects, streams, overrides);
    EXPECT_FALSE(links);
    return links ? std::string() : links.error().message;
  };
  EXPECT_EQ(error({"Nobody", 3}), "--link Nobody=3: no node has the DEF name 'Nobody' (the scene's Face is 'Talker')");
  EXPECT_EQ(error({"999", 3}), "--link 999=3: no node has the ID 999 (the scene's Face is 'Talker')");
  EXPECT_EQ(error({"Box", 3}), "--link Box=3: Box is a Transform node, not a Face (the scene's Face is 'Talker')");
  EXPECT_EQ(error({"Talker", 7}), "--link Talker=7: ES 7 is not an FBA stream of the file (FBA streams: 3)");

  const std::vector<std::uint32_t> streams{3, 4};
  const std::vector<FaceLinkOverride> twice{{"Talker", 3}, {"Talker", 4}};
  auto links = resolve_face_links(scene.graph, scene.objects, streams, twice);
  ASSERT_FALSE(links);
  EXPECT_NE(links.error().message.find("already animated by ES 3"), std::string::npos) << links.error().message;
}

TEST(FaceLinks, OverridesParse) {
  auto parsed = parse_face_link("Talker=3");
  ASSERT_TRUE(parsed);
  EXPECT_EQ(*parsed, (FaceLinkOverride{"Talker", 3}));
  EXPECT_EQ(*parse_face_link("12=40"), (FaceLinkOverride{"12", 40}));
  for (const char* bad : {"Talker", "=3", "Talker=", "Talker=x", "Talker=-1", "Talker=3 "}) {
    auto refused = parse_face_link(bad);
    ASSERT_FALSE(refused) << bad;
    EXPECT_NE(refused.error().message.find("expected FACE=ES_ID"), std::string::npos);
  }
}

}  // namespace
}  // namespace m4f::compositor
