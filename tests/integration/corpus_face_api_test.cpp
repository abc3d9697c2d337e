// The nine face scenes of the corpus (bifs/face/*) through the scene graph API: each scene.mp4 is
// decoded with all its commands (and, for the scenes with timed commands, up to each command
// time), and every field of every node is compared with source.bt. The expected values are
// transcribed by hand from source.bt; a field source.bt does not write must hold its table
// default, which for a FAP integer is +I, "not set" (bifs.md §10.4). Each test prints how many
// field values it asserted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "tests/support/corpus.hpp"
#include "tests/support/scene_file.hpp"

namespace m4f::test {
namespace {

namespace fs = std::filesystem;
using bifs::FieldValue;
using bifs::NodePtr;
using bifs::Rotation;
using bifs::Url;
using bifs::Vec2f;
using bifs::Vec3f;
using Int32s = std::vector<std::int32_t>;
using Floats = std::vector<float>;
using Vec2fs = std::vector<Vec2f>;
using Vec3fs = std::vector<Vec3f>;
using Nodes = std::vector<NodePtr>;

// The fields source.bt writes for one node, in any order. A node value is compared by identity.
using Written = std::vector<std::pair<std::string_view, FieldValue>>;

template <class T>
bool close_item(const T& got, const T& want, float tolerance) {
  if constexpr (std::is_same_v<T, float>) {
    return got == want || std::fabs(got - want) <= tolerance;  // == for the infinite QP bounds
  } else if constexpr (std::is_same_v<T, Vec2f>) {
    return close_item(got.x, want.x, tolerance) && close_item(got.y, want.y, tolerance);
  } else if constexpr (std::is_same_v<T, Vec3f>) {
    return close_item(got.x, want.x, tolerance) && close_item(got.y, want.y, tolerance) &&
           close_item(got.z, want.z, tolerance);
  } else if constexpr (std::is_same_v<T, Rotation>) {
    return close_item(got.x, want.x, tolerance) && close_item(got.y, want.y, tolerance) &&
           close_item(got.z, want.z, tolerance) && close_item(got.angle, want.angle, tolerance);
  } else {
    return got == want;
  }
}

// Equal, float components within `tolerance` (0: exactly, as unquantised floats are coded as
// IEEE singles).
bool close(const FieldValue& got, const FieldValue& want, float tolerance) {
  if (got.index() != want.index()) return false;
  return std::visit(
      [&](const auto& value) {
        using T = std::decay_t<decltype(value)>;
        const T& expected = std::get<T>(want);
        if constexpr (bifs::is_mf_v<T>) {
          if (value.size() != expected.size()) return false;
          for (std::size_t i = 0; i < value.size(); ++i)
            if (!close_item<typename T::value_type>(value[i], expected[i], tolerance)) return false;
          return true;
        } else {
          return close_item(value, expected, tolerance);
        }
      },
      got);
}

template <class T>
void show_item(std::ostream& out, const T& value) {
  if constexpr (std::is_same_v<T, bool>) {
    out << (value ? "TRUE" : "FALSE");
  } else if constexpr (std::is_same_v<T, std::int32_t>) {
    if (bifs::is_unset_fap(value)) out << "+I";
    else out << value;
  } else if constexpr (std::is_arithmetic_v<T>) {
    out << value;
  } else if constexpr (std::is_same_v<T, std::string>) {
    out << '"' << value << '"';
  } else if constexpr (std::is_same_v<T, Vec2f>) {
    out << value.x << ' ' << value.y;
  } else if constexpr (std::is_same_v<T, Vec3f>) {
    out << value.x << ' ' << value.y << ' ' << value.z;
  } else if constexpr (std::is_same_v<T, Rotation>) {
    out << value.x << ' ' << value.y << ' ' << value.z << ' ' << value.angle;
  } else if constexpr (std::is_same_v<T, NodePtr>) {
    if (!value) out << "NULL";
    else out << value->type_name() << (value->name().empty() ? "" : " " + value->name());
  } else if constexpr (std::is_same_v<T, Url>) {
    if (value.is_od) out << "od:" << value.od_id;
    else out << '"' << value.url << '"';
  } else {
    out << "(a value of another type)";
  }
}

std::string show(const FieldValue& value) {
  std::ostringstream out;
  out << std::setprecision(9);
  std::visit(
      [&](const auto& slot) {
        using T = std::decay_t<decltype(slot)>;
        if constexpr (bifs::is_mf_v<T>) {
          out << '[';
          for (std::size_t i = 0; i < slot.size(); ++i) {
            if (i > 0) out << ", ";
            show_item(out, static_cast<typename T::value_type>(slot[i]));
          }
          out << ']';
        } else {
          show_item(out, slot);
        }
      },
      value);
  return out.str();
}

// The fields of the nodes of one scene against source.bt, counting what was asserted.
class SceneCheck {
 public:
  explicit SceneCheck(std::string scene) : scene_(std::move(scene)) {}

