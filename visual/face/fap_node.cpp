#include "visual/face/fap_node.hpp"

#include <algorithm>
#include <cstdint>
#include <string_view>

#include <fmt/format.h>

namespace m4f::visual::face {

namespace {

namespace sys = systems;
using bifs::FieldValue;
using bifs::Node;
using bifs::NodePtr;

// ALL ids of the FAP node (nodes.txt): field k is FAP k + 1.
constexpr std::size_t kVisemeField = kVisemeFap - 1;
constexpr std::size_t kExpressionField = kExpressionFap - 1;
constexpr std::size_t field_of(int fap) { return std::size_t(fap - 1); }

// Viseme: viseme_select1, viseme_select2, viseme_blend, viseme_def.
enum VisemeField : std::size_t { kVisemeSelect1, kVisemeSelect2, kVisemeBlend, kVisemeDef };
// Expression: expression_select1, expression_intensity1, expression_select2,
// expression_intensity2, init_face, expression_def.
enum ExpressionField : std::size_t {
  kExpressionSelect1,
  kExpressionIntensity1,
  kExpressionSelect2,
  kExpressionIntensity2,
  kInitFace,
  kExpressionDef
};

bool is_table_node(const Node& node, std::string_view type) { return !node.is_proto_instance() && node.type_name() == type; }

void warn(std::vector<std::string>* warnings, std::string message) {
  if (warnings != nullptr) warnings->push_back(std::move(message));
}

std::int32_t int_field(const Node& node, std::size_t field) {
  const auto* value = std::get_if<std::int32_t>(&node.value(field));
  return value != nullptr ? *value : 0;
}

bool bool_field(const Node& node, std::size_t field) {
  const auto* value = std::get_if<bool>(&node.value(field));
  return value != nullptr && *value;
}

// A select in 0..max, else 0 (reserved: the neutral entry) with a warning.
std::uint8_t select_field(const Node& node, std::size_t field, int max, std::vector<std::string>* warnings) {
  const std::int32_t value = int_field(node, field);
  if (value >= 0 && value <= max) return std::uint8_t(value);
  warn(warnings, fmt::format("{}.{} {} is reserved (0..{} are defined): read as 0", node.type_name(),
                             node.field_info(field).name, value, max));
  return 0;
}

// A blend or intensity in 0..63, clamped with a warning.
std::uint8_t weight_field(const Node& node, std::size_t field, std::vector<std::string>* warnings) {
  const std::int32_t value = int_field(node, field);
  if (value >= 0 && value <= kBlendMax) return std::uint8_t(value);
  const std::int32_t clamped = std::clamp<std::int32_t>(value, 0, kBlendMax);
  warn(warnings, fmt::format("{}.{} {} is outside 0..{}: read as {}", node.type_name(), node.field_info(field).name, value,
                             kBlendMax, clamped));
  return std::uint8_t(clamped);
}

// Writes `value` into `node`'s field when it differs; counts the change.
sys::Result<void> update(bifs::SceneGraph& graph, Node& node, std::size_t field, FieldValue value, std::size_t& changes) {
  if (node.value(field) == value) return {};
  M4F_TRY(graph.set_field(node, field, std::move(value)));
  ++changes;
  return {};
}

// The child node of `fap`'s `field` when it is a `type` table node; otherwise a new one, set
// into the field. (A new node starts with its defaults, then takes the frame's values.)
sys::Result<NodePtr> child_of_type(bifs::SceneGraph& graph, Node& fap, std::size_t field, std::string_view type,
                                   std::size_t& changes) {
  if (const auto* child = std::get_if<NodePtr>(&fap.value(field)); child != nullptr && *child && is_table_node(**child, type))
    return *child;
  M4F_TRY_ASSIGN(NodePtr created, graph.create_node(type));
  M4F_TRY(graph.set_field(fap, field, created));
  ++changes;
  return created;
}

}  // namespace

FapFrame read_fap_node(const bifs::Node& fap, std::vector<std::string>* warnings) {
  FapFrame frame;
  if (!is_table_node(fap, "FAP")) {
    warn(warnings, fmt::format("a {} node where a FAP node was expected: no FAP is set", fap.type_name()));
    return frame;
  }
  for (int number = kFirstLowLevelFap; number <= kFapCount; ++number) {
    const std::int32_t value = int_field(fap, field_of(number));
    if (!bifs::is_unset_fap(value)) frame.set_value(number, value);
  }
  if (const auto* viseme = std::get_if<NodePtr>(&fap.value(kVisemeField)); viseme != nullptr && *viseme) {
    const Node& node = **viseme;
    if (is_table_node(node, "Viseme")) {
      VisemeParams params;
      params.select1 = select_field(node, kVisemeSelect1, kVisemeSelectMax, warnings);
      params.select2 = select_field(node, kVisemeSelect2, kVisemeSelectMax, warnings);
      params.blend = weight_field(node, kVisemeBlend, warnings);
      params.define = bool_field(node, kVisemeDef);
      frame.set_viseme(params);
    } else {
      warn(warnings, fmt::format("FAP.viseme holds a {} node: FAP 1 is not set", node.type_name()));
    }
  }
  if (const auto* expression = std::get_if<NodePtr>(&fap.value(kExpressionField)); expression != nullptr && *expression) {
    const Node& node = **expression;
    if (is_table_node(node, "Expression")) {
      ExpressionParams params;
      params.select1 = select_field(node, kExpressionSelect1, kExpressionSelectMax, warnings);
      params.intensity1 = weight_field(node, kExpressionIntensity1, warnings);
      params.select2 = select_field(node, kExpressionSelect2, kExpressionSelectMax, warnings);
      params.intensity2 = weight_field(node, kExpressionIntensity2, warnings);
      params.init_face = bool_field(node, kInitFace);
      params.define = bool_field(node, kExpressionDef);
      frame.set_expression(params);
    } else {
      warn(warnings, fmt::format("FAP.expression holds a {} node: FAP 2 is not set", node.type_name()));
    }
  }
  return frame;
}

sys::Result<std::size_t> write_fap_node(bifs::SceneGraph& graph, bifs::Node& fap, const FapFrame& frame) {
  if (!is_table_node(fap, "FAP"))
    return sys::make_error(sys::Errc::Invalid, fmt::format("FAP values cannot be written into a {} node", fap.type_name()));
  std::size_t changes = 0;
  for (int number = kFirstLowLevelFap; number <= kFapCount; ++number) {
    const std::int32_t value = frame.state(number) == FapState::Unset ? bifs::kUnsetInt32 : frame.value(number);
    M4F_TRY(update(graph, fap, field_of(number), value, changes));
  }

  if (frame.state(kVisemeFap) == FapState::Unset) {
    M4F_TRY(update(graph, fap, kVisemeField, NodePtr{}, changes));
  } else {
    M4F_TRY_ASSIGN(const NodePtr viseme, child_of_type(graph, fap, kVisemeField, "Viseme", changes));
    const VisemeParams& params = frame.viseme();
    M4F_TRY(update(graph, *viseme, kVisemeSelect1, std::int32_t{params.select1}, changes));
    M4F_TRY(update(graph, *viseme, kVisemeSelect2, std::int32_t{params.select2}, changes));
    M4F_TRY(update(graph, *viseme, kVisemeBlend, std::int32_t{params.blend}, changes));
    M4F_TRY(update(graph, *viseme, kVisemeDef, params.define, changes));
  }

  if (frame.state(kExpressionFap) == FapState::Unset) {
    M4F_TRY(update(graph, fap, kExpressionField, NodePtr{}, changes));
  } else {
    M4F_TRY_ASSIGN(const NodePtr expression, child_of_type(graph, fap, kExpressionField, "Expression", changes));
    const ExpressionParams& params = frame.expression();
    M4F_TRY(update(graph, *expression, kExpressionSelect1, std::int32_t{params.select1}, changes));
    M4F_TRY(update(graph, *expression, kExpressionIntensity1, std::int32_t{params.intensity1}, changes));
    M4F_TRY(update(graph, *expression, kExpressionSelect2, std::int32_t{params.select2}, changes));
    M4F_TRY(update(graph, *expression, kExpressionIntensity2, std::int32_t{params.intensity2}, changes));
    M4F_TRY(update(graph, *expression, kInitFace, params.init_face, changes));
    M4F_TRY(update(graph, *expression, kExpressionDef, params.define, changes));
  }
  return changes;
}

}  // namespace m4f::visual::face
