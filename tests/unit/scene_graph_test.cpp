// The BIFS scene graph (bifs/scene): field values and table defaults (bifs.md §9, §10.4, §12),
// DEF/USE, field writes and observers, the BIFS command operations (bifs.md §3), ROUTEs, PROTOs,
// Script fields and traversal (ISO/IEC 14496-1 §9; VRML97 §4).
#include <gtest/gtest.h>

#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "bifs/scene/field_value.hpp"
#include "bifs/scene/node.hpp"
#include "bifs/scene/scene_graph.hpp"
#include "bifs/scene/traverse.hpp"

namespace m4f::bifs {
namespace {

using systems::Errc;

NodePtr make(SceneGraph& graph, std::string_view type) { return graph.create_node(type).value(); }

std::size_t index_of(const Node& node, std::string_view field) {
  const auto index = node.field_index(field);
  if (!index) ADD_FAILURE() << node.type_name() << " has no field " << field;
  return index.value_or(0);
}

void set(Node& node, std::string_view field, FieldValue value) {
  const auto result = node.set(index_of(node, field), std::move(value));
  ASSERT_TRUE(result.ok()) << result.error().describe();
}

// The type names of the nodes a traversal enters, in order.
std::vector<std::string> visit_order(const NodePtr& root) {
  std::vector<std::string> order;
  EXPECT_TRUE(traverse(root, [&](Node& node) {
                order.emplace_back(node.type_name());
                return true;
              }).ok());
  return order;
}

// Group { children [ DEF FACE Face { fap FAP { open_jaw 100 }
//                                    fdp FDP { useOrthoTexture TRUE faceDefTables [ FaceDefTables { fapID 3 } ] } } ] }
struct FaceScene {
  explicit FaceScene(SceneGraph& graph) {
    group = make(graph, "Group");
    face = make(graph, "Face");
    fap = make(graph, "FAP");
    fdp = make(graph, "FDP");
    tables = make(graph, "FaceDefTables");
    set(*fap, "open_jaw", 100);
    set(*tables, "fapID", 3);
    set(*fdp, "useOrthoTexture", true);
    set(*fdp, "faceDefTables", std::vector<NodePtr>{tables});
    set(*face, "fap", fap);
    set(*face, "fdp", fdp);
    set(*group, "children", std::vector<NodePtr>{face});
    SceneContent content;
    content.root = group;
    content.defs.define(face, 1, "FACE");
    EXPECT_TRUE(graph.replace_scene(std::move(content)).ok());
  }
  NodePtr group, face, fap, fdp, tables;
};

TEST(FieldValue, VariantFollowsFieldTypeCodes) {
  EXPECT_EQ(type_of(FieldValue(Vec3f{})), FieldType::SFVec3f);
  EXPECT_EQ(type_of(FieldValue(std::int32_t{7})), FieldType::SFInt32);
  EXPECT_EQ(type_of(FieldValue(std::vector<Url>{})), FieldType::MFUrl);
  EXPECT_EQ(type_of(FieldValue(ScriptSource{"javascript:"})), FieldType::SFScript);
  EXPECT_EQ(type_of(empty_value(FieldType::MFAttrRef)), FieldType::MFAttrRef);
  EXPECT_EQ(std::get<Rotation>(empty_value(FieldType::SFRotation)), (Rotation{0, 0, 1, 0}));
  EXPECT_TRUE(is_unset_fap(kUnsetInt32));
  EXPECT_EQ(std::uint32_t(kUnsetInt32), 0x80000000u);  // GPAC's FAP "+I"
}

TEST(FieldValue, NodeValuesCompareByIdentity) {
  SceneGraph graph;
  const NodePtr a = make(graph, "Group"), b = make(graph, "Group");
  EXPECT_EQ(FieldValue(a), FieldValue(a));
  EXPECT_NE(FieldValue(a), FieldValue(b));
}

// Defaults from hand-made table rows: packed SFImage pixels and an SFInt32 +I.
TEST(FieldValue, DefaultsFromTableNumbers) {
  static constexpr double image_numbers[] = {2, 1, 3, 0xFF8001, 0x00FF00};
  FieldSpec image{};
  image.name = "image";
  image.type = FieldType::SFImage;
  image.event = EventKind::ExposedField;
  image.default_numbers = image_numbers;
  EXPECT_EQ(std::get<Image>(default_value(image)), (Image{2, 1, 3, {0xFF, 0x80, 0x01, 0x00, 0xFF, 0x00}}));
  static constexpr double infinity[] = {std::numeric_limits<double>::infinity()};
  FieldSpec fap{};
  fap.type = FieldType::SFInt32;
  fap.event = EventKind::ExposedField;
  fap.default_numbers = infinity;
  EXPECT_EQ(std::get<std::int32_t>(default_value(fap)), kUnsetInt32);
  static constexpr std::string_view urls[] = {"a.mp4", "b.mp4"};
  FieldSpec url{};
  url.type = FieldType::MFUrl;
  url.event = EventKind::ExposedField;
  url.default_strings = urls;
  EXPECT_EQ(std::get<std::vector<Url>>(default_value(url)), (std::vector<Url>{{false, 0, "a.mp4"}, {false, 0, "b.mp4"}}));
  url.event = EventKind::EventIn;
  EXPECT_TRUE(std::get<std::vector<Url>>(default_value(url)).empty());
}

// Every field of every node: the default has the field's type, and nodes can be created.
TEST(FieldValue, EveryTableDefaultHasItsFieldType) {
  SceneGraph graph;
  for (std::size_t tag = 0; tag < node_count(); ++tag) {
    const NodeSpec& spec = node(NodeTag(tag));
    for (const FieldSpec& field : spec.fields)
      EXPECT_EQ(type_of(default_value(field)), field.type) << spec.name << "." << field.name;
    const auto created = graph.create_node(NodeTag(tag));
    ASSERT_TRUE(created.ok()) << spec.name;
    EXPECT_EQ((*created)->field_count(), spec.fields.size());
  }
  EXPECT_EQ(graph.node_count(), 0u);  // all dropped again
  EXPECT_EQ(graph.nodes_created(), node_count());  // but counted as created
}

TEST(Defaults, CommonNodes) {
  SceneGraph graph;
  const NodePtr transform = make(graph, "Transform");
  EXPECT_EQ(transform->get<Vec3f>(index_of(*transform, "scale")), (Vec3f{1, 1, 1}));
  EXPECT_EQ(transform->get<Rotation>(index_of(*transform, "rotation")), (Rotation{0, 0, 1, 0}));
  EXPECT_TRUE(transform->get<std::vector<NodePtr>>(index_of(*transform, "children")).empty());
  const NodePtr material = make(graph, "Material");
  EXPECT_EQ(*material->get_if<Color>("diffuseColor"), (Color{0.8f, 0.8f, 0.8f}));
  const NodePtr font = make(graph, "FontStyle");
  EXPECT_EQ(*font->get_if<std::vector<std::string>>("family"), std::vector<std::string>{"SERIF"});
  EXPECT_EQ(*font->get_if<std::string>("style"), "PLAIN");
  EXPECT_TRUE(*font->get_if<bool>("horizontal"));
  const NodePtr background = make(graph, "Background");
  EXPECT_EQ(*background->get_if<std::vector<Color>>("skyColor"), std::vector<Color>{Color{}});
  const NodePtr timer = make(graph, "TimeSensor");
  EXPECT_EQ(*timer->get_if<double>("cycleInterval"), 1.0);
  EXPECT_EQ(*timer->get_if<float>("fraction_changed"), 0.0f);  // eventOut: empty
}

TEST(Defaults, FaceNodes) {
  SceneGraph graph;
  const NodePtr fap = make(graph, "FAP");
  EXPECT_EQ(fap->get<NodePtr>(0), nullptr);  // viseme
  for (std::size_t i = 2; i < fap->field_count(); ++i)
    EXPECT_TRUE(is_unset_fap(fap->get<std::int32_t>(i))) << fap->field_info(i).name;
  const NodePtr tables = make(graph, "FaceDefTables");
  EXPECT_EQ(*tables->get_if<std::int32_t>("fapID"), 1);
  EXPECT_EQ(*tables->get_if<std::int32_t>("highLevelSelect"), 1);
  const NodePtr viseme = make(graph, "Viseme");
  EXPECT_EQ(*viseme->get_if<std::int32_t>("viseme_select1"), 0);
  EXPECT_EQ(*viseme->get_if<std::int32_t>("viseme_select2"), 0);
  EXPECT_EQ(*viseme->get_if<std::int32_t>("viseme_blend"), 0);
  EXPECT_FALSE(*viseme->get_if<bool>("viseme_def"));
  const NodePtr transform = make(graph, "FaceDefTransform");
  EXPECT_EQ(*transform->get_if<std::int32_t>("fieldId"), 1);
  EXPECT_EQ(*transform->get_if<Vec3f>("scaleDef"), (Vec3f{1, 1, 1}));
  const NodePtr fdp = make(graph, "FDP");
  EXPECT_FALSE(*fdp->get_if<bool>("useOrthoTexture"));
  EXPECT_EQ(fdp->field_info(4).event, EventKind::Field);
}

TEST(SceneGraph, BuildsAFaceScene) {
  SceneGraph graph;
  const FaceScene scene(graph);
  EXPECT_EQ(graph.root(), scene.group);
  EXPECT_EQ(graph.generation(), 1u);
  EXPECT_EQ(visit_order(graph.root()), (std::vector<std::string>{"Group", "Face", "FAP", "FDP", "FaceDefTables"}));
  const NodePtr face = graph.find_by_name("FACE");
  ASSERT_EQ(face, scene.face);
  EXPECT_EQ(graph.find_by_id(1), face);
  EXPECT_EQ(face->id(), 1u);
  EXPECT_EQ(face->name(), "FACE");
  const NodePtr fap = face->get<NodePtr>(index_of(*face, "fap"));
  EXPECT_EQ(fap->get<std::int32_t>(index_of(*fap, "open_jaw")), 100);
  EXPECT_TRUE(is_unset_fap(*fap->get_if<std::int32_t>("lower_t_midlip")));
  const auto faces = graph.find_all(node_by_name("Face")->tag);
  ASSERT_EQ(faces.size(), 1u);
  EXPECT_EQ(faces[0], face);
}

TEST(SceneGraph, DefUseSharesOneNode) {
  SceneGraph graph;
  const NodePtr group = make(graph, "Group");
  const NodePtr shared = make(graph, "Transform");
  graph.define(shared, 5, "T");
  set(*group, "children", std::vector<NodePtr>{shared, shared});
  ASSERT_TRUE(graph.replace_scene({group, std::move(graph.defs()), {}, {}, true}).ok());
  EXPECT_TRUE(graph.use_names());
  EXPECT_EQ(graph.find_by_id(5), shared);
  EXPECT_EQ(graph.find_by_name("T"), shared);
  EXPECT_EQ(graph.find_by_id(6), nullptr);
  EXPECT_EQ(graph.find_by_name("U"), nullptr);
  // Traversal visits each path; find_all each node once.
  EXPECT_EQ(visit_order(group), (std::vector<std::string>{"Group", "Transform", "Transform"}));
  EXPECT_EQ(graph.find_all(shared->tag()).size(), 1u);
  // A write through one path is seen through the other.
  ASSERT_TRUE(graph.set_field(*graph.find_by_id(5), "translation", Vec3f{1, 2, 3}).ok());
  const auto& children = group->get<std::vector<NodePtr>>(index_of(*group, "children"));
  EXPECT_EQ(*children[1]->get_if<Vec3f>("translation"), (Vec3f{1, 2, 3}));
}

TEST(SceneGraph, LaterDefWinsAndTheTableDoesNotOwnNodes) {
  SceneGraph graph;
  const NodePtr first = make(graph, "Group");
  const NodePtr second = make(graph, "Group");
  graph.define(first, 3, "G");
  graph.define(second, 3, "G2");
  EXPECT_EQ(graph.find_by_id(3), second);
  EXPECT_EQ(graph.find_by_name("G"), nullptr);
  EXPECT_EQ(graph.find_by_name("G2"), second);
  const NodePtr third = make(graph, "Group");
  graph.define(third, 4, "G2");
  EXPECT_EQ(graph.find_by_name("G2"), third);
  EXPECT_EQ(graph.find_by_id(3), second);
  NodePtr dropped = make(graph, "Group");
  graph.define(dropped, 9);
  dropped.reset();  // its last owner: the ID no longer resolves, as in GPAC
  EXPECT_EQ(graph.find_by_id(9), nullptr);
}

TEST(SceneGraph, SetFieldChecksTypesAndNotifies) {
  SceneGraph graph;
  const FaceScene scene(graph);
  std::vector<std::pair<const Node*, std::size_t>> seen;
  graph.observe([&](Node& node, std::size_t field) { seen.emplace_back(&node, field); });
  Node& fap = *scene.fap;
  const std::size_t open_jaw = index_of(fap, "open_jaw");
  ASSERT_TRUE(graph.set_field(fap, open_jaw, std::int32_t{-50}).ok());
  EXPECT_EQ(fap.get<std::int32_t>(open_jaw), -50);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0], (std::pair<const Node*, std::size_t>{&fap, open_jaw}));

