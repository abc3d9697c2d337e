// The BT text writer: scene graphs, nodes, field values, ROUTEs, PROTO declarations and BIFS
// commands as BT text, in GPAC's dump conventions, so `m4face scene` output compares token for
// token with `MP4Box -bt` (dump.bt in the corpus).
//
// Source: GPAC's BT dumper, gpac/gpac:src/scene_manager/scene_dump.c at d34570e3 (the commit
// that wrote the corpus), and its default test gf_sg_vrml_field_equal
// (src/scenegraph/vrml_tools.c), read for behaviour; checked against the corpus dumps
// (../shared/fixtures/bifs/*/dump.bt). Confidence [high] for everything the corpus shows; the
// rest follows the GPAC source. bifs/text/BT_CONVENTIONS.md lists the conventions found.
//
// The writer is stateful like GPAC's dumper: the first time a DEF'd node is written it is written
// in full as `DEF name Type { … }`, every later time (in the same writer, across the scene and all
// later commands) as `USE name`. One writer should therefore print one whole dump.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include "bifs/scene/field_value.hpp"
#include "bifs/scene/node.hpp"
#include "bifs/scene/scene_graph.hpp"

namespace m4f::bifs {

class BtWriter;

struct BtWriterOptions {
  char indent_char = ' ';  // GPAC's BT dumps indent one space per level
  // Prints the commands of an SFCommandBuffer (Conditional.buffer) at writer.indent(), one
  // command per line, through the command methods below. The scene graph keeps buffers as coded
  // bytes, so only the caller (who has a decoder) can do it. Without it a non-empty buffer prints
  // the comment line GPAC prints for undecoded buffers.
  std::function<void(BtWriter& writer, const CommandBuffer& buffer)> command_buffer;
  // Finds a node by ID, for SFAttrRef/MFAttrRef values (`NODE.field`); write_bt_scene sets it
  // to the graph's DEF table when unset. Unresolved references print nothing, as in GPAC.
  std::function<NodePtr(std::uint32_t id)> find_node;
};

// How a ROUTE line is written (GPAC's three route forms).
enum class RouteForm : std::uint8_t {
  Statement,  // `<indent>[DEF R ]ROUTE A.f TO B.f` (scene routes, PROTO body routes)
  Insert,     // `ROUTE [DEF R ]A.f TO B.f` after "INSERT " (no indent)
  Replace,    // `[DEF R ]A.f TO B.f` after "REPLACE ROUTE R BY " (no indent)
};

class BtWriter {
 public:
  // The PROTO whose body is being written, or null: an SFCommandBuffer there names the body's
  // own node IDs.
  const Proto* current_proto() const { return current_proto_; }
  explicit BtWriter(BtWriterOptions options = {});

  // The text so far; take() returns it and clears it (the DEF/USE memory is kept).
  const std::string& text() const { return out_; }
  std::string take();
  // Appends text as is: the hook for what the systems layer prints (the IOD block, OD commands,
  // `AT t {` framing).
  void raw(std::string_view text) { out_ += text; }
  int indent() const { return indent_; }
  void set_indent(int indent) { indent_ = indent < 0 ? 0 : indent; }
  void write_indent();
  // Forgets which nodes were already written (the next occurrence of each is a DEF again).
  void forget_written_nodes();

  // --- scenes, nodes, fields ---

