// The BIFS command decoder on hand-derived access units (../shared/spec/data/bifs/
// worked_example_bits.txt, bifs.md §11) and on malformed ones.
#include <gtest/gtest.h>

#include "bifs/decoder/decoder.hpp"

namespace m4f::bifs {
namespace {

systems::od::BifsConfig face_config() {
  systems::od::BifsConfig config;
  config.version = 1;
  config.node_id_bits = 1;
  config.is_command_stream = true;
  return config;
}

void expect_face_scene(const SceneGraph& graph) {
  ASSERT_TRUE(graph.root());
  EXPECT_EQ(graph.root()->type_name(), "Group");
  const auto& children = graph.root()->get<std::vector<NodePtr>>(*graph.root()->field_index("children"));
  ASSERT_EQ(children.size(), 1u);
  EXPECT_EQ(children[0]->type_name(), "Face");
  const auto* fap = children[0]->get_if<NodePtr>("fap");
  ASSERT_TRUE(fap && *fap);
  EXPECT_EQ(*(*fap)->get_if<std::int32_t>("open_jaw"), 100);
  EXPECT_TRUE(is_unset_fap(*(*fap)->get_if<std::int32_t>("thrust_jaw")));
}

TEST(BifsDecoder, WorkedExampleInMaskMode) {
  const std::vector<std::uint8_t> au = {0xC0, 0x05, 0xA1, 0xCD, 0x00, 0x80, 0x00, 0x00, 0x19, 0x21, 0x00};
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(face_config(), graph, context);
  auto decoded = decoder.decode_access_unit(au, 1);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  expect_face_scene(graph);
}

TEST(BifsDecoder, WorkedExampleInListMode) {
  const std::vector<std::uint8_t> au = {0xC0, 0x05, 0xA1, 0xC0, 0x20, 0x10, 0x00, 0x00, 0x03, 0x27, 0x00};
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(face_config(), graph, context);
  auto decoded = decoder.decode_access_unit(au, 1);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  expect_face_scene(graph);
}

TEST(BifsDecoder, TraceNamesEveryElement) {
  const std::vector<std::uint8_t> au = {0xC0, 0x05, 0xA1, 0xCD, 0x00, 0x80, 0x00, 0x00, 0x19, 0x21, 0x00};
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(face_config(), graph, context);
  std::vector<TraceElement> trace;
  decoder.set_trace([&](const TraceElement& element) { trace.push_back(element); });
  ASSERT_TRUE(decoder.decode_access_unit(au, 1));
  ASSERT_GE(trace.size(), 3u);
  EXPECT_EQ(trace[0].element, "SceneReplace");  // codes are named by what they select, as GPAC does
  EXPECT_EQ(trace[0].value, 3);
  EXPECT_EQ(trace[0].width, 2u);
  std::uint64_t bits = 0;
  for (const auto& element : trace) bits += element.width;
  EXPECT_EQ(bits, 82u);  // every bit of the 82-bit frame is accounted for
}

TEST(BifsDecoder, TruncatedFrameIsOneClearError) {
  const std::vector<std::uint8_t> au = {0xC0, 0x05, 0xA1, 0xCD, 0x00};
  SceneGraph graph;
  systems::ParseContext context({}, systems::Strictness::Normal, "x.mp4");
  Decoder decoder(face_config(), graph, context);
  auto decoded = decoder.decode_access_unit(au, 3, 8 * 100);
  ASSERT_FALSE(decoded);
  EXPECT_EQ(decoded.error().code, systems::Errc::Truncated);
  EXPECT_NE(decoded.error().describe().find("BIFS AU 3/command[0]/SceneReplace/Group/children/[0]/Face"), std::string::npos)
      << decoded.error().describe();
  EXPECT_FALSE(graph.root());  // the scene is not replaced by half a scene
}

TEST(BifsDecoder, UseOfAnUnknownNodeIsInvalid) {
  // NodeDelete of ID 2 with nodeIDbits 1: Delete (01), type 0 (00), id-1 = 1, continue 0.
  const std::vector<std::uint8_t> au = {0b0100'0100};
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(face_config(), graph, context);
  auto decoded = decoder.decode_access_unit(au, 1);
  ASSERT_FALSE(decoded);
  EXPECT_EQ(decoded.error().code, systems::Errc::Invalid);
}

TEST(BifsDecoder, NestingBeyondTheLimit) {
  const std::vector<std::uint8_t> au = {0xC0, 0x05, 0xA1, 0xCD, 0x00, 0x80, 0x00, 0x00, 0x19, 0x21, 0x00};
  systems::Limits limits;
  limits.max_node_depth = 2;
  SceneGraph graph(limits);
  systems::ParseContext context(limits);
  Decoder decoder(face_config(), graph, context);
  auto decoded = decoder.decode_access_unit(au, 1);
  ASSERT_FALSE(decoded);
  EXPECT_EQ(decoded.error().code, systems::Errc::LimitExceeded);
}

}  // namespace
}  // namespace m4f::bifs