  const auto wrong = graph.set_field(fap, open_jaw, 1.5f);
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.error().code, Errc::Invalid);
  EXPECT_NE(wrong.error().message.find("FAP.open_jaw is SFInt32, not SFFloat"), std::string::npos);
  EXPECT_FALSE(graph.set_field(fap, "no_such_fap", std::int32_t{1}).ok());
  EXPECT_FALSE(graph.set_field(fap, fap.field_count(), std::int32_t{1}).ok());
  EXPECT_EQ(fap.get<std::int32_t>(open_jaw), -50);
  EXPECT_EQ(seen.size(), 1u);  // failed writes do not notify
  // MPEG-4 keeps NULL items in node lists (a node replaced by NULL keeps its siblings' index).
  EXPECT_TRUE(graph.set_field(*scene.fdp, "faceDefTables", std::vector<NodePtr>{nullptr}).ok());
}

TEST(SceneGraph, NodeValuesMayNotMakeACycle) {
  SceneGraph graph;
  const FaceScene scene(graph);
  const auto self = graph.set_field(*scene.group, "children", std::vector<NodePtr>{scene.group});
  ASSERT_FALSE(self.ok());
  EXPECT_NE(self.error().message.find("cycle"), std::string::npos);
  // FDP.faceSceneGraph holding the Group above it.
  EXPECT_FALSE(graph.set_field(*scene.fdp, "faceSceneGraph", std::vector<NodePtr>{scene.group}).ok());
  EXPECT_FALSE(
      graph.insert_value(*scene.fdp, index_of(*scene.fdp, "faceSceneGraph"), MfPosition::end(), scene.face).ok());
  // A USE of a sibling subtree is no cycle (FaceDefMesh naming a mesh of faceSceneGraph).
  const NodePtr mesh = make(graph, "Shape"), def_mesh = make(graph, "FaceDefMesh");
  ASSERT_TRUE(graph.set_field(*scene.fdp, "faceSceneGraph", std::vector<NodePtr>{mesh}).ok());
  EXPECT_TRUE(graph.set_field(*def_mesh, "faceSceneGraphNode", mesh).ok());
}