  // The scene as GPAC prints the first (SceneReplace) access unit of a single BIFS stream:
  // PROTO declarations, the root node (NULL when there is none), a blank line, then one
  // `ROUTE` line per scene route at the current indent. The caller adds the IOD block before
  // and the access unit's closing "\n" after.
  void write_scene(const SceneGraph& graph);
  void write_scene(const std::vector<ProtoPtr>& protos, const NodePtr& root, const std::vector<Route>& routes);
  // A node as GPAC's gf_dump_vrml_node: `in_list` nodes (MFNode items) start with the indent
  // and end with "\n"; others (SFNode values, command operands) are written from the current
  // column and end with "}" (or "{}\n" for a node with nothing to print). NULL prints "NULL".
  void write_node(const NodePtr& node, bool in_list);
  // One field line of `node` (gf_dump_vrml_field): `<indent>name value\n`, `name [\n … ]\n` for
  // MFNode, `name {\n … }\n` for SFCommandBuffer. `value` replaces the node's own value when
  // given (MULTIPLEREPLACE).
  void write_field(const Node& node, std::size_t field, const FieldValue* value = nullptr);
  // A value alone (gf_dump_vrml_simple_field): an SF value, `[a b c]` for MF values, the node
  // for SFNode, the items (no brackets) for MFNode. `owner` is the node the value belongs to.
  void write_value(const FieldValue& value, const Node* owner = nullptr);
  // PROTO and EXTERNPROTO declarations, each starting with the indent.
  void write_protos(const std::vector<ProtoPtr>& protos);
  void write_route(const Route& route, RouteForm form);
  // `name` or, for a node DEF'd without a name, `N<id-1>`; routes: `name` or `R<id-1>`.
  static std::string node_ref(const Node& node);
  static std::string route_ref(std::uint32_t id, std::string_view name);

  // --- commands (gf_sm_dump_command_list); each writes its own indent and final "\n" ---
  // Positions: MfPosition::end() is GPAC's -1 (APPEND TO / LAST); begin() is index 0.

  // `REPLACE SCENE BY ` (unless `keyword` is false: the first AU of a single BIFS stream), then
  // as write_scene.
  void scene_replace(const std::vector<ProtoPtr>& protos, const NodePtr& root, const std::vector<Route>& routes,
                     bool keyword = true);
  void node_insert(const Node& parent, MfPosition position, const NodePtr& node);
  void indexed_insert(const Node& target, std::size_t field, MfPosition position, const FieldValue& value);
  void route_insert(const Route& route);
  void node_delete(const Node& target, bool extended = false);  // DELETE / XDELETE
  void indexed_delete(const Node& target, std::size_t field, MfPosition position);
  void route_delete(std::uint32_t id, std::string_view name);
  void node_replace(const Node& target, const NodePtr& node);  // node may be NULL
  void field_replace(const Node& target, std::size_t field, const FieldValue& value);
  void indexed_replace(const Node& target, std::size_t field, MfPosition position, const FieldValue& value);
  void xreplace(const XReplace& command);
  // `route` holds the new ends; its id/name are the replaced route's.
  void route_replace(const Route& route);
  void proto_insert(const std::vector<ProtoPtr>& protos);
  void proto_delete(const std::vector<std::uint32_t>& ids);
  void proto_delete_all();
  void global_qp(const NodePtr& node);
  void multiple_replace(const Node& target, const std::vector<std::pair<std::size_t, FieldValue>>& fields);
  void multiple_indexed_replace(const Node& target, std::size_t field,
                                const std::vector<std::pair<std::int32_t, FieldValue>>& items);

 private:
  enum class Dump : std::uint8_t { Skip, Plain, Sub, Is };

  bool first_time(const Node& node);
  void write_node_body(const Node& node, bool in_list);
  bool equals_default(const Node& node, std::size_t field) const;
  void write_sf(const FieldValue& value, const Node* owner);
  void write_items(const FieldValue& value, const Node* owner);
  void write_dyn_field(const FieldDecl& decl);
  void write_is_field(const Node& node, std::size_t field, bool is_script);
  const IsBinding* is_binding(const Node& node, std::size_t field) const;
  void write_position_target(const Node& target, std::size_t field, MfPosition position, std::string_view last_word);