  // `node` is a `type` whose fields named in `written` have those values; the node-valued fields
  // named in `linked` are set (their nodes are checked on their own); every other field holds its
  // table default, which for a FAP integer is "not set". eventIn/eventOut fields hold no state
  // and are skipped.
  void node(const NodePtr& node, std::string_view type, const Written& written,
            std::initializer_list<std::string_view> linked = {}, float tolerance = 0) {
    if (!node) {
      ADD_FAILURE() << scene_ << ": no " << type << " node";
      return;
    }
    if (node->type_name() != type) {
      ADD_FAILURE() << scene_ << ": a " << node->type_name() << " where source.bt has a " << type;
      return;
    }
    const auto listed = [&](std::string_view name) {
      return std::ranges::any_of(written, [&](const auto& field) { return field.first == name; }) ||
             std::ranges::find(linked, name) != linked.end();
    };
    for (const auto& [name, want] : written) {
      const FieldValue* got = node->field(name);
      if (got == nullptr) {
        ADD_FAILURE() << scene_ << ": " << type << " has no field " << name;
        continue;
      }
      EXPECT_TRUE(close(*got, want, tolerance))
          << scene_ << ": " << type << "." << name << " is " << show(*got) << ", source.bt has " << show(want);
      ++written_;
    }
    for (const std::string_view name : linked) {
      const FieldValue* got = node->field(name);
      if (got == nullptr || !bifs::is_node_type(bifs::type_of(*got))) {
        ADD_FAILURE() << scene_ << ": " << type << " has no node field " << name;
        continue;
      }
      const bool set = std::holds_alternative<NodePtr>(*got) ? std::get<NodePtr>(*got) != nullptr
                                                             : !std::get<Nodes>(*got).empty();
      EXPECT_TRUE(set) << scene_ << ": " << type << "." << name << " is empty, source.bt sets it";
      ++linked_;
    }
    for (std::size_t i = 0; i < node->field_count(); ++i) {
      const bifs::FieldInfo info = node->field_info(i);
      if (info.event == bifs::EventKind::EventIn || info.event == bifs::EventKind::EventOut) continue;
      if (listed(info.name)) continue;
      const FieldValue want = bifs::default_value(*info.spec);
      const FieldValue& got = node->value(i);
      if (const auto* fap = std::get_if<std::int32_t>(&want); fap != nullptr && bifs::is_unset_fap(*fap)) {
        const auto* value = std::get_if<std::int32_t>(&got);
        EXPECT_TRUE(value != nullptr && bifs::is_unset_fap(*value))
            << scene_ << ": " << type << "." << info.name << " is " << show(got) << ", not set in source.bt";
        ++unset_;
        continue;
      }
      EXPECT_TRUE(close(got, want, 0)) << scene_ << ": " << type << "." << info.name << " is " << show(got)
                                       << ", source.bt leaves it at its default " << show(want);
      ++defaults_;
    }
  }

  void report() const {
    std::cout << scene_ << ": " << written_ << " fields as source.bt writes them, " << linked_
              << " node fields set, " << unset_ << " FAPs not set, " << defaults_ << " fields at their defaults\n";
    ::testing::Test::RecordProperty("written", int(written_));
    ::testing::Test::RecordProperty("linked", int(linked_));
    ::testing::Test::RecordProperty("unset", int(unset_));
    ::testing::Test::RecordProperty("defaults", int(defaults_));
  }

