// GPAC's own BIFS decoder bug classes, as regression tests on hand-built hostile access units:
//  - gpac/gpac#3324: stack overflow from unbounded recursion between gf_bifs_dec_node and the MF
//    field decoders (BD_DecMFFieldList / BD_DecMFFieldVec) on deeply nested nodes;
//  - gpac/gpac#1970: stack overflow in gf_bifs_dec_proto_list, which recurses into the PROTO list
//    of every PROTO body with no nesting limit; here also overlong PROTO lists and ProtoDelete ID
//    lists, the other ways a PROTO list grows without bound;
//  - gpac/gpac#2058: heap-use-after-free in Q_IsTypeOn, a QuantizationParameter read through the
//    decoder's QP state after its node was freed (its list failed, or it was deleted).
// Each must end in a clean error (code, place, message) or decode as specified, with nothing
// left half-applied; under ASan (make asan-test) nothing may be read after it is freed.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "bifs/decoder/decoder.hpp"
#include "bifs/scene/traverse.hpp"
#include "tests/support/bifs_bits.hpp"

namespace m4f::bifs {
namespace {

using systems::BitWriter;
using systems::Errc;
using test::write_float;
using test::write_scene_replace_header;
using test::write_shape_face_set_coord;
using test::write_top_group_children;
using test::write_list_field;
using test::write_node_header;

constexpr unsigned kSceneReplaceHeader = 2 + 6 + 1;  // code, reserved, USENAMES: then the PROTO list

std::size_t count_of(const std::string& text, const std::string& part) {
  std::size_t count = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + part.size())) ++count;
  return count;
}

// ---- gpac/gpac#3324: node <-> MF field recursion ----

constexpr unsigned kNodeHeader = 1 + 6 + 1;  // USE, SF3DNode code, DEF
constexpr unsigned kListLevel = 1 + 1 + 2 + 1 + kNodeHeader;      // list mode, field, MF header, item, child
constexpr unsigned kVectorLevel = 1 + 1 + 7 + 1 + kNodeHeader;    // list mode, field, vector of 1, child

// SceneReplace of Group { children [ Group { children [ ... ] } ] }, `levels` Groups in all, each
// children field a list (BD_DecMFFieldList) or a one-item vector (BD_DecMFFieldVec).
std::vector<std::uint8_t> nested_groups(std::uint32_t levels, bool vectors) {
  BitWriter out;
  write_scene_replace_header(out);
  out.write(0, 1);  // no PROTOs
  write_node_header(out, "SFTopNode", "Group");
  for (std::uint32_t level = 1; level < levels; ++level) {
    out.write(0, 1);  // list mode
    write_list_field(out, "Group", "children");
    if (vectors) {
      test::write_mf_vector_header(out, 1);
    } else {
      out.write(0b01, 2);  // not reserved, list
      out.write(0, 1);     // an item
    }
    write_node_header(out, "SF3DNode", "Group");
  }
  out.write(0b01, 2);  // the innermost Group: list mode, no field
  for (std::uint32_t level = 1; level < levels; ++level) out.write(vectors ? 0b1 : 0b11, vectors ? 1 : 2);
  out.write(0, 2);  // no ROUTEs, no more commands
  out.align();
  return out.take();
}

systems::od::BifsConfig v1_config(unsigned node_id_bits = 0) {
  systems::od::BifsConfig config;
  config.node_id_bits = node_id_bits;
  return config;
}

// The USE bit of the first Group past the depth limit: the decoder must stop there, reading none
// of the levels below (so a deep input costs no more than a shallow one).
std::uint64_t first_node_past_the_limit(unsigned level_bits, std::uint32_t limit) {
  return kSceneReplaceHeader + 1 + (1 + 3 + 1) + std::uint64_t(limit) * level_bits - kNodeHeader;
}

void expect_depth_limit(bool vectors) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v1_config(), graph, context);
  auto decoded = decoder.decode_access_unit(nested_groups(100'000, vectors), 1);
  ASSERT_FALSE(decoded);
  const systems::Error& error = decoded.error();
  EXPECT_EQ(error.code, Errc::LimitExceeded);
  EXPECT_EQ(error.message, "nodes nested deeper than 256");
  EXPECT_EQ(error.bit_offset, first_node_past_the_limit(vectors ? kVectorLevel : kListLevel, 256));
  EXPECT_EQ(error.context.rfind("BIFS AU 1/command[0]/SceneReplace/Group/children/[0]/Group/", 0), 0u) << error.context;
  EXPECT_EQ(count_of(error.context, "Group/children/[0]"), 256u);
  EXPECT_FALSE(graph.root());  // no half scene
  EXPECT_EQ(graph.node_count(), 0u);
}

TEST(GpacIssue3324, DeepNodeMfRecursionIsLimitExceeded) { expect_depth_limit(false); }

TEST(GpacIssue3324, DeepNodeMfVectorRecursionIsLimitExceeded) { expect_depth_limit(true); }

TEST(GpacIssue3324, NestingAtTheLimitDecodes) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v1_config(), graph, context);
  auto decoded = decoder.decode_access_unit(nested_groups(256, false), 1);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(graph.node_count(), 256u);
  EXPECT_EQ(graph.find_all(test::node_spec("Group").tag).size(), 256u);
}