// References that are not children may close cycles the rule for children does not see; the
// graph frees them when it goes, also after the scene dropped them.
TEST(SceneGraph, TeardownFreesReferenceCycles) {
  std::vector<std::weak_ptr<Node>> nodes;
  {
    SceneGraph graph;
    // An event value holding its own node (coded in a PROTO body, where eventIns have values).
    const NodePtr self = make(graph, "Transform");
    set(*self, "addChildren", std::vector<NodePtr>{self});
    // A Script field holding the Group above the Script.
    const NodePtr group = make(graph, "Group"), script = make(graph, "Script");
    ASSERT_TRUE(script->add_script_field({"node", FieldType::SFNode, EventKind::Field, group}).ok());
    set(*group, "children", std::vector<NodePtr>{script});
    // A PROTO default holding a Group that holds an instance: interface values are no children.
    // Its body is the Transform above, so each instance copies that cycle as well.
    auto proto = std::make_shared<Proto>();
    proto->id = 1;
    proto->name = "Holder";
    const NodePtr outer = make(graph, "Group");
    proto->interface.push_back({"held", FieldType::MFNode, EventKind::Field, std::vector<NodePtr>{outer}});
    proto->body.push_back(self);
    const NodePtr instance = graph.create_instance(proto).value();
    set(*outer, "children", std::vector<NodePtr>{instance});
    ASSERT_TRUE(graph.replace_scene({outer, {}, {proto}, {}, false}).ok());
    ASSERT_TRUE(graph.replace_scene({}).ok());
    nodes = {self, group, script, outer, instance, instance->instance_body().at(0)};
  }
  for (const auto& node : nodes) EXPECT_TRUE(node.expired());
}

TEST(SceneGraph, NodesKeptPastTheGraphDropTheirNodes) {
  NodePtr kept;
  std::weak_ptr<Node> child;
  {
    SceneGraph graph;
    kept = make(graph, "Transform");
    const NodePtr shape = make(graph, "Shape");
    set(*kept, "children", std::vector<NodePtr>{shape});
    set(*kept, "scale", Vec3f{2, 2, 2});
    child = shape;
  }
  EXPECT_TRUE(child.expired());
  EXPECT_TRUE(kept->get_if<std::vector<NodePtr>>("children")->empty());
  EXPECT_EQ(*kept->get_if<Vec3f>("scale"), (Vec3f{2, 2, 2}));
}

TEST(SceneGraph, ObserversFilterUnsubscribeAndReenter) {
  SceneGraph graph;
  const FaceScene scene(graph);
  int all = 0, fap_only = 0;
  const ObserverId everything = graph.observe([&](Node&, std::size_t) { ++all; });
  graph.observe([&](Node&, std::size_t) { ++fap_only; }, scene.fap.get());
  ASSERT_TRUE(graph.set_field(*scene.tables, "fapID", std::int32_t{4}).ok());
  ASSERT_TRUE(graph.set_field(*scene.fap, "open_jaw", std::int32_t{1}).ok());
  EXPECT_EQ(all, 2);
  EXPECT_EQ(fap_only, 1);
  graph.unobserve(everything);
  ASSERT_TRUE(graph.set_field(*scene.fap, "open_jaw", std::int32_t{2}).ok());
  EXPECT_EQ(all, 2);
  EXPECT_EQ(fap_only, 2);

  // An observer that writes (the animator mirroring FAPs into renderedFace) and unsubscribes
  // itself during the notification.
  ObserverId mirror = 0;
  mirror = graph.observe(
      [&](Node&, std::size_t) {
        graph.unobserve(mirror);
        const NodePtr rendered = make(graph, "Transform");
        EXPECT_TRUE(graph.set_field(*scene.face, "renderedFace", std::vector<NodePtr>{rendered}).ok());
      },
      scene.fap.get());
  ASSERT_TRUE(graph.set_field(*scene.fap, "open_jaw", std::int32_t{3}).ok());
  ASSERT_TRUE(graph.set_field(*scene.fap, "open_jaw", std::int32_t{4}).ok());
  EXPECT_EQ(scene.face->get_if<std::vector<NodePtr>>("renderedFace")->size(), 1u);
  EXPECT_EQ(fap_only, 4);
}

TEST(SceneGraph, DeleteNodeRemovesEveryInstanceAndItsRoutes) {
  SceneGraph graph;
  const NodePtr root = make(graph, "Group"), inner = make(graph, "Group");
  const NodePtr shared = make(graph, "Transform"), other = make(graph, "Shape");
  const NodePtr timer = make(graph, "TimeSensor"), mover = make(graph, "PositionInterpolator");
  SceneContent content;
  content.defs.define(shared, 2, "SHARED");
  content.defs.define(mover, 3);
  set(*inner, "children", std::vector<NodePtr>{shared, other, shared});
  set(*root, "children", std::vector<NodePtr>{shared, inner, timer, mover});
  content.root = root;
  content.routes.push_back({1, "R", mover, std::uint16_t(index_of(*mover, "value_changed")), shared,
                            std::uint16_t(index_of(*shared, "translation"))});
  ASSERT_TRUE(graph.replace_scene(std::move(content)).ok());
  ASSERT_TRUE(graph.add_route({0, "", timer, std::uint16_t(index_of(*timer, "fraction_changed")), mover,
                               std::uint16_t(index_of(*mover, "set_fraction"))})
                  .ok());
  int changes = 0;
  graph.observe([&](Node&, std::size_t) { ++changes; });

  ASSERT_TRUE(graph.delete_node(2).ok());
  EXPECT_EQ(*root->get_if<std::vector<NodePtr>>("children"), (std::vector<NodePtr>{inner, timer, mover}));
  EXPECT_EQ(*inner->get_if<std::vector<NodePtr>>("children"), std::vector<NodePtr>{other});
  EXPECT_EQ(changes, 2);
  EXPECT_EQ(graph.find_by_id(2), nullptr);
  EXPECT_EQ(graph.find_by_name("SHARED"), nullptr);
  EXPECT_EQ(graph.routes().size(), 1u);  // R went with its target; the timer route stays
  EXPECT_EQ(graph.find_route("R"), nullptr);
  const auto unknown = graph.delete_node(2);
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("unknown node ID 2"), std::string::npos);
  // Deleting the root empties the scene.
  graph.define(root, 7);
  ASSERT_TRUE(graph.delete_node(7).ok());
  EXPECT_EQ(graph.root(), nullptr);
}