 private:
  std::string scene_;
  std::size_t written_ = 0, linked_ = 0, unset_ = 0, defaults_ = 0;
};

NodePtr sf(const NodePtr& node, std::string_view field) {
  const NodePtr* value = node ? node->get_if<NodePtr>(field) : nullptr;
  return value != nullptr ? *value : nullptr;
}
Nodes mf(const NodePtr& node, std::string_view field) {
  const Nodes* value = node ? node->get_if<Nodes>(field) : nullptr;
  return value != nullptr ? *value : Nodes{};
}

struct Scene {
  bifs::SceneGraph graph;
  systems::demux::OdTable ods;

  Nodes faces() const { return graph.find_all(bifs::node_by_name("Face")->tag); }
};

// scene.mp4 of face scene `name`, decoded through the library with its OD stream, up to `until`
// seconds (all of it by default); nullptr (and a failure) when it does not decode.
std::unique_ptr<Scene> decode(const fs::path& root, std::string_view name, std::optional<double> until = std::nullopt,
                              bifs::QuantOptions quant = {}) {
  auto scene = std::make_unique<Scene>();
  const auto failure = decode_scene_file(root / "bifs/face" / name / "scene.mp4", scene->graph,
                                         {.until = until, .ods = &scene->ods, .quant = quant});
  if (failure) {
    ADD_FAILURE() << name << ": " << failure->describe();
    return nullptr;
  }
  return scene;
}

TEST(CorpusFaceApi, Face1FapWithVisemeAndExpression) {
  M4F_REQUIRE_CORPUS(root);
  const auto scene = decode(root, "face1");
  ASSERT_TRUE(scene);
  SceneCheck check("face1");
  const NodePtr face = scene->graph.find_by_name("FACE1");
  const NodePtr fap = scene->graph.find_by_name("FAP1");
  ASSERT_TRUE(face && fap);
  EXPECT_EQ(scene->faces(), Nodes{face});

  const NodePtr& group = scene->graph.root();
  check.node(group, "Group", {}, {"children"});
  ASSERT_EQ(mf(group, "children").size(), 1u);
  const NodePtr transform = mf(group, "children")[0];
  check.node(transform, "Transform", {{"translation", Vec3f{0, 0, -1}}, {"children", Nodes{face}}});
  check.node(face, "Face", {{"fap", fap}});
  check.node(fap, "FAP",
             {{"open_jaw", 100}, {"lower_t_midlip", -20}, {"stretch_l_corner", 0}, {"head_yaw", 512}, {"pull_r_ear", 7}},
             {"viseme", "expression"});
  check.node(sf(fap, "viseme"), "Viseme",
             {{"viseme_select1", 3}, {"viseme_select2", 7}, {"viseme_blend", 32}, {"viseme_def", true}});
  check.node(sf(fap, "expression"), "Expression",
             {{"expression_select1", 2}, {"expression_intensity1", 40}, {"expression_select2", 5},
              {"expression_intensity2", 10}, {"init_face", true}, {"expression_def", false}});
  check.report();
}

TEST(CorpusFaceApi, Face2FdpWithMeshTransformAndSceneGraph) {
  M4F_REQUIRE_CORPUS(root);
  const auto scene = decode(root, "face2");
  ASSERT_TRUE(scene);
  SceneCheck check("face2");
  const NodePtr face = scene->graph.find_by_name("FACE2");
  const NodePtr skin = scene->graph.find_by_name("SKIN");
  const NodePtr jaw = scene->graph.find_by_name("JAW");
  ASSERT_TRUE(face && skin && jaw);
  EXPECT_EQ(scene->faces(), Nodes{face});

  check.node(scene->graph.root(), "Group", {{"children", Nodes{face}}});
  check.node(face, "Face", {}, {"fdp", "fap"});
  check.node(sf(face, "fap"), "FAP", {{"open_jaw", 10}});
  const NodePtr fdp = sf(face, "fdp");
  // The USEs in faceDefTables name the nodes faceSceneGraph DEFs (GPAC codes faceSceneGraph first).
  check.node(fdp, "FDP", {{"useOrthoTexture", true}, {"faceSceneGraph", Nodes{skin, jaw}}},
             {"featurePointsCoord", "textureCoord", "faceDefTables"});
  check.node(sf(fdp, "featurePointsCoord"), "Coordinate",
             {{"point", Vec3fs{{0, 0, 0}, {0.1f, 0.2f, 0.3f}, {-0.5f, 1.5f, 2.25f}}}});
  check.node(sf(fdp, "textureCoord"), "TextureCoordinate", {{"point", Vec2fs{{0, 0}, {1, 0}, {0.5f, 1}}}});
  const Nodes tables = mf(fdp, "faceDefTables");
  ASSERT_EQ(tables.size(), 1u);
  check.node(tables[0], "FaceDefTables", {{"fapID", 3}, {"highLevelSelect", 2}}, {"faceDefMesh", "faceDefTransform"});
  const Nodes meshes = mf(tables[0], "faceDefMesh");
  ASSERT_EQ(meshes.size(), 1u);
  check.node(meshes[0], "FaceDefMesh",
             {{"faceSceneGraphNode", skin},
              {"intervalBorders", Int32s{-100, 0, 100}},
              {"coordIndex", Int32s{0, 2}},
              {"displacements", Vec3fs{{0, 0.01f, 0}, {0, 0.02f, 0}, {0, -0.01f, 0}, {0, -0.02f, 0}}}});
  const Nodes transforms = mf(tables[0], "faceDefTransform");
  ASSERT_EQ(transforms.size(), 1u);
  check.node(transforms[0], "FaceDefTransform",
             {{"faceSceneGraphNode", jaw},
              {"fieldId", 2},
              {"rotationDef", Rotation{1, 0, 0, 0.5f}},
              {"scaleDef", Vec3f{1, 1, 1}},
              {"translationDef", Vec3f{0, -0.1f, 0}}});
  check.node(skin, "Shape", {}, {"geometry"});
  const NodePtr mesh = sf(skin, "geometry");
  check.node(mesh, "IndexedFaceSet", {{"coordIndex", Int32s{0, 1, 2, -1}}}, {"coord"});
  check.node(sf(mesh, "coord"), "Coordinate", {{"point", Vec3fs{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}});
  check.node(jaw, "Transform", {}, {"children"});
  ASSERT_EQ(mf(jaw, "children").size(), 1u);
  const NodePtr shape = mf(jaw, "children")[0];
  check.node(shape, "Shape", {}, {"geometry"});
  check.node(sf(shape, "geometry"), "Box", {{"size", Vec3f{0.2f, 0.1f, 0.1f}}});
  check.report();
}

// FIT of face3 and face4_qp: the same values, coded as 32-bit integers in face3 and as
// category-13 integers under face4_qp's QuantizationParameter (bifs.md §10.3).
// A function, not a namespace-scope constant: GCC 12 needs gigabytes to compile the constant.
Written fit_fields() {
  return {{"FAPs", Int32s{3, 4, -1, 5}},
          {"Graph", Int32s{3, 4, 4, 5}},
          {"numeratorExp", Int32s{1, 0, 2}},
          {"denominatorExp", Int32s{0, 1, 0}},
          {"numeratorImpulse", Int32s{0, 1023}},
          {"numeratorTerms", Int32s{2, 1}},
          {"denominatorTerms", Int32s{1, 1}},
          {"numeratorCoefs", Floats{0.5f, -0.25f, 1.0f}},
          {"denominatorCoefs", Floats{2.0f, 1.5f}}};
}

TEST(CorpusFaceApi, Face3Fit) {
  M4F_REQUIRE_CORPUS(root);
  const auto scene = decode(root, "face3");
  ASSERT_TRUE(scene);
  SceneCheck check("face3");
  const Nodes faces = scene->faces();
  ASSERT_EQ(faces.size(), 1u);
  check.node(scene->graph.root(), "Group", {{"children", faces}});
  check.node(faces[0], "Face", {}, {"fap", "fit"});
  check.node(sf(faces[0], "fap"), "FAP", {{"open_jaw", 50}, {"lower_t_midlip", 25}});
  check.node(sf(faces[0], "fit"), "FIT", fit_fields());
  check.report();
}

// face4_qp as decoded with some quantisation options; `translation_def` is what they read from
// the FaceDefTransform's bits (see the test).
void check_face4(SceneCheck& check, const Scene& scene, Vec3f translation_def) {
  const Nodes faces = scene.faces();
  ASSERT_EQ(faces.size(), 1u);
  const NodePtr jaw = scene.graph.find_by_name("JAW");
  ASSERT_TRUE(jaw);
  const Nodes children = mf(scene.graph.root(), "children");
  ASSERT_EQ(children.size(), 2u);
  check.node(scene.graph.root(), "Group", {{"children", Nodes{children[0], faces[0]}}});
  check.node(children[0], "QuantizationParameter",
             {{"isLocal", false},
              {"position3DQuant", true},
              {"position3DMin", Vec3f{-2, -2, -2}},
              {"position3DMax", Vec3f{2, 2, 2}},
              {"position3DNbBits", 12}});
  const NodePtr face = faces[0];
  check.node(face, "Face", {}, {"fap", "fdp", "fit"});
  const NodePtr fap = sf(face, "fap");
  // FAP integers are category 0: 32 bits even under the QP; the Viseme and Expression integers
  // are category 13 (bifs.md §10.3), exact at their bit widths.
  check.node(fap, "FAP", {{"open_jaw", 100}, {"depress_chin", -3}}, {"viseme", "expression"});
  check.node(sf(fap, "viseme"), "Viseme",
             {{"viseme_select1", 3}, {"viseme_select2", 7}, {"viseme_blend", 32}, {"viseme_def", true}});
  check.node(sf(fap, "expression"), "Expression",
             {{"expression_select1", 2}, {"expression_intensity1", 40}, {"expression_select2", 5},
              {"expression_intensity2", 10}, {"init_face", true}});
  const NodePtr fdp = sf(face, "fdp");
  check.node(fdp, "FDP", {{"faceSceneGraph", Nodes{jaw}}}, {"featurePointsCoord", "faceDefTables"});
  // 12 bits over [-2, 2]: a point is within half a step of what source.bt writes.
  constexpr float kHalfStep = 0.5f * 4.0f / 4095.0f + 1e-6f;
  check.node(sf(fdp, "featurePointsCoord"), "Coordinate",
             {{"point", Vec3fs{{0, 0, 0}, {0.1f, 0.2f, 0.3f}, {-0.5f, 1.5f, 1.25f}}}}, {}, kHalfStep);
  const Nodes tables = mf(fdp, "faceDefTables");
  ASSERT_EQ(tables.size(), 1u);
  check.node(tables[0], "FaceDefTables", {{"fapID", 3}, {"highLevelSelect", 2}}, {"faceDefTransform"});
  const Nodes transforms = mf(tables[0], "faceDefTransform");
  ASSERT_EQ(transforms.size(), 1u);
  check.node(transforms[0], "FaceDefTransform",
             {{"faceSceneGraphNode", jaw}, {"fieldId", 2}, {"translationDef", translation_def}});
  check.node(jaw, "Transform", {}, {"children"});
  ASSERT_EQ(mf(jaw, "children").size(), 1u);
  const NodePtr shape = mf(jaw, "children")[0];
  check.node(shape, "Shape", {}, {"geometry"});
  check.node(sf(shape, "geometry"), "Sphere", {{"radius", 0.1f}});  // a size: sizeQuant is off
  check.node(sf(face, "fit"), "FIT", fit_fields());
}

TEST(CorpusFaceApi, Face4QuantisedFaceNodes) {
  M4F_REQUIRE_CORPUS(root);
  // source.bt writes translationDef 0 -0.1 0, but the bits hold q = 0 0 0: GPAC's encoder
  // quantised it against its table's [0, 0] bounds (fixtures README, bifs.md §10.5), and GPAC's
  // decoder reads 0 0 0 back (dump.bt), as ours does by default (docs/DECISIONS.md D7). Read
  // with bifs.md's (-inf, +inf) for bound-less fields, q = 0 is the QP's minimum.
  SceneCheck check("face4_qp");
  const auto gpac = decode(root, "face4_qp");
  ASSERT_TRUE(gpac);
  check_face4(check, *gpac, Vec3f{0, 0, 0});
  const auto standard = decode(root, "face4_qp", std::nullopt, {.gpac_missing_bounds = false});
  ASSERT_TRUE(standard);
  check_face4(check, *standard, Vec3f{-2, -2, -2});
  check.report();
}

TEST(CorpusFaceApi, Face5FieldReplacementsAtEachTime) {
  M4F_REQUIRE_CORPUS(root);
  SceneCheck check("face5_cmds");
  // The scene at 0 s, after AT 500 and after AT 1000 (the last AU).
  for (const std::optional<double> until : {std::optional<double>(0.0), std::optional<double>(0.5), std::optional<double>()}) {
    SCOPED_TRACE(until ? "at " + std::to_string(*until) + " s" : "all commands");
    const auto scene = decode(root, "face5_cmds", until);
    ASSERT_TRUE(scene);
    const NodePtr face = scene->graph.find_by_name("FACE5");
    const NodePtr fap = scene->graph.find_by_name("FAP5");
    const NodePtr viseme = scene->graph.find_by_name("VIS5");
    ASSERT_TRUE(face && fap && viseme);
    EXPECT_EQ(scene->faces(), Nodes{face});
    check.node(scene->graph.root(), "Group", {{"children", Nodes{face}}});
    if (!until) {
      check.node(face, "Face", {{"fap", fap}}, {"fit"});
      check.node(sf(face, "fit"), "FIT", {{"FAPs", Int32s{3, -1}}});
      check.node(fap, "FAP", {{"open_jaw", 200}, {"viseme", viseme}}, {"expression"});
      check.node(sf(fap, "expression"), "Expression", {{"expression_select1", 4}, {"expression_intensity1", 63}});
    } else {
      check.node(face, "Face", {{"fap", fap}});
      check.node(fap, "FAP", {{"open_jaw", *until < 0.5 ? 10 : 200}, {"viseme", viseme}});
    }
    if (until && *until < 0.5) check.node(viseme, "Viseme", {{"viseme_select1", 1}});
    else check.node(viseme, "Viseme", {{"viseme_select1", 1}, {"viseme_blend", 12}});
  }
  check.report();
}

TEST(CorpusFaceApi, Face6TtsSourceThroughAnObjectDescriptor) {
  M4F_REQUIRE_CORPUS(root);
  const auto scene = decode(root, "face6_od");
  ASSERT_TRUE(scene);
  SceneCheck check("face6_od");
  const Nodes faces = scene->faces();
  ASSERT_EQ(faces.size(), 1u);
  check.node(scene->graph.root(), "Group", {{"children", faces}});
  check.node(faces[0], "Face", {}, {"fap", "ttsSource", "renderedFace"});
  check.node(sf(faces[0], "fap"), "FAP", {{"open_jaw", 1}});
  check.node(sf(faces[0], "ttsSource"), "AudioSource", {{"url", std::vector<Url>{Url{.is_od = true, .od_id = 10, .url = {}}}}});
  const Nodes rendered = mf(faces[0], "renderedFace");
  ASSERT_EQ(rendered.size(), 1u);
  check.node(rendered[0], "Shape", {}, {"geometry"});
  check.node(sf(rendered[0], "geometry"), "Sphere", {{"radius", 0.5f}});
  // The OD the ttsSource URL names, from the scene's OD stream (UPDATE OD at 0).
  const auto* od = scene->ods.find(10);
  ASSERT_NE(od, nullptr);
  EXPECT_EQ(od->url, "tts_stream.mp4");
  check.report();
}

TEST(CorpusFaceApi, Face7ManyFapsRoutesAndEdits) {
  M4F_REQUIRE_CORPUS(root);
  SceneCheck check("face7_mask_routes");
  const Written fapa = {{"open_jaw", 1},         {"lower_t_midlip", 2},  {"raise_b_midlip", 3},  {"stretch_l_corner", 4},
                        {"stretch_r_corner", 5}, {"lower_t_lip_lm", 6},  {"lower_t_lip_rm", 7},  {"lower_b_lip_lm", 8},
                        {"lower_b_lip_rm", 9},   {"raise_l_cornerlip", 10}, {"head_pitch", -11}, {"head_roll", 12},
                        {"tongue_roll", 13},     {"pull_l_ear", 14},     {"pull_r_ear", 15}};
  // The scene at 0 s, after AT 200 and after AT 400 (the last AU).
  for (const std::optional<double> until : {std::optional<double>(0.0), std::optional<double>(0.2), std::optional<double>()}) {
    SCOPED_TRACE(until ? "at " + std::to_string(*until) + " s" : "all commands");
    const auto scene = decode(root, "face7_mask_routes", until);
    ASSERT_TRUE(scene);
    const NodePtr fa = scene->graph.find_by_name("FA");
    const NodePtr fb = scene->graph.find_by_name("FB");
    const NodePtr fap_a = scene->graph.find_by_name("FAPA");
    const NodePtr fap_b = scene->graph.find_by_name("FAPB");
    ASSERT_TRUE(fa && fb && fap_a && fap_b);
    const Nodes faces = scene->faces();
    ASSERT_EQ(faces.size(), 3u);
    EXPECT_EQ(faces[0], fa);
    EXPECT_EQ(faces[1], fb);
    check.node(scene->graph.root(), "Group", {{"children", faces}});
    const bool first = until && *until < 0.2, last = !until;

    // FA's renderedFace: [Box]; INSERT AT [0] a Sphere at 200; DELETE [1], the Box, at 400.
    check.node(fa, "Face", {{"fap", fap_a}}, {"renderedFace"});
    const Nodes rendered = mf(fa, "renderedFace");
    ASSERT_EQ(rendered.size(), first || last ? 1u : 2u);
    for (std::size_t i = 0; i < rendered.size(); ++i) {
      check.node(rendered[i], "Shape", {}, {"geometry"});
      check.node(sf(rendered[i], "geometry"), !first && i == 0 ? "Sphere" : "Box", {});
    }
    if (last) {
      check.node(fap_a, "FAP", fapa, {"viseme"});
      check.node(sf(fap_a, "viseme"), "Viseme", {{"viseme_select1", 9}});
    } else {
      check.node(fap_a, "FAP", fapa);
    }

    // Decoding applies no ROUTE: FAPB keeps the open_jaw it was written with.
    if (first) {
      check.node(fb, "Face", {{"fap", fap_b}});
    } else {
      check.node(fb, "Face", {{"fap", fap_b}}, {"fdp"});
      const NodePtr fdp = sf(fb, "fdp");
      check.node(fdp, "FDP", {{"useOrthoTexture", true}}, {"featurePointsCoord"});
      check.node(sf(fdp, "featurePointsCoord"), "Coordinate", {{"point", Vec3fs{{1, 2, 3}}}});
    }
    check.node(fap_b, "FAP", {{"open_jaw", 0}});
    check.node(faces[2], "Face", {{"fap", fap_a}});  // USE FAPA: the same node

    const std::vector<bifs::Route> routes(scene->graph.routes().begin(), scene->graph.routes().end());
    ASSERT_EQ(routes.size(), 2u);
    const std::pair<std::string_view, std::string_view> ends[] = {{"open_jaw", "open_jaw"}, {"head_roll", "head_yaw"}};
    for (std::size_t i = 0; i < routes.size(); ++i) {
      EXPECT_EQ(routes[i].from, fap_a);
      EXPECT_EQ(routes[i].from->field_info(routes[i].from_field).name, ends[i].first);
      EXPECT_EQ(routes[i].to, fap_b);
      EXPECT_EQ(routes[i].to->field_info(routes[i].to_field).name, ends[i].second);
    }
  }
  check.report();
}

TEST(CorpusFaceApi, Face8InATwoDimensionalScene) {
  M4F_REQUIRE_CORPUS(root);
  const auto scene = decode(root, "face8_2d");
  ASSERT_TRUE(scene);
  SceneCheck check("face8_2d");
  const Nodes faces = scene->faces();
  ASSERT_EQ(faces.size(), 1u);
  const NodePtr& group = scene->graph.root();
  check.node(group, "OrderedGroup", {}, {"children"});
  ASSERT_EQ(mf(group, "children").size(), 1u);
  check.node(mf(group, "children")[0], "Transform2D", {{"translation", Vec2f{10, 20}}, {"children", faces}});
  check.node(faces[0], "Face", {}, {"fap", "renderedFace"});
  check.node(sf(faces[0], "fap"), "FAP", {{"open_jaw", 5}});
  const Nodes rendered = mf(faces[0], "renderedFace");
  ASSERT_EQ(rendered.size(), 1u);
  check.node(rendered[0], "Shape", {}, {"geometry"});
  check.node(sf(rendered[0], "geometry"), "Box", {{"size", Vec3f{1, 1, 1}}});
  check.report();
}

TEST(CorpusFaceApi, Face9LongVectorsInFdpAndFit) {
  M4F_REQUIRE_CORPUS(root);
  const auto scene = decode(root, "face9_vector");
  ASSERT_TRUE(scene);
  SceneCheck check("face9_vector");
  const Nodes faces = scene->faces();
  ASSERT_EQ(faces.size(), 1u);
  const NodePtr skin = scene->graph.find_by_name("SKIN");
  ASSERT_TRUE(skin);
  check.node(scene->graph.root(), "Group", {{"children", faces}});
  check.node(faces[0], "Face", {}, {"fdp", "fit"});
  const NodePtr fdp = sf(faces[0], "fdp");
  check.node(fdp, "FDP", {{"faceSceneGraph", Nodes{skin}}}, {"featurePointsCoord", "faceDefTables"});
  check.node(sf(fdp, "featurePointsCoord"), "Coordinate",
             {{"point", Vec3fs{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}}}});
  const Nodes tables = mf(fdp, "faceDefTables");
  ASSERT_EQ(tables.size(), 1u);
  check.node(tables[0], "FaceDefTables", {{"fapID", 19}, {"highLevelSelect", 1}}, {"faceDefMesh"});
  const Nodes meshes = mf(tables[0], "faceDefMesh");
  ASSERT_EQ(meshes.size(), 1u);
  check.node(meshes[0], "FaceDefMesh",
             {{"faceSceneGraphNode", skin},
              {"intervalBorders", Int32s{-300, -200, -100, 0, 100, 200, 300, 400}},
              {"coordIndex", Int32s{0, 1, 2, 3, 4, 5, 6, 7}},
              {"displacements", Vec3fs{{0, 0.01f, 0}, {0, 0.02f, 0}, {0, 0.03f, 0}, {0, 0.04f, 0},
                                       {0, -0.01f, 0}, {0, -0.02f, 0}, {0, -0.03f, 0}, {0, -0.04f, 0}}}});
  check.node(skin, "Shape", {}, {"geometry"});
  const NodePtr mesh = sf(skin, "geometry");
  check.node(mesh, "IndexedFaceSet", {{"coordIndex", Int32s{0, 1, 2, -1}}}, {"coord"});
  check.node(sf(mesh, "coord"), "Coordinate", {{"point", Vec3fs{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}});
  check.node(sf(faces[0], "fit"), "FIT",
             {{"FAPs", Int32s{3, 4, 5, 6, 7, 8, 9, 10, 11, 12}},
              {"Graph", Int32s{3, 4, 4, 5, 5, 6, 6, 7, 7, 8}},
              {"numeratorCoefs", Floats{0.5f, -0.25f, 1.0f, 2, 3, 4, 5, 6}}});
  check.report();
}

}  // namespace
}  // namespace m4f::test