// The same recursion through SFCommandBuffers: a Conditional whose buffer holds a SceneReplace
// with a Conditional whose buffer holds ..., 8 bytes a level. Applying the AU never decodes the
// buffers; tracing it and describing it (m4face scene --trace, --commands) do, level by level.
// Found while writing these tests: 5000 levels (35 KB) overflowed the stack of --commands, and
// the trace took time cubic in the levels (1.7 KB: 6 s). With `groups`, each Conditional sits
// below that many more Groups.
std::vector<std::uint8_t> nested_command_buffers(std::uint32_t levels, std::uint32_t groups = 0) {
  std::vector<std::uint8_t> frame;
  for (std::uint32_t level = 0; level <= levels; ++level) {
    BitWriter out;  // SceneReplace of Group { children [ Group { ... Conditional { buffer <frame> } ... } ] }
    write_scene_replace_header(out);
    out.write(0, 1);
    write_node_header(out, "SFTopNode", "Group");
    for (std::uint32_t group = 0; group < groups; ++group) {
      out.write(0, 1);
      write_list_field(out, "Group", "children");
      out.write(0b01, 2);
      out.write(0, 1);
      write_node_header(out, "SF3DNode", "Group");
    }
    out.write(0, 1);
    write_list_field(out, "Group", "children");
    out.write(0b01, 2);
    if (level > 0) {
      out.write(0, 1);
      write_node_header(out, "SF3DNode", "Conditional");
      out.write(0, 1);
      write_list_field(out, "Conditional", "buffer");
      // A BufferSize wider than it needs puts the bytes on a byte boundary: copied whole.
      auto bits = unsigned(std::bit_width(frame.size()));
      bits += unsigned(8 - (out.bit_count() + 5 + bits) % 8) % 8;
      out.write(bits, 5);
      out.write(frame.size(), bits);
      out.write_bytes(frame);
      out.write(1, 1);
    }
    for (std::uint32_t group = 0; group <= groups; ++group) out.write(0b11, 2);
    out.write(0, 2);
    out.align();
    frame = out.take();
  }
  return frame;
}

TEST(GpacIssue3324, TracedCommandBufferNestingIsLimitExceeded) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v1_config(), graph, context);
  unsigned deepest = 0;
  std::size_t elements = 0;
  decoder.set_trace([&](const TraceElement& element) {
    deepest = std::max(deepest, element.depth);
    ++elements;
  });
  const auto au = nested_command_buffers(1000);
  auto decoded = decoder.decode_access_unit(au, 1);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(deepest, systems::Limits{}.max_command_buffer_nesting);  // the buffers below are traced as bytes only
  EXPECT_LT(elements, (systems::Limits{}.max_command_buffer_nesting + 1) * au.size() + 1000);
}

// Describes the buffers of the Conditionals of each SceneReplace it is told of, from inside the
// call, as m4face scene --commands does while it writes them.
class NestedBufferSink final : public CommandSink {
 public:
  explicit NestedBufferSink(Decoder& decoder) : decoder_(decoder) {}
  std::uint32_t deepest = 0;
  std::optional<systems::Error> error;

  void scene_replace(const SceneContent& content) override {
    ++nesting_;
    deepest = std::max(deepest, nesting_);
    (void)traverse(content.root, [&](Node& node) {
      if (!error && node.is(test::node_spec("Conditional").tag)) describe(node.get<CommandBuffer>(*node.field_index("buffer")));
      return true;
    });
    --nesting_;
  }
  void describe(const CommandBuffer& buffer) {
    DefTable defs;
    auto described = decoder_.describe_command_buffer(buffer.bytes, defs, {}, false, *this);
    if (!described && !error) error = described.error();
  }
  void node_insert(const Node&, MfPosition, const NodePtr&) override {}
  void indexed_insert(const Node&, std::size_t, MfPosition, const FieldValue&) override {}
  void route_insert(const Route&) override {}
  void node_delete(const Node&, bool) override {}
  void indexed_delete(const Node&, std::size_t, MfPosition) override {}
  void route_delete(std::uint32_t, std::string_view) override {}
  void node_replace(const Node&, const NodePtr&) override {}
  void field_replace(const Node&, std::size_t, const FieldValue&) override {}
  void indexed_replace(const Node&, std::size_t, MfPosition, const FieldValue&) override {}
  void route_replace(const Route&) override {}
  void proto_insert(const std::vector<ProtoPtr>&) override {}
  void proto_delete(const std::vector<std::uint32_t>&) override {}
  void proto_delete_all() override {}
  void global_qp(const NodePtr&) override {}
  void multiple_replace(const Node&, const std::vector<std::pair<std::size_t, FieldValue>>&) override {}
  void multiple_indexed_replace(const Node&, std::size_t, const std::vector<std::pair<std::int32_t, FieldValue>>&) override {}
  void xreplace(const XReplace&) override {}

 private:
  Decoder& decoder_;
  std::uint32_t nesting_ = 0;
};

