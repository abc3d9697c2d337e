// Hand-coded BIFS for tests and benchmarks (bifs.md §3-§5): node codes and field ids come from
// the node tables, so an access unit is written element by element as the decoder reads it,
// without magic numbers. Header-only, so the benchmarks use it without the gtest support library.
#pragma once

#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string_view>

#include "bifs/tables/node_tables.hpp"
#include "systems/core/bit_writer.hpp"

namespace m4f::test {

// A name that is not in the tables is a typo in the caller, not a decoding fault: abort loudly.
[[noreturn]] inline void bifs_bits_misuse(std::string_view what, std::string_view name) {
  std::fprintf(stderr, "bifs_bits: %.*s '%.*s'\n", int(what.size()), what.data(), int(name.size()), name.data());
  std::abort();
}

inline const bifs::NodeSpec& node_spec(std::string_view node) {
  const bifs::NodeSpec* spec = bifs::node_by_name(node);
  if (spec == nullptr) bifs_bits_misuse("no node", node);
  return *spec;
}

inline const bifs::FieldSpec& field_spec(std::string_view node, std::string_view field) {
  const bifs::FieldSpec* spec = node_spec(node).field_by_name(field);
  if (spec == nullptr) bifs_bits_misuse("no field", field);
  return *spec;
}

// A new node of a version-1 type in the version-1 table of `ndt`: not USE, its code, then DEF
// (the ID coded as ID - 1 on node_id_bits) or not.
inline void write_node_header(systems::BitWriter& out, std::string_view ndt, std::string_view node,
                              std::optional<std::uint32_t> def_id = std::nullopt, unsigned node_id_bits = 0) {
  const auto tag = bifs::ndt_by_name(ndt);
  if (!tag) bifs_bits_misuse("no NDT", ndt);
  const auto code = bifs::node_code(*tag, node_spec(node).tag);
  if (!code || node_spec(node).version != 1) bifs_bits_misuse("no version-1 code in the NDT for", node);
  out.write(0, 1);  // not USE
  out.write(*code, bifs::ndt_table(*tag, 1)->bits);
  out.write(def_id ? 1 : 0, 1);
  if (def_id) out.write(*def_id - 1, node_id_bits);
}

// A new instance of PROTO `proto_id` in `ndt`: not USE, the escape out of the version-1 table,
// the PROTO code (1) of the version-2 table, the ID; then not DEF.
inline void write_proto_instance_header(systems::BitWriter& out, std::string_view ndt, std::uint32_t proto_id,
                                        unsigned proto_id_bits) {
  const auto tag = bifs::ndt_by_name(ndt);
  if (!tag) bifs_bits_misuse("no NDT", ndt);
  out.write(0, 1);
  out.write(0, bifs::ndt_table(*tag, 1)->bits);
  out.write(1, bifs::ndt_table(*tag, 2)->bits);
  out.write(proto_id, proto_id_bits);
  out.write(0, 1);
}

// One field of a node in list mode (after isMask 0): "not the end", then its DEF id.
inline void write_list_field(systems::BitWriter& out, std::string_view node, std::string_view field) {
  out.write(0, 1);
  out.write(field_spec(node, field).def_id, node_spec(node).def_bits);
}

// A SceneReplace's opening: its code, the reserved bits, no USENAMES; the PROTO list follows.
inline void write_scene_replace_header(systems::BitWriter& out) {
  out.write(3, 2);
  out.write(0, 6);
  out.write(0, 1);
}

// `Group { children [` as the SFTopNode, in list mode, its children an MF list: the first
// item's "not the end" bit comes next.
inline void write_top_group_children(systems::BitWriter& out) {
  write_node_header(out, "SFTopNode", "Group");
  out.write(0, 1);  // list mode
  write_list_field(out, "Group", "children");
  out.write(0b01, 2);  // not reserved, a list
}

// `Shape { geometry IndexedFaceSet { coord`, Shape and IndexedFaceSet in list mode: the
// Coordinate's node header comes next.
inline void write_shape_face_set_coord(systems::BitWriter& out) {
  write_node_header(out, "SF3DNode", "Shape");
  out.write(0, 1);
  write_list_field(out, "Shape", "geometry");
  write_node_header(out, "SFGeometryNode", "IndexedFaceSet");
  out.write(0, 1);
  write_list_field(out, "IndexedFaceSet", "coord");
}

// A field's IN id, as FieldReplace and the indexed commands code it.
inline void write_in_field(systems::BitWriter& out, std::string_view node, std::string_view field) {
  out.write(field_spec(node, field).in_id, node_spec(node).in_bits);
}

// The header of an MF field coded as a vector of `count` items: not reserved, not a list, the
// count on the fewest bits that hold it (as encoders write it).
inline void write_mf_vector_header(systems::BitWriter& out, std::uint32_t count) {
  const auto bits = unsigned(std::bit_width(count));
  out.write(0, 1);
  out.write(0, 1);
  out.write(bits, 5);
  out.write(count, bits);
}

inline void write_float(systems::BitWriter& out, float value) { out.write(std::bit_cast<std::uint32_t>(value), 32); }

// QuantizationParameter { position3DQuant TRUE position3DMin -r -r -r position3DMax r r r
// position3DNbBits bits } in list mode. NbBits is an SFInt32 of category 13 on 5 bits: coded so
// while another QP is active (bifs.md §10.3), on 32 bits otherwise.
inline void write_position_qp(systems::BitWriter& out, std::string_view ndt, float range, unsigned bits,
                              std::optional<std::uint32_t> def_id = std::nullopt, unsigned node_id_bits = 0,
                              bool under_another_qp = false) {
  write_node_header(out, ndt, "QuantizationParameter", def_id, node_id_bits);
  out.write(0, 1);  // list mode
  write_list_field(out, "QuantizationParameter", "position3DQuant");
  out.write(1, 1);
  write_list_field(out, "QuantizationParameter", "position3DMin");
  for (int i = 0; i < 3; ++i) write_float(out, -range);
  write_list_field(out, "QuantizationParameter", "position3DMax");
  for (int i = 0; i < 3; ++i) write_float(out, range);
  write_list_field(out, "QuantizationParameter", "position3DNbBits");
  out.write(bits, under_another_qp ? field_spec("QuantizationParameter", "position3DNbBits").quant13_bits : 32);
  out.write(1, 1);  // end of the fields
}

}  // namespace m4f::test
