// Reader of bifs/spec/nodes.txt, the BIFS node-table data file (layout in its header comment;
// ../shared/spec/bifs.md §4.1, §5.1, §12). Build-time tool code: errors are exceptions carrying
// "file:line: message", which main() prints before exiting non-zero.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "bifs/tables/node_tables.hpp"

namespace m4f::bifs::gen {

struct SpecError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum Mode : unsigned { Def, In, Out, Dyn, kModeCount };

struct Field {
  std::string name;
  FieldType type;
  EventKind event;
  NdtTag ndt = kNoNdt;
  std::uint16_t all_id = 0;
  std::uint16_t ids[kModeCount] = {kNoId, kNoId, kNoId, kNoId};
  std::uint8_t quant_category = 0;
  std::uint8_t quant13_bits = 0;
  std::uint8_t anim_category = 0xFF;
  Bounds bounds;
  std::vector<double> default_numbers;
  std::vector<std::string> default_strings;
  std::string default_text;
};

struct Node {
  std::string name;
  unsigned version = 0;
  bool script_coding = false;
  std::uint16_t counts[kModeCount] = {};
  std::uint8_t bits[kModeCount] = {};
  std::vector<Field> fields;
};

struct Table {
  NdtTag ndt = kNoNdt;
  unsigned version = 0;
  unsigned bits = 0;
  unsigned reserved_codes = 0;
  std::vector<NodeTag> nodes;  // code order
};

struct Spec {
  std::vector<Node> nodes;  // index = NodeTag
  std::vector<std::string> ndt_names;  // index = NdtTag, in order of first table
  std::vector<Table> tables;
};

// Reads and checks the whole file; throws SpecError naming path:line on the first problem.
Spec read_spec_file(const std::string& path);

// The C++ enumerator of FieldType, for the generated source ("SFUrl", "MFNode").
std::string field_type_enumerator(FieldType type);

}  // namespace m4f::bifs::gen