TEST(GpacIssue3324, DescribedCommandBufferNestingIsLimitExceeded) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v1_config(), graph, context);
  ASSERT_TRUE(decoder.decode_access_unit(nested_command_buffers(5000), 1));
  NestedBufferSink sink(decoder);
  sink.scene_replace(SceneContent{graph.root(), {}, {}, {}, false});
  const std::uint32_t limit = systems::Limits{}.max_command_buffer_nesting;
  EXPECT_EQ(sink.deepest, limit + 1);  // the AU's scene, then `limit` buffers
  ASSERT_TRUE(sink.error);
  EXPECT_EQ(sink.error->code, Errc::LimitExceeded);
  EXPECT_EQ(sink.error->message, "SFCommandBuffers nested deeper than 8");
  EXPECT_EQ(sink.error->bit_offset, 0u);  // the start of the buffer, before any of it is read
  EXPECT_EQ(count_of(sink.error->context, "SFCommandBuffer"), limit + 1);
}

// Each level's Conditional 101 nodes deep: a buffer's nodes count on from its Conditional.
TEST(GpacIssue3324, NodesInNestedCommandBuffersShareTheDepthLimit) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v1_config(), graph, context);
  unsigned deepest = 0;
  decoder.set_trace([&](const TraceElement& element) { deepest = std::max(deepest, element.depth); });
  ASSERT_TRUE(decoder.decode_access_unit(nested_command_buffers(4, 100), 1));
  EXPECT_EQ(deepest, 2u);  // the second buffer's commands stop at depth 256, the third is not reached

  NestedBufferSink sink(decoder);
  sink.scene_replace(SceneContent{graph.root(), {}, {}, {}, false});
  // A buffer described from the graph starts at depth 0 (where its node is, only the caller
  // knows): the AU's scene and two buffers, and the third stops at depth 256.
  EXPECT_EQ(sink.deepest, 3u);
  ASSERT_TRUE(sink.error);
  EXPECT_EQ(sink.error->code, Errc::LimitExceeded);
  EXPECT_EQ(sink.error->message, "nodes nested deeper than 256");
  EXPECT_EQ(count_of(sink.error->context, "SFCommandBuffer"), 3u);
}

// ---- gpac/gpac#1970: PROTO lists ----

systems::od::BifsConfig v2_config(unsigned proto_id_bits) {
  systems::od::BifsConfig config;
  config.version = 2;
  config.proto_id_bits = proto_id_bits;
  return config;
}

constexpr unsigned kProtoIdBits = 1;
constexpr unsigned kProtoOpening = 1 + kProtoIdBits + 1 + 1;  // moreProto, protoID, moreField, externProto

// SceneReplace whose one PROTO has in its body one PROTO, which has one in its body, ... `levels`
// deep, each body then a Group (GPAC's gf_bifs_dec_proto_list recursion); the scene is a Group.
std::vector<std::uint8_t> nested_protos(std::uint32_t levels) {
  BitWriter out;
  write_scene_replace_header(out);
  for (std::uint32_t level = 0; level < levels; ++level) {
    out.write(1, 1);
    out.write(0, kProtoIdBits);
    out.write(0, 1);  // no interface field
    out.write(0, 1);  // a PROTO, not an EXTERNPROTO: its body starts with its PROTO list
  }
  out.write(0, 1);  // the innermost body declares no PROTO
  for (std::uint32_t level = 0; level < levels; ++level) {
    write_node_header(out, "SFWorldNode", "Group");
    out.write(0b01, 2);   // list mode, no field
    out.write(0b0000, 4);  // no more body nodes, no ROUTEs, no quantisation or animation data
    out.write(0, 1);      // the end of the PROTO list holding this PROTO
  }
  write_node_header(out, "SFTopNode", "Group");
  out.write(0b01, 2);
  out.write(0, 2);
  out.align();
  return out.take();
}

TEST(GpacIssue1970, ProtoNestingIsLimitExceeded) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v2_config(kProtoIdBits), graph, context);
  auto decoded = decoder.decode_access_unit(nested_protos(100'000), 1);
  ASSERT_FALSE(decoded);
  const systems::Error& error = decoded.error();
  EXPECT_EQ(error.code, Errc::LimitExceeded);
  EXPECT_EQ(error.message, "PROTOs nested deeper than 64");
  EXPECT_EQ(error.bit_offset, kSceneReplaceHeader + 64 * kProtoOpening + 1);  // just after the 65th moreProto
  EXPECT_EQ(count_of(error.context, "/PROTO Proto0"), 64u) << error.context;
  EXPECT_FALSE(graph.root());
  EXPECT_TRUE(graph.protos().empty());
}

TEST(GpacIssue1970, ProtoNestingAtTheLimitDecodes) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v2_config(kProtoIdBits), graph, context);
  auto decoded = decoder.decode_access_unit(nested_protos(64), 1);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  ASSERT_EQ(graph.protos().size(), 1u);
  EXPECT_EQ(graph.root()->type_name(), "Group");
}

constexpr unsigned kExternProto = 1 + kProtoIdBits + 1 + 1 + 3 + 2;  // ... externProto, empty URL list, no quant/anim

// SceneReplace declaring `count` EXTERNPROTOs with no field and no URL, then a Group.
std::vector<std::uint8_t> extern_protos(std::uint32_t count) {
  BitWriter out;
  write_scene_replace_header(out);
  for (std::uint32_t i = 0; i < count; ++i) {
    out.write(1, 1);
    out.write(i & 1, kProtoIdBits);
    out.write(0, 1);      // no interface field
    out.write(1, 1);      // EXTERNPROTO
    out.write(0b011, 3);  // url: not reserved, a list, empty
    out.write(0b00, 2);   // no quantisation or animation data
  }
  out.write(0, 1);
  write_node_header(out, "SFTopNode", "Group");
  out.write(0b01, 2);
  out.write(0, 2);
  out.align();
  return out.take();
}