TEST(SceneGraph, DeleteNodeClearsSFNodeFields) {
  SceneGraph graph;
  const FaceScene scene(graph);
  graph.define(scene.fap, 2);
  ASSERT_TRUE(graph.delete_node(2).ok());
  EXPECT_EQ(*scene.face->get_if<NodePtr>("fap"), nullptr);
}

TEST(SceneGraph, ReplaceNodeReplacesEveryInstance) {
  SceneGraph graph;
  const NodePtr root = make(graph, "Group"), old_node = make(graph, "Transform");
  set(*root, "children", std::vector<NodePtr>{old_node, old_node});
  SceneContent content;
  content.root = root;
  content.defs.define(old_node, 4);
  ASSERT_TRUE(graph.replace_scene(std::move(content)).ok());
  // REPLACE NODE 4 BY DEF 4 Shape {}: the new node is decoded (and DEF'd) before the command acts.
  const NodePtr old_looked_up = graph.find_by_id(4);
  const NodePtr replacement = make(graph, "Shape");
  graph.define(replacement, 4);
  ASSERT_TRUE(graph.replace_node(old_looked_up, replacement).ok());
  EXPECT_EQ(*root->get_if<std::vector<NodePtr>>("children"), (std::vector<NodePtr>{replacement, replacement}));
  EXPECT_EQ(graph.find_by_id(4), replacement);
  // A replacement holding the old node's parent is a cycle.
  const NodePtr wrapper = make(graph, "Group");
  set(*wrapper, "children", std::vector<NodePtr>{root});
  EXPECT_FALSE(graph.replace_node(4, wrapper).ok());
  EXPECT_FALSE(graph.replace_node(99, wrapper).ok());
}

TEST(SceneGraph, IndexedMfEdits) {
  SceneGraph graph;
  const NodePtr fit = make(graph, "FIT");
  const std::size_t faps = index_of(*fit, "FAPs");
  const auto values = [&] { return fit->get<std::vector<std::int32_t>>(faps); };
  int changes = 0;
  graph.observe([&](Node&, std::size_t field) { changes += field == faps; });
  ASSERT_TRUE(graph.insert_value(*fit, faps, MfPosition::end(), std::int32_t{3}).ok());
  ASSERT_TRUE(graph.insert_value(*fit, faps, MfPosition::begin(), std::int32_t{1}).ok());
  ASSERT_TRUE(graph.insert_value(*fit, faps, MfPosition::at(1), std::int32_t{2}).ok());
  ASSERT_TRUE(graph.insert_value(*fit, faps, MfPosition::at(99), std::int32_t{4}).ok());  // appends
  EXPECT_EQ(values(), (std::vector<std::int32_t>{1, 2, 3, 4}));
  ASSERT_TRUE(graph.replace_value(*fit, faps, MfPosition::begin(), std::int32_t{10}).ok());
  ASSERT_TRUE(graph.replace_value(*fit, faps, MfPosition::end(), std::int32_t{40}).ok());
  ASSERT_TRUE(graph.replace_value(*fit, faps, MfPosition::at(2), std::int32_t{30}).ok());
  EXPECT_EQ(values(), (std::vector<std::int32_t>{10, 2, 30, 40}));
  ASSERT_TRUE(graph.remove_value(*fit, faps, MfPosition::at(1)).ok());
  ASSERT_TRUE(graph.remove_value(*fit, faps, MfPosition::end()).ok());
  ASSERT_TRUE(graph.remove_value(*fit, faps, MfPosition::begin()).ok());
  EXPECT_EQ(values(), (std::vector<std::int32_t>{30}));
  EXPECT_EQ(changes, 10);

  EXPECT_FALSE(graph.remove_value(*fit, faps, MfPosition::at(1)).ok());
  EXPECT_FALSE(graph.replace_value(*fit, faps, MfPosition::at(5), std::int32_t{1}).ok());
  EXPECT_FALSE(graph.insert_value(*fit, faps, MfPosition::end(), 1.0f).ok());  // MFInt32 item
  EXPECT_FALSE(graph.insert_value(*fit, index_of(*fit, "numeratorCoefs"), MfPosition::end(),
                                  std::int32_t{1}).ok());
  ASSERT_TRUE(graph.remove_value(*fit, faps, MfPosition::end()).ok());
  EXPECT_FALSE(graph.remove_value(*fit, faps, MfPosition::end()).ok());  // now empty
  EXPECT_EQ(changes, 11);

  const NodePtr transform = make(graph, "Transform");
  EXPECT_FALSE(graph.insert_value(*transform, index_of(*transform, "scale"), MfPosition::end(), Vec3f{}).ok());
  const std::size_t children = index_of(*transform, "children");
  const NodePtr a = make(graph, "Shape"), b = make(graph, "Shape");
  ASSERT_TRUE(graph.insert_value(*transform, children, MfPosition::end(), a).ok());
  ASSERT_TRUE(graph.insert_value(*transform, children, MfPosition::begin(), b).ok());
  EXPECT_EQ(transform->get<std::vector<NodePtr>>(children), (std::vector<NodePtr>{b, a}));
  ASSERT_TRUE(graph.insert_value(*transform, children, MfPosition::end(), NodePtr{}).ok());
  EXPECT_EQ(transform->get<std::vector<NodePtr>>(children), (std::vector<NodePtr>{b, a, nullptr}));
}

