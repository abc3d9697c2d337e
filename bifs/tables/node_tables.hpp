// The BIFS node tables (ISO/IEC 14496-1 / 14496-11 node set, BIFS versions 1-10): nodes, their
// fields with types, event kinds, ids per mode, defaults, bounds, quantisation and animation
// categories, and the node data type (NDT) tables with per-version codes and widths.
// The data is bifs/spec/nodes.txt, turned into constexpr arrays at build time by bifs/gen;
// see ../shared/spec/bifs.md §4-§5 and §12.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace m4f::bifs {

// Field value types. MF types are the SF type + kMultiple (the PROTO fieldType codes of
// bifs.md §3 are these values for the first 11 types).
enum class FieldType : std::uint8_t {
  SFBool = 0, SFFloat = 1, SFTime = 2, SFInt32 = 3, SFString = 4, SFVec3f = 5, SFVec2f = 6, SFColor = 7,
  SFRotation = 8, SFImage = 9, SFNode = 10, SFUrl = 11, SFCommandBuffer = 12, SFScript = 13, SFVec4f = 14,
  SFAttrRef = 15,
  MFBool = 32, MFFloat = 33, MFTime = 34, MFInt32 = 35, MFString = 36, MFVec3f = 37, MFVec2f = 38, MFColor = 39,
  MFRotation = 40, MFImage = 41, MFNode = 42, MFUrl = 43, MFCommandBuffer = 44, MFScript = 45, MFVec4f = 46,
  MFAttrRef = 47,
};
inline constexpr std::uint8_t kMultiple = 32;
constexpr bool is_multiple(FieldType type) { return std::uint8_t(type) >= kMultiple; }
constexpr FieldType single_of(FieldType type) { return FieldType(std::uint8_t(type) & (kMultiple - 1)); }
std::string_view field_type_name(FieldType type);  // "SFInt32", "MFURL" (VRML spelling: SFURL/MFURL)

enum class EventKind : std::uint8_t { Field, ExposedField, EventIn, EventOut };
std::string_view event_kind_name(EventKind kind);

// Indices into the generated arrays.
using NodeTag = std::uint16_t;  // one per node name, 0 .. node_count()-1
using NdtTag = std::uint8_t;    // one per NDT name (SFWorldNode, SF3DNode, …)
inline constexpr std::uint16_t kNoId = 0xFFFF;
inline constexpr NdtTag kNoNdt = 0xFF;
inline constexpr unsigned kMaxBifsVersion = 10;

struct Bounds {
  bool has_min = false, has_max = false;
  double min = 0, max = 0;  // -inf/+inf written as I in the templates become has_min/has_max = false
};

struct FieldSpec {
  std::string_view name;
  FieldType type;
  EventKind event;
  NdtTag ndt;  // for SFNode/MFNode fields: the NDT a child is coded in; kNoNdt otherwise
  std::uint16_t all_id, def_id, in_id, out_id, dyn_id;  // kNoId when the field has none in that mode
  std::uint8_t quant_category;  // 0 = none
  std::uint8_t quant13_bits;    // category 13 width
  std::uint8_t anim_category;   // 0xFF = not animatable
  Bounds bounds;
  // Default value: numbers flattened (SF: its components; MF: all items' components), strings
  // for SFString/MFString/MFURL, node fields NULL / empty. `default_text` is the template text.
  std::span<const double> default_numbers;
  std::span<const std::string_view> default_strings;
  std::string_view default_text;
};

struct NodeSpec {
  std::string_view name;
  NodeTag tag;
  std::uint8_t version;       // BIFS version that defines it, 1..10
  bool script_coding;         // Script's special field coding
  std::span<const FieldSpec> fields;  // in ALL-id order
  std::uint16_t def_count, in_count, out_count, dyn_count;
  std::uint8_t def_bits, in_bits, out_bits, dyn_bits;  // ⌈log2(count)⌉, 0 when count <= 1

  const FieldSpec* field_by_name(std::string_view name) const;
  const FieldSpec* field_by_def(std::uint16_t id) const;
  const FieldSpec* field_by_in(std::uint16_t id) const;
  const FieldSpec* field_by_out(std::uint16_t id) const;
  const FieldSpec* field_by_dyn(std::uint16_t id) const;
};

// One version's table of one NDT.
struct NdtTable {
  NdtTag ndt;
  std::uint8_t version;
  std::uint8_t bits;            // code width
  std::uint8_t reserved_codes;  // 1 (escape) in v1 and v3+, 2 (escape, PROTO) in v2
  std::span<const NodeTag> nodes;  // code = position + reserved_codes
};

std::size_t node_count();
const NodeSpec& node(NodeTag tag);
const NodeSpec* node_by_name(std::string_view name);

std::size_t ndt_count();
std::string_view ndt_name(NdtTag ndt);
std::optional<NdtTag> ndt_by_name(std::string_view name);  // "SF3DNode"; "MF3DNode" is not an NDT

// nullptr when the NDT has no table in that version (0 bits are then read: an escape).
const NdtTable* ndt_table(NdtTag ndt, unsigned version);
// The node's code in the NDT table of the node's own version, or nullopt when not a member.
std::optional<std::uint32_t> node_code(NdtTag ndt, NodeTag node);
bool node_in_ndt(NodeTag node, NdtTag ndt);

}  // namespace m4f::bifs