TEST(GpacIssue1970, ProtoListOverflowIsLimitExceeded) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v2_config(kProtoIdBits), graph, context);
  auto decoded = decoder.decode_access_unit(extern_protos(100'000), 1);
  ASSERT_FALSE(decoded);
  const systems::Error& error = decoded.error();
  EXPECT_EQ(error.code, Errc::LimitExceeded);
  EXPECT_EQ(error.message, "more than 4096 PROTOs in one list");
  EXPECT_EQ(error.bit_offset, kSceneReplaceHeader + 4096 * kExternProto + 1);
  EXPECT_EQ(error.context, "BIFS AU 1/command[0]/SceneReplace");
  EXPECT_TRUE(graph.protos().empty());
}

constexpr unsigned kProtoDeleteHeader = 2 + 2 + 8 + 1;  // Insert, extended update, ProtoDelete, isList

// ProtoDelete (extended update 1) of `count` PROTO IDs, as a list (moreProto before each ID) or as
// a vector (a count, then the IDs). With 0-bit IDs a vector costs no bits per ID, so its count is
// bounded only by the bits left in the AU: here padded to make room for it.
std::vector<std::uint8_t> proto_delete(std::uint32_t count, bool list, unsigned id_bits) {
  BitWriter out;
  out.write(0, 2);
  out.write(1, 2);
  out.write(1, 8);
  out.write(list ? 1 : 0, 1);
  if (list) {
    for (std::uint32_t i = 0; i < count; ++i) {
      out.write(1, 1);
      out.write(i, id_bits);
    }
    out.write(0, 1);
  } else {
    const auto bits = unsigned(std::bit_width(count));
    out.write(bits, 5);
    out.write(count, bits);
    for (std::uint32_t i = 0; i < count; ++i) out.write(i, id_bits);
    for (std::uint32_t i = 0; i <= count; ++i) out.write(0, 1);  // no more commands, then padding
  }
  out.align();
  return out.take();
}

void expect_proto_id_limit(bool list, std::uint64_t bit_offset) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v2_config(0), graph, context);
  auto decoded = decoder.decode_access_unit(proto_delete(100'000, list, 0), 1);
  ASSERT_FALSE(decoded);
  EXPECT_EQ(decoded.error().code, Errc::LimitExceeded);
  EXPECT_EQ(decoded.error().message, "too many PROTO IDs");
  EXPECT_EQ(decoded.error().bit_offset, bit_offset);
  EXPECT_EQ(decoded.error().context, "BIFS AU 1/command[0]/Insert");
}

TEST(GpacIssue1970, ManyProtoIdsInAListAreLimitExceeded) {
  expect_proto_id_limit(true, kProtoDeleteHeader + 4096 + 1);  // just after the 4097th moreProto
}

TEST(GpacIssue1970, ManyProtoIdsInAVectorAreLimitExceeded) {
  expect_proto_id_limit(false, kProtoDeleteHeader + 5 + 17);  // just after the count
}

TEST(GpacIssue1970, ProtoIdsUpToTheLimitDecode) {
  for (const bool list : {true, false}) {
    SceneGraph graph;
    systems::ParseContext context;
    Decoder decoder(v2_config(0), graph, context);
    auto decoded = decoder.decode_access_unit(proto_delete(4096, list, 0), 1);
    EXPECT_TRUE(decoded) << decoded.error().describe();
  }
}

constexpr unsigned kChainIdBits = 6;

// SceneReplace declaring PROTOs P0, P1, ...: each body a chain of `depth` Groups whose innermost
// holds an instance of the PROTO before it (P0's holds nothing); the scene is an instance of the
// last. Instantiating P(k) expands k bodies, one inside the other, each by a recursive call.
struct ProtoChain {
  std::vector<std::uint8_t> au;
  std::vector<std::uint64_t> starts;  // the bit where each PROTO's declaration starts
};
ProtoChain proto_chain(std::uint32_t protos, std::uint32_t depth) {
  BitWriter out;
  ProtoChain chain;
  const auto body_children = [&] {  // in a PROTO body, a list-mode field is also "not IS"
    out.write(0b000, 3);  // list mode, not the end, not IS
    out.write(test::field_spec("Group", "children").def_id, test::node_spec("Group").def_bits);
    out.write(0b01, 2);
  };
  write_scene_replace_header(out);
  for (std::uint32_t proto = 0; proto < protos; ++proto) {
    chain.starts.push_back(out.bit_count());
    out.write(1, 1);
    out.write(proto, kChainIdBits);
    out.write(0b000, 3);  // no interface field, not EXTERNPROTO, no PROTO in the body
    write_node_header(out, "SFWorldNode", "Group");
    for (std::uint32_t level = 1; level < depth; ++level) {
      body_children();
      out.write(0, 1);
      write_node_header(out, "SF3DNode", "Group");
    }
    body_children();
    if (proto > 0) {
      out.write(0, 1);
      test::write_proto_instance_header(out, "SF3DNode", proto - 1, kChainIdBits);
      out.write(0b01, 2);  // list mode, no field
    }
    out.write(0b11, 2);  // end of the innermost children, of the innermost Group
    for (std::uint32_t level = 1; level < depth; ++level) out.write(0b11, 2);
    out.write(0b0000, 4);
  }
  chain.starts.push_back(out.bit_count());
  out.write(0, 1);
  write_top_group_children(out);
  out.write(0, 1);
  test::write_proto_instance_header(out, "SF3DNode", protos - 1, kChainIdBits);
  out.write(0b01, 2);
  out.write(0b11, 2);
  out.write(0, 2);
  out.align();
  chain.au = out.take();
  return chain;
}

// 64 bodies of 250 Groups are within max_proto_nesting and max_node_depth each, but expanded one
// inside the other they recursed 16,000 calls deep: a stack overflow (found while writing these
// tests). The expanded depth is bounded as a whole, so P2 (three bodies, 750 deep) is refused.
TEST(GpacIssue1970, NestedInstanceExpansionIsLimitExceeded) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v2_config(kChainIdBits), graph, context);
  const ProtoChain chain = proto_chain(64, 250);
  auto decoded = decoder.decode_access_unit(chain.au, 1);
  ASSERT_FALSE(decoded);
  const systems::Error& error = decoded.error();
  EXPECT_EQ(error.code, Errc::LimitExceeded);
  EXPECT_EQ(error.message, "PROTO body deeper than 256 nodes");
  EXPECT_GT(error.bit_offset, chain.starts[2]);  // located in P2's body
  EXPECT_LT(error.bit_offset, chain.starts[3]);
  EXPECT_EQ(error.context.rfind("BIFS AU 1/command[0]/SceneReplace/PROTO Proto2/Group/", 0), 0u) << error.context;
  EXPECT_FALSE(graph.root());
}

