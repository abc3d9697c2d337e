// The generated BIFS node tables (bifs/tables/node_tables.hpp): totals, the face-node rows of
// ../shared/spec/bifs.md §8-§9, the common nodes of §12, the NDT rules of §4.1, the id modes of
// §5.1 with the two template quirks, and an independent re-read of bifs/spec/nodes.txt.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "bifs/tables/node_tables.hpp"

namespace m4f::bifs {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

const NodeSpec& node_named(std::string_view name) {
  const NodeSpec* spec = node_by_name(name);
  if (spec == nullptr) ADD_FAILURE() << "no node " << name;
  return spec != nullptr ? *spec : node(0);
}

const FieldSpec& field_named(std::string_view node_name, std::string_view field_name) {
  const FieldSpec* field = node_named(node_name).field_by_name(field_name);
  if (field == nullptr) ADD_FAILURE() << "no field " << node_name << "." << field_name;
  return field != nullptr ? *field : node(0).fields[0];
}

NdtTag ndt(std::string_view name) {
  const auto tag = ndt_by_name(name);
  if (!tag) ADD_FAILURE() << "no NDT " << name;
  return tag.value_or(0);
}

unsigned width_of(unsigned values) {
  unsigned bits = 0;
  while ((1u << bits) < values) ++bits;
  return bits;
}

// "NDT:code/bits" of a node, in its own version's table.
std::string coded(std::string_view node_name, std::string_view ndt_name) {
  const NodeSpec& spec = node_named(node_name);
  const auto code = node_code(ndt(ndt_name), spec.tag);
  const NdtTable* table = ndt_table(ndt(ndt_name), spec.version);
  if (!code || table == nullptr) return "not a member";
  return std::string(ndt_name) + ":" + std::to_string(*code) + "/" + std::to_string(table->bits);
}

std::string id_bits(const NodeSpec& spec) {
  return std::to_string(spec.def_bits) + "/" + std::to_string(spec.in_bits) + "/" + std::to_string(spec.out_bits) +
         "/" + std::to_string(spec.dyn_bits);
}

std::string id_counts(const NodeSpec& spec) {
  return std::to_string(spec.def_count) + "/" + std::to_string(spec.in_count) + "/" + std::to_string(spec.out_count) +
         "/" + std::to_string(spec.dyn_count);
}

std::vector<double> numbers(const FieldSpec& field) {
  return {field.default_numbers.begin(), field.default_numbers.end()};
}

std::vector<std::string_view> strings(const FieldSpec& field) {
  return {field.default_strings.begin(), field.default_strings.end()};
}

TEST(BifsNodeTables, Totals) {
  EXPECT_EQ(node_count(), 195u);
  std::size_t fields = 0;
  for (NodeTag tag = 0; tag < node_count(); ++tag) fields += node(tag).fields.size();
  EXPECT_EQ(fields, 1816u);
  std::size_t tables = 0;
  for (NdtTag tag = 0; tag < ndt_count(); ++tag)
    for (unsigned version = 1; version <= kMaxBifsVersion; ++version) tables += ndt_table(tag, version) != nullptr;
  EXPECT_EQ(tables, 97u);
  EXPECT_EQ(ndt_count(), 54u);
}

TEST(BifsNodeTables, LookupsAreConsistent) {
  for (NodeTag tag = 0; tag < node_count(); ++tag) {
    const NodeSpec& spec = node(tag);
    EXPECT_EQ(spec.tag, tag);
    EXPECT_EQ(node_by_name(spec.name), &spec);
    EXPECT_EQ(std::to_string(spec.def_bits) + std::to_string(spec.in_bits) + std::to_string(spec.out_bits) +
                  std::to_string(spec.dyn_bits),
              std::to_string(width_of(spec.def_count)) + std::to_string(width_of(spec.in_count)) +
                  std::to_string(width_of(spec.out_count)) + std::to_string(width_of(spec.dyn_count)))
        << spec.name;
    for (std::uint16_t id = 0; id < spec.def_count; ++id) EXPECT_EQ(spec.field_by_def(id)->def_id, id);
    for (std::uint16_t id = 0; id < spec.in_count; ++id) EXPECT_EQ(spec.field_by_in(id)->in_id, id);
    for (std::uint16_t id = 0; id < spec.out_count; ++id) EXPECT_EQ(spec.field_by_out(id)->out_id, id);
    for (std::uint16_t id = 0; id < spec.dyn_count; ++id) EXPECT_EQ(spec.field_by_dyn(id)->dyn_id, id);
    EXPECT_EQ(spec.field_by_def(spec.def_count), nullptr);
    EXPECT_EQ(spec.field_by_in(spec.in_count), nullptr);
    EXPECT_EQ(spec.field_by_out(spec.out_count), nullptr);
    EXPECT_EQ(spec.field_by_dyn(spec.dyn_count), nullptr);
    for (const FieldSpec& field : spec.fields) {
      EXPECT_EQ(&spec.fields[field.all_id], &field);
      EXPECT_EQ(spec.field_by_name(field.name), &field);
      EXPECT_EQ(field.ndt != kNoNdt, single_of(field.type) == FieldType::SFNode) << spec.name << "." << field.name;
    }
    bool coded_somewhere = false;
    for (NdtTag ndt_tag = 0; ndt_tag < ndt_count(); ++ndt_tag) coded_somewhere |= node_in_ndt(tag, ndt_tag);
    EXPECT_TRUE(coded_somewhere) << spec.name;
  }
  EXPECT_EQ(node_by_name("NoSuchNode"), nullptr);
  EXPECT_EQ(node_by_name(""), nullptr);
  EXPECT_EQ(node_named("Group").field_by_name("noSuchField"), nullptr);
  EXPECT_FALSE(ndt_by_name("MF3DNode").has_value());
  EXPECT_EQ(ndt_name(ndt("SFWorldNode")), "SFWorldNode");
  EXPECT_EQ(ndt_table(ndt("SFWorldNode"), 0), nullptr);
  EXPECT_EQ(ndt_table(ndt("SFWorldNode"), kMaxBifsVersion + 1), nullptr);
}

TEST(BifsNodeTables, Names) {
  EXPECT_EQ(field_type_name(FieldType::SFUrl), "SFURL");
  EXPECT_EQ(field_type_name(FieldType::MFUrl), "MFURL");
  EXPECT_EQ(field_type_name(FieldType::MFVec4f), "MFVec4f");
  EXPECT_EQ(field_type_name(FieldType::SFNode), "SFNode");
  EXPECT_EQ(event_kind_name(EventKind::ExposedField), "exposedField");
  EXPECT_EQ(event_kind_name(EventKind::EventOut), "eventOut");
}

// §4.1: 1 reserved code (escape), 2 in version 2 (escape, PROTO); width ⌈log2(count + reserved)⌉;
// a node is coded only in its own version's tables.
TEST(BifsNodeTables, NdtTableRules) {
  for (NdtTag tag = 0; tag < ndt_count(); ++tag)
    for (unsigned version = 1; version <= kMaxBifsVersion; ++version) {
      const NdtTable* table = ndt_table(tag, version);
      if (table == nullptr) continue;
      SCOPED_TRACE(std::string(ndt_name(tag)) + " v" + std::to_string(version));
      EXPECT_EQ(table->ndt, tag);
      EXPECT_EQ(table->version, version);
      EXPECT_EQ(table->reserved_codes, version == 2 ? 2u : 1u);
      EXPECT_EQ(table->bits, width_of(unsigned(table->nodes.size()) + table->reserved_codes));
      for (std::size_t i = 0; i < table->nodes.size(); ++i) {
        EXPECT_EQ(node(table->nodes[i]).version, version);
        EXPECT_EQ(node_code(tag, table->nodes[i]), std::uint32_t(i + table->reserved_codes));
      }
    }
}

TEST(BifsNodeTables, VersionOneNdtSizes) {
  const std::vector<std::tuple<std::string_view, std::size_t, unsigned>> sizes = {
      {"SFWorldNode", 100, 7}, {"SF3DNode", 52, 6},        {"SF2DNode", 31, 5},       {"SFTopNode", 4, 3},
      {"SFGeometryNode", 17, 5}, {"SFTextureNode", 5, 3}, {"SFStreamingNode", 5, 3}, {"SFAudioNode", 7, 3},
      {"SFMaterialNode", 2, 2}};
  std::size_t v1_tables = 0;
  for (NdtTag tag = 0; tag < ndt_count(); ++tag) {
    const NdtTable* table = ndt_table(tag, 1);
    if (table == nullptr) continue;
    ++v1_tables;
    std::size_t count = 1;
    unsigned bits = 1;
    for (const auto& [name, n, b] : sizes)
      if (name == ndt_name(tag)) count = n, bits = b;
    EXPECT_EQ(table->nodes.size(), count) << ndt_name(tag);
    EXPECT_EQ(table->bits, bits) << ndt_name(tag);
  }
  EXPECT_EQ(v1_tables, 31u);
}

TEST(BifsNodeTables, TopNode) {
  const NdtTable* top = ndt_table(ndt("SFTopNode"), 1);
  ASSERT_NE(top, nullptr);
  EXPECT_EQ(top->bits, 3u);
  ASSERT_EQ(top->nodes.size(), 4u);
  EXPECT_EQ(coded("Group", "SFTopNode"), "SFTopNode:1/3");
  EXPECT_EQ(coded("Layer2D", "SFTopNode"), "SFTopNode:2/3");
  EXPECT_EQ(coded("Layer3D", "SFTopNode"), "SFTopNode:3/3");
  EXPECT_EQ(coded("OrderedGroup", "SFTopNode"), "SFTopNode:4/3");
  EXPECT_EQ(node_code(ndt("SFTopNode"), node_named("Transform").tag), std::nullopt);
}

// §8: codes, counts and widths of the face nodes.
TEST(BifsNodeTables, FaceNodeCodes) {
  struct Row {
    std::string_view node;
    std::vector<std::string> codes;
    std::string counts, bits;
  };
  const std::vector<Row> rows = {
      {"Face", {"SFWorldNode:36/7", "SF3DNode:14/6", "SF2DNode:8/5"}, "5/5/5/0", "3/3/3/0"},
      {"FAP", {"SFWorldNode:40/7", "SFFAPNode:1/1"}, "68/68/68/0", "7/7/7/0"},
      {"FDP", {"SFWorldNode:41/7", "SFFDPNode:1/1"}, "5/4/4/0", "3/2/2/0"},
      {"FIT", {"SFWorldNode:42/7", "SFFITNode:1/1"}, "9/9/9/0", "4/4/4/0"},
      {"FaceDefMesh", {"SFWorldNode:37/7", "SFFaceDefMeshNode:1/1"}, "4/0/0/0", "2/0/0/0"},
      {"FaceDefTables", {"SFWorldNode:38/7", "SFFaceDefTablesNode:1/1"}, "4/2/2/0", "2/1/1/0"},
      {"FaceDefTransform", {"SFWorldNode:39/7", "SFFaceDefTransformNode:1/1"}, "5/0/0/0", "3/0/0/0"},
      {"Viseme", {"SFWorldNode:99/7", "SFVisemeNode:1/1"}, "4/4/4/0", "2/2/2/0"},
      {"Expression", {"SFWorldNode:34/7", "SFExpressionNode:1/1"}, "6/6/6/0", "3/3/3/0"},
  };
  for (const Row& row : rows) {
    SCOPED_TRACE(row.node);
    const NodeSpec& spec = node_named(row.node);
    EXPECT_EQ(spec.version, 1u);
    EXPECT_FALSE(spec.script_coding);
    std::size_t memberships = 0;
    for (NdtTag tag = 0; tag < ndt_count(); ++tag) memberships += node_in_ndt(spec.tag, tag);
    EXPECT_EQ(memberships, row.codes.size());
    for (const std::string& code : row.codes) EXPECT_EQ(coded(row.node, code.substr(0, code.find(':'))), code);
    EXPECT_EQ(id_counts(spec), row.counts);
    EXPECT_EQ(id_bits(spec), row.bits);
  }
  EXPECT_FALSE(ndt_by_name("SFFaceNode").has_value());
}

TEST(BifsNodeTables, FaceFields) {
  const NodeSpec& face = node_named("Face");
  const std::vector<std::tuple<std::string_view, FieldType, std::string_view>> fields = {
      {"fap", FieldType::SFNode, "SFFAPNode"},          {"fdp", FieldType::SFNode, "SFFDPNode"},
      {"fit", FieldType::SFNode, "SFFITNode"},          {"ttsSource", FieldType::SFNode, "SFAudioNode"},
      {"renderedFace", FieldType::MFNode, "SF3DNode"}};
  ASSERT_EQ(face.fields.size(), fields.size());
  for (std::uint16_t i = 0; i < fields.size(); ++i) {
    const FieldSpec& field = face.fields[i];
    EXPECT_EQ(field.name, std::get<0>(fields[i]));
    EXPECT_EQ(field.type, std::get<1>(fields[i]));
    EXPECT_EQ(ndt_name(field.ndt), std::get<2>(fields[i]));
    EXPECT_EQ(field.event, EventKind::ExposedField);
    EXPECT_EQ(field.def_id, i);
    EXPECT_EQ(field.in_id, i);
    EXPECT_EQ(field.out_id, i);
    EXPECT_EQ(field.dyn_id, kNoId);
    EXPECT_TRUE(field.default_numbers.empty() && field.default_strings.empty());
  }
  EXPECT_EQ(face.fields[0].default_text, "NULL");
  EXPECT_EQ(face.fields[4].default_text, "[]");
  EXPECT_EQ(face.field_by_name("url"), nullptr);
}

TEST(BifsNodeTables, FapFieldsAreFapNumberMinusOne) {
  const NodeSpec& fap = node_named("FAP");
  ASSERT_EQ(fap.fields.size(), 68u);
  EXPECT_EQ(fap.fields[0].name, "viseme");
  EXPECT_EQ(ndt_name(fap.fields[0].ndt), "SFVisemeNode");
  EXPECT_EQ(fap.fields[1].name, "expression");
  EXPECT_EQ(ndt_name(fap.fields[1].ndt), "SFExpressionNode");
  const std::vector<std::string_view> from_zero = {"open_jaw", "thrust_jaw", "lift_l_cheek", "lift_r_cheek",
                                                   "tongue_roll"};
  for (std::uint16_t k = 0; k < 68; ++k) {
    const FieldSpec* field = fap.field_by_def(k);
    ASSERT_NE(field, nullptr);
    EXPECT_EQ(field->all_id, k);
    EXPECT_EQ(fap.field_by_in(k), field);
    EXPECT_EQ(fap.field_by_out(k), field);
    EXPECT_EQ(field->event, EventKind::ExposedField);
    if (k < 2) continue;
    SCOPED_TRACE(field->name);
    EXPECT_EQ(field->type, FieldType::SFInt32);
    EXPECT_EQ(numbers(*field), std::vector<double>{kInf});
    EXPECT_EQ(field->default_text, "+I");
    EXPECT_EQ(field->quant_category, 0u);
    EXPECT_EQ(field->anim_category, 0xFF);
    const bool non_negative = std::find(from_zero.begin(), from_zero.end(), field->name) != from_zero.end();
    EXPECT_EQ(field->bounds.has_min, non_negative);
    EXPECT_EQ(field->bounds.min, 0.0);
    EXPECT_FALSE(field->bounds.has_max);
  }
  EXPECT_EQ(fap.field_by_def(2)->name, "open_jaw");  // FAP 3
  EXPECT_EQ(fap.field_by_def(67)->name, "pull_r_ear");  // FAP 68
}

TEST(BifsNodeTables, FdpFields) {
  const NodeSpec& fdp = node_named("FDP");
  const std::vector<std::tuple<std::string_view, std::string_view, std::uint16_t>> rows = {
      {"featurePointsCoord", "SFCoordinateNode", 0}, {"textureCoord", "SFTextureCoordinateNode", 1},
      {"faceDefTables", "SFFaceDefTablesNode", 2}, {"faceSceneGraph", "SF3DNode", 3}};
  for (std::uint16_t i = 0; i < rows.size(); ++i) {
    const FieldSpec& field = fdp.fields[i];
    EXPECT_EQ(field.name, std::get<0>(rows[i]));
    EXPECT_EQ(ndt_name(field.ndt), std::get<1>(rows[i]));
    EXPECT_EQ(field.def_id, i);
    EXPECT_EQ(field.in_id, std::get<2>(rows[i]));
    EXPECT_EQ(field.out_id, std::get<2>(rows[i]));
  }
  EXPECT_EQ(fdp.fields[2].type, FieldType::MFNode);
  EXPECT_EQ(fdp.fields[3].type, FieldType::MFNode);
  const FieldSpec& ortho = fdp.fields[4];
  EXPECT_EQ(ortho.name, "useOrthoTexture");
  EXPECT_EQ(ortho.event, EventKind::Field);
  EXPECT_EQ(ortho.type, FieldType::SFBool);
  EXPECT_EQ(numbers(ortho), std::vector<double>{0});
  EXPECT_EQ(ortho.def_id, 4u);
  EXPECT_EQ(ortho.in_id, kNoId);
  EXPECT_EQ(ortho.out_id, kNoId);
}

TEST(BifsNodeTables, FitFields) {
  const NodeSpec& fit = node_named("FIT");
  const std::vector<std::tuple<std::string_view, double, double, unsigned>> ints = {
      {"FAPs", -1, 68, 7},        {"Graph", 0, 68, 7},           {"numeratorExp", 0, 15, 4},
      {"denominatorExp", 0, 15, 4}, {"numeratorImpulse", 0, 1023, 10}, {"numeratorTerms", 0, 10, 4},
      {"denominatorTerms", 0, 10, 4}};
  ASSERT_EQ(fit.fields.size(), 9u);
  for (std::size_t i = 0; i < ints.size(); ++i) {
    const FieldSpec& field = fit.fields[i];
    SCOPED_TRACE(field.name);
    EXPECT_EQ(field.name, std::get<0>(ints[i]));
    EXPECT_EQ(field.type, FieldType::MFInt32);
    EXPECT_TRUE(field.bounds.has_min && field.bounds.has_max);
    EXPECT_EQ(field.bounds.min, std::get<1>(ints[i]));
    EXPECT_EQ(field.bounds.max, std::get<2>(ints[i]));
    EXPECT_EQ(field.quant_category, 13u);
    EXPECT_EQ(field.quant13_bits, std::get<3>(ints[i]));
  }
  for (const char* name : {"numeratorCoefs", "denominatorCoefs"}) {
    const FieldSpec& field = field_named("FIT", name);
    EXPECT_EQ(field.type, FieldType::MFFloat);
    EXPECT_FALSE(field.bounds.has_min || field.bounds.has_max);
    EXPECT_EQ(field.quant_category, 0u);
  }
}

TEST(BifsNodeTables, FaceDefFields) {
  const NodeSpec& mesh = node_named("FaceDefMesh");
  EXPECT_EQ(ndt_name(mesh.fields[0].ndt), "SF3DNode");  // §10.2: typed SF3DNode
  for (const FieldSpec& field : mesh.fields) EXPECT_EQ(field.event, EventKind::Field);
  EXPECT_EQ(field_named("FaceDefMesh", "displacements").type, FieldType::MFVec3f);

  const FieldSpec& fap_id = field_named("FaceDefTables", "fapID");
  EXPECT_EQ(numbers(fap_id), std::vector<double>{1});
  EXPECT_EQ(fap_id.bounds.min, 1.0);
  EXPECT_EQ(fap_id.bounds.max, 68.0);
  EXPECT_EQ(fap_id.quant_category, 13u);
  EXPECT_EQ(fap_id.quant13_bits, 7u);
  EXPECT_EQ(fap_id.in_id, kNoId);
  const FieldSpec& high_level = field_named("FaceDefTables", "highLevelSelect");
  EXPECT_EQ(high_level.bounds.max, 64.0);
  EXPECT_EQ(high_level.quant13_bits, 6u);
  EXPECT_EQ(field_named("FaceDefTables", "faceDefMesh").def_id, 2u);
  EXPECT_EQ(field_named("FaceDefTables", "faceDefMesh").in_id, 0u);
  EXPECT_EQ(field_named("FaceDefTables", "faceDefTransform").out_id, 1u);
  EXPECT_EQ(ndt_name(field_named("FaceDefTables", "faceDefTransform").ndt), "SFFaceDefTransformNode");

  const NodeSpec& transform = node_named("FaceDefTransform");
  for (const FieldSpec& field : transform.fields) EXPECT_EQ(field.event, EventKind::Field);
  EXPECT_EQ(numbers(field_named("FaceDefTransform", "rotationDef")), (std::vector<double>{0, 0, 1, 0}));
  EXPECT_EQ(field_named("FaceDefTransform", "rotationDef").quant_category, 10u);
  const FieldSpec& scale = field_named("FaceDefTransform", "scaleDef");
  EXPECT_EQ(numbers(scale), (std::vector<double>{1, 1, 1}));
  EXPECT_EQ(scale.quant_category, 7u);
  EXPECT_FALSE(scale.bounds.has_min || scale.bounds.has_max);  // §10.5: no bounds
  EXPECT_EQ(field_named("FaceDefTransform", "translationDef").quant_category, 1u);
  EXPECT_EQ(numbers(field_named("FaceDefTransform", "fieldId")), std::vector<double>{1});
}

TEST(BifsNodeTables, VisemeAndExpressionFields) {
  const std::vector<std::tuple<std::string_view, std::string_view, double, unsigned>> ints = {
      {"Viseme", "viseme_select1", 31, 5},          {"Viseme", "viseme_select2", 31, 5},
      {"Viseme", "viseme_blend", 63, 6},            {"Expression", "expression_select1", 31, 5},
      {"Expression", "expression_intensity1", 63, 6}, {"Expression", "expression_select2", 31, 5},
      {"Expression", "expression_intensity2", 63, 6}};
  for (const auto& [node_name, name, max, bits] : ints) {
    const FieldSpec& field = field_named(node_name, name);
    SCOPED_TRACE(field.name);
    EXPECT_EQ(field.type, FieldType::SFInt32);
    EXPECT_EQ(numbers(field), std::vector<double>{0});
    EXPECT_TRUE(field.bounds.has_min && field.bounds.has_max);
    EXPECT_EQ(field.bounds.min, 0.0);
    EXPECT_EQ(field.bounds.max, max);
    EXPECT_EQ(field.quant_category, 13u);
    EXPECT_EQ(field.quant13_bits, bits);
  }
  for (const auto& [node_name, name] : {std::pair{"Viseme", "viseme_def"}, std::pair{"Expression", "init_face"},
                                        std::pair{"Expression", "expression_def"}}) {
    const FieldSpec& field = field_named(node_name, name);
    EXPECT_EQ(field.type, FieldType::SFBool);
    EXPECT_EQ(numbers(field), std::vector<double>{0});
  }
  EXPECT_EQ(field_named("Expression", "expression_def").all_id, 5u);
}

// §12: common v1 node codes and id widths.
TEST(BifsNodeTables, CommonNodeCodes) {
  struct Row {
    std::string_view node;
    std::vector<std::string> codes;
    std::string bits;
  };
  const std::vector<Row> rows = {
      {"Group", {"SFWorldNode:46/7", "SF3DNode:17/6", "SF2DNode:10/5", "SFTopNode:1/3"}, "0/2/0/0"},
      {"OrderedGroup", {"SFWorldNode:65/7", "SF3DNode:26/6", "SF2DNode:16/5", "SFTopNode:4/3"}, "1/2/1/0"},
      {"Transform", {"SFWorldNode:94/7", "SF3DNode:47/6"}, "3/3/3/3"},
      {"Shape", {"SFWorldNode:81/7", "SF3DNode:38/6", "SF2DNode:23/5"}, "1/1/1/0"},
      {"Appearance", {"SFWorldNode:3/7", "SFAppearanceNode:1/1"}, "2/2/2/0"},
      {"Material", {"SFWorldNode:59/7", "SFMaterialNode:1/2"}, "3/3/3/3"},
      {"IndexedFaceSet", {"SFWorldNode:48/7", "SFGeometryNode:9/5"}, "4/3/2/0"},
      {"Coordinate", {"SFWorldNode:24/7", "SFCoordinateNode:1/1"}, "0/0/0/0"},
      {"TextureCoordinate", {"SFWorldNode:90/7", "SFTextureCoordinateNode:1/1"}, "0/0/0/0"},
      {"ImageTexture", {"SFWorldNode:47/7", "SFTextureNode:3/3"}, "2/0/0/0"},
      {"MovieTexture", {"SFWorldNode:61/7", "SFStreamingNode:5/3", "SFTextureNode:4/3"}, "3/3/3/0"},
      {"Viewpoint", {"SFWorldNode:97/7", "SF3DNode:50/6", "SFViewpointNode:1/1"}, "3/3/3/2"},
      {"DirectionalLight", {"SFWorldNode:31/7", "SF3DNode:12/6"}, "3/3/3/2"},
      {"QuantizationParameter", {"SFWorldNode:77/7", "SF3DNode:35/6", "SF2DNode:20/5"}, "6/0/0/0"},
      {"AnimationStream", {"SFWorldNode:2/7", "SF3DNode:2/6", "SF2DNode:2/5", "SFStreamingNode:1/3"}, "3/3/3/0"},
      {"Sound2D", {"SFWorldNode:83/7", "SF3DNode:40/6", "SF2DNode:24/5"}, "2/2/2/1"},
      {"AudioSource", {"SFWorldNode:9/7", "SFStreamingNode:3/3", "SFAudioNode:6/3"}, "3/3/3/1"},
      {"WorldInfo", {"SFWorldNode:100/7", "SF3DNode:52/6", "SF2DNode:31/5"}, "1/0/0/0"},
  };
  for (const Row& row : rows) {
    SCOPED_TRACE(row.node);
    const NodeSpec& spec = node_named(row.node);
    EXPECT_EQ(spec.version, 1u);
    std::size_t memberships = 0;
    for (NdtTag tag = 0; tag < ndt_count(); ++tag) memberships += node_in_ndt(spec.tag, tag);
    EXPECT_EQ(memberships, row.codes.size());
    for (const std::string& code : row.codes) EXPECT_EQ(coded(row.node, code.substr(0, code.find(':'))), code);
    EXPECT_EQ(id_bits(spec), row.bits);
  }
}

TEST(BifsNodeTables, CommonNodeFields) {
  const FieldSpec& children = field_named("Group", "children");
  EXPECT_EQ(children.type, FieldType::MFNode);
  EXPECT_EQ(ndt_name(children.ndt), "SF3DNode");
  EXPECT_EQ(field_named("Group", "addChildren").event, EventKind::EventIn);

  const FieldSpec& rotation = field_named("Transform", "rotation");
  EXPECT_EQ(rotation.type, FieldType::SFRotation);
  EXPECT_EQ(numbers(rotation), (std::vector<double>{0, 0, 1, 0}));
  EXPECT_EQ(rotation.quant_category, 10u);
  EXPECT_EQ(rotation.anim_category, 10u);
  EXPECT_NE(rotation.dyn_id, kNoId);
  EXPECT_EQ(field_named("Transform", "translation").quant_category, 1u);

  EXPECT_EQ(ndt_name(field_named("Shape", "geometry").ndt), "SFGeometryNode");
  EXPECT_EQ(ndt_name(field_named("Shape", "appearance").ndt), "SFAppearanceNode");

  const FieldSpec& coord_index = field_named("IndexedFaceSet", "coordIndex");
  EXPECT_EQ(coord_index.type, FieldType::MFInt32);
  EXPECT_EQ(coord_index.event, EventKind::Field);
  EXPECT_EQ(coord_index.quant_category, 14u);
  EXPECT_EQ(coord_index.bounds.min, -1.0);
  EXPECT_FALSE(coord_index.bounds.has_max);
  EXPECT_EQ(numbers(field_named("IndexedFaceSet", "creaseAngle")), std::vector<double>{0});

  // Defaults of every shape: strings, MF lists flattened, SFImage, TRUE.
  EXPECT_EQ(strings(field_named("Anchor", "description")), std::vector<std::string_view>{""});
  EXPECT_EQ(strings(field_named("NavigationInfo", "type")), (std::vector<std::string_view>{"WALK", "ANY"}));
  EXPECT_TRUE(strings(field_named("Anchor", "url")).empty());
  EXPECT_EQ(numbers(field_named("Extrusion", "crossSection")),
            (std::vector<double>{1, 1, 1, -1, -1, -1, -1, 1, 1, 1}));
  EXPECT_EQ(numbers(field_named("PixelTexture", "image")), (std::vector<double>{0, 0, 0}));
  EXPECT_EQ(numbers(field_named("AudioBuffer", "phaseGroup")), std::vector<double>{1});
  EXPECT_EQ(numbers(field_named("Material", "diffuseColor")), (std::vector<double>{0.8, 0.8, 0.8}));
  EXPECT_EQ(numbers(field_named("IndexedFaceSet", "ccw")), std::vector<double>{1});
  EXPECT_TRUE(numbers(field_named("Anchor", "activate")).empty());  // eventIn: no default
}

TEST(BifsNodeTables, QuantizationParameter) {
  const NodeSpec& qp = node_named("QuantizationParameter");
  EXPECT_EQ(qp.def_count, 40u);
  EXPECT_EQ(qp.fields.size(), 40u);
  for (const FieldSpec& field : qp.fields) EXPECT_EQ(field.event, EventKind::Field) << field.name;
  EXPECT_EQ(qp.fields.front().name, "isLocal");
  EXPECT_EQ(qp.fields.back().name, "useEfficientCoding");
  EXPECT_EQ(numbers(field_named("QuantizationParameter", "colorQuant")), std::vector<double>{1});
  EXPECT_EQ(numbers(field_named("QuantizationParameter", "colorMin")), std::vector<double>{0});
  EXPECT_EQ(numbers(field_named("QuantizationParameter", "colorMax")), std::vector<double>{1});
  EXPECT_EQ(numbers(field_named("QuantizationParameter", "colorNbBits")), std::vector<double>{8});
  EXPECT_EQ(numbers(field_named("QuantizationParameter", "textureCoordinateNbBits")), std::vector<double>{16});
  EXPECT_EQ(numbers(field_named("QuantizationParameter", "angleMax")), std::vector<double>{6.2831853});
  EXPECT_EQ(numbers(field_named("QuantizationParameter", "position3DMin")), (std::vector<double>{-kInf, -kInf, -kInf}));
  EXPECT_EQ(numbers(field_named("QuantizationParameter", "position3DQuant")), std::vector<double>{0});
  EXPECT_EQ(numbers(field_named("QuantizationParameter", "normalQuant")), std::vector<double>{1});
}

// §5.1 generator quirks of the templates.
TEST(BifsNodeTables, TemplateQuirks) {
  const FieldSpec& height = field_named("ElevationGrid", "height");
  EXPECT_EQ(height.event, EventKind::Field);
  EXPECT_EQ(height.anim_category, 7u);
  EXPECT_EQ(height.dyn_id, kNoId);
  EXPECT_EQ(field_named("Fog", "visibilityRange").anim_category, 7u);
  EXPECT_NE(field_named("Fog", "visibilityRange").dyn_id, kNoId);
}

TEST(BifsNodeTables, LaterVersions) {
  const NodeSpec& script = node_named("Script");
  EXPECT_TRUE(script.script_coding);
  EXPECT_EQ(field_named("Script", "url").type, FieldType::MFScript);
  EXPECT_EQ(node_named("BAP").version, 2u);
  EXPECT_EQ(node_named("Body").version, 2u);
  EXPECT_EQ(field_named("Storage", "storageList").type, FieldType::MFAttrRef);
  EXPECT_EQ(field_named("Conditional", "buffer").type, FieldType::SFCommandBuffer);
  // v2 codes start at 2 (1 is a PROTO instance).
  const NodeSpec& body = node_named("Body");
  EXPECT_GE(node_code(ndt("SFWorldNode"), body.tag).value_or(0), 2u);
  EXPECT_EQ(ndt_table(ndt("SFWorldNode"), 2)->reserved_codes, 2u);
  EXPECT_EQ(ndt_table(ndt("SFTopNode"), 2), nullptr);
}

// --- An independent re-read of the committed data file (layout in its header comment). ---

std::filesystem::path nodes_txt() {
  // ctest sets M4FACE_SOURCE_DIR; the compiled-in path serves a binary started by hand.
  const char* root = std::getenv("M4FACE_SOURCE_DIR");
  return root != nullptr ? std::filesystem::path(root) / "bifs" / "spec" / "nodes.txt"
                         : std::filesystem::path(M4FACE_BIFS_NODES_TXT);
}

std::string trimmed(std::string_view text) {
  const auto first = text.find_first_not_of(' ');
  if (first == std::string_view::npos) return {};
  return std::string(text.substr(first, text.find_last_not_of(' ') - first + 1));
}

std::vector<std::string> split(std::string_view text, char separator) {
  std::vector<std::string> parts;
  for (std::size_t pos = 0;;) {
    const auto end = text.find(separator, pos);
    const std::string part = trimmed(text.substr(pos, end - pos));
    if (separator == '|' || !part.empty()) parts.push_back(part);
    if (end == std::string_view::npos) return parts;
    pos = end + 1;
  }
}

// "key=value" of a header word.
std::string value_of(const std::vector<std::string>& words, std::string_view key) {
  for (const std::string& word : words)
    if (word.starts_with(std::string(key) + "=")) return word.substr(key.size() + 1);
  ADD_FAILURE() << "no " << key << "= in the header";
  return {};
}

double bound(const std::string& text) {
  if (text == "I" || text == "+I") return kInf;
  if (text == "-I") return -kInf;
  return std::strtod(text.c_str(), nullptr);
}

std::string id_text(std::uint16_t id) { return id == kNoId ? "" : std::to_string(id); }

TEST(BifsNodeTables, AgreeWithTheDataFile) {
  std::ifstream in(nodes_txt());
  ASSERT_TRUE(in) << nodes_txt();
  const NodeSpec* current = nullptr;
  const NdtTable* table = nullptr;
  std::size_t nodes_seen = 0, fields_seen = 0, tables_seen = 0, members_seen = 0, line_number = 0;
  std::string line;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string content = trimmed(line);
    if (content.empty() || content.front() == '#') continue;
    SCOPED_TRACE("nodes.txt:" + std::to_string(line_number));
    const auto words = split(content, ' ');
    if (words[0] == "node") {
      ASSERT_LT(nodes_seen, node_count());
      current = &node(NodeTag(nodes_seen++));
      table = nullptr;
      EXPECT_EQ(current->name, words[1]);
      EXPECT_EQ(std::to_string(current->version), value_of(words, "version"));
      EXPECT_EQ(current->script_coding ? "script" : "normal", value_of(words, "coding"));
      EXPECT_EQ(std::to_string(current->def_count) + "/" + std::to_string(current->def_bits), value_of(words, "DEF"));
      EXPECT_EQ(std::to_string(current->in_count) + "/" + std::to_string(current->in_bits), value_of(words, "IN"));
      EXPECT_EQ(std::to_string(current->out_count) + "/" + std::to_string(current->out_bits), value_of(words, "OUT"));
      EXPECT_EQ(std::to_string(current->dyn_count) + "/" + std::to_string(current->dyn_bits), value_of(words, "DYN"));
    } else if (words[0] == "ndt") {
      current = nullptr;
      ++tables_seen;
      const auto tag = ndt_by_name(words[1]);
      ASSERT_TRUE(tag) << words[1];
      table = ndt_table(*tag, unsigned(std::stoul(value_of(words, "version"))));
      ASSERT_NE(table, nullptr) << words[1];
      EXPECT_EQ(std::to_string(table->bits), value_of(words, "bits"));
      EXPECT_EQ(table->reserved_codes == 2 ? "escape,PROTO" : "escape", value_of(words, "reserved"));
      EXPECT_EQ(std::to_string(table->nodes.size()), value_of(words, "nodes"));
      members_seen = 0;
    } else if (table != nullptr) {
      ASSERT_EQ(words.size(), 2u);
      ASSERT_LT(members_seen, table->nodes.size());
      EXPECT_EQ(std::to_string(members_seen + table->reserved_codes), words[0]);
      EXPECT_EQ(node(table->nodes[members_seen++]).name, words[1]);
    } else {
      ASSERT_NE(current, nullptr);
      const auto cells = split(content, '|');
      ASSERT_EQ(cells.size(), 14u);
      const std::size_t all = std::stoul(cells[0]);
      ASSERT_LT(all, current->fields.size());
      const FieldSpec& field = current->fields[all];
      ++fields_seen;
      EXPECT_EQ(field.all_id, all);
      EXPECT_EQ(event_kind_name(field.event), cells[1]);
      if (field.ndt == kNoNdt) {
        EXPECT_EQ(field_type_name(field.type), cells[2]);
        EXPECT_EQ(cells[3], "");
      } else {  // MF<X>Node / SF<X>Node is an MFNode / SFNode coded in SF<X>Node
        EXPECT_EQ((is_multiple(field.type) ? "MF" : "SF") + std::string(ndt_name(field.ndt).substr(2)), cells[2]);
        EXPECT_EQ(ndt_name(field.ndt), cells[3]);
      }
      EXPECT_EQ(field.name, cells[4]);
      EXPECT_EQ(field.default_text, cells[5]);
      if (cells[6].empty()) {
        EXPECT_FALSE(field.bounds.has_min || field.bounds.has_max);
      } else {
        const auto ends = split(cells[6].substr(1, cells[6].size() - 2), ',');
        ASSERT_EQ(ends.size(), 2u);
        const double min = bound(ends[0]), max = bound(ends[1]);
        EXPECT_EQ(field.bounds.has_min, std::isfinite(min));
        EXPECT_EQ(field.bounds.has_max, std::isfinite(max));
        EXPECT_EQ(field.bounds.min, std::isfinite(min) ? min : 0.0);
        EXPECT_EQ(field.bounds.max, std::isfinite(max) ? max : 0.0);
      }
      EXPECT_EQ(std::to_string(field.quant_category), cells[7].empty() ? "0" : cells[7]);
      EXPECT_EQ(std::to_string(field.quant13_bits), cells[8].empty() ? "0" : cells[8]);
      EXPECT_EQ(std::to_string(field.anim_category), cells[9].empty() ? "255" : cells[9]);
      EXPECT_EQ(id_text(field.def_id), cells[10]);
      EXPECT_EQ(id_text(field.in_id), cells[11]);
      EXPECT_EQ(id_text(field.out_id), cells[12]);
      EXPECT_EQ(id_text(field.dyn_id), cells[13]);
    }
  }
  EXPECT_EQ(nodes_seen, node_count());
  EXPECT_EQ(fields_seen, 1816u);
  EXPECT_EQ(tables_seen, 97u);
}

