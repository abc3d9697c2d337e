// The BT text writer (bifs/text/bt_writer.hpp): GPAC's dump conventions, pinned on small scenes of
// our own (literal expected text) and compared with GPAC's dump.bt of corpus scenes, read at run
// time (scenes rebuilt by hand through the scene graph API; M4FACE_CORPUS).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "bifs/scene/field_value.hpp"
#include "bifs/scene/node.hpp"
#include "bifs/scene/scene_graph.hpp"
#include "bifs/text/bt_writer.hpp"
#include "tests/support/corpus.hpp"

namespace m4f::bifs {
namespace {

NodePtr make(SceneGraph& graph, std::string_view type) {
  auto node = graph.create_node(type);
  if (!node.ok()) ADD_FAILURE() << "no node type " << type;
  return node.value();
}

std::size_t index_of(const Node& node, std::string_view field) {
  const auto index = node.field_index(field);
  if (!index) ADD_FAILURE() << node.type_name() << " has no field " << field;
  return index.value_or(0);
}

void set(const NodePtr& node, std::string_view field, FieldValue value) {
  const auto result = node->set(index_of(*node, field), std::move(value));
  ASSERT_TRUE(result.ok()) << result.error().describe();
}

using Nodes = std::vector<NodePtr>;

// Installs root and DEFs (id = position + 1) as a SceneReplace would.
void install(SceneGraph& graph, const NodePtr& root, const std::vector<std::pair<NodePtr, std::string>>& defs,
             std::vector<Route> routes = {}) {
  SceneContent content;
  content.root = root;
  std::uint32_t id = 1;
  for (const auto& [node, name] : defs) content.defs.define(node, id++, name);
  content.routes = std::move(routes);
  content.use_names = true;
  const auto result = graph.replace_scene(std::move(content));
  ASSERT_TRUE(result.ok()) << result.error().describe();
}

Route route(const NodePtr& from, std::string_view from_field, const NodePtr& to, std::string_view to_field,
            std::uint32_t id = 0, std::string name = {}) {
  return Route{id, std::move(name), from, std::uint16_t(index_of(*from, from_field)), to,
               std::uint16_t(index_of(*to, to_field))};
}

// --- corpus helpers: the text is read at run time, never stored here ---

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << "cannot read " << path;
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// What follows the IOD block (its closing "}" line and the blank line GPAC writes after it).
std::string after_iod(const std::string& dump) {
  const std::size_t end = dump.find("\n}\n\n");
  EXPECT_NE(end, std::string::npos);
  return end == std::string::npos ? std::string() : dump.substr(end + 4);
}

// The first access unit of a dump whose first AU is the SceneReplace of a single BIFS stream
// (written without AT): everything up to the first AT block.
std::string first_au(const std::string& dump) {
  std::string rest = after_iod(dump);
  for (std::size_t at = 0; at < rest.size();) {
    if (rest.compare(at, 3, "AT ") == 0 || rest.compare(at, 7, "RAP AT ") == 0) return rest.substr(0, at);
    const std::size_t next = rest.find('\n', at);
    if (next == std::string::npos) break;
    at = next + 1;
  }
  return rest;
}

// The block that starts at the first line whose text after the indent begins with `start`, up to
// the line holding its closing "}" or "]" at the same indent (or just that line when it closes
// on itself). Returns the lines with their indent and final newlines.
std::string block(const std::string& text, std::string_view start, std::size_t occurrence = 0) {
  std::size_t line = 0;
  while (line < text.size()) {
    const std::size_t end = text.find('\n', line);
    const std::string_view row(text.data() + line, (end == std::string::npos ? text.size() : end) - line);
    const std::size_t indent = row.find_first_not_of(' ');
    if (indent != std::string_view::npos && row.substr(indent).substr(0, start.size()) == start) {
      if (occurrence-- == 0) {
        const char last = row.empty() ? ' ' : row.back();
        if (last != '{' && last != '[') return std::string(row) + "\n";
        const std::string closing = std::string(indent, ' ') + (last == '{' ? "}" : "]");
        std::size_t cursor = end + 1;
        while (cursor < text.size()) {
          const std::size_t stop = text.find('\n', cursor);
          const std::string_view next(text.data() + cursor, (stop == std::string::npos ? text.size() : stop) - cursor);
          if (next.substr(0, closing.size()) == closing && next.size() > indent &&
              next.find_first_not_of(' ') == indent)
            return text.substr(line, stop + 1 - line);
          cursor = stop + 1;
        }
        return {};
      }
    }
    if (end == std::string::npos) break;
    line = end + 1;
  }
  ADD_FAILURE() << "no line starting with " << start;
  return {};
}

std::filesystem::path scene_dir(const std::filesystem::path& root, std::string_view group, std::string_view name) {
  return root / "bifs" / std::string(group) / std::string(name);
}

// ===================== conventions on our own scenes =====================

TEST(BtNumber, PrintsLikePrintfG) {
  EXPECT_EQ(bt_number(0.5), "0.5");
  EXPECT_EQ(bt_number(1.0f), "1");
  EXPECT_EQ(bt_number(-0.001f), "-0.001");
  EXPECT_EQ(bt_number(3.14159265f), "3.14159");
  EXPECT_EQ(bt_number(0.1f), "0.1");             // the float widened, then 6 significant digits
  EXPECT_EQ(bt_number(2.0f / 3.0f), "0.666667");
  EXPECT_EQ(bt_number(1e6), "1e+06");
  EXPECT_EQ(bt_number(123456.0), "123456");
  EXPECT_EQ(bt_number(0.0001), "0.0001");
  EXPECT_EQ(bt_number(0.00001), "1e-05");
  EXPECT_EQ(bt_number(-0.0f), "-0");
  EXPECT_EQ(bt_number(1234567.0), "1.23457e+06");
}

TEST(BtWriter, OnlyNonDefaultFieldsNodeFieldsLastOneSpaceIndent) {
  SceneGraph graph;
  const NodePtr transform = make(graph, "Transform");
  const NodePtr shape = make(graph, "Shape");
  const NodePtr material = make(graph, "Material");
  const NodePtr appearance = make(graph, "Appearance");
  set(material, "diffuseColor", Color{1, 0.5f, 0});
  set(material, "transparency", 0.0f);  // the default: not written
  set(appearance, "material", material);
  set(shape, "appearance", appearance);
  set(shape, "geometry", make(graph, "Sphere"));
  set(transform, "children", Nodes{shape});
  set(transform, "translation", Vec3f{0, 1.5f, -2});
  set(transform, "rotation", Rotation{0, 1, 0, 0.785398f});
  install(graph, transform, {});
  // translation is after children in the table, but children is a node field: written last.
  // A node with nothing to write is `Type {}`; as an SFNode value the line is followed by an
  // empty line (GPAC writes "{}\n" and then the field's own "\n").
  EXPECT_EQ(write_bt_scene(graph),
            "Transform {\n"
            " rotation 0 1 0 0.785398\n"
            " translation 0 1.5 -2\n"
            " children [\n"
            "  Shape {\n"
            "   appearance Appearance {\n"
            "    material Material {\n"
            "     diffuseColor 1 0.5 0\n"
            "    }\n"
            "   }\n"
            "   geometry Sphere {}\n"
            "\n"
            "  }\n"
            " ]\n"
            "}\n\n");
}

TEST(BtWriter, DefThenUseAndNamelessIds) {
  SceneGraph graph;
  const NodePtr group = make(graph, "Group");
  const NodePtr box = make(graph, "Box");
  const NodePtr sensor = make(graph, "TouchSensor");
  const NodePtr timer = make(graph, "TimeSensor");
  set(box, "size", Vec3f{1, 1, 1});
  const NodePtr first = make(graph, "Shape");
  const NodePtr second = make(graph, "Shape");
  set(first, "geometry", box);
  set(second, "geometry", box);
  set(group, "children", Nodes{first, second, sensor, sensor, timer});
  SceneContent content;
  content.root = group;
  content.defs.define(box, 1, "BOX");
  content.defs.define(sensor, 2, "");  // DEF'd without a name: N<id-1>
  content.defs.define(timer, 3, "");
  content.routes.push_back(route(sensor, "touchTime", timer, "startTime", 5, ""));  // DEF'd route: R<id-1>
  ASSERT_TRUE(graph.replace_scene(std::move(content)).ok());
  EXPECT_EQ(write_bt_scene(graph),
            "Group {\n"
            " children [\n"
            "  Shape {\n"
            "   geometry DEF BOX Box {\n"
            "    size 1 1 1\n"
            "   }\n"
            "  }\n"
            "  Shape {\n"
            "   geometry USE BOX\n"
            "  }\n"
            "  DEF N1 TouchSensor {}\n"
            "  USE N1\n"
            "  DEF N2 TimeSensor {}\n"
            " ]\n"
            "}\n\n"
            "DEF R4 ROUTE N1.touchTime TO N2.startTime\n");
}

TEST(BtWriter, ValuesOfEveryKind) {
  SceneGraph graph;
  const NodePtr info = make(graph, "WorldInfo");
  set(info, "info", std::vector<std::string>{"say \"hi\"", "", "back\\slash é"});
  set(info, "title", std::string("t"));
  const NodePtr ifs = make(graph, "IndexedFaceSet");
  set(ifs, "coordIndex", std::vector<std::int32_t>{0, 1, 2, -1});
  set(ifs, "solid", false);
  const NodePtr coord = make(graph, "Coordinate");
  set(coord, "point", std::vector<Vec3f>{{0, 0, 0}, {1, 0.25f, 1e-5f}});
  set(ifs, "coord", coord);
  const NodePtr texture = make(graph, "PixelTexture");
  set(texture, "image", Image{2, 1, 3, {0xFF, 0x00, 0x80, 0x01, 0x02, 0x03}});
  const NodePtr image = make(graph, "ImageTexture");
  set(image, "url", std::vector<Url>{{true, 12, {}}, {false, 0, "a.png"}});
  const NodePtr timer = make(graph, "TimeSensor");
  set(timer, "startTime", 2.5);
  set(timer, "cycleInterval", 1.0);  // the default
  const NodePtr group = make(graph, "Group");
  set(group, "children", Nodes{info, image, timer});
  install(graph, group, {});
  BtWriter writer;
  writer.write_node(info, true);
  writer.write_node(ifs, true);
  writer.write_node(texture, true);
  writer.write_node(image, true);
  writer.write_node(timer, true);
  // Strings: only '"' is escaped. MF lists: one line, items separated by one blank, no commas.
  // SFBool: true/false. SFImage: width height components, then one 0x.. per pixel.
  EXPECT_EQ(writer.take(),
            "WorldInfo {\n"
            " info [\"say \\\"hi\\\"\" \"\" \"back\\slash é\"]\n"
            " title \"t\"\n"
            "}\n"
            "IndexedFaceSet {\n"
            " coordIndex [0 1 2 -1]\n"
            " solid false\n"
            " coord Coordinate {\n"
            "  point [0 0 0 1 0.25 1e-05]\n"
            " }\n"
            "}\n"
            "PixelTexture {\n"
            " image 2 1 3 0xFF0080 0x010203\n"
            "}\n"
            "ImageTexture {\n"
            " url [od:12 \"a.png\"]\n"
            "}\n"
            "TimeSensor {\n"
            " startTime 2.5\n"
            "}\n");
}

TEST(BtWriter, FapFieldsAtTheUnsetValueAreOmitted) {
  SceneGraph graph;
  const NodePtr face = make(graph, "Face");
  const NodePtr fap = make(graph, "FAP");
  set(fap, "open_jaw", 0);  // set to 0: not the +I default, so written
  set(fap, "head_yaw", kUnsetInt32);
  set(fap, "viseme", make(graph, "Viseme"));
  set(face, "fap", fap);
  EXPECT_EQ(write_bt_node(face),
            "Face {\n"
            " fap FAP {\n"
            "  open_jaw 0\n"
            "  viseme Viseme {}\n"
            "\n"
            " }\n"
            "}\n");
}

TEST(BtWriter, ScriptFieldsThenUrlWithGpacsTrailingIndent) {
  SceneGraph graph;
  const NodePtr script = make(graph, "Script");
  ASSERT_TRUE(script->add_script_field({"go", FieldType::SFBool, EventKind::EventIn, false}).ok());
  ASSERT_TRUE(script->add_script_field({"n", FieldType::SFInt32, EventKind::Field, std::int32_t{3}}).ok());
  ASSERT_TRUE(script->add_script_field({"out", FieldType::MFString, EventKind::EventOut, std::vector<std::string>{}}).ok());
  ASSERT_TRUE(script->add_script_field({"target", FieldType::SFNode, EventKind::Field, NodePtr{}}).ok());
  set(script, "url", std::vector<ScriptSource>{{"javascript:\nfunction go(v) { n++; }\n"}});
  set(script, "mustEvaluate", true);
  const NodePtr group = make(graph, "Group");
  set(group, "children", Nodes{script});
  install(graph, group, {{script, "S"}});
  EXPECT_EQ(write_bt_scene(graph),
            "Group {\n"
            " children [\n"
            "  DEF S Script {\n"
            "   mustEvaluate true\n"
            "   eventIn SFBool go\n"
            "   field SFInt32 n 3\n"
            "   eventOut MFString out\n"
            "   field SFNode target NULL\n"
            "   url [\"javascript:\nfunction go(v) { n++; }\n\"   ]\n"
            "  }\n"
            " ]\n"
            "}\n\n");
}

// PROTO Pair [ exposedField SFColor c 1 0 0  eventIn SFBool flip  exposedField MFNode kids [] ]
//   { Group { children IS kids }  DEF M Material { diffuseColor IS c } ROUTE ... }
TEST(BtWriter, ProtoDeclarationsAndInstances) {
  SceneGraph graph;
  auto proto = std::make_shared<Proto>();
  proto->id = 1;
  proto->name = "Pair";
  proto->interface.push_back({"c", FieldType::SFColor, EventKind::ExposedField, Color{1, 0, 0}});
  proto->interface.push_back({"flip", FieldType::SFBool, EventKind::EventIn, false});
  proto->interface.push_back({"kids", FieldType::MFNode, EventKind::ExposedField, Nodes{}});
  const NodePtr body_group = make(graph, "Group");
  const NodePtr body_material = make(graph, "Material");
  const NodePtr body_timer = make(graph, "TimeSensor");
  set(body_material, "shininess", 0.5f);
  proto->body = {body_group, body_material, body_timer};
  proto->is_bindings.push_back({body_group, std::uint16_t(index_of(*body_group, "children")), 2});
  proto->is_bindings.push_back({body_material, std::uint16_t(index_of(*body_material, "diffuseColor")), 0});
  proto->is_bindings.push_back({body_timer, std::uint16_t(index_of(*body_timer, "enabled")), 1});
  ASSERT_TRUE(graph.add_proto(proto).ok());

  auto external = std::make_shared<Proto>();
  external->id = 2;
  external->name = "Far";
  external->is_extern = true;
  external->interface.push_back({"u", FieldType::MFString, EventKind::ExposedField, std::vector<std::string>{""}});
  external->extern_urls = {Url{false, 0, "lib.bt#Far"}};
  ASSERT_TRUE(graph.add_proto(external).ok());

  const NodePtr instance = graph.create_instance(proto).value();
  set(instance, "c", Color{0, 0, 1});
  set(instance, "kids", Nodes{make(graph, "Shape")});
  const NodePtr plain = graph.create_instance(proto).value();
  const NodePtr group = make(graph, "Group");
  set(group, "children", Nodes{instance, plain});
  SceneContent content;
  content.root = group;
  content.protos = graph.protos();
  ASSERT_TRUE(graph.replace_scene(std::move(content)).ok());
  EXPECT_EQ(write_bt_scene(graph),
            "PROTO Pair [\n"
            " exposedField SFColor c 1 0 0\n"
            " eventIn SFBool flip\n"
            " exposedField MFNode kids [\n"
            " ]\n"
            "] {\n"
            " Group {\n"
            "  children IS kids\n"
            " }\n"
            " Material {\n"
            "  diffuseColor IS c\n"
            "  shininess 0.5\n"
            " }\n"
            " TimeSensor {\n"
            "  enabled IS flip\n"
            " }\n"
            "}\n"
            "EXTERNPROTO Far [\n"
            " exposedField MFString u [\"\"]\n"
            "] \"\"lib.bt#Far\"\"\n"
            "\n"
            "Group {\n"
            " children [\n"
            "  Pair {\n"
            "   c 0 0 1\n"
            "   kids [\n"
            "    Shape {}\n"
            "   ]\n"
            "  }\n"
            "  Pair {}\n"
            " ]\n"
            "}\n\n");
}

TEST(BtWriter, CommandForms) {
  SceneGraph graph;
  const NodePtr group = make(graph, "Group");
  const NodePtr coord = make(graph, "Coordinate");
  const NodePtr text = make(graph, "Text");
  const NodePtr timer = make(graph, "TimeSensor");
  const NodePtr material = make(graph, "Material");
  set(group, "children", Nodes{timer});
  install(graph, group, {{group, "G"}, {coord, "C"}, {text, "T"}, {timer, "TS"}, {material, "M"}});
  const std::size_t point = index_of(*coord, "point");
  const std::size_t string = index_of(*text, "string");
  BtWriter writer;
  writer.set_indent(1);
  writer.node_insert(*group, MfPosition::end(), make(graph, "Shape"));
  writer.node_insert(*group, MfPosition::at(2), timer);  // the first time: a DEF
  writer.node_insert(*group, MfPosition::begin(), timer);
  writer.indexed_insert(*coord, point, MfPosition::end(), Vec3f{1, 2, 3});
  writer.indexed_insert(*text, string, MfPosition::at(1), std::string("x"));
  writer.indexed_delete(*coord, point, MfPosition::end());
  writer.indexed_delete(*coord, point, MfPosition::at(3));
  writer.indexed_replace(*coord, point, MfPosition::end(), Vec3f{0, 0, 0});
  writer.indexed_replace(*text, string, MfPosition::begin(), std::string(""));
  writer.field_replace(*text, string, std::vector<std::string>{});
  writer.field_replace(*group, index_of(*group, "children"), Nodes{make(graph, "Shape")});
  writer.field_replace(*timer, index_of(*timer, "loop"), true);
  writer.node_replace(*material, NodePtr{});
  writer.node_delete(*material);
  writer.node_delete(*material, true);
  writer.route_insert(route(timer, "fraction_changed", material, "transparency", 3, "RT"));
  writer.route_replace(route(timer, "isActive", material, "shininess", 3, "RT"));
  writer.route_delete(3, "RT");
  writer.route_delete(7, "");
  writer.proto_delete({3, 4});
  writer.proto_delete_all();
  writer.multiple_replace(*material, {{index_of(*material, "shininess"), 0.25f}});
  writer.multiple_indexed_replace(*coord, point, {{0, Vec3f{1, 1, 1}}, {4, Vec3f{2, 2, 2}}});
  EXPECT_EQ(writer.take(),
            " APPEND TO G.children Shape {}\n"
            "\n"
            " INSERT AT G.children[2] DEF TS TimeSensor {}\n"
            "\n"
            " INSERT AT G.children[0] USE TS\n"
            " APPEND TO C.point 1 2 3\n"
            " INSERT AT T.string[1] \"x\"\n"
            " DELETE LAST C.point\n"
            " DELETE C.point[3]\n"
            " REPLACE LAST C.point BY 0 0 0\n"
            " REPLACE T.string[0] BY \"\"\n"
            " REPLACE T.string BY []\n"
            " REPLACE G.children BY  [\n"
            "  Shape {}\n"
            " ]\n"
            " REPLACE TS.loop BY true\n"
            " REPLACE M BY NULL\n"
            " DELETE M\n"
            " XDELETE M\n"
            " INSERT ROUTE DEF RT TS.fraction_changed TO M.transparency\n"
            " REPLACE ROUTE RT BY TS.isActive TO M.shininess\n"
            " DELETE ROUTE RT\n"
            " DELETE ROUTE R6\n"
            " DELETEPROTO [3 4]\n"
            " DELETEPROTO ALL\n"
            " MULTIPLEREPLACE M {\n"
            "  shininess 0.25\n"
            " }\n"
            " MULTIPLEINDREPLACE C.point [\n"
            "  0 BY 1 1 1\n"
            "  4 BY 2 2 2\n"
            " ]\n");
}

TEST(BtWriter, CommandBufferHook) {
  SceneGraph graph;
  const NodePtr conditional = make(graph, "Conditional");
  set(conditional, "buffer", CommandBuffer{{0x80, 0x01}});
  EXPECT_EQ(write_bt_node(conditional),
            "Conditional {\n"
            " buffer {\n"
            "#SFCommandBuffer cannot be dumped while playing - use MP4Box instead\n"
            " }\n"
            "}\n");
  BtWriterOptions options;
  options.command_buffer = [](BtWriter& writer, const CommandBuffer& buffer) {
    writer.write_indent();
    writer.raw("# " + std::to_string(buffer.bytes.size()) + " bytes\n");
  };
  EXPECT_EQ(write_bt_node(conditional, 1, options),
            " Conditional {\n"
            "  buffer {\n"
            "   # 2 bytes\n"
            "  }\n"
            " }\n");
}

// GPAC's access-unit framing: an OD AU before the first BIFS AU takes the bare slot, is never
// closed, and leaves every later block indented one level more; commands after a SceneReplace's
// routes in the same AU go into a pseudo "AT 0" block.
TEST(BtDumpFramer, OdFirstQuirkAndPseudoAtZero) {
  SceneGraph graph;
  const NodePtr group = make(graph, "Group"), sensor = make(graph, "TouchSensor"), timer = make(graph, "TimeSensor");
  set(group, "children", Nodes{sensor, timer});
  install(graph, group, {{sensor, "S"}, {timer, "T"}}, {route(sensor, "touchTime", timer, "startTime")});
  {
    BtWriter writer;
    BtDumpFramer framer(writer, 1, 1);
    framer.begin_au(false, 0, true, 2);
    writer.set_indent(writer.indent() + 1);
    writer.write_indent();
    writer.raw("UPDATE OD [ ]\n");  // what the systems layer would print
    framer.end_au();
    framer.begin_au(true, 0, true, 1);
    framer.before_command(BtDumpFramer::Command::SceneReplace);
    writer.scene_replace({}, group, {}, framer.scene_keyword());
    framer.after_command();
    framer.before_command(BtDumpFramer::Command::RouteInsert);
    ASSERT_TRUE(framer.in_scene_routes());
    writer.write_route(graph.routes().front(), RouteForm::Statement);
    framer.after_command();
    framer.end_au();
    framer.begin_au(true, 1000, false, 1);
    writer.field_replace(*timer, index_of(*timer, "loop"), true);
    framer.end_au();
    EXPECT_EQ(writer.take(),
              "RAP AT 0 {\n"
              "  UPDATE OD [ ]\n"
              "\n"
              "RAP AT 0 {\n"
              "  REPLACE SCENE BY Group {\n"
              "   children [\n"
              "    DEF S TouchSensor {}\n"
              "    DEF T TimeSensor {}\n"
              "   ]\n"
              "  }\n"
              "\n"
              "  ROUTE S.touchTime TO T.startTime\n"
              "}\n"
              "\n"
              "AT 1000 {\n"
              "  REPLACE T.loop BY true\n"
              "}\n"
              "\n");
  }
  {
    BtWriter writer;
    BtDumpFramer framer(writer, 1, 0);
    framer.begin_au(true, 0, true, 1);
    framer.before_command(BtDumpFramer::Command::SceneReplace);
    EXPECT_FALSE(framer.scene_keyword());
    writer.scene_replace({}, group, {graph.routes().begin(), graph.routes().end()}, framer.scene_keyword());
    framer.after_command();
    framer.before_command(BtDumpFramer::Command::Other);
    writer.field_replace(*timer, index_of(*timer, "loop"), true);
    framer.after_command();
    framer.end_au();
    EXPECT_EQ(writer.take(),
              "Group {\n"
              " children [\n"
              "  DEF S TouchSensor {}\n"
              "  DEF T TimeSensor {}\n"
              " ]\n"
              "}\n"
              "\n"
              "ROUTE S.touchTime TO T.startTime\n"
              "\n"
              "AT 0 {\n"
              " REPLACE T.loop BY true\n"
              "}\n"
              "\n");
  }
}

// gf_sm_dump's ReorderAUContext among AUs of equal key, streams taken in track order.
TEST(GpacEqualKeyOrder, BifsBeforeTheFirstOdNotAfterABifs) {
  EXPECT_EQ(gpac_equal_key_order({}), std::vector<std::size_t>{});
  EXPECT_EQ(gpac_equal_key_order({true, false}), (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(gpac_equal_key_order({false, true}), (std::vector<std::size_t>{1, 0}));
  EXPECT_EQ(gpac_equal_key_order({false, false, true}), (std::vector<std::size_t>{2, 0, 1}));
  EXPECT_EQ(gpac_equal_key_order({true, false, true}), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_EQ(gpac_equal_key_order({true, false, false, true}), (std::vector<std::size_t>{0, 1, 3, 2}));
  EXPECT_EQ(gpac_equal_key_order({false, true, true}), (std::vector<std::size_t>{1, 0, 2}));
}

// ===================== against GPAC's dumps (corpus, read at run time) =====================

// face/face1: Group { Transform { DEF FACE1 Face { fap DEF FAP1 FAP { viseme … expression … } } } }
TEST(BtWriterCorpus, Face1) {
  M4F_REQUIRE_CORPUS(root);
  SceneGraph graph;
  const NodePtr group = make(graph, "Group"), transform = make(graph, "Transform"), face = make(graph, "Face");
  const NodePtr fap = make(graph, "FAP"), viseme = make(graph, "Viseme"), expression = make(graph, "Expression");
  set(viseme, "viseme_select1", 3);
  set(viseme, "viseme_select2", 7);
  set(viseme, "viseme_blend", 32);
  set(viseme, "viseme_def", true);
  set(expression, "expression_select1", 2);
  set(expression, "expression_intensity1", 40);
  set(expression, "expression_select2", 5);
  set(expression, "expression_intensity2", 10);
  set(expression, "init_face", true);
  set(expression, "expression_def", false);
  set(fap, "viseme", viseme);
  set(fap, "expression", expression);
  set(fap, "open_jaw", 100);
  set(fap, "lower_t_midlip", -20);
  set(fap, "stretch_l_corner", 0);
  set(fap, "head_yaw", 512);
  set(fap, "pull_r_ear", 7);
  set(face, "fap", fap);
  set(transform, "translation", Vec3f{0, 0, -1});
  set(transform, "children", Nodes{face});
  set(group, "children", Nodes{transform});
  install(graph, group, {{face, "FACE1"}, {fap, "FAP1"}});
  EXPECT_EQ(write_bt_scene(graph) + "\n", first_au(read_text(scene_dir(root, "face", "face1") / "dump.bt")));
}

// face/face2: FDP with feature points, texture coordinates, FaceDefTables (FaceDefMesh and
// FaceDefTransform USE nodes of faceSceneGraph): DEF moves to the first node printed.
TEST(BtWriterCorpus, Face2) {
  M4F_REQUIRE_CORPUS(root);
  SceneGraph graph;
  const NodePtr group = make(graph, "Group"), face = make(graph, "Face"), fdp = make(graph, "FDP");
  const NodePtr points = make(graph, "Coordinate"), texcoords = make(graph, "TextureCoordinate");
  set(points, "point", std::vector<Vec3f>{{0, 0, 0}, {0.1f, 0.2f, 0.3f}, {-0.5f, 1.5f, 2.25f}});
  set(texcoords, "point", std::vector<Vec2f>{{0, 0}, {1, 0}, {0.5f, 1}});
  const NodePtr skin = make(graph, "Shape"), ifs = make(graph, "IndexedFaceSet"), skin_coord = make(graph, "Coordinate");
  set(skin_coord, "point", std::vector<Vec3f>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  set(ifs, "coord", skin_coord);
  set(ifs, "coordIndex", std::vector<std::int32_t>{0, 1, 2, -1});
  set(skin, "geometry", ifs);
  const NodePtr jaw = make(graph, "Transform"), jaw_shape = make(graph, "Shape"), box = make(graph, "Box");
  set(box, "size", Vec3f{0.2f, 0.1f, 0.1f});
  set(jaw_shape, "geometry", box);
  set(jaw, "children", Nodes{jaw_shape});
  const NodePtr tables = make(graph, "FaceDefTables"), mesh = make(graph, "FaceDefMesh");
  const NodePtr deform = make(graph, "FaceDefTransform");
  set(mesh, "faceSceneGraphNode", skin);
  set(mesh, "intervalBorders", std::vector<std::int32_t>{-100, 0, 100});
  set(mesh, "coordIndex", std::vector<std::int32_t>{0, 2});
  set(mesh, "displacements", std::vector<Vec3f>{{0, 0.01f, 0}, {0, 0.02f, 0}, {0, -0.01f, 0}, {0, -0.02f, 0}});
  set(deform, "faceSceneGraphNode", jaw);
  set(deform, "fieldId", 2);
  set(deform, "rotationDef", Rotation{1, 0, 0, 0.5f});
  set(deform, "scaleDef", Vec3f{1, 1, 1});
  set(deform, "translationDef", Vec3f{0, -0.1f, 0});
  set(tables, "fapID", 3);
  set(tables, "highLevelSelect", 2);
  set(tables, "faceDefMesh", Nodes{mesh});
  set(tables, "faceDefTransform", Nodes{deform});
  set(fdp, "featurePointsCoord", points);
  set(fdp, "textureCoord", texcoords);
  set(fdp, "useOrthoTexture", true);
  set(fdp, "faceDefTables", Nodes{tables});
  set(fdp, "faceSceneGraph", Nodes{skin, jaw});
  const NodePtr fap = make(graph, "FAP");
  set(fap, "open_jaw", 10);
  set(face, "fdp", fdp);
  set(face, "fap", fap);
  set(group, "children", Nodes{face});
  install(graph, group, {{face, "FACE2"}, {skin, "SKIN"}, {jaw, "JAW"}});
  EXPECT_EQ(write_bt_scene(graph) + "\n", first_au(read_text(scene_dir(root, "face", "face2") / "dump.bt")));
}

// face/face3: FIT with MFInt32 and MFFloat lists.
TEST(BtWriterCorpus, Face3) {
  M4F_REQUIRE_CORPUS(root);
  SceneGraph graph;
  const NodePtr group = make(graph, "Group"), face = make(graph, "Face"), fap = make(graph, "FAP"), fit = make(graph, "FIT");
  set(fap, "open_jaw", 50);
  set(fap, "lower_t_midlip", 25);
  set(fit, "FAPs", std::vector<std::int32_t>{3, 4, -1, 5});
  set(fit, "Graph", std::vector<std::int32_t>{3, 4, 4, 5});
  set(fit, "numeratorExp", std::vector<std::int32_t>{1, 0, 2});
  set(fit, "denominatorExp", std::vector<std::int32_t>{0, 1, 0});
  set(fit, "numeratorImpulse", std::vector<std::int32_t>{0, 1023});
  set(fit, "numeratorTerms", std::vector<std::int32_t>{2, 1});
  set(fit, "denominatorTerms", std::vector<std::int32_t>{1, 1});
  set(fit, "numeratorCoefs", std::vector<float>{0.5f, -0.25f, 1.0f});
  set(fit, "denominatorCoefs", std::vector<float>{2.0f, 1.5f});
  set(face, "fap", fap);
  set(face, "fit", fit);
  set(group, "children", Nodes{face});
  install(graph, group, {});
  EXPECT_EQ(write_bt_scene(graph) + "\n", first_au(read_text(scene_dir(root, "face", "face3") / "dump.bt")));
}

// face/face5_cmds: the scene, then two AT blocks of field replacements, framed as GPAC frames
// them ("AT t {", commands at indent 1, "}", blank line).
TEST(BtWriterCorpus, Face5CommandsAfterTheScene) {
  M4F_REQUIRE_CORPUS(root);
  SceneGraph graph;
  const NodePtr group = make(graph, "Group"), face = make(graph, "Face"), fap = make(graph, "FAP");
  const NodePtr viseme = make(graph, "Viseme");
  set(viseme, "viseme_select1", 1);
  set(fap, "viseme", viseme);
  set(fap, "open_jaw", 10);
  set(face, "fap", fap);
  set(group, "children", Nodes{face});
  install(graph, group, {{face, "FACE5"}, {fap, "FAP5"}, {viseme, "VIS5"}});
  BtWriter writer;
  BtDumpFramer framer(writer, 1, 0);
  framer.begin_au(true, 0, true, 1);
  framer.before_command(BtDumpFramer::Command::SceneReplace);
  writer.scene_replace(graph.protos(), graph.root(), {graph.routes().begin(), graph.routes().end()}, framer.scene_keyword());
  framer.after_command();
  framer.end_au();
  framer.begin_au(true, 500, false, 1);
  writer.field_replace(*fap, index_of(*fap, "open_jaw"), 200);
  writer.field_replace(*viseme, index_of(*viseme, "viseme_blend"), 12);
  framer.end_au();
  framer.begin_au(true, 1000, false, 1);
  const NodePtr expression = make(graph, "Expression");
  set(expression, "expression_select1", 4);
  set(expression, "expression_intensity1", 63);
  writer.field_replace(*fap, index_of(*fap, "expression"), expression);
  const NodePtr fit = make(graph, "FIT");
  set(fit, "FAPs", std::vector<std::int32_t>{3, -1});
  writer.field_replace(*face, index_of(*face, "fit"), fit);
  framer.end_au();
  EXPECT_EQ(writer.take(), after_iod(read_text(scene_dir(root, "face", "face5_cmds") / "dump.bt")));
}

// face/face7_mask_routes: USE of a FAP, an empty node as an MFNode item, ROUTEs after the scene,
// indexed insertion and deletion in an MFNode field.
TEST(BtWriterCorpus, Face7RoutesAndIndexedCommands) {
  M4F_REQUIRE_CORPUS(root);
  SceneGraph graph;
  const NodePtr group = make(graph, "Group"), fa = make(graph, "Face"), fapa = make(graph, "FAP");
  const char* names[] = {"open_jaw",       "lower_t_midlip", "raise_b_midlip",    "stretch_l_corner", "stretch_r_corner",
                         "lower_t_lip_lm", "lower_t_lip_rm", "lower_b_lip_lm",    "lower_b_lip_rm",   "raise_l_cornerlip",
                         "head_pitch",     "head_roll",      "tongue_roll",       "pull_l_ear",       "pull_r_ear"};
  const int values[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, -11, 12, 13, 14, 15};
  for (int i = 0; i < 15; ++i) set(fapa, names[i], values[i]);
  const NodePtr shape = make(graph, "Shape");
  set(shape, "geometry", make(graph, "Box"));
  set(fa, "fap", fapa);
  set(fa, "renderedFace", Nodes{shape});
  const NodePtr fb = make(graph, "Face"), fapb = make(graph, "FAP");
  set(fapb, "open_jaw", 0);
  set(fb, "fap", fapb);
  const NodePtr third = make(graph, "Face");
  set(third, "fap", fapa);
  set(group, "children", Nodes{fa, fb, third});
  install(graph, group, {{fa, "FA"}, {fapa, "FAPA"}, {fb, "FB"}, {fapb, "FAPB"}},
          {route(fapa, "open_jaw", fapb, "open_jaw"), route(fapa, "head_roll", fapb, "head_yaw")});
  BtWriter writer;
  writer.write_scene(graph);
  writer.raw("\nAT 200 {\n");
  writer.set_indent(1);
  const NodePtr inserted = make(graph, "Shape");
  set(inserted, "geometry", make(graph, "Sphere"));
  writer.indexed_insert(*fa, index_of(*fa, "renderedFace"), MfPosition::at(0), inserted);
  const NodePtr fdp = make(graph, "FDP"), points = make(graph, "Coordinate");
  set(points, "point", std::vector<Vec3f>{{1, 2, 3}});
  set(fdp, "useOrthoTexture", true);
  set(fdp, "featurePointsCoord", points);
  writer.field_replace(*fb, index_of(*fb, "fdp"), fdp);
  writer.set_indent(0);
  writer.raw("}\n\nAT 400 {\n");
  writer.set_indent(1);
  writer.indexed_delete(*fa, index_of(*fa, "renderedFace"), MfPosition::at(1));
  const NodePtr viseme = make(graph, "Viseme");
  set(viseme, "viseme_select1", 9);
  writer.field_replace(*fapa, index_of(*fapa, "viseme"), viseme);
  writer.set_indent(0);
  writer.raw("}\n\n");
  EXPECT_EQ(writer.take(), after_iod(read_text(scene_dir(root, "face", "face7_mask_routes") / "dump.bt")));
}

// testsuite bifs-proto-simple: a PROTO whose body binds fields with IS (IS lines among the
// plain fields, in field order, before node fields) and two instances.
TEST(BtWriterCorpus, ProtoSimpleDeclarationAndInstances) {
  M4F_REQUIRE_CORPUS(root);
  SceneGraph graph;
  auto proto = std::make_shared<Proto>();
  proto->id = 1;
  proto->name = "GEOMETRY_PROTO";
  using E = EventKind;
  using T = FieldType;
  proto->interface = {{"translation", T::SFVec2f, E::ExposedField, Vec2f{0, 0}},
                      {"scale", T::SFVec2f, E::ExposedField, Vec2f{1, 1}},
                      {"rotation", T::SFFloat, E::ExposedField, 0.0f},
                      {"Color", T::SFColor, E::ExposedField, Color{1, 1, 1}},
                      {"filled", T::SFBool, E::ExposedField, true},
                      {"transparency", T::SFFloat, E::ExposedField, 0.0f},
                      {"lineColor", T::SFColor, E::ExposedField, Color{0, 0, 0}},
                      {"lineWidth", T::SFFloat, E::ExposedField, 0.0f},
                      {"obj", T::SFNode, E::ExposedField, NodePtr{}}};
  const NodePtr transform = make(graph, "Transform2D"), shape = make(graph, "Shape");
  const NodePtr appearance = make(graph, "Appearance"), material = make(graph, "Material2D");
  const NodePtr line = make(graph, "LineProperties");
  set(material, "lineProps", line);
  set(appearance, "material", material);
  set(shape, "appearance", appearance);
  set(transform, "children", Nodes{shape});
  proto->body = {transform};
  const auto bind = [&](const NodePtr& node, std::string_view field, std::uint16_t interface) {
    proto->is_bindings.push_back({node, std::uint16_t(index_of(*node, field)), interface});
  };
  bind(transform, "translation", 0);
  bind(transform, "scale", 1);
  bind(transform, "rotationAngle", 2);
  bind(material, "emissiveColor", 3);
  bind(material, "filled", 4);
  bind(material, "transparency", 5);
  bind(line, "lineColor", 6);
  bind(line, "width", 7);
  bind(shape, "geometry", 8);
  ASSERT_TRUE(graph.add_proto(proto).ok());
  const NodePtr first = graph.create_instance(proto).value();
  set(first, "translation", Vec2f{-100, 0});
  set(first, "Color", Color{0, 1, 1});
  const NodePtr rectangle = make(graph, "Rectangle");
  set(rectangle, "size", Vec2f{100, 100});
  set(first, "obj", rectangle);
  const NodePtr second = graph.create_instance(proto).value();
  set(second, "translation", Vec2f{100, 0});
  set(second, "scale", Vec2f{1, 1.5f});
  set(second, "rotation", 0.78f);
  set(second, "Color", Color{1, 0, 1});
  set(second, "transparency", 0.75f);
  set(second, "lineColor", Color{1, 0, 0});
  set(second, "lineWidth", 2.0f);
  const NodePtr circle = make(graph, "Circle");
  set(circle, "radius", 75.0f);
  set(second, "obj", circle);

  const std::string dump = after_iod(read_text(scene_dir(root, "testsuite", "bifs-proto-simple") / "dump.bt"));
  BtWriter writer;
  writer.write_protos({proto});
  const std::size_t start = dump.find("PROTO GEOMETRY_PROTO [");
  ASSERT_NE(start, std::string::npos);
  EXPECT_EQ(writer.take(), dump.substr(start, dump.find("\n}\n", start) + 3 - start));  // "[ … ] { … }"
  writer.set_indent(2);
  writer.write_node(first, true);
  EXPECT_EQ(writer.take(), block(dump, "GEOMETRY_PROTO {", 0));
  writer.write_node(second, true);
  EXPECT_EQ(writer.take(), block(dump, "GEOMETRY_PROTO {", 1));
}

// testsuite bifs-2D-texturing-pixeltexture: SFImage with 1 to 4 components.
TEST(BtWriterCorpus, PixelTextureImages) {
  M4F_REQUIRE_CORPUS(root);
  SceneGraph graph;
  const std::string dump =
      after_iod(read_text(scene_dir(root, "testsuite", "bifs-2D-texturing-pixeltexture") / "dump.bt"));
  // The 4x4 test pattern of the scene: rows of two "on" and two "off" pixels.
  const std::vector<std::vector<std::uint8_t>> on = {{0xFF}, {0x00, 0xFF}, {0xFF, 0xFF, 0xFF}, {0xFF, 0xFF, 0xFF, 0x00}};
  const std::vector<std::vector<std::uint8_t>> off = {{0x00}, {0x00, 0x00}, {0x00, 0xFF, 0x00}, {0x00, 0xFF, 0x00, 0xFF}};
  const std::vector<std::vector<std::uint8_t>> on2 = {{0x00}, {0x00, 0x00}, {0xFF, 0x00, 0xFF}, {0xFF, 0x00, 0xFF, 0xFF}};
  const std::vector<std::vector<std::uint8_t>> off2 = {{0xFF}, {0x00, 0xFF}, {0x00, 0x00, 0x00}, {0x00, 0x00, 0x00, 0x00}};
  for (std::uint8_t components = 1; components <= 4; ++components) {
    Image image{4, 4, components, {}};
    const auto add = [&](const std::vector<std::uint8_t>& pixel, int times) {
      for (int k = 0; k < times; ++k) image.pixels.insert(image.pixels.end(), pixel.begin(), pixel.end());
    };
    for (int row = 0; row < 2; ++row) {
      add(on[components - 1], 2);
      add(off[components - 1], 2);
    }
    for (int row = 0; row < 2; ++row) {
      add(on2[components - 1], 2);
      add(off2[components - 1], 2);
    }
    const NodePtr texture = make(graph, "PixelTexture");
    set(texture, "image", image);
    BtWriter writer;
    writer.set_indent(6);
    writer.raw("      texture ");
    writer.write_node(texture, false);
    writer.raw("\n");
    EXPECT_EQ(writer.take(), block(dump, "texture PixelTexture {", components - 1)) << int(components);
  }
}

// testsuite bifs-2D-viewport-simple: MFInt32, MFFloat, MFColor, strings, an empty node in a
// list, and the ROUTE line.
TEST(BtWriterCorpus, ViewportGradientAndRoute) {
  M4F_REQUIRE_CORPUS(root);
  SceneGraph graph;
  const NodePtr viewport = make(graph, "Viewport");
  set(viewport, "size", Vec2f{200, 200});
  set(viewport, "orientation", 0.5f);
  set(viewport, "alignment", std::vector<std::int32_t>{0, 0});
  set(viewport, "fit", 2);
  set(viewport, "description", std::string("basic Viewport"));
  const NodePtr gradient = make(graph, "RadialGradient");
  set(gradient, "focalPoint", Vec2f{0.5f, 0.5f});
  set(gradient, "key", std::vector<float>{0, 1});
  set(gradient, "keyValue", std::vector<Color>{{0, 1, 0}, {0, 1, 1}});
  set(gradient, "radius", 0.8f);
  const NodePtr sensor = make(graph, "TouchSensor");
  const NodePtr group = make(graph, "OrderedGroup");
  set(group, "children", Nodes{viewport, sensor});
  install(graph, group, {{viewport, "VP"}, {sensor, "TS"}}, {route(sensor, "isOver", viewport, "set_bind")});
  const std::string dump = after_iod(read_text(scene_dir(root, "testsuite", "bifs-2D-viewport-simple") / "dump.bt"));
  EXPECT_EQ(write_bt_node(viewport, 2), block(dump, "DEF VP Viewport {"));
  EXPECT_EQ(write_bt_node(sensor, 4), block(dump, "DEF TS TouchSensor {}"));
  BtWriter writer;
  writer.set_indent(6);
  writer.raw("      texture ");
  writer.write_node(gradient, false);
  writer.raw("\n");
  EXPECT_EQ(writer.take(), block(dump, "texture RadialGradient {"));
  writer.set_indent(0);
  writer.write_route(graph.routes().front(), RouteForm::Statement);
  EXPECT_EQ(writer.take(), block(dump, "ROUTE TS.isOver TO VP.set_bind"));
}

// testsuite bifs-2D-background-background2D-image: Conditional buffers, printed through the
// command-buffer hook (here the decoded command is given by hand).
TEST(BtWriterCorpus, ConditionalBufferThroughTheHook) {
  M4F_REQUIRE_CORPUS(root);
  SceneGraph graph;
  const NodePtr background = make(graph, "Background2D");
  set(background, "url", std::vector<Url>{{true, 10, {}}});
  const NodePtr conditional = make(graph, "Conditional");
  set(conditional, "buffer", CommandBuffer{{0x00}});  // stands for the coded REPLACE
  const NodePtr group = make(graph, "OrderedGroup");
  set(group, "children", Nodes{background, conditional});
  install(graph, group, {{background, "B1"}, {conditional, "C2"}});
  BtWriterOptions options;
  options.command_buffer = [&](BtWriter& writer, const CommandBuffer&) {
    writer.field_replace(*background, index_of(*background, "set_bind"), true);
  };
  const std::string dump =
      after_iod(read_text(scene_dir(root, "testsuite", "bifs-2D-background-background2D-image") / "dump.bt"));
  BtWriter writer(options);
  writer.set_indent(4);
  writer.write_node(background, true);
  EXPECT_EQ(writer.take(), block(dump, "DEF B1 Background2D {"));
  writer.write_node(conditional, true);
  EXPECT_EQ(writer.take(), block(dump, "DEF C2 Conditional {"));
}

// testsuite bifs-externproto-mfurl: an EXTERNPROTO whose URL is an OD.
TEST(BtWriterCorpus, ExternProtoWithOdUrl) {
  M4F_REQUIRE_CORPUS(root);
  auto proto = std::make_shared<Proto>();
  proto->id = 1;
  proto->name = "testURL";
  proto->is_extern = true;
  proto->interface.push_back({"theURL", FieldType::MFString, EventKind::ExposedField, std::vector<std::string>{""}});
  proto->extern_urls = {Url{true, 20, {}}};
  BtWriter writer;
  writer.write_protos({proto});
  const std::string dump = after_iod(read_text(scene_dir(root, "testsuite", "bifs-externproto-mfurl") / "dump.bt"));
  const std::size_t start = dump.find("EXTERNPROTO testURL [");
  ASSERT_NE(start, std::string::npos);
  EXPECT_EQ(writer.take(), dump.substr(start, dump.find("\n\n", start) + 2 - start));
}

}  // namespace
}  // namespace m4f::bifs