TEST(GpacIssue1970, NestedInstanceExpansionWithinTheLimitDecodes) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v2_config(kChainIdBits), graph, context);
  auto decoded = decoder.decode_access_unit(proto_chain(4, 60).au, 1);  // 4 bodies and 3 instances: 243 deep
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(graph.protos().size(), 4u);
  std::uint32_t deepest = 0, depth = 0;
  struct Depth final : Visitor {
    std::uint32_t& depth;
    std::uint32_t& deepest;
    Depth(std::uint32_t& d, std::uint32_t& m) : depth(d), deepest(m) {}
    bool enter(Node&) override {
      deepest = std::max(deepest, ++depth);
      return true;
    }
    void leave(Node&) override { --depth; }
  } visitor(depth, deepest);
  ASSERT_TRUE(traverse(graph.root(), visitor));
  EXPECT_EQ(deepest, 1 + 4 * 60 + 4);  // the root Group, the bodies, the four instances
}

// The same class for ROUTE lists (found while writing these tests): a ROUTE between two fields of
// a node with one IN and one OUT field, node IDs on 0 bits, is 1 bit in a vector, so 1 MB of
// BIFS made 8 million routes (726 MB).
std::vector<std::uint8_t> routes_scene(std::uint32_t count) {
  BitWriter out;  // Group { children [ Shape { geometry IndexedFaceSet { coord DEF C Coordinate {} } } ] }
  write_scene_replace_header(out);
  out.write(0, 1);
  write_top_group_children(out);
  out.write(0, 1);
  write_shape_face_set_coord(out);
  write_node_header(out, "SFCoordinateNode", "Coordinate", 1, 0);
  out.write(0b01, 2);
  out.write(0b1111, 4);  // end of IndexedFaceSet, Shape, children, Group
  out.write(0b10, 2);    // ROUTEs, as a vector
  const auto bits = unsigned(std::bit_width(count));
  out.write(bits, 5);
  out.write(count, bits);
  for (std::uint32_t i = 0; i < count; ++i) out.write(0, 1);  // not DEF; C.point to C.point
  out.write(0, 1);
  out.align();
  return out.take();
}

TEST(GpacIssue1970, RouteListOverflowStaysBounded) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v1_config(), graph, context);
  // The million 1-bit ROUTEs are one path: redundant routing is ignored (VRML97 §4.10.2), so
  // memory stays flat; distinct routes would stop at Limits::max_route_count.
  auto decoded = decoder.decode_access_unit(routes_scene(1'000'000), 1);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(graph.routes().size(), 1u);
  // The same path inserted again is no new route either.
  BitWriter out;
  out.write(0b0011, 4);
  out.write(0b00, 2);  // not DEF, C.point to C.point; no more commands
  decoded = decoder.decode_access_unit([&] { out.align(); return out.take(); }(), 2);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(graph.routes().size(), 1u);
}

// ---- PROTO expansion ("billion laughs"; found with these tests) ----

constexpr unsigned kBombIdBits = 4;