// --- The generator (bifs/gen) on small files: a valid one passes, each defect is reported at its line. ---

constexpr std::string_view kMinimalFile =
    "node A version=1 coding=normal DEF=1/0 IN=1/0 OUT=1/0 DYN=0/0\n"
    "  0 | exposedField | SFInt32 | | x | 0 | [0,1] | 13 | 1 | | 0 | 0 | 0 |\n"
    "ndt SFWorldNode version=1 bits=1 reserved=escape nodes=1\n"
    "  1 A\n";

// Runs m4face_bifs_gen on `text`; returns its exit status and stderr.
std::pair<int, std::string> run_generator(std::string_view text, const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(M4FACE_BIFS_TEST_SCRATCH) / name;  // one per build tree
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "nodes.txt") << text;
  const std::string command = std::string("\"") + M4FACE_BIFS_GEN + "\" \"" + (dir / "nodes.txt").string() + "\" \"" +
                              (dir / "out.inc").string() + "\" 2> \"" + (dir / "stderr.txt").string() + "\"";
  const int status = std::system(command.c_str());
  std::ostringstream errors;
  errors << std::ifstream(dir / "stderr.txt").rdbuf();
  std::filesystem::remove_all(dir);
  return {status, errors.str()};
}

std::string replaced(std::string_view text, std::string_view from, std::string_view to) {
  std::string out(text);
  const auto pos = out.find(from);
  if (pos == std::string::npos) ADD_FAILURE() << "no '" << from << "' in the minimal file";
  else out.replace(pos, from.size(), to);
  return out;
}