  BtWriterOptions options_;
  std::string out_;
  int indent_ = 0;
  std::unordered_set<const Node*> written_;
  std::vector<NodePtr> keep_;    // written nodes stay alive so their addresses are not reused
  const Proto* current_proto_ = nullptr;  // the PROTO whose body is being written (IS fields)
};

// GPAC's framing of a whole dump (gf_sm_dump and gf_sm_dump_command_list, BT branch), for the
// `scene` command: the caller writes the IOD block and "\n" first, then walks the access units of
// the BIFS and OD streams in GPAC's order (by time; at equal times as GPAC's ReorderAUContext
// puts them) and, for each, calls begin_au, writes its commands, and calls end_au.
class BtDumpFramer {
 public:
  // `bifs_streams`/`od_streams`: how many streams of each kind the dump holds (`IN <ES_ID>`
  // appears only where there are several of that kind).
  BtDumpFramer(BtWriter& writer, unsigned bifs_streams, unsigned od_streams);
  // Writes `[RAP ]AT <time> [IN <es_id> ]{` unless this is the first BIFS AU of a dump with one
  // BIFS stream, which GPAC writes bare (its SceneReplace then has no keyword: see
  // scene_keyword()). Afterwards, BIFS commands go at writer.indent(); OD commands at
  // writer.indent() + 1, as GPAC dumps them.
  void begin_au(bool is_scene, std::uint64_t time, bool rap, std::uint16_t es_id);
  void end_au();
  // Inside a BIFS AU, before each command: GPAC closes the SceneReplace's run of ROUTE
  // insertions by opening a pseudo block "\nAT 0 {" for the other commands of the same AU.
  enum class Command : std::uint8_t { SceneReplace, RouteInsert, Other };
  void before_command(Command kind);
  // Whether the SceneReplace about to be written takes the "REPLACE SCENE BY " keyword; a
  // RouteInsert right after a SceneReplace is written as a scene ROUTE statement
  // (write_route(Statement)), not as "INSERT ROUTE" (see in_scene_routes()).
  bool scene_keyword() const { return !skip_scene_replace_; }
  bool in_scene_routes() const { return has_scene_replace_; }
  void after_command();

 private:
  BtWriter& writer_;
  bool first_bifs_;
  bool several_bifs_, several_od_;
  // Per BIFS AU.
  bool skip_scene_replace_ = false, has_scene_replace_ = false, open_pseudo_ = false;
  std::size_t commands_ = 0;
  int au_indent_ = 0;  // GPAC's `indent` of gf_sm_dump (it never returns to 0 after an OD-first dump)
};

// The order of MP4Box -bt among AUs of several streams (gf_sm_dump inserts them, stream by
// stream in track order, into one list, ReorderAUContext): by a key, the AU's DTS plus the DTS
// of its stream's last AU, both in that stream's ticks (GPAC adds the stream's imp_exp_time,
// which its MP4 loader leaves at the last AU's time; keys of different timescales are compared
// as raw ticks, as GPAC does). `is_scene` lists, in track order, the kinds (BIFS or else OD)
// of the streams whose next AU has the smallest key; the result is their positions in dump
// order: each OD AU after those already placed, each BIFS AU before the first OD AU that does
// not follow a BIFS AU, else last. (GPAC also merges AUs of one stream with equal DTS into one;
// no corpus file has such AUs, and they are not merged here.)
std::vector<std::size_t> gpac_equal_key_order(const std::vector<bool>& is_scene);

// `%g` of a float widened to double, as GPAC prints SFFloat/SFVec*/SFColor/SFRotation (and
// SFTime, a double): 6 significant digits, exponent form below 1e-4 and from 1e6.
std::string bt_number(double value);

// The scene (write_scene) of a graph, with a fresh writer.
std::string write_bt_scene(const SceneGraph& graph, BtWriterOptions options = {});
// One node at `indent`, as an MFNode item (a full line), with a fresh writer.
std::string write_bt_node(const NodePtr& node, int indent = 0, BtWriterOptions options = {});

}  // namespace m4f::bifs
