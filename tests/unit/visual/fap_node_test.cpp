// FapFrame ⇄ BIFS FAP node (visual/face/fap_node.hpp): the field mapping, +I as Unset, the
// Viseme and Expression children, reserved selects, and writes that touch only changed fields.
#include <gtest/gtest.h>

#include <vector>

#include "bifs/scene/scene_graph.hpp"
#include "visual/face/fap_node.hpp"

namespace m4f::visual::face {
namespace {

using bifs::NodePtr;

NodePtr make(bifs::SceneGraph& graph, std::string_view type) {
  auto node = graph.create_node(type);
  EXPECT_TRUE(node) << node.error().describe();
  return *node;
}

// A scene whose root holds a Face with a fresh FAP node; returns the FAP node.
NodePtr fap_in_scene(bifs::SceneGraph& graph) {
  const NodePtr fap = make(graph, "FAP");
  const NodePtr face = make(graph, "Face");
  EXPECT_TRUE(face->set(*face->field_index("fap"), fap));
  bifs::SceneContent content;
  content.root = face;
  EXPECT_TRUE(graph.replace_scene(std::move(content)));
  return fap;
}

TEST(FapNode, FieldKHoldsFapKPlusOneUnderItsBifsName) {
  bifs::SceneGraph graph;
  const NodePtr fap = make(graph, "FAP");
  ASSERT_EQ(fap->field_count(), std::size_t(kFapCount));
  for (int number = 1; number <= kFapCount; ++number)
    EXPECT_EQ(fap->field_info(std::size_t(number - 1)).name, kFapTable[std::size_t(number - 1)].bifs_name) << "FAP " << number;
}

TEST(FapNode, AFreshNodeIsAllUnsetAndValuesAreSet) {
  bifs::SceneGraph graph;
  const NodePtr fap = make(graph, "FAP");
  EXPECT_EQ(read_fap_node(*fap).count(FapState::Unset), kFapCount);

  ASSERT_TRUE(fap->set(*fap->field_index("open_jaw"), std::int32_t{120}));
  ASSERT_TRUE(fap->set(*fap->field_index("pull_r_ear"), std::int32_t{-7}));
  ASSERT_TRUE(fap->set(*fap->field_index("head_yaw"), std::int32_t{0}));
  const FapFrame frame = read_fap_node(*fap);
  EXPECT_EQ(frame.state(3), FapState::Set);
  EXPECT_EQ(frame.value(3), 120);
  EXPECT_EQ(frame.state(68), FapState::Set);
  EXPECT_EQ(frame.value(68), -7);
  EXPECT_EQ(frame.state(49), FapState::Set);  // head_yaw: 0 is a value, +I is "not set"
  EXPECT_EQ(frame.count(FapState::Set), 3);
  EXPECT_EQ(frame.state(1), FapState::Unset);
  EXPECT_EQ(frame.state(2), FapState::Unset);
}

TEST(FapNode, RoundTripWithVisemeAndExpression) {
  bifs::SceneGraph graph;
  const NodePtr fap = fap_in_scene(graph);
  FapFrame frame;
  for (int number = kFirstLowLevelFap; number <= kFapCount; number += 5) frame.set_value(number, number * 11 - 300);
  frame.set_value(4, 9, FapState::Retained);
  frame.set_value(5, -9, FapState::Interpolated);
  frame.set_viseme({3, 14, 40, true});
  frame.set_expression({6, 63, 2, 1, true, false});

  auto changed = write_fap_node(graph, *fap, frame);
  ASSERT_TRUE(changed) << changed.error().describe();
  EXPECT_GT(*changed, 0u);
  const auto* viseme = std::get_if<NodePtr>(&fap->value(0));
  ASSERT_TRUE(viseme != nullptr && *viseme);
  EXPECT_EQ((*viseme)->type_name(), "Viseme");
  EXPECT_EQ(*(*viseme)->get_if<std::int32_t>("viseme_select2"), 14);
  EXPECT_EQ(*(*viseme)->get_if<bool>("viseme_def"), true);

  std::vector<std::string> warnings;
  const FapFrame back = read_fap_node(*fap, &warnings);
  EXPECT_TRUE(warnings.empty());
  for (int number = 1; number <= kFapCount; ++number) {
    // Retained and Interpolated values are written as values and read back as Set.
    const FapState expected = frame.state(number) == FapState::Unset ? FapState::Unset : FapState::Set;
    EXPECT_EQ(back.state(number), expected) << "FAP " << number;
    if (number >= kFirstLowLevelFap) {
      EXPECT_EQ(back.value(number), frame.value(number)) << "FAP " << number;
    }
  }
  EXPECT_EQ(back.viseme(), frame.viseme());
  EXPECT_EQ(back.expression(), frame.expression());
}

TEST(FapNode, UnsetFapsBecomePlusInfinityAndDropTheChildren) {
  bifs::SceneGraph graph;
  const NodePtr fap = fap_in_scene(graph);
  FapFrame first;
  first.set_value(3, 50);
  first.set_viseme({1, 2, 3, false});
  first.set_expression({1, 10, 0, 0, false, false});
  ASSERT_TRUE(write_fap_node(graph, *fap, first));

  const FapFrame unset;  // every FAP Unset
  ASSERT_TRUE(write_fap_node(graph, *fap, unset));
  EXPECT_EQ(*fap->get_if<std::int32_t>("open_jaw"), bifs::kUnsetInt32);
  EXPECT_EQ(*fap->get_if<NodePtr>("viseme"), nullptr);
  EXPECT_EQ(*fap->get_if<NodePtr>("expression"), nullptr);
  EXPECT_EQ(read_fap_node(*fap).count(FapState::Unset), kFapCount);
}

TEST(FapNode, AnEqualFrameWritesNothingAndAChangeOnlyItsFields) {
  bifs::SceneGraph graph;
  const NodePtr fap = fap_in_scene(graph);
  FapFrame frame;
  frame.set_value(3, 50);
  frame.set_value(19, -4);
  frame.set_viseme({1, 2, 3, false});
  ASSERT_TRUE(write_fap_node(graph, *fap, frame));

  std::vector<std::pair<std::string, std::string>> seen;
  graph.observe([&](bifs::Node& node, std::size_t field) {
    seen.emplace_back(std::string(node.type_name()), std::string(node.field_info(field).name));
  });
  auto changed = write_fap_node(graph, *fap, frame);
  ASSERT_TRUE(changed);
  EXPECT_EQ(*changed, 0u);
  EXPECT_TRUE(seen.empty());

  frame.set_value(19, -5);
  frame.set_viseme({1, 2, 4, false});
  changed = write_fap_node(graph, *fap, frame);
  ASSERT_TRUE(changed);
  EXPECT_EQ(*changed, 2u);
  const std::vector<std::pair<std::string, std::string>> expected{{"FAP", "close_t_l_eyelid"}, {"Viseme", "viseme_blend"}};
  EXPECT_EQ(seen, expected);
}

TEST(FapNode, AnExistingVisemeNodeIsUpdatedInPlace) {
  bifs::SceneGraph graph;
  const NodePtr fap = fap_in_scene(graph);
  const NodePtr viseme = make(graph, "Viseme");
  ASSERT_TRUE(graph.set_field(*fap, "viseme", viseme));
  FapFrame frame;
  frame.set_viseme({7, 8, 9, false});
  ASSERT_TRUE(write_fap_node(graph, *fap, frame));
  EXPECT_EQ(*fap->get_if<NodePtr>("viseme"), viseme);
  EXPECT_EQ(*viseme->get_if<std::int32_t>("viseme_select1"), 7);
}

TEST(FapNode, ReservedSelectsAreReadAsNeutralWithAWarning) {
  bifs::SceneGraph graph;
  const NodePtr fap = make(graph, "FAP");
  const NodePtr viseme = make(graph, "Viseme");
  ASSERT_TRUE(viseme->set(*viseme->field_index("viseme_select1"), std::int32_t{15}));  // 15..31 reserved
  ASSERT_TRUE(viseme->set(*viseme->field_index("viseme_select2"), std::int32_t{14}));
  ASSERT_TRUE(viseme->set(*viseme->field_index("viseme_blend"), std::int32_t{70}));
  const NodePtr expression = make(graph, "Expression");
  ASSERT_TRUE(expression->set(*expression->field_index("expression_select1"), std::int32_t{6}));
  ASSERT_TRUE(expression->set(*expression->field_index("expression_select2"), std::int32_t{7}));  // 7..31 reserved
  ASSERT_TRUE(fap->set(0, viseme));
  ASSERT_TRUE(fap->set(1, expression));

  std::vector<std::string> warnings;
  const FapFrame frame = read_fap_node(*fap, &warnings);
  EXPECT_EQ(frame.state(1), FapState::Set);
  EXPECT_EQ(frame.viseme().select1, 0);
  EXPECT_EQ(frame.viseme().select2, 14);
  EXPECT_EQ(frame.viseme().blend, 63);  // clamped
  EXPECT_EQ(frame.expression().select1, 6);
  EXPECT_EQ(frame.expression().select2, 0);
  ASSERT_EQ(warnings.size(), 3u);
  EXPECT_NE(warnings[0].find("viseme_select1 15 is reserved"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find("viseme_blend 70"), std::string::npos) << warnings[1];
  EXPECT_NE(warnings[2].find("expression_select2 7 is reserved"), std::string::npos) << warnings[2];
  EXPECT_EQ(read_fap_node(*fap).viseme(), frame.viseme());  // no list: the same values, quietly
}

TEST(FapNode, OtherNodesAreRefused) {
  bifs::SceneGraph graph;
  const NodePtr face = make(graph, "Face");
  std::vector<std::string> warnings;
  EXPECT_EQ(read_fap_node(*face, &warnings).count(FapState::Unset), kFapCount);
  EXPECT_EQ(warnings.size(), 1u);
  auto written = write_fap_node(graph, *face, FapFrame{});
  ASSERT_FALSE(written);
  EXPECT_EQ(written.error().code, systems::Errc::Invalid);
}

}  // namespace
}  // namespace m4f::visual::face