// SceneReplace declaring P0 [] { Group {} } and P(k) [] { Group { children [ P(k-1) x copies ] } },
// the scene Group { children [ P(last) x scene_copies ] }. As tests/corrupt/make_corrupt_files.py
// writes bifs-proto-expansion-bomb.mp4.
struct ProtoBomb {
  std::vector<std::uint8_t> au;
  std::vector<std::vector<std::uint64_t>> after_ids;  // per PROTO, then the scene: after each instance's protoID
};
ProtoBomb proto_bomb(std::uint32_t protos, std::uint32_t copies, std::uint32_t scene_copies) {
  BitWriter out;
  ProtoBomb bomb;
  const auto instances = [&](std::uint32_t proto, std::uint32_t count) {
    bomb.after_ids.emplace_back();
    for (std::uint32_t copy = 0; copy < count; ++copy) {
      out.write(0, 1);
      test::write_proto_instance_header(out, "SF3DNode", proto, kBombIdBits);
      bomb.after_ids.back().push_back(out.bit_count() - 1);  // before the instance's DEF bit
      out.write(0b01, 2);  // list mode, no field
    }
  };
  write_scene_replace_header(out);
  for (std::uint32_t proto = 0; proto < protos; ++proto) {
    out.write(1, 1);
    out.write(proto, kBombIdBits);
    out.write(0b000, 3);  // no interface field, not EXTERNPROTO, no PROTO in the body
    write_node_header(out, "SFWorldNode", "Group");
    out.write(0, 1);  // list mode
    if (proto > 0) {
      out.write(0b00, 2);  // not the end, not IS
      out.write(test::field_spec("Group", "children").def_id, test::node_spec("Group").def_bits);
      out.write(0b01, 2);
      instances(proto - 1, copies);
      out.write(1, 1);
    } else {
      bomb.after_ids.emplace_back();
    }
    out.write(1, 1);
    out.write(0b0000, 4);  // no more body nodes, no ROUTEs, no quantisation or animation data
  }
  out.write(0, 1);
  write_top_group_children(out);
  instances(protos - 1, scene_copies);
  out.write(0b11, 2);
  out.write(0, 2);
  out.align();
  bomb.au = out.take();
  return bomb;
}

// The nodes an instance of P(k) makes: itself, its Group, `copies` instances of P(k-1).
std::uint64_t bomb_instance_nodes(std::uint32_t k, std::uint32_t copies) {
  return k == 0 ? 2 : 2 + copies * bomb_instance_nodes(k - 1, copies);
}

// Ten PROTOs of eight instances each (202 bytes) asked for 8^9 bodies: the decoder made 10
// million nodes (3 GB) before max_node_count stopped it, after 89 s (Debug). Instances are
// counted before they are made, so it stops at the first one past max_proto_instance_nodes:
// P0..P5's bodies hold 85,584 nodes, and P6's first instance of P5 would add 74,898.
TEST(ProtoExpansion, BombIsLimitExceededBeforeItsNodesAreMade) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v2_config(kBombIdBits), graph, context);
  const ProtoBomb bomb = proto_bomb(10, 8, 1);
  auto decoded = decoder.decode_access_unit(bomb.au, 1);
  ASSERT_FALSE(decoded);
  const systems::Error& error = decoded.error();
  std::uint64_t held = 0;
  for (std::uint32_t k = 1; k <= 5; ++k) held += 8 * bomb_instance_nodes(k - 1, 8);
  ASSERT_EQ(held, 85'584u);
  EXPECT_EQ(error.code, Errc::LimitExceeded);
  EXPECT_EQ(error.message, fmt::format("an instance of PROTO Proto5 makes 74898 nodes: PROTO instances would hold {}, "
                                       "more than {}", held + 74'898, systems::Limits{}.max_proto_instance_nodes));
  EXPECT_EQ(error.bit_offset, bomb.after_ids[6][0]);
  EXPECT_EQ(error.context, "BIFS AU 1/command[0]/SceneReplace/PROTO Proto6/Group/children/[0]/Proto5");
  EXPECT_EQ(graph.nodes_created(), held + 7);  // and the Groups of the seven bodies decoded
  EXPECT_FALSE(graph.root());
  EXPECT_EQ(graph.node_count(), 0u);
}

// Below the budget the same PROTOs decode: P0..P4 and an instance of P4 in the scene.
TEST(ProtoExpansion, InstancesWithinTheBudgetDecode) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v2_config(kBombIdBits), graph, context);
  auto decoded = decoder.decode_access_unit(proto_bomb(5, 8, 1).au, 1);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  std::uint64_t bodies = 0;
  for (std::uint32_t k = 1; k <= 4; ++k) bodies += 8 * bomb_instance_nodes(k - 1, 8);
  EXPECT_EQ(graph.node_count(), 1 + 5 + bodies + bomb_instance_nodes(4, 8));  // scene Group, body Groups, instances
  EXPECT_EQ(graph.find_all(test::node_spec("Group").tag).size(), 1 + bomb_instance_nodes(4, 8) / 2);
}

// Many instances of a PROTO within the budget: the budget is what all live instances hold.
TEST(ProtoExpansion, ManyInstancesInTheSceneAreLimitExceeded) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v2_config(kBombIdBits), graph, context);
  const ProtoBomb bomb = proto_bomb(5, 8, 1000);
  auto decoded = decoder.decode_access_unit(bomb.au, 1);
  ASSERT_FALSE(decoded);
  // 10,688 nodes in the bodies, 9,362 an instance: the tenth is refused.
  EXPECT_EQ(decoded.error().code, Errc::LimitExceeded);
  EXPECT_EQ(decoded.error().bit_offset, bomb.after_ids[5][9]);
  EXPECT_EQ(decoded.error().context, "BIFS AU 1/command[0]/SceneReplace/Group/children/[9]/Proto4");
  EXPECT_EQ(graph.node_count(), 0u);
}