TEST(SceneGraph, XReplaceForms) {
  SceneGraph graph;
  const NodePtr fit = make(graph, "FIT");
  const std::size_t faps = index_of(*fit, "FAPs");
  set(*fit, "FAPs", std::vector<std::int32_t>{1, 2, 3});
  XReplace item;
  item.target = fit;
  item.field = faps;
  item.position = MfPosition::at(7);  // past the end: the last item, as GPAC applies it
  item.value = std::int32_t{30};
  ASSERT_TRUE(graph.xreplace(item).ok());
  EXPECT_EQ(fit->get<std::vector<std::int32_t>>(faps), (std::vector<std::int32_t>{1, 2, 30}));

  const NodePtr choice = make(graph, "Switch");
  set(*choice, "whichChoice", std::int32_t{1});
  XReplace dynamic;
  dynamic.target = fit;
  dynamic.field = faps;
  dynamic.index_node = choice;
  dynamic.index_field = index_of(*choice, "whichChoice");
  dynamic.value = std::int32_t{20};
  ASSERT_TRUE(graph.xreplace(dynamic).ok());
  EXPECT_EQ(fit->get<std::vector<std::int32_t>>(faps), (std::vector<std::int32_t>{1, 20, 30}));

  XReplace whole;
  whole.target = fit;
  whole.field = faps;
  whole.source = fit;
  whole.source_field = index_of(*fit, "numeratorExp");  // MFInt32, empty
  ASSERT_TRUE(graph.xreplace(whole).ok());
  EXPECT_TRUE(fit->get<std::vector<std::int32_t>>(faps).empty());

  const NodePtr sensor = make(graph, "TouchSensor");
  XReplace child;
  child.target = choice;
  child.field = index_of(*choice, "choice");
  child.index_node = choice;
  child.child = sensor;
  child.child_field = index_of(*sensor, "enabled");
  child.value = false;
  ASSERT_TRUE(graph.xreplace(child).ok());
  EXPECT_FALSE(sensor->get<bool>(child.child_field));
  XReplace wrong_type;
  wrong_type.target = fit;
  wrong_type.field = faps;
  wrong_type.value = 1.0f;
  EXPECT_FALSE(graph.xreplace(wrong_type).ok());
}

TEST(SceneGraph, Limits) {
  systems::Limits limits;
  limits.max_node_count = 2;
  limits.max_field_array_length = 2;
  SceneGraph graph(limits);
  const NodePtr fit = make(graph, "FIT");
  const NodePtr group = make(graph, "Group");
  const auto third = graph.create_node("Shape");
  ASSERT_FALSE(third.ok());
  EXPECT_EQ(third.error().code, Errc::LimitExceeded);
  const std::size_t faps = index_of(*fit, "FAPs");
  EXPECT_EQ(graph.set_field(*fit, faps, std::vector<std::int32_t>{1, 2, 3}).error().code, Errc::LimitExceeded);
  ASSERT_TRUE(graph.set_field(*fit, faps, std::vector<std::int32_t>{1, 2}).ok());
  EXPECT_EQ(graph.insert_value(*fit, faps, MfPosition::end(), std::int32_t{3}).error().code, Errc::LimitExceeded);
  EXPECT_FALSE(graph.create_node("NoSuchNode").ok());
}

TEST(SceneGraph, Routes) {
  SceneGraph graph;
  const NodePtr timer = make(graph, "TimeSensor"), mover = make(graph, "PositionInterpolator");
  const NodePtr target = make(graph, "Transform");
  const auto field = [](const NodePtr& node, std::string_view name) { return std::uint16_t(index_of(*node, name)); };
  ASSERT_TRUE(graph.add_route({1, "A", timer, field(timer, "fraction_changed"), mover, field(mover, "set_fraction")}).ok());
  EXPECT_FALSE(graph.add_route({1, "", timer, field(timer, "fraction_changed"), mover, field(mover, "set_fraction")}).ok());
  EXPECT_FALSE(graph.add_route({2, "A", timer, field(timer, "fraction_changed"), mover, field(mover, "set_fraction")}).ok());
  // Types must match; the source must send and the target receive.
  EXPECT_FALSE(graph.add_route({2, "", timer, field(timer, "cycleTime"), mover, field(mover, "set_fraction")}).ok());
  EXPECT_FALSE(graph.add_route({2, "", mover, field(mover, "set_fraction"), mover, field(mover, "set_fraction")}).ok());
  EXPECT_FALSE(graph.add_route({2, "", mover, field(mover, "value_changed"), mover, field(mover, "value_changed")}).ok());
  EXPECT_FALSE(graph.add_route({2, "", nullptr, 0, mover, 0}).ok());
  // VRML97 §4.10.2: redundant routing is ignored.
  const std::size_t before = graph.routes().size();
  ASSERT_TRUE(graph.add_route({0, "", timer, field(timer, "fraction_changed"), mover, field(mover, "set_fraction")}).ok());
  EXPECT_EQ(graph.routes().size(), before);
  EXPECT_FALSE(graph.add_route({2, "", timer, 99, mover, 0}).ok());
  ASSERT_TRUE(graph.add_route({2, "B", mover, field(mover, "value_changed"), target, field(target, "translation")}).ok());
  ASSERT_TRUE(graph.add_route({0, "", mover, field(mover, "value_changed"), target, field(target, "center")}).ok());
  EXPECT_EQ(graph.routes().size(), 3u);

  ASSERT_TRUE(graph.replace_route(2, mover, field(mover, "value_changed"), target, field(target, "scale")).ok());
  const Route* replaced = graph.find_route(2);
  ASSERT_NE(replaced, nullptr);
  EXPECT_EQ(replaced->name, "B");
  EXPECT_EQ(replaced->to_field, field(target, "scale"));
  EXPECT_FALSE(graph.replace_route(2, mover, field(mover, "value_changed"), target, field(target, "rotation")).ok());
  EXPECT_EQ(graph.find_route(2)->to_field, field(target, "scale"));  // unchanged on error
  EXPECT_FALSE(graph.replace_route(9, mover, 0, target, 0).ok());

  ASSERT_TRUE(graph.delete_route(1).ok());
  EXPECT_EQ(graph.find_route("A"), nullptr);
  EXPECT_FALSE(graph.delete_route(1).ok());
  EXPECT_FALSE(graph.delete_route(0).ok());  // unnamed routes cannot be addressed
  EXPECT_EQ(graph.routes().size(), 2u);
}

