// Reader of bifs/spec/nodes.txt. Besides the syntax it recomputes what the file states twice
// (../shared/spec/bifs.md): the ids of each mode from the event kinds (§5.1), the id counts and
// widths ⌈log2(n)⌉ (§5.1), NDT codes and widths ⌈log2(n + reserved)⌉ with 1 reserved code, 2 in
// version 2 (§4.1), and the NDT of MF<X>Node / SF<X>Node fields (§4.1, "Contexts").
#include "bifs/gen/spec_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <string_view>
#include <utility>

namespace m4f::bifs::gen {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::string_view kModeNames[kModeCount] = {"DEF", "IN", "OUT", "DYN"};

// What a default value of a type is made of.
enum class ValueKind { Bool, Number, Image, String, Node, Empty };

struct TypeInfo {
  std::string_view file_tail;  // spelling after SF/MF in the data file
  std::string_view enum_tail;  // spelling after SF/MF in FieldType
  FieldType single;
  ValueKind kind;
  unsigned arity;  // numbers per item for Bool/Number
};

constexpr TypeInfo kTypes[] = {
    {"Bool", "Bool", FieldType::SFBool, ValueKind::Bool, 1},
    {"Float", "Float", FieldType::SFFloat, ValueKind::Number, 1},
    {"Time", "Time", FieldType::SFTime, ValueKind::Number, 1},
    {"Int32", "Int32", FieldType::SFInt32, ValueKind::Number, 1},
    {"String", "String", FieldType::SFString, ValueKind::String, 1},
    {"Vec3f", "Vec3f", FieldType::SFVec3f, ValueKind::Number, 3},
    {"Vec2f", "Vec2f", FieldType::SFVec2f, ValueKind::Number, 2},
    {"Color", "Color", FieldType::SFColor, ValueKind::Number, 3},
    {"Rotation", "Rotation", FieldType::SFRotation, ValueKind::Number, 4},
    {"Image", "Image", FieldType::SFImage, ValueKind::Image, 1},
    {"Node", "Node", FieldType::SFNode, ValueKind::Node, 0},
    {"URL", "Url", FieldType::SFUrl, ValueKind::String, 1},
    {"CommandBuffer", "CommandBuffer", FieldType::SFCommandBuffer, ValueKind::String, 1},
    {"Script", "Script", FieldType::SFScript, ValueKind::String, 1},
    {"Vec4f", "Vec4f", FieldType::SFVec4f, ValueKind::Number, 4},
    {"AttrRef", "AttrRef", FieldType::SFAttrRef, ValueKind::Empty, 0},
};

const TypeInfo& type_info(FieldType type) {
  for (const TypeInfo& info : kTypes)
    if (info.single == single_of(type)) return info;
  throw std::logic_error("FieldType without a kTypes row");
}

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

std::vector<std::string_view> split_blanks(std::string_view text) {
  std::vector<std::string_view> words;
  for (std::size_t pos = 0;;) {
    pos = text.find_first_not_of(" \t", pos);
    if (pos == std::string_view::npos) return words;
    const auto end = std::min(text.find_first_of(" \t", pos), text.size());
    words.push_back(text.substr(pos, end - pos));
    pos = end;
  }
}

std::vector<std::string_view> split_cells(std::string_view text) {
  std::vector<std::string_view> cells;
  for (std::size_t pos = 0;;) {
    const auto bar = text.find('|', pos);
    cells.push_back(trim(text.substr(pos, bar - pos)));
    if (bar == std::string_view::npos) return cells;
    pos = bar + 1;
  }
}

unsigned width_of(unsigned values) {  // ⌈log2(values)⌉, 0 for values <= 1
  unsigned bits = 0;
  while ((1u << bits) < values) ++bits;
  return bits;
}

struct PendingMember {
  std::size_t line;
  std::size_t table;
  std::string node;
};

struct PendingNdt {
  std::size_t line;
  std::size_t node;
  std::size_t field;
  std::string ndt;
};

class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  Spec read() {
    std::ifstream in(path_);
    if (!in) throw SpecError(path_ + ": error: cannot open the file");
    std::string text;
    while (std::getline(in, text)) {
      ++line_;
      if (!text.empty() && text.back() == '\r') text.pop_back();
      const std::string_view content = trim(text);
      if (content.empty() || content.front() == '#') continue;
      if (content.starts_with("node ")) {
        finish_block();
        begin_node(content);
      } else if (content.starts_with("ndt ")) {
        finish_block();
        begin_table(content);
      } else if (in_node_) {
        add_field(content);
      } else if (in_table_) {
        add_member(content);
      } else {
        fail("expected a 'node' or 'ndt' line");
      }
    }
    if (in.bad()) throw SpecError(path_ + ": error: read failure");
    finish_block();
    resolve();
    return std::move(spec_);
  }