TEST(BifsNodeTableGenerator, AcceptsAMinimalFile) {
  const auto [status, errors] = run_generator(kMinimalFile, "minimal");
  EXPECT_EQ(status, 0) << errors;
  EXPECT_EQ(errors, "");
}

TEST(BifsNodeTableGenerator, RejectsMalformedFilesAtTheirLine) {
  struct Case {
    std::string_view from, to;
    int line;
    std::string_view message;
  };
  const std::vector<Case> cases = {
      {"DEF=1/0", "DEF=2/1", 1, "DEF count 2 but the fields have 1"},
      {"IN=1/0", "IN=1/1", 1, "IN width 1, expected 0"},
      {"coding=normal", "coding=odd", 1, "coding must be"},
      {"exposedField", "exposedFeld", 2, "unknown event kind"},
      {"SFInt32", "SFInt33", 2, "unknown field type"},
      {"SFInt32 | |", "SF3DNode | |", 2, "the NDT of SF3DNode is SF3DNode"},
      {"| 0 | [0,1]", "| zero | [0,1]", 2, "is not a number"},
      {"| 0 | [0,1]", "| 0 0 | [0,1]", 2, "1 number(s) per value"},
      {"[0,1]", "[1,0]", 2, "are empty"},
      {"| 13 | 1 |", "| 13 | |", 2, "q13 is given exactly for quant category 13"},
      {"| 0 | 0 | 0 |", "| 0 | 0 | |", 2, "missing OUT id"},
      {"| 0 | 0 | 0 |", "| 0 | 1 | 0 |", 2, "IN id 1, expected 0"},
      {"| 0 | 0 | 0 |", "| 0 | 0 | 0", 2, "14 '|'-separated cells"},
      {"| 0 | 0 | 0 |", "| 0 | 0 | 0 | 0", 2, "unexpected DYN id"},
      {"bits=1", "bits=2", 3, "bits=2, expected 1"},
      {"reserved=escape", "reserved=escape,PROTO", 3, "reserved=escape"},
      {"nodes=1", "nodes=2", 3, "nodes=2 but 1 are listed"},
      {"  1 A", "  2 A", 4, "code 2, expected 1"},
      {"  1 A", "  1 B", 4, "unknown node B"},
      {"ndt ", "node B version=1 coding=normal DEF=0/0 IN=0/0 OUT=1/0 DYN=0/0\n  0 | eventOut | SFBool | | y | | | | | | | | 0 |\nndt ",
       3, "B is in no NDT table"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.from) + " -> " + std::string(c.to));
    const auto [status, errors] = run_generator(replaced(kMinimalFile, c.from, c.to), "malformed");
    EXPECT_NE(status, 0);
    EXPECT_NE(errors.find("nodes.txt:" + std::to_string(c.line) + ": error: "), std::string::npos) << errors;
    EXPECT_NE(errors.find(c.message), std::string::npos) << errors;
  }
}

}  // namespace
}  // namespace m4f::bifs