// The ID, name and path indexes follow every change, also for an ID or name a SceneReplace lists
// twice (the first route added is the one found; RouteDelete removes all).
TEST(SceneGraph, RouteIndexes) {
  SceneGraph graph;
  const NodePtr mover = make(graph, "PositionInterpolator"), target = make(graph, "Transform");
  const auto out = std::uint16_t(index_of(*mover, "value_changed"));
  const auto to = [&](std::string_view name) { return std::uint16_t(index_of(*target, name)); };
  SceneContent content{make(graph, "Group"), {}, {}, {}, false};
  content.routes = {{1, "A", mover, out, target, to("translation")},
                    {1, "", mover, out, target, to("center")},
                    {2, "A", mover, out, target, to("scale")},
                    {3, "C", mover, out, target, to("scale")}};
  ASSERT_TRUE(graph.replace_scene(std::move(content)).ok());
  EXPECT_EQ(graph.find_route(1)->to_field, to("translation"));
  EXPECT_EQ(graph.find_route("A")->id, 1u);
  ASSERT_TRUE(graph.delete_route(1).ok());
  EXPECT_EQ(graph.routes().size(), 2u);
  EXPECT_EQ(graph.find_route(1), nullptr);
  EXPECT_EQ(graph.find_route("A")->id, 2u);
  EXPECT_TRUE(graph.add_route({1, "", mover, out, target, to("center")}).ok());  // the ID is free again

  // An unnamed route is redundant while some route takes its path.
  EXPECT_TRUE(graph.add_route({0, "", mover, out, target, to("scale")}).ok());
  EXPECT_EQ(graph.routes().size(), 3u);
  ASSERT_TRUE(graph.replace_route(2, mover, out, target, to("translation")).ok());
  EXPECT_TRUE(graph.add_route({0, "", mover, out, target, to("scale")}).ok());  // C still takes it
  EXPECT_EQ(graph.routes().size(), 3u);
  ASSERT_TRUE(graph.delete_route(3).ok());
  EXPECT_TRUE(graph.add_route({0, "", mover, out, target, to("scale")}).ok());
  EXPECT_TRUE(graph.add_route({0, "", mover, out, target, to("translation")}).ok());  // A (ID 2) takes it
  ASSERT_EQ(graph.routes().size(), 3u);
  EXPECT_EQ(graph.routes().back().id, 0u);

  graph.delete_node(target);  // its routes go, and their entries
  EXPECT_TRUE(graph.routes().empty());
  EXPECT_EQ(graph.find_route(2), nullptr);
  EXPECT_EQ(graph.find_route("A"), nullptr);
  EXPECT_FALSE(graph.delete_route(1).ok());
}

// PROTO Box [ exposedField SFVec3f size 2 2 2 ] { Transform { scale IS size children [ Shape {} ] } }
ProtoPtr box_proto(SceneGraph& graph, std::uint32_t id = 1) {
  auto proto = std::make_shared<Proto>();
  proto->id = id;
  proto->name = "Box";
  proto->interface.push_back({"size", FieldType::SFVec3f, EventKind::ExposedField, Vec3f{2, 2, 2}});
  const NodePtr transform = make(graph, "Transform");
  set(*transform, "children", std::vector<NodePtr>{make(graph, "Shape")});
  proto->body.push_back(transform);
  proto->is_bindings.push_back({transform, std::uint16_t(index_of(*transform, "scale")), 0});
  return proto;
}

TEST(Proto, InstancesCopyTheBodyAndForwardIsBindings) {
  SceneGraph graph;
  const ProtoPtr proto = box_proto(graph);
  ASSERT_TRUE(graph.add_proto(proto).ok());
  EXPECT_EQ(graph.find_proto("Box"), proto);
  EXPECT_EQ(graph.find_proto(1), proto);
  EXPECT_FALSE(graph.add_proto(box_proto(graph)).ok());  // id 1 again

  const NodePtr first = graph.create_instance(proto).value();
  const NodePtr second = graph.create_instance(proto).value();
  ASSERT_TRUE(first->is_proto_instance());
  EXPECT_EQ(first->type_name(), "Box");
  EXPECT_EQ(first->field_count(), 1u);
  ASSERT_EQ(first->instance_body().size(), 1u);
  const NodePtr body = first->instance_body()[0];
  EXPECT_NE(body, proto->body[0]);  // a copy per instance
  EXPECT_EQ(*body->get_if<Vec3f>("scale"), (Vec3f{2, 2, 2}));
  EXPECT_EQ(*proto->body[0]->get_if<Vec3f>("scale"), (Vec3f{1, 1, 1}));  // the declaration is untouched

  std::vector<const Node*> changed;
  graph.observe([&](Node& node, std::size_t) { changed.push_back(&node); });
  ASSERT_TRUE(graph.set_field(*first, "size", Vec3f{3, 4, 5}).ok());
  EXPECT_EQ(*body->get_if<Vec3f>("scale"), (Vec3f{3, 4, 5}));
  EXPECT_EQ(*second->instance_body()[0]->get_if<Vec3f>("scale"), (Vec3f{2, 2, 2}));
  EXPECT_EQ(changed, (std::vector<const Node*>{body.get(), first.get()}));
  EXPECT_FALSE(graph.set_field(*first, "size", Vec2f{}).ok());

  // Traversal renders the body.
  const NodePtr group = make(graph, "Group");
  set(*group, "children", std::vector<NodePtr>{first});
  EXPECT_EQ(visit_order(group), (std::vector<std::string>{"Group", "Box", "Transform", "Shape"}));
  EXPECT_EQ(graph.find_all(body->tag()).size(), 0u);  // no scene yet
  ASSERT_TRUE(graph.replace_scene({group, {}, {proto}, {}, false}).ok());
  EXPECT_EQ(graph.find_all(body->tag()), std::vector<NodePtr>{body});

  ASSERT_TRUE(graph.delete_proto(1).ok());
  EXPECT_EQ(graph.find_proto(1), nullptr);
  EXPECT_FALSE(graph.delete_proto(1).ok());
  EXPECT_EQ(*first->get_if<Vec3f>("size"), (Vec3f{3, 4, 5}));  // instances keep their declaration
}

// docs/DECISIONS.md G6: what GPAC binds beyond VRML97 table 4.4.
TEST(Proto, UrlFieldsBindToStringsAndFieldsToExposedFields) {
  SceneGraph graph;
  auto proto = std::make_shared<Proto>();
  proto->id = 1;
  proto->name = "Picture";
  proto->interface.push_back({"where", FieldType::MFString, EventKind::ExposedField, std::vector<std::string>{"a.png"}});
  proto->interface.push_back({"ccw", FieldType::SFBool, EventKind::ExposedField, false});
  const NodePtr texture = make(graph, "ImageTexture");
  const NodePtr faces = make(graph, "IndexedFaceSet");
  proto->body = {texture, faces};
  proto->is_bindings.push_back({texture, std::uint16_t(index_of(*texture, "url")), 0});
  proto->is_bindings.push_back({faces, std::uint16_t(index_of(*faces, "ccw")), 1});
  ASSERT_TRUE(graph.add_proto(proto).ok());
  const NodePtr instance = graph.create_instance(proto).value();
  const NodePtr body = instance->instance_body()[0];
  EXPECT_EQ(*body->get_if<std::vector<Url>>("url"), (std::vector<Url>{Url{false, 0, "a.png"}}));
  EXPECT_EQ(*instance->instance_body()[1]->get_if<bool>("ccw"), false);
  ASSERT_TRUE(graph.set_field(*instance, "where", std::vector<std::string>{"b.jpg", "c.jpg"}).ok());
  EXPECT_EQ(*body->get_if<std::vector<Url>>("url"), (std::vector<Url>{Url{false, 0, "b.jpg"}, Url{false, 0, "c.jpg"}}));
  EXPECT_EQ(bound_value(std::vector<Url>{Url{true, 7, ""}}, FieldType::MFString), FieldValue(std::vector<std::string>{"od:7"}));

  auto mismatched = std::make_shared<Proto>(*proto);
  mismatched->id = 2;
  mismatched->name = "Mismatched";
  mismatched->interface[0].type = FieldType::SFString;
  mismatched->interface[0].default_value = std::string("a.png");
  EXPECT_FALSE(graph.add_proto(mismatched).ok());  // SF to MF never binds
}