// ---- gpac/gpac#2058: quantizer state after its node is gone ----

constexpr unsigned kNodeIdBits = 2;
constexpr std::uint32_t kTransformId = 1, kQpId = 2, kOtherQpId = 3;
constexpr unsigned kQpBits = 2;

// SceneReplace of Group { children [ DEF T Transform {} ] } (T = node ID 1).
std::vector<std::uint8_t> transform_scene() {
  BitWriter out;
  write_scene_replace_header(out);
  out.write(0, 1);
  write_top_group_children(out);
  out.write(0, 1);
  write_node_header(out, "SF3DNode", "Transform", kTransformId, kNodeIdBits);
  out.write(0b01, 2);  // list mode, no field
  out.write(0b11, 2);  // end of children, of Group
  out.write(0, 2);
  out.align();
  return out.take();
}

// GlobalQuantizer (extended update 5) of a DEF'd QuantizationParameter quantising positions in
// [-1, 1] on `bits` bits.
void write_global_quantizer(BitWriter& out, std::uint32_t id, unsigned bits) {
  out.write(0, 2);
  out.write(1, 2);
  out.write(5, 8);
  test::write_position_qp(out, "SFWorldNode", 1.0f, bits, id, kNodeIdBits);
}

void write_node_delete(BitWriter& out, std::uint32_t id) {
  out.write(1, 2);
  out.write(0, 2);
  out.write(id - 1, kNodeIdBits);
}

// FieldReplace of T.translation, quantised (q on kQpBits bits each) or as 32-bit floats.
void write_translation_replace(BitWriter& out) {
  out.write(2, 2);
  out.write(1, 2);
  out.write(kTransformId - 1, kNodeIdBits);
  test::write_in_field(out, "Transform", "translation");
}
void write_quantized_translation(BitWriter& out, std::array<std::uint32_t, 3> q) {
  write_translation_replace(out);
  for (const std::uint32_t component : q) out.write(component, kQpBits);
}
void write_float_translation(BitWriter& out, Vec3f value) {
  write_translation_replace(out);
  for (const float component : {value.x, value.y, value.z}) write_float(out, component);
}

Vec3f dequantized(std::array<std::uint32_t, 3> q) {
  return {inverse_quantize(-1, 1, kQpBits, q[0]), inverse_quantize(-1, 1, kQpBits, q[1]), inverse_quantize(-1, 1, kQpBits, q[2])};
}

std::vector<std::uint8_t> end_frame(BitWriter& out) {
  out.write(0, 1);  // no more commands
  out.align();
  return out.take();
}

Vec3f translation(const SceneGraph& graph) {
  const NodePtr transform = graph.find_by_id(kTransformId);
  if (!transform) {
    ADD_FAILURE() << "no node " << kTransformId;
    return {};
  }
  return *transform->get_if<Vec3f>("translation");
}

// The GlobalQuantizer's node is deleted in the AU that installs it; the decoder keeps that QP
// (it holds the node, as GPAC's scene graph registers global_qp) for the rest of the AU, the next
// AUs and the next scene, and reads it from its own reference, not from the graph.
TEST(GpacIssue2058, QuantizerOutlivesItsNode) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v1_config(kNodeIdBits), graph, context);
  ASSERT_TRUE(decoder.decode_access_unit(transform_scene(), 1));

  BitWriter out;
  write_global_quantizer(out, kQpId, kQpBits);
  out.write(1, 1);
  write_node_delete(out, kQpId);
  out.write(1, 1);
  write_quantized_translation(out, {0, 3, 1});
  auto decoded = decoder.decode_access_unit(end_frame(out), 2);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_FALSE(graph.find_by_id(kQpId));
  EXPECT_EQ(translation(graph), dequantized({0, 3, 1}));

  write_quantized_translation(out, {3, 0, 2});
  decoded = decoder.decode_access_unit(end_frame(out), 3);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(translation(graph), dequantized({3, 0, 2}));

  ASSERT_TRUE(decoder.decode_access_unit(transform_scene(), 4));  // a new scene keeps it (GPAC's gf_sg_reset)
  write_quantized_translation(out, {1, 2, 3});
  decoded = decoder.decode_access_unit(end_frame(out), 5);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(translation(graph), dequantized({1, 2, 3}));
}

// NodeReplace of the GlobalQuantizer's node: the GlobalQuantizer is the node it decoded, so the
// replaced one keeps quantising, and stays alive for it.
TEST(GpacIssue2058, QuantizerOutlivesItsReplacement) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v1_config(kNodeIdBits), graph, context);
  ASSERT_TRUE(decoder.decode_access_unit(transform_scene(), 1));
  BitWriter out;
  write_global_quantizer(out, kQpId, kQpBits);
  out.write(1, 1);
  out.write(2, 2);  // NodeReplace of the QP by a 16-bit one, DEF'd under another ID
  out.write(0, 2);
  out.write(kQpId - 1, kNodeIdBits);
  test::write_position_qp(out, "SFWorldNode", 1.0f, 16, kOtherQpId, kNodeIdBits, true);
  out.write(1, 1);
  write_quantized_translation(out, {2, 1, 0});
  auto decoded = decoder.decode_access_unit(end_frame(out), 2);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_FALSE(graph.find_by_id(kQpId));
  EXPECT_FALSE(graph.find_by_id(kOtherQpId));  // no parent holds the new QP, so it is gone too
  EXPECT_EQ(translation(graph), dequantized({2, 1, 0}));
}