 private:
  [[noreturn]] void fail_at(std::size_t line, const std::string& message) const {
    throw SpecError(path_ + ":" + std::to_string(line) + ": error: " + message);
  }
  [[noreturn]] void fail(const std::string& message) const { fail_at(line_, message); }

  unsigned parse_uint(std::string_view text, unsigned max, std::string_view what) const {
    unsigned value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || ec != std::errc() || end != text.data() + text.size() || value > max)
      fail(std::string(what) + " '" + std::string(text) + "' is not an integer in 0.." + std::to_string(max));
    return value;
  }

  // +I / I / -I are the templates' infinities.
  double parse_number(std::string_view text, std::string_view what) const {
    if (text == "+I" || text == "I") return kInf;
    if (text == "-I") return -kInf;
    double value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value))
      fail(std::string(what) + ": '" + std::string(text) + "' is not a number");
    return value;
  }

  // "Node.field", for messages about the field being read.
  std::string label(const Field& field) const { return spec_.nodes.back().name + "." + field.name; }

  static bool is_name(std::string_view text) {
    return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
      return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
    });
  }

  // Splits "key=value ..." words after the block keyword and name; every key exactly once.
  std::map<std::string_view, std::string_view> parse_keys(const std::vector<std::string_view>& words,
                                                          std::initializer_list<std::string_view> keys) const {
    std::map<std::string_view, std::string_view> values;
    for (std::size_t i = 2; i < words.size(); ++i) {
      const auto eq = words[i].find('=');
      const std::string_view key = words[i].substr(0, eq);
      if (eq == std::string_view::npos || std::find(keys.begin(), keys.end(), key) == keys.end())
        fail("unexpected '" + std::string(words[i]) + "'");
      if (!values.emplace(key, words[i].substr(eq + 1)).second) fail("'" + std::string(key) + "' given twice");
    }
    for (std::string_view key : keys)
      if (!values.contains(key)) fail("missing '" + std::string(key) + "='");
    return values;
  }

  void begin_node(std::string_view content) {
    const auto words = split_blanks(content);
    if (words.size() < 2 || !is_name(words[1])) fail("expected 'node NAME key=value ...'");
    const auto keys = parse_keys(words, {"version", "coding", "DEF", "IN", "OUT", "DYN"});
    Node node;
    node.name = words[1];
    if (!node_tags_.emplace(node.name, NodeTag(spec_.nodes.size())).second) fail("node " + node.name + " defined twice");
    node.version = parse_uint(keys.at("version"), kMaxBifsVersion, "version");
    if (node.version == 0) fail("version must be 1.." + std::to_string(kMaxBifsVersion));
    const std::string_view coding = keys.at("coding");
    if (coding != "normal" && coding != "script") fail("coding must be 'normal' or 'script'");
    node.script_coding = coding == "script";
    for (unsigned mode = 0; mode < kModeCount; ++mode) {
      const std::string_view value = keys.at(kModeNames[mode]);
      const auto slash = value.find('/');
      if (slash == std::string_view::npos) fail(std::string(kModeNames[mode]) + " must be count/bits");
      node.counts[mode] = std::uint16_t(parse_uint(value.substr(0, slash), kNoId - 1, "id count"));
      node.bits[mode] = std::uint8_t(parse_uint(value.substr(slash + 1), 16, "id width"));
    }
    spec_.nodes.push_back(std::move(node));
    node_lines_.push_back(line_);
    in_node_ = true;
  }

  void add_field(std::string_view content) {
    enum Cell { All, Event, Type, Ndt, Name, Default, BoundsCell, Quant, Q13, Anim, IdDef, IdIn, IdOut, IdDyn, kCells };
    const auto cells = split_cells(content);
    if (cells.size() != kCells)
      fail("a field line has " + std::to_string(int(kCells)) + " '|'-separated cells, this one " +
           std::to_string(cells.size()));
    Node& node = spec_.nodes.back();
    Field field;
    field.all_id = std::uint16_t(parse_uint(cells[All], kNoId - 1, "ALL id"));
    if (field.all_id != node.fields.size())
      fail("ALL id " + std::to_string(field.all_id) + " out of order, expected " + std::to_string(node.fields.size()));
    field.event = parse_event(cells[Event]);
    field.name = cells[Name];
    if (!is_name(field.name)) fail("bad field name '" + field.name + "'");
    for (const Field& other : node.fields)
      if (other.name == field.name) fail("field " + field.name + " defined twice in " + node.name);
    parse_type(cells[Type], cells[Ndt], field);
    field.default_text = cells[Default];
    parse_default(field);
    if (!cells[BoundsCell].empty()) field.bounds = parse_bounds(cells[BoundsCell]);
    if (!cells[Quant].empty()) field.quant_category = std::uint8_t(parse_uint(cells[Quant], 15, "quant category"));
    if (!cells[Q13].empty()) field.quant13_bits = std::uint8_t(parse_uint(cells[Q13], 32, "q13 width"));
    if ((field.quant_category == 13) != (field.quant13_bits != 0))
      fail("q13 is given exactly for quant category 13, with a width of 1..32");
    if (!cells[Anim].empty()) field.anim_category = std::uint8_t(parse_uint(cells[Anim], 15, "anim category"));

    // §5.1: DEF = field/exposedField, IN = eventIn/exposedField, OUT = eventOut/exposedField,
    // DYN = animated IN fields (a plain field with an anim category has none: ElevationGrid.height).
    const bool exposed = field.event == EventKind::ExposedField;
    const bool in_mode = exposed || field.event == EventKind::EventIn;
    const bool expected[kModeCount] = {exposed || field.event == EventKind::Field, in_mode,
                                       exposed || field.event == EventKind::EventOut,
                                       in_mode && field.anim_category != 0xFF};
    for (unsigned mode = 0; mode < kModeCount; ++mode) {
      const std::string_view cell = cells[IdDef + mode];
      const std::string mode_name(kModeNames[mode]);
      if (cell.empty() == expected[mode])
        fail(label(field) + " (" + std::string(event_text(field.event)) + "): " + (expected[mode] ? "missing " : "unexpected ") +
             mode_name + " id" + (mode == Dyn ? " (DYN ids go to animated eventIn/exposedField fields)" : ""));
      if (cell.empty()) continue;
      field.ids[mode] = std::uint16_t(parse_uint(cell, kNoId - 1, mode_name + " id"));
      if (field.ids[mode] != next_id_[mode])
        fail(label(field) + ": " + mode_name + " id " + std::string(cell) + ", expected " + std::to_string(next_id_[mode]) +
             " (ids are numbered in ALL order)");
      ++next_id_[mode];
    }
    node.fields.push_back(std::move(field));
  }

  static std::string_view event_text(EventKind kind) {
    switch (kind) {
      case EventKind::Field: return "field";
      case EventKind::ExposedField: return "exposedField";
      case EventKind::EventIn: return "eventIn";
      case EventKind::EventOut: return "eventOut";
    }
    return {};
  }

  EventKind parse_event(std::string_view text) const {
    for (EventKind kind : {EventKind::Field, EventKind::ExposedField, EventKind::EventIn, EventKind::EventOut})
      if (text == event_text(kind)) return kind;
    fail("unknown event kind '" + std::string(text) + "'");
  }

  // "SFInt32", "MFURL", or a node type SF<X>Node / MF<X>Node whose NDT is SF<X>Node.
  void parse_type(std::string_view text, std::string_view ndt, Field& field) {
    const bool multiple = text.starts_with("MF");
    if (!multiple && !text.starts_with("SF")) fail("unknown field type '" + std::string(text) + "'");
    const std::string_view tail = text.substr(2);
    const auto* info = std::find_if(std::begin(kTypes), std::end(kTypes), [&](const TypeInfo& row) {
      return row.file_tail == tail && row.kind != ValueKind::Node;
    });
    const bool node_type = info == std::end(kTypes) && tail.size() > 4 && tail.ends_with("Node");
    if (node_type) info = std::find_if(std::begin(kTypes), std::end(kTypes), [](const TypeInfo& row) {
      return row.kind == ValueKind::Node;
    });
    if (info == std::end(kTypes)) fail("unknown field type '" + std::string(text) + "'");
    field.type = FieldType(std::uint8_t(info->single) + (multiple ? kMultiple : 0));
    const std::string expected_ndt = node_type ? "SF" + std::string(tail) : "";
    if (ndt != expected_ndt)
      fail(node_type ? "the NDT of " + std::string(text) + " is " + expected_ndt + ", not '" + std::string(ndt) + "'"
                     : "a " + std::string(text) + " field has no NDT");
    if (node_type) pending_ndts_.push_back({line_, spec_.nodes.size() - 1, spec_.nodes.back().fields.size(), expected_ndt});
  }

  // Defaults as the templates write them: numbers, TRUE/FALSE, +I/-I, "strings", NULL, and
  // brackets around MF lists whose items may be separated by commas. MF values are flattened.
  void parse_default(Field& field) const {
    const std::string_view text = field.default_text;
    if (text.empty()) {
      if (field.event == EventKind::Field || field.event == EventKind::ExposedField)
        fail(label(field) + ": a " + std::string(event_text(field.event)) + " needs a default");
      return;
    }
    const TypeInfo& info = type_info(field.type);
    const bool multiple = is_multiple(field.type);
    bool bracketed = false, null = false;
    std::size_t words = 0, bools = 0;
    for (std::size_t pos = 0; pos < text.size();) {
      const char c = text[pos];
      if (c == ' ' || c == '\t' || (c == ',' && bracketed)) {
        ++pos;
      } else if (c == '[' && pos == 0) {
        if (text.back() != ']') fail(label(field) + ": unbalanced '[' in the default");
        bracketed = true;
        ++pos;
      } else if (c == ']' && bracketed && pos == text.size() - 1) {
        ++pos;
      } else if (c == '"') {
        const auto close = text.find('"', pos + 1);
        if (close == std::string_view::npos) fail(label(field) + ": unterminated string in the default");
        field.default_strings.emplace_back(text.substr(pos + 1, close - pos - 1));
        pos = close + 1;
      } else {
        const auto end = std::min(text.find_first_of(" \t,[]\"", pos), text.size());
        const std::string_view word = text.substr(pos, end - pos);
        if (word.empty()) fail(label(field) + ": unexpected '" + std::string(1, c) + "' in the default");
        ++words;
        if (word == "NULL") {
          null = true;
        } else if (word == "TRUE" || word == "FALSE") {
          ++bools;
          field.default_numbers.push_back(word == "TRUE" ? 1 : 0);
        } else {
          field.default_numbers.push_back(parse_number(word, label(field) + " default"));
        }
        pos = end;
      }
    }
    const std::size_t strings = field.default_strings.size();
    const std::size_t numbers = field.default_numbers.size();
    const auto require = [&](bool ok, const char* what) {
      if (!ok) fail(label(field) + ": default '" + field.default_text + "' is not " + what);
    };
    require(!bracketed || multiple || info.kind == ValueKind::Node, "a single value (no brackets)");
    require(!null || (!multiple && words == 1 && strings == 0 && !bracketed) || info.kind == ValueKind::Node,
            "allowed to be NULL");
    switch (info.kind) {
      case ValueKind::Node:
      case ValueKind::Empty:
        require(numbers == 0 && strings == 0 && (null ? words == 1 && !bracketed : bracketed), "NULL or []");
        break;
      case ValueKind::Bool:
      case ValueKind::Number:
        require(strings == 0 && !null && (info.kind == ValueKind::Bool ? bools == numbers : bools == 0),
                info.kind == ValueKind::Bool ? "TRUE/FALSE values" : "numbers");
        require(multiple ? numbers % info.arity == 0 : numbers == info.arity,
                (std::to_string(info.arity) + " number(s) per value").c_str());
        break;
      case ValueKind::Image:  // width height components, then width·height pixels (§5.2)
        require(!multiple && strings == 0 && bools == 0 && numbers >= 3 &&
                    numbers == 3 + field.default_numbers[0] * field.default_numbers[1],
                "an SFImage 'width height components pixels...'");
        break;
      case ValueKind::String:
        require(numbers == 0 && (multiple ? !null : strings + (null ? 1 : 0) == 1), "string(s)");
        break;
    }
  }

  Bounds parse_bounds(std::string_view text) const {
    const auto comma = text.find(',');
    if (text.size() < 5 || (text.front() != '[' && text.front() != '(') || (text.back() != ']' && text.back() != ')') ||
        comma == std::string_view::npos)
      fail("bounds '" + std::string(text) + "' are not [min,max] or (min,max)");
    const double min = parse_number(trim(text.substr(1, comma - 1)), "bounds minimum");
    const double max = parse_number(trim(text.substr(comma + 1, text.size() - comma - 2)), "bounds maximum");
    if (min == kInf || max == -kInf || min > max) fail("bounds '" + std::string(text) + "' are empty");
    Bounds bounds;
    bounds.has_min = std::isfinite(min);
    bounds.has_max = std::isfinite(max);
    bounds.min = bounds.has_min ? min : 0;
    bounds.max = bounds.has_max ? max : 0;
    return bounds;
  }

  void begin_table(std::string_view content) {
    const auto words = split_blanks(content);
    if (words.size() < 2 || !words[1].starts_with("SF") || !words[1].ends_with("Node") || !is_name(words[1]))
      fail("expected 'ndt SF<X>Node key=value ...'");
    const auto keys = parse_keys(words, {"version", "bits", "reserved", "nodes"});
    Table table;
    const std::string name(words[1]);
    const auto found = std::find(spec_.ndt_names.begin(), spec_.ndt_names.end(), name);
    table.ndt = NdtTag(found - spec_.ndt_names.begin());
    if (found == spec_.ndt_names.end()) {
      if (spec_.ndt_names.size() == kNoNdt) fail("too many NDTs for NdtTag");
      spec_.ndt_names.push_back(name);
    }
    table.version = parse_uint(keys.at("version"), kMaxBifsVersion, "version");
    if (table.version == 0) fail("version must be 1.." + std::to_string(kMaxBifsVersion));
    for (const Table& other : spec_.tables)
      if (other.ndt == table.ndt && other.version == table.version)
        fail(name + " has two version-" + std::to_string(table.version) + " tables");
    // §4.1: code 0 escapes to the next version; version 2 reserves code 1 for PROTO instances.
    const std::string_view expected_reserved = table.version == 2 ? "escape,PROTO" : "escape";
    if (keys.at("reserved") != expected_reserved)
      fail("version-" + std::to_string(table.version) + " tables have reserved=" + std::string(expected_reserved));
    table.reserved_codes = table.version == 2 ? 2 : 1;
    table.bits = parse_uint(keys.at("bits"), 32, "bits");
    table_sizes_.push_back(parse_uint(keys.at("nodes"), 0xFFFF, "nodes"));
    table_lines_.push_back(line_);
    spec_.tables.push_back(std::move(table));
    in_table_ = true;
  }

  void add_member(std::string_view content) {
    const auto words = split_blanks(content);
    if (words.size() != 2) fail("expected 'CODE NODE'");
    const std::size_t table = spec_.tables.size() - 1;
    const unsigned code = parse_uint(words[0], 0xFFFF, "code");
    const std::size_t position = members_in_table_++;
    const unsigned expected = unsigned(position) + spec_.tables.back().reserved_codes;
    if (code != expected)
      fail("code " + std::to_string(code) + ", expected " + std::to_string(expected) + " (codes follow the reserved ones)");
    pending_members_.push_back({line_, table, std::string(words[1])});
  }

  // Checks the counts and widths a header line states against the block below it.
  void finish_block() {
    if (in_node_) {
      const Node& node = spec_.nodes.back();
      for (unsigned mode = 0; mode < kModeCount; ++mode) {
        if (node.counts[mode] != next_id_[mode])
          fail_at(node_lines_.back(), node.name + ": " + std::string(kModeNames[mode]) + " count " + std::to_string(node.counts[mode]) +
                                          " but the fields have " + std::to_string(next_id_[mode]));
        if (node.bits[mode] != width_of(node.counts[mode]))
          fail_at(node_lines_.back(), node.name + ": " + std::string(kModeNames[mode]) + " width " + std::to_string(node.bits[mode]) +
                                          ", expected " + std::to_string(width_of(node.counts[mode])));
      }
      std::fill(std::begin(next_id_), std::end(next_id_), 0);
    }
    if (in_table_) {
      const Table& table = spec_.tables.back();
      const std::string& name = spec_.ndt_names[table.ndt];
      if (members_in_table_ != table_sizes_.back())
        fail_at(table_lines_.back(), name + ": nodes=" + std::to_string(table_sizes_.back()) + " but " +
                                         std::to_string(members_in_table_) + " are listed");
      const unsigned bits = width_of(unsigned(members_in_table_) + table.reserved_codes);
      if (table.bits != bits)
        fail_at(table_lines_.back(), name + ": bits=" + std::to_string(table.bits) + ", expected " + std::to_string(bits));
      members_in_table_ = 0;
    }
    in_node_ = in_table_ = false;
  }

  // Cross-references that may point forward: table members and field NDTs.
  void resolve() {
    std::vector<bool> listed(spec_.nodes.size());
    for (const PendingMember& member : pending_members_) {
      const auto found = node_tags_.find(member.node);
      if (found == node_tags_.end()) fail_at(member.line, "unknown node " + member.node);
      Table& table = spec_.tables[member.table];
      const Node& node = spec_.nodes[found->second];
      if (node.version != table.version)
        fail_at(member.line, member.node + " is a version-" + std::to_string(node.version) +
                                 " node and cannot be in a version-" + std::to_string(table.version) + " table");
      if (std::find(table.nodes.begin(), table.nodes.end(), found->second) != table.nodes.end())
        fail_at(member.line, member.node + " listed twice");
      table.nodes.push_back(found->second);
      listed[found->second] = true;
    }
    for (std::size_t tag = 0; tag < spec_.nodes.size(); ++tag)
      if (!listed[tag]) fail_at(node_lines_[tag], spec_.nodes[tag].name + " is in no NDT table, so it cannot be coded");
    for (const PendingNdt& pending : pending_ndts_) {
      const auto found = std::find(spec_.ndt_names.begin(), spec_.ndt_names.end(), pending.ndt);
      if (found == spec_.ndt_names.end()) fail_at(pending.line, "NDT " + pending.ndt + " has no table");
      spec_.nodes[pending.node].fields[pending.field].ndt = NdtTag(found - spec_.ndt_names.begin());
    }
    if (spec_.nodes.empty() || spec_.tables.empty()) throw SpecError(path_ + ": error: no nodes or no NDT tables");
  }

  std::string path_;
  std::size_t line_ = 0;
  Spec spec_;
  bool in_node_ = false, in_table_ = false;
  std::map<std::string, NodeTag, std::less<>> node_tags_;
  std::vector<std::size_t> node_lines_, table_lines_, table_sizes_;
  unsigned next_id_[kModeCount] = {};
  std::size_t members_in_table_ = 0;
  std::vector<PendingMember> pending_members_;
  std::vector<PendingNdt> pending_ndts_;
};

}  // namespace

Spec read_spec_file(const std::string& path) { return Reader(path).read(); }

std::string field_type_enumerator(FieldType type) {
  return (is_multiple(type) ? "MF" : "SF") + std::string(type_info(type).enum_tail);
}

}  // namespace m4f::bifs::gen