TEST(Proto, DeletedDeclarationsStayFindable) {
  SceneGraph graph;
  ASSERT_TRUE(graph.add_proto(box_proto(graph, 1)).ok());
  auto other = std::make_shared<Proto>(*box_proto(graph, 2));
  other->name = "Other";
  ASSERT_TRUE(graph.add_proto(other).ok());
  ASSERT_TRUE(graph.delete_proto(1).ok());
  EXPECT_EQ(graph.find_proto(1), nullptr);
  ASSERT_NE(graph.find_deleted_proto(1), nullptr);
  EXPECT_EQ(graph.find_deleted_proto(1)->name, "Box");
  graph.delete_all_protos();
  EXPECT_TRUE(graph.protos().empty());
  EXPECT_EQ(graph.find_deleted_proto(2), other);
  ASSERT_TRUE(graph.add_proto(box_proto(graph, 1)).ok());  // the id may be declared again
  ASSERT_TRUE(graph.replace_scene({make(graph, "Group"), {}, {}, {}, false}).ok());
  EXPECT_EQ(graph.find_deleted_proto(2), nullptr);  // a new scene forgets them
}

TEST(Proto, NestedInstancesAndBodyRoutes) {
  SceneGraph graph;
  const ProtoPtr inner = box_proto(graph);
  // PROTO Pair [ field SFVec3f size 1 1 1 ] { Group { children [ Box { size IS size } ] }
  //                                           TimeSensor {} PositionInterpolator {} ROUTE … }
  auto outer = std::make_shared<Proto>();
  outer->id = 2;
  outer->name = "Pair";
  outer->interface.push_back({"size", FieldType::SFVec3f, EventKind::Field, Vec3f{1, 1, 1}});
  const NodePtr group = make(graph, "Group");
  const NodePtr box = graph.create_instance(inner).value();
  set(*group, "children", std::vector<NodePtr>{box});
  const NodePtr timer = make(graph, "TimeSensor"), mover = make(graph, "PositionInterpolator");
  outer->body = {group, timer, mover};
  outer->is_bindings.push_back({box, 0, 0});
  outer->routes.push_back({0, "", timer, std::uint16_t(index_of(*timer, "fraction_changed")), mover,
                           std::uint16_t(index_of(*mover, "set_fraction"))});
  ASSERT_TRUE(check_proto(*outer).ok());

  const NodePtr pair = graph.create_instance(outer).value();
  ASSERT_EQ(pair->instance_body().size(), 3u);
  const NodePtr box_copy = pair->instance_body()[0]->get_if<std::vector<NodePtr>>("children")->at(0);
  ASSERT_TRUE(box_copy->is_proto_instance());
  EXPECT_NE(box_copy, box);
  EXPECT_EQ(*box_copy->get_if<Vec3f>("size"), (Vec3f{1, 1, 1}));
  EXPECT_EQ(*box_copy->instance_body()[0]->get_if<Vec3f>("scale"), (Vec3f{1, 1, 1}));
  ASSERT_TRUE(graph.set_field(*pair, 0, Vec3f{7, 7, 7}).ok());
  EXPECT_EQ(*box_copy->instance_body()[0]->get_if<Vec3f>("scale"), (Vec3f{7, 7, 7}));
  ASSERT_EQ(pair->instance_routes().size(), 1u);
  EXPECT_EQ(pair->instance_routes()[0].from, pair->instance_body()[1]);
  EXPECT_EQ(pair->instance_routes()[0].to, pair->instance_body()[2]);

  systems::Limits limits;
  limits.max_proto_nesting = 0;
  SceneGraph shallow(limits);
  EXPECT_EQ(shallow.create_instance(outer).error().code, Errc::LimitExceeded);
  EXPECT_TRUE(shallow.create_instance(inner).ok());
}

// Each instance's nodes are counted before any is made, and only while the instance lives.
TEST(Proto, InstanceNodesAreCountedBeforeTheyAreMade) {
  systems::Limits limits;
  limits.max_proto_instance_nodes = 16;
  SceneGraph graph(limits);
  const ProtoPtr box = box_proto(graph);  // an instance is 3 nodes: Box, Transform, Shape
  // PROTO Twice [] { Group { children [ DEF B Box {} USE B ] } Box {} }: 1 + 1 + 3 + 3 nodes.
  auto twice = std::make_shared<Proto>();
  twice->id = 2;
  twice->name = "Twice";
  NodePtr shared = graph.create_instance(box).value();
  const NodePtr group = make(graph, "Group");
  set(*group, "children", std::vector<NodePtr>{shared, shared});
  twice->body = {group, graph.create_instance(box).value()};
  const std::uint64_t made = graph.nodes_created();
  const NodePtr first = graph.create_instance(twice).value();
  EXPECT_EQ(graph.nodes_created() - made, 8u);

  const std::uint64_t alive = graph.node_count();
  const auto refused = graph.create_instance(box);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, Errc::LimitExceeded);
  EXPECT_EQ(refused.error().message, "an instance of PROTO Box makes 3 nodes: PROTO instances would hold 17, more than 16");
  EXPECT_EQ(graph.nodes_created(), made + 8);  // nothing made
  EXPECT_EQ(graph.node_count(), alive);

  twice->body.clear();  // the declaration's two Box instances go: 8 nodes held
  shared.reset();
  EXPECT_TRUE(graph.create_instance(box).ok());

  systems::Limits few;
  few.max_node_count = 4;
  SceneGraph small(few);
  const ProtoPtr small_box = box_proto(small);  // 2 nodes alive
  const auto too_many = small.create_instance(small_box);
  ASSERT_FALSE(too_many.ok());
  EXPECT_EQ(too_many.error().message, "an instance of PROTO Box makes 3 nodes: more than 4 nodes");
  EXPECT_EQ(small.node_count(), 2u);
}