// docs/DECISIONS.md D12: a MultipleReplace of the GlobalQuantizer's node (the one command that
// can reach a QP's fields, which have DEF ids only) quantises the next command of the same AU, as
// in GPAC, where the QP in use is the node itself; before, only the next AU saw it.
TEST(GlobalQuantizer, AnEditAppliesFromTheNextCommand) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v1_config(kNodeIdBits), graph, context);
  ASSERT_TRUE(decoder.decode_access_unit(transform_scene(), 1));
  constexpr unsigned kEditedBits = 3;
  const auto translation_on = [](BitWriter& out, std::array<std::uint32_t, 3> q) {
    write_translation_replace(out);
    for (const std::uint32_t component : q) out.write(component, kEditedBits);
  };
  const auto dequantized_on = [](std::array<std::uint32_t, 3> q) {
    return Vec3f{inverse_quantize(-1, 1, kEditedBits, q[0]), inverse_quantize(-1, 1, kEditedBits, q[1]),
                 inverse_quantize(-1, 1, kEditedBits, q[2])};
  };

  BitWriter out;
  write_global_quantizer(out, kQpId, kQpBits);
  out.write(1, 1);
  out.write(0, 2);  // Insert, an extended update: MultipleReplace of Q
  out.write(1, 2);
  out.write(4, 8);
  out.write(kQpId - 1, kNodeIdBits);
  out.write(0, 1);  // list mode
  write_list_field(out, "QuantizationParameter", "position3DNbBits");
  out.write(kEditedBits, test::field_spec("QuantizationParameter", "position3DNbBits").quant13_bits);
  out.write(1, 1);
  out.write(1, 1);
  translation_on(out, {7, 0, 5});
  auto decoded = decoder.decode_access_unit(end_frame(out), 2);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(*graph.find_by_id(kQpId)->get_if<std::int32_t>("position3DNbBits"), std::int32_t(kEditedBits));
  EXPECT_EQ(translation(graph), dequantized_on({7, 0, 5}));

  translation_on(out, {1, 6, 2});  // and the next AUs
  decoded = decoder.decode_access_unit(end_frame(out), 3);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(translation(graph), dequantized_on({1, 6, 2}));
}

// A QP whose list fails to decode is dropped with the list; neither a later AU, nor a sibling
// after an inner list that held a QP, may be decoded with it (GPAC's stale ActiveQP).
TEST(GpacIssue2058, QuantizerOfAFailedListIsNotUsedLater) {
  SceneGraph graph;
  systems::ParseContext context;
  Decoder decoder(v1_config(kNodeIdBits), graph, context);

  BitWriter out;  // Group { children [ QP { 2 bits } Transform { <DEF field 7, which it has not> } ] }
  write_scene_replace_header(out);
  out.write(0, 1);
  write_top_group_children(out);
  out.write(0, 1);
  test::write_position_qp(out, "SF3DNode", 1.0f, kQpBits);
  out.write(0, 1);
  write_node_header(out, "SF3DNode", "Transform");
  out.write(0, 1);
  out.write(0, 1);
  out.write(7, test::node_spec("Transform").def_bits);
  auto decoded = decoder.decode_access_unit(end_frame(out), 1);
  ASSERT_FALSE(decoded);
  EXPECT_EQ(decoded.error().code, Errc::Invalid);
  EXPECT_EQ(decoded.error().message, "Transform has no field with DEF id 7");
  EXPECT_FALSE(graph.root());

  // Group { children [ Group { children [ QP { 2 bits } ] } DEF T Transform { translation 1.5 2.5 3.5 } ] }
  write_scene_replace_header(out);
  out.write(0, 1);
  write_top_group_children(out);
  out.write(0, 1);
  write_node_header(out, "SF3DNode", "Group");
  out.write(0, 1);
  write_list_field(out, "Group", "children");
  out.write(0b01, 2);
  out.write(0, 1);
  test::write_position_qp(out, "SF3DNode", 1.0f, kQpBits);
  out.write(0b11, 2);  // end of the inner children, of the inner Group
  out.write(0, 1);
  write_node_header(out, "SF3DNode", "Transform", kTransformId, kNodeIdBits);
  out.write(0, 1);
  write_list_field(out, "Transform", "translation");
  for (const float component : {1.5f, 2.5f, 3.5f}) write_float(out, component);
  out.write(0b1, 1);   // end of Transform
  out.write(0b11, 2);  // end of children, of Group
  out.write(0, 1);     // no ROUTEs
  decoded = decoder.decode_access_unit(end_frame(out), 2);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(translation(graph), (Vec3f{1.5f, 2.5f, 3.5f}));

  write_float_translation(out, {4.5f, 5.5f, 6.5f});
  decoded = decoder.decode_access_unit(end_frame(out), 3);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(translation(graph), (Vec3f{4.5f, 5.5f, 6.5f}));
}

}  // namespace
}  // namespace m4f::bifs
