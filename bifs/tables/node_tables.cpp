// Lookups over the generated BIFS node tables: nodes by tag and name, fields by DEF/IN/OUT/DYN id
// (../shared/spec/bifs.md §5.1), and NDT tables by version with node codes (§4.1). The data is
// bifs/spec/nodes.txt, turned into node_tables_data.inc by bifs/gen at build time.
#include "bifs/tables/node_tables.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace m4f::bifs {
namespace generated {

// What the generated data refers to besides node_tables.hpp.
struct IdMaps {
  std::span<const std::uint16_t> def, in, out, dyn;  // mode id -> ALL id
};
inline constexpr std::uint16_t kNoTable = 0xFFFF;

}  // namespace generated
}  // namespace m4f::bifs

#include "node_tables_data.inc"

namespace m4f::bifs {
namespace {

using namespace generated;

[[noreturn]] void precondition_failed(const char* what) {
  std::fprintf(stderr, "m4f::bifs node tables: precondition failed: %s\n", what);
  std::abort();
}

const FieldSpec* field_by_mode(const NodeSpec& spec, std::span<const std::uint16_t> to_all, std::uint16_t id) {
  return id < to_all.size() ? &spec.fields[to_all[id]] : nullptr;
}

}  // namespace

std::string_view field_type_name(FieldType type) {
  switch (single_of(type)) {
    case FieldType::SFBool: return is_multiple(type) ? "MFBool" : "SFBool";
    case FieldType::SFFloat: return is_multiple(type) ? "MFFloat" : "SFFloat";
    case FieldType::SFTime: return is_multiple(type) ? "MFTime" : "SFTime";
    case FieldType::SFInt32: return is_multiple(type) ? "MFInt32" : "SFInt32";
    case FieldType::SFString: return is_multiple(type) ? "MFString" : "SFString";
    case FieldType::SFVec3f: return is_multiple(type) ? "MFVec3f" : "SFVec3f";
    case FieldType::SFVec2f: return is_multiple(type) ? "MFVec2f" : "SFVec2f";
    case FieldType::SFColor: return is_multiple(type) ? "MFColor" : "SFColor";
    case FieldType::SFRotation: return is_multiple(type) ? "MFRotation" : "SFRotation";
    case FieldType::SFImage: return is_multiple(type) ? "MFImage" : "SFImage";
    case FieldType::SFNode: return is_multiple(type) ? "MFNode" : "SFNode";
    case FieldType::SFUrl: return is_multiple(type) ? "MFURL" : "SFURL";
    case FieldType::SFCommandBuffer: return is_multiple(type) ? "MFCommandBuffer" : "SFCommandBuffer";
    case FieldType::SFScript: return is_multiple(type) ? "MFScript" : "SFScript";
    case FieldType::SFVec4f: return is_multiple(type) ? "MFVec4f" : "SFVec4f";
    case FieldType::SFAttrRef: return is_multiple(type) ? "MFAttrRef" : "SFAttrRef";
    default: return "unknown";
  }
}

std::string_view event_kind_name(EventKind kind) {
  switch (kind) {
    case EventKind::Field: return "field";
    case EventKind::ExposedField: return "exposedField";
    case EventKind::EventIn: return "eventIn";
    case EventKind::EventOut: return "eventOut";
  }
  return "unknown";
}

const FieldSpec* NodeSpec::field_by_name(std::string_view field_name) const {
  const auto found = std::find_if(fields.begin(), fields.end(), [&](const FieldSpec& f) { return f.name == field_name; });
  return found == fields.end() ? nullptr : &*found;
}
const FieldSpec* NodeSpec::field_by_def(std::uint16_t id) const { return field_by_mode(*this, kIdMaps[tag].def, id); }
const FieldSpec* NodeSpec::field_by_in(std::uint16_t id) const { return field_by_mode(*this, kIdMaps[tag].in, id); }
const FieldSpec* NodeSpec::field_by_out(std::uint16_t id) const { return field_by_mode(*this, kIdMaps[tag].out, id); }
const FieldSpec* NodeSpec::field_by_dyn(std::uint16_t id) const { return field_by_mode(*this, kIdMaps[tag].dyn, id); }

std::size_t node_count() { return kNodes.size(); }

const NodeSpec& node(NodeTag tag) {
  if (tag >= kNodes.size()) precondition_failed("node(tag) with tag >= node_count()");
  return kNodes[tag];
}

const NodeSpec* node_by_name(std::string_view name) {
  const auto found = std::lower_bound(kNodesByName.begin(), kNodesByName.end(), name,
                                      [](NodeTag tag, std::string_view key) { return kNodes[tag].name < key; });
  return found != kNodesByName.end() && kNodes[*found].name == name ? &kNodes[*found] : nullptr;
}

std::size_t ndt_count() { return kNdtNames.size(); }

std::string_view ndt_name(NdtTag ndt) {
  if (ndt >= kNdtNames.size()) precondition_failed("ndt_name(ndt) with ndt >= ndt_count()");
  return kNdtNames[ndt];
}

std::optional<NdtTag> ndt_by_name(std::string_view name) {
  const auto found = std::find(kNdtNames.begin(), kNdtNames.end(), name);
  if (found == kNdtNames.end()) return std::nullopt;
  return NdtTag(found - kNdtNames.begin());
}

const NdtTable* ndt_table(NdtTag ndt, unsigned version) {
  if (ndt >= kNdtTableIndex.size() || version < 1 || version > kMaxBifsVersion) return nullptr;
  const std::uint16_t index = kNdtTableIndex[ndt][version - 1];
  return index == kNoTable ? nullptr : &kNdtTables[index];
}

std::optional<std::uint32_t> node_code(NdtTag ndt, NodeTag node_tag) {
  if (node_tag >= kNodes.size()) return std::nullopt;
  const NdtTable* table = ndt_table(ndt, kNodes[node_tag].version);
  if (table == nullptr) return std::nullopt;
  const auto found = std::find(table->nodes.begin(), table->nodes.end(), node_tag);
  if (found == table->nodes.end()) return std::nullopt;
  return std::uint32_t(found - table->nodes.begin()) + table->reserved_codes;
}

bool node_in_ndt(NodeTag node_tag, NdtTag ndt) { return node_code(ndt, node_tag).has_value(); }

}  // namespace m4f::bifs