TEST(Proto, DeclarationsAreChecked) {
  SceneGraph graph;
  const auto broken = [&](auto&& edit) {
    auto proto = std::make_shared<Proto>(*box_proto(graph));
    edit(*proto);
    return check_proto(*proto).ok();
  };
  EXPECT_TRUE(broken([](Proto&) {}));
  EXPECT_FALSE(broken([](Proto& p) { p.interface[0].default_value = 1.0f; }));
  EXPECT_FALSE(broken([](Proto& p) { p.interface.push_back(p.interface[0]); }));
  EXPECT_FALSE(broken([](Proto& p) {
    p.interface[0].type = FieldType::SFVec2f;
    p.interface[0].default_value = Vec2f{};
  }));
  EXPECT_FALSE(broken([](Proto& p) { p.is_bindings[0].proto_field = 1; }));
  EXPECT_FALSE(broken([](Proto& p) { p.is_bindings[0].node_field = 99; }));
  EXPECT_FALSE(broken([&](Proto& p) { p.is_bindings[0].node = make(graph, "Transform"); }));
  EXPECT_FALSE(broken([](Proto& p) { p.is_extern = true; }));
  // A body `field` may be IS-bound to an interface `field`, or an `exposedField` as GPAC allows
  // (docs/DECISIONS.md G6), never to an event.
  EXPECT_FALSE(broken([&](Proto& p) {
    const NodePtr fdp = make(graph, "FDP");
    p.body.push_back(fdp);
    p.interface.push_back({"ortho", FieldType::SFBool, EventKind::EventIn, empty_value(FieldType::SFBool)});
    p.is_bindings.push_back({fdp, std::uint16_t(index_of(*fdp, "useOrthoTexture")), 1});
  }));
  EXPECT_TRUE(broken([&](Proto& p) {
    const NodePtr fdp = make(graph, "FDP");
    p.body.push_back(fdp);
    p.interface.push_back({"ortho", FieldType::SFBool, EventKind::Field, true});
    p.is_bindings.push_back({fdp, std::uint16_t(index_of(*fdp, "useOrthoTexture")), 1});
  }));
}

TEST(Proto, ExternProtoInstancesHaveOnlyTheirInterface) {
  SceneGraph graph;
  auto proto = std::make_shared<Proto>();
  proto->id = 3;
  proto->name = "Remote";
  proto->is_extern = true;
  proto->extern_urls = {Url{true, 12, ""}, Url{false, 0, "http://example.com/lib.mp4#Remote"}};
  proto->interface.push_back({"set_on", FieldType::SFBool, EventKind::EventIn, {}});
  proto->interface.push_back({"label", FieldType::MFString, EventKind::Field, std::vector<std::string>{"a"}});
  ASSERT_TRUE(graph.add_proto(proto).ok());
  const NodePtr instance = graph.create_instance(proto).value();
  EXPECT_TRUE(instance->instance_body().empty());
  EXPECT_EQ(instance->get<bool>(0), false);  // eventIn: empty value
  EXPECT_EQ(*instance->get_if<std::vector<std::string>>("label"), std::vector<std::string>{"a"});
  EXPECT_EQ(instance->field_info(0).spec, nullptr);
  EXPECT_EQ(visit_order(instance), std::vector<std::string>{"Remote"});
}

TEST(Script, KeepsSourceAndDeclaredFields) {
  SceneGraph graph;
  const NodePtr script = make(graph, "Script");
  const NodePtr target = make(graph, "Transform");
  set(*script, "url", std::vector<ScriptSource>{{"javascript: function set_x(v) { out = v; }"}});
  ASSERT_TRUE(script->add_script_field({"set_x", FieldType::SFInt32, EventKind::EventIn, {}}).ok());
  ASSERT_TRUE(script->add_script_field({"out", FieldType::SFInt32, EventKind::EventOut, {}}).ok());
  ASSERT_TRUE(script->add_script_field({"node", FieldType::SFNode, EventKind::Field, target}).ok());
  EXPECT_FALSE(script->add_script_field({"out", FieldType::SFInt32, EventKind::EventOut, {}}).ok());
  EXPECT_FALSE(script->add_script_field({"bad", FieldType::SFFloat, EventKind::Field, std::int32_t{1}}).ok());
  EXPECT_EQ(script->field_count(), script->spec().fields.size() + 3);
  EXPECT_EQ(script->script_fields().size(), 3u);
  EXPECT_EQ(script->get_if<std::vector<ScriptSource>>("url")->at(0).text.substr(0, 11), "javascript:");
  EXPECT_EQ(*script->get_if<NodePtr>("node"), target);
  const std::size_t out = index_of(*script, "out");
  EXPECT_EQ(script->field_info(out).event, EventKind::EventOut);
  // A Script's node fields are references, not children: a USE of an ancestor is allowed.
  const NodePtr group = make(graph, "Group");
  set(*group, "children", std::vector<NodePtr>{script});
  EXPECT_TRUE(script->set(index_of(*script, "node"), group).ok());
  EXPECT_EQ(visit_order(group), (std::vector<std::string>{"Group", "Script"}));
  EXPECT_TRUE(graph.add_route({0, "", script, std::uint16_t(out), script, std::uint16_t(index_of(*script, "set_x"))}).ok());
}

TEST(Traverse, VisitorSkipsAndLeaves) {
  SceneGraph graph;
  const FaceScene scene(graph);
  struct Recorder : Visitor {
    bool enter(Node& node) override {
      events.push_back("enter " + std::string(node.type_name()));
      return node.type_name() != "FDP";  // the renderer does not draw fdp
    }
    void leave(Node& node) override { events.push_back("leave " + std::string(node.type_name())); }
    std::vector<std::string> events;
  } recorder;
  ASSERT_TRUE(traverse(graph.root(), recorder).ok());
  EXPECT_EQ(recorder.events, (std::vector<std::string>{"enter Group", "enter Face", "enter FAP", "leave FAP",
                                                       "enter FDP", "leave Face", "leave Group"}));
  EXPECT_TRUE(traverse(nullptr, recorder).ok());
}

TEST(Traverse, DepthLimit) {
  SceneGraph graph;
  const FaceScene scene(graph);
  int entered = 0;
  const auto counted = [&](Node&) {
    ++entered;
    return true;
  };
  const auto shallow = traverse(graph.root(), counted, 3);  // Group, Face, FAP, FDP; not FaceDefTables
  ASSERT_FALSE(shallow.ok());
  EXPECT_EQ(shallow.error().code, Errc::LimitExceeded);
  EXPECT_EQ(entered, 4);
  entered = 0;
  EXPECT_TRUE(traverse(graph.root(), counted, 4).ok());
  EXPECT_EQ(entered, 5);
}

TEST(SceneGraph, ReplaceSceneChecksBeforeChanging) {
  SceneGraph graph;
  const FaceScene scene(graph);
  SceneContent bad;
  bad.root = make(graph, "Group");
  bad.routes.push_back({1, "", scene.fap, 0, nullptr, 0});
  EXPECT_FALSE(graph.replace_scene(std::move(bad)).ok());
  EXPECT_EQ(graph.root(), scene.group);
  EXPECT_EQ(graph.find_by_name("FACE"), scene.face);
  SceneContent twice;
  twice.protos = {box_proto(graph), box_proto(graph)};
  EXPECT_FALSE(graph.replace_scene(std::move(twice)).ok());
  ASSERT_TRUE(graph.replace_scene({}).ok());
  EXPECT_EQ(graph.root(), nullptr);
  EXPECT_EQ(graph.find_by_name("FACE"), nullptr);
  EXPECT_EQ(graph.generation(), 2u);
  EXPECT_TRUE(graph.find_all(0).empty());
}

}  // namespace
}  // namespace m4f::bifs
