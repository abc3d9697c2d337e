// The BT text writer in GPAC's dump conventions (see bt_writer.hpp for the sources).
#include "bifs/text/bt_writer.hpp"

#include <cstdio>
#include <type_traits>
#include <variant>

namespace m4f::bifs {

namespace {

bool is_event(EventKind kind) { return kind == EventKind::EventIn || kind == EventKind::EventOut; }
bool has_value(EventKind kind) { return kind == EventKind::Field || kind == EventKind::ExposedField; }

std::string base64(std::string_view bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string text;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = unsigned(std::uint8_t(bytes[i])) << 16 | unsigned(std::uint8_t(bytes[i + 1])) << 8 |
                       unsigned(std::uint8_t(bytes[i + 2]));
    for (int shift = 18; shift >= 0; shift -= 6) text += kAlphabet[(v >> shift) & 63];
  }
  if (i < bytes.size()) {
    unsigned v = unsigned(std::uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= unsigned(std::uint8_t(bytes[i + 1])) << 8;
    text += kAlphabet[(v >> 18) & 63];
    text += kAlphabet[(v >> 12) & 63];
    text += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    text += '=';
  }
  return text;
}

std::string hex_pixel(const std::uint8_t* bytes, unsigned count) {
  std::string text = "0x";
  for (unsigned k = 0; k < count; ++k) {
    char byte[3];
    std::snprintf(byte, sizeof byte, "%02X", unsigned(bytes[k]));
    text += byte;
  }
  return text;
}

// gf_sg_vrml_field_equal for one SF value: images, attribute references, scripts and command
// buffers never compare equal (GPAC always prints them); URLs compare by OD ID when either has
// one, by string otherwise.
template <class T>
bool sf_equal(const T& a, const T& b) {
  if constexpr (std::is_same_v<T, Image> || std::is_same_v<T, AttrRef> || std::is_same_v<T, ScriptSource> ||
                std::is_same_v<T, CommandBuffer>) {
    return false;
  } else if constexpr (std::is_same_v<T, Url>) {
    const bool a_od = a.is_od && a.od_id > 0, b_od = b.is_od && b.od_id > 0;
    if (a_od || b_od) return a_od && b_od && a.od_id == b.od_id;
    return a.url == b.url;
  } else {
    return a == b;  // floats compare exactly, as GPAC compares them
  }
}

bool values_equal(const FieldValue& a, const FieldValue& b) {
  if (a.index() != b.index()) return false;
  return std::visit(
      [&](const auto& left) {
        using V = std::decay_t<decltype(left)>;
        const V& right = std::get<V>(b);
        if constexpr (std::is_same_v<V, std::vector<AttrRef>>) {
          return false;
        } else if constexpr (is_mf_v<V>) {
          if (left.size() != right.size()) return false;
          for (std::size_t i = 0; i < left.size(); ++i) {
            if constexpr (std::is_same_v<V, std::vector<bool>>) {
              if (left[i] != right[i]) return false;
            } else if (!sf_equal(left[i], right[i])) {
              return false;
            }
          }
          return true;
        } else {
          return sf_equal(left, right);
        }
      },
      a);
}

// The four fields whose default in GPAC's node constructors (src/scenegraph/mpeg4_nodes.c)
// differs from the template default in our tables; GPAC compares against its constructor, so
// the dump does too. Found by comparing every *_Create function with bifs/spec/nodes.txt.
const FieldValue* gpac_default_override(std::string_view node, std::string_view field) {
  static const FieldValue kOneZero = std::vector<std::int32_t>{0};
  static const FieldValue kNoStrings = std::vector<std::string>{};
  static const FieldValue kNoUrls = std::vector<Url>{};
  if (field == "alignment" && (node == "Viewport" || node == "PathLayout")) return &kOneZero;  // [0], not [0 0]
  if (node == "XFontStyle" && field == "featureName") return &kNoStrings;                        // [], not [""]
  if (node == "InputSensor" && field == "url") return &kNoUrls;                                  // [], not [""]
  return nullptr;
}

}  // namespace

std::string bt_number(double value) {
  char text[40];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

BtWriter::BtWriter(BtWriterOptions options) : options_(std::move(options)) {}

std::string BtWriter::take() {
  std::string text = std::move(out_);
  out_.clear();
  return text;
}

void BtWriter::write_indent() { out_.append(std::size_t(indent_), options_.indent_char); }

void BtWriter::forget_written_nodes() {
  written_.clear();
  keep_.clear();
}

bool BtWriter::first_time(const Node& node) { return written_.insert(&node).second; }

std::string BtWriter::node_ref(const Node& node) {
  if (!node.name().empty()) return node.name();
  return "N" + std::to_string(std::int32_t(node.id() - 1));  // GPAC prints id-1 with %d
}

std::string BtWriter::route_ref(std::uint32_t id, std::string_view name) {
  if (!name.empty()) return std::string(name);
  return "R" + std::to_string(std::int32_t(id - 1));
}

// --- scenes ---

void BtWriter::write_scene(const SceneGraph& graph) {
  write_scene(graph.protos(), graph.root(), std::vector<Route>(graph.routes().begin(), graph.routes().end()));
}

void BtWriter::write_scene(const std::vector<ProtoPtr>& protos, const NodePtr& root, const std::vector<Route>& routes) {
  write_protos(protos);
  write_node(root, false);
  out_ += "\n\n";
  for (const Route& route : routes) write_route(route, RouteForm::Statement);
}

// --- nodes ---

void BtWriter::write_node(const NodePtr& node, bool in_list) {
  if (!node) {
    out_ += "NULL";
    return;
  }
  if (node->id() != 0 && written_.count(node.get()) == 0) keep_.push_back(node);
  write_node_body(*node, in_list);
}

const IsBinding* BtWriter::is_binding(const Node& node, std::size_t field) const {
  if (current_proto_ == nullptr) return nullptr;
  for (const IsBinding& binding : current_proto_->is_bindings)
    if (binding.node.get() == &node && binding.node_field == field) return &binding;
  return nullptr;
}

bool BtWriter::equals_default(const Node& node, std::size_t field) const {
  const FieldValue& value = node.value(field);
  if (node.is_proto_instance()) return values_equal(value, node.proto()->interface[field].default_value);
  const FieldInfo info = node.field_info(field);
  if (info.spec == nullptr) return false;
  if (const FieldValue* gpac = gpac_default_override(node.type_name(), info.name)) return values_equal(value, *gpac);
  return values_equal(value, default_value(*info.spec));
}

// gf_dump_vrml_node, BT branch. Fields print in two passes: first the non-node fields that
// differ from the node's defaults and the IS fields, in field order; then the node-valued
// (SFNode, MFNode, SFCommandBuffer, MFAttrRef) fields that are not empty, in field order.
// eventIn/eventOut fields print only when IS-bound (and always for Script).
void BtWriter::write_node_body(const Node& node, bool in_list) {
  if (node.id() != 0 && !first_time(node)) {
    if (in_list) write_indent();
    out_ += "USE " + node_ref(node);
    if (in_list) out_ += '\n';
    return;
  }
  const bool is_def = node.id() != 0;
  const bool is_script = !node.is_proto_instance() && node.spec().script_coding;
  const std::size_t count = node.field_count();
  std::vector<Dump> dump(count, Dump::Skip);
  std::size_t to_dump = 0, sub_elements = 0;
  for (std::size_t i = 0; i < count; ++i) {
    if (is_script) dump[i] = i > 2 ? Dump::Sub : Dump::Plain;  // declared Script fields are written last
    const FieldInfo info = node.field_info(i);
    if (is_binding(node, i) != nullptr) {
      dump[i] = Dump::Is;
      ++to_dump;
      continue;
    }
    if (!is_script && is_event(info.event)) continue;
    const FieldValue& value = node.value(i);
    bool sub = false;
    if (const auto* single = std::get_if<NodePtr>(&value)) {
      sub = *single != nullptr;
    } else if (const auto* list = std::get_if<std::vector<NodePtr>>(&value)) {
      sub = !list->empty();
    } else if (const auto* buffer = std::get_if<CommandBuffer>(&value)) {
      sub = !buffer->bytes.empty();
    } else if (const auto* refs = std::get_if<std::vector<AttrRef>>(&value)) {
      sub = !refs->empty();
    } else {
      if (is_script) {
        ++to_dump;
      } else if (!equals_default(node, i)) {
        dump[i] = Dump::Plain;
        ++to_dump;
      }
      continue;
    }
    if (sub) {
      dump[i] = Dump::Sub;
      ++to_dump;
      ++sub_elements;
    }
  }

  if (in_list) write_indent();
  if (is_def) out_ += "DEF " + node_ref(node) + " ";
  out_ += node.type_name();
  if (to_dump == 0) {
    out_ += " {}\n";  // also after an SFNode field name: GPAC then leaves an empty line
    return;
  }
  out_ += " {\n";
  ++indent_;
  for (std::size_t i = 0; i < count; ++i) {
    if (dump[i] == Dump::Plain) {
      if (!is_script) {
        write_field(node, i);
      } else if (i == 1 || i == 2) {  // directOutput, mustEvaluate: only when TRUE
        if (const bool* flag = std::get_if<bool>(&node.value(i)); flag != nullptr && *flag) write_field(node, i);
      }
    } else if (dump[i] == Dump::Is) {
      write_is_field(node, i, is_script);
    }
  }
  if (is_script || sub_elements != 0) {
    for (std::size_t i = 0; i < count; ++i) {
      if (dump[i] != Dump::Sub) continue;
      if (!is_script) {
        write_field(node, i);
      } else {
        const FieldInfo info = node.field_info(i);
        FieldDecl decl;
        decl.name = std::string(info.name);
        decl.type = info.type;
        decl.event = info.event;
        decl.default_value = node.value(i);
        write_dyn_field(decl);
      }
    }
  }
  if (is_script) write_field(node, 0);  // the url (script text) comes last
  --indent_;
  write_indent();
  out_ += in_list ? "}\n" : "}";
}

void BtWriter::write_is_field(const Node& node, std::size_t field, bool is_script) {
  const IsBinding* binding = is_binding(node, field);
  const FieldInfo info = node.field_info(field);
  write_indent();
  if (is_script) {
    out_ += event_kind_name(info.event);
    out_ += ' ';
    out_ += field_type_name(info.type);
    out_ += ' ';
  }
  out_ += info.name;
  out_ += " IS ";
  if (binding != nullptr && binding->proto_field < current_proto_->interface.size())
    out_ += current_proto_->interface[binding->proto_field].name;
  out_ += '\n';
}

// --- fields and values ---

void BtWriter::write_field(const Node& node, std::size_t field, const FieldValue* value) {
  const FieldInfo info = node.field_info(field);
  const FieldValue& v = value != nullptr ? *value : node.value(field);
  if (const auto* single = std::get_if<NodePtr>(&v)) {
    write_indent();
    out_ += info.name;
    out_ += ' ';
    write_node(*single, false);
    out_ += '\n';
    return;
  }
  if (const auto* list = std::get_if<std::vector<NodePtr>>(&v)) {
    write_indent();
    out_ += info.name;
    out_ += " [\n";
    ++indent_;
    for (const NodePtr& child : *list) write_node(child, true);
    --indent_;
    write_indent();
    out_ += "]\n";
    return;
  }
  if (const auto* buffer = std::get_if<CommandBuffer>(&v)) {
    write_indent();
    out_ += info.name;
    out_ += " {\n";
    ++indent_;
    if (options_.command_buffer) {
      options_.command_buffer(*this, *buffer);
    } else if (!buffer->bytes.empty()) {
      out_ += "#SFCommandBuffer cannot be dumped while playing - use MP4Box instead\n";
    }
    --indent_;
    write_indent();
    out_ += "}\n";
    return;
  }
  write_indent();
  out_ += info.name;
  out_ += ' ';
  write_value(v, &node);
  out_ += '\n';
}

void BtWriter::write_value(const FieldValue& value, const Node* owner) {
  if (const auto* single = std::get_if<NodePtr>(&value)) {
    write_node(*single, false);
    return;
  }
  if (const auto* list = std::get_if<std::vector<NodePtr>>(&value)) {
    ++indent_;
    for (const NodePtr& child : *list) write_node(child, true);
    --indent_;
    return;
  }
  if (std::holds_alternative<CommandBuffer>(value)) return;  // GPAC prints nothing here
  if (is_multiple(type_of(value))) {
    out_ += '[';
    write_items(value, owner);
    out_ += ']';
    return;
  }
  write_sf(value, owner);
}

void BtWriter::write_items(const FieldValue& value, const Node* owner) {
  std::visit(
      [&](const auto& list) {
        using V = std::decay_t<decltype(list)>;
        if constexpr (is_mf_v<V>) {
          for (std::size_t i = 0; i < list.size(); ++i) {
            if (i != 0) out_ += ' ';
            if constexpr (std::is_same_v<V, std::vector<bool>>) {
              out_ += list[i] ? "true" : "false";
            } else {
              write_sf(FieldValue(list[i]), owner);
            }
          }
        }
      },
      value);
}

// gf_dump_vrml_sffield, BT branch.
void BtWriter::write_sf(const FieldValue& value, const Node* owner) {
  std::visit(
      [&](const auto& v) {
        using V = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<V, bool>) {
          out_ += v ? "true" : "false";
        } else if constexpr (std::is_same_v<V, float> || std::is_same_v<V, double>) {
          out_ += bt_number(v);
        } else if constexpr (std::is_same_v<V, std::int32_t>) {
          out_ += std::to_string(v);
        } else if constexpr (std::is_same_v<V, Vec2f>) {
          out_ += bt_number(v.x) + " " + bt_number(v.y);
        } else if constexpr (std::is_same_v<V, Vec3f>) {
          out_ += bt_number(v.x) + " " + bt_number(v.y) + " " + bt_number(v.z);
        } else if constexpr (std::is_same_v<V, Vec4f>) {
          out_ += bt_number(v.x) + " " + bt_number(v.y) + " " + bt_number(v.z) + " " + bt_number(v.w);
        } else if constexpr (std::is_same_v<V, Color>) {
          out_ += bt_number(v.r) + " " + bt_number(v.g) + " " + bt_number(v.b);
        } else if constexpr (std::is_same_v<V, Rotation>) {
          out_ += bt_number(v.x) + " " + bt_number(v.y) + " " + bt_number(v.z) + " " + bt_number(v.angle);
        } else if constexpr (std::is_same_v<V, std::string>) {
          // Only '"' is escaped; other bytes (UTF-8, backslashes, newlines) are written as they are.
          // GPAC writes any SFString of a BitWrapper as a base64 data: URL of its buffer.
          out_ += '"';
          if (owner != nullptr && owner->type_name() == "BitWrapper") {
            out_ += "data:application/octet-string;base64," + base64(v);
          } else {
            for (char c : v) {
              if (c == '"') out_ += '\\';
              out_ += c;
            }
          }
          out_ += '"';
        } else if constexpr (std::is_same_v<V, Url>) {
          if (v.is_od) {
            out_ += "od:" + std::to_string(v.od_id);
          } else {
            out_ += '"' + v.url + '"';  // not escaped
          }
        } else if constexpr (std::is_same_v<V, ScriptSource>) {
          out_ += '"' + v.text + '"';  // not escaped; GPAC then writes the current indent
          write_indent();
        } else if constexpr (std::is_same_v<V, Image>) {
          out_ += std::to_string(v.width) + " " + std::to_string(v.height) + " " + std::to_string(v.components);
          const std::size_t size = std::size_t(v.width) * v.height * v.components;
          if (v.components >= 1 && v.components <= 4 && v.pixels.size() >= size)
            for (std::size_t i = 0; i < size; i += v.components) out_ += " " + hex_pixel(&v.pixels[i], v.components);
        } else if constexpr (std::is_same_v<V, AttrRef>) {
          const NodePtr target = options_.find_node ? options_.find_node(v.node_id) : nullptr;
          if (target && v.field < target->field_count())
            out_ += node_ref(*target) + "." + std::string(target->field_info(v.field).name);
        } else {
          static_assert(std::is_same_v<V, NodePtr> || std::is_same_v<V, CommandBuffer> || is_mf_v<V>);
        }
      },
      value);
}

// gf_dump_vrml_dyn_field, BT branch: a PROTO interface field or a declared Script field.
void BtWriter::write_dyn_field(const FieldDecl& decl) {
  write_indent();
  out_ += event_kind_name(decl.event);
  out_ += ' ';
  out_ += field_type_name(decl.type);
  out_ += ' ';
  out_ += decl.name;
  if (has_value(decl.event)) {
    if (!is_multiple(decl.type)) {
      out_ += ' ';
      if (const auto* node = std::get_if<NodePtr>(&decl.default_value)) {
        write_node(*node, false);
      } else {
        write_value(decl.default_value, nullptr);
      }
    } else {
      out_ += " [";
      if (const auto* list = std::get_if<std::vector<NodePtr>>(&decl.default_value)) {
        out_ += '\n';
        ++indent_;
        for (const NodePtr& child : *list) write_node(child, true);
        --indent_;
        write_indent();
      } else {
        write_items(decl.default_value, nullptr);
      }
      out_ += ']';
    }
  }
  out_ += '\n';
}

// --- PROTOs and ROUTEs ---

void BtWriter::write_protos(const std::vector<ProtoPtr>& protos) {
  const Proto* previous = current_proto_;
  for (const ProtoPtr& proto : protos) {
    if (!proto) continue;
    current_proto_ = proto.get();
    // GPAC tells an EXTERNPROTO by its URL list.
    const bool external = !proto->extern_urls.empty();
    write_indent();
    out_ += external ? "EXTERNPROTO " : "PROTO ";
    out_ += proto->name + " [\n";
    ++indent_;
    for (const FieldDecl& decl : proto->interface) {
      write_dyn_field(decl);
      if (decl.quant_category == 0) continue;
      // Interface coding parameters, a GPAC BT extension.
      ++indent_;
      write_indent();
      out_ += "{QP " + std::to_string(decl.quant_category);
      if (decl.quant_category == 13) out_ += " nbBits " + std::to_string(decl.quant13_bits);
      if (decl.bounds.has_min || decl.bounds.has_max) {
        if (decl.quant_category == 13 || decl.quant_category == 14) {
          out_ += " b {" + std::to_string(std::int32_t(decl.bounds.min)) + " " +
                  std::to_string(std::int32_t(decl.bounds.max)) + "}";
        } else {
          out_ += " b {" + bt_number(float(decl.bounds.min)) + " " + bt_number(float(decl.bounds.max)) + "}";
        }
      }
      out_ += "}\n";
      --indent_;
    }
    --indent_;
    write_indent();
    out_ += ']';
    if (external) {
      // GPAC quotes the first URL once more: `""file.bt#NAME""`, `"od:20"`.
      out_ += " \"";
      write_sf(FieldValue(proto->extern_urls.front()), nullptr);
      out_ += "\"\n\n";
      continue;
    }
    out_ += " {\n";
    ++indent_;
    write_protos(proto->protos);
    current_proto_ = proto.get();
    for (const NodePtr& node : proto->body) write_node(node, true);
    for (const Route& route : proto->routes) write_route(route, RouteForm::Statement);
    --indent_;
    write_indent();
    out_ += "}\n";
  }
  current_proto_ = previous;
}

void BtWriter::write_route(const Route& route, RouteForm form) {
  if (!route.from || !route.to) return;  // GPAC refuses such routes
  std::string from, to;
  if (!route.from->name().empty()) {
    from = route.from->name();
    to = !route.to->name().empty() ? route.to->name() : "node_" + std::to_string(route.to->id());
  } else {
    from = "N" + std::to_string(std::int32_t(route.from->id() - 1));
    to = "N" + std::to_string(std::int32_t(route.to->id() - 1));
  }
  const auto field_name = [](const Node& node, std::size_t field) {
    return field < node.field_count() ? std::string(node.field_info(field).name) : std::string();
  };
  if (form == RouteForm::Statement) write_indent();
  if (form == RouteForm::Insert) out_ += "ROUTE ";
  if (route.id != 0) out_ += "DEF " + route_ref(route.id, route.name) + " ";
  if (form == RouteForm::Statement) out_ += "ROUTE ";
  out_ += from + "." + field_name(*route.from, route.from_field) + " TO " + to + "." +
          field_name(*route.to, route.to_field) + "\n";
}

// --- commands ---

namespace {
// GPAC's command position: 0 for the beginning, -1 for the end, else the index.
std::int64_t gpac_position(MfPosition position) {
  switch (position.kind) {
    case MfPosition::Kind::Begin: return 0;
    case MfPosition::Kind::End: return -1;
    case MfPosition::Kind::Index: return position.index;
  }
  return -1;
}
}  // namespace

void BtWriter::scene_replace(const std::vector<ProtoPtr>& protos, const NodePtr& root,
                             const std::vector<Route>& routes, bool keyword) {
  if (keyword) {
    write_indent();
    out_ += "REPLACE SCENE BY ";
  }
  write_scene(protos, root, routes);
}

void BtWriter::write_position_target(const Node& target, std::size_t field, MfPosition position,
                                     std::string_view last_word) {
  const std::int64_t pos = gpac_position(position);
  if (pos == -1 && !last_word.empty()) out_ += std::string(last_word) + " ";
  out_ += node_ref(target) + "." + std::string(target.field_info(field).name);
  if (pos != -1) out_ += "[" + std::to_string(pos) + "]";
}

void BtWriter::node_insert(const Node& parent, MfPosition position, const NodePtr& node) {
  const std::int64_t pos = gpac_position(position);
  write_indent();
  out_ += pos == -1 ? "APPEND TO " : "INSERT AT ";
  out_ += node_ref(parent) + ".children";
  if (pos != -1) out_ += "[" + std::to_string(pos) + "]";
  out_ += ' ';
  write_node(node, false);
  out_ += '\n';
}

void BtWriter::indexed_insert(const Node& target, std::size_t field, MfPosition position, const FieldValue& value) {
  if (!is_multiple(target.field_info(field).type)) return;  // GPAC: non-compliant, nothing printed
  write_indent();
  out_ += gpac_position(position) == -1 ? "APPEND TO " : "INSERT AT ";
  write_position_target(target, field, position, {});
  out_ += ' ';
  write_value(value, &target);
  out_ += '\n';
}

void BtWriter::route_insert(const Route& route) {
  write_indent();
  out_ += "INSERT ";
  write_route(route, RouteForm::Insert);
}

void BtWriter::node_delete(const Node& target, bool extended) {
  write_indent();
  if (extended) out_ += 'X';
  out_ += "DELETE " + node_ref(target) + "\n";
}

void BtWriter::indexed_delete(const Node& target, std::size_t field, MfPosition position) {
  write_indent();
  out_ += "DELETE ";
  write_position_target(target, field, position, "LAST");
  out_ += '\n';
}

void BtWriter::route_delete(std::uint32_t id, std::string_view name) {
  write_indent();
  out_ += "DELETE ROUTE " + route_ref(id, name) + "\n";
}

void BtWriter::node_replace(const Node& target, const NodePtr& node) {
  write_indent();
  out_ += "REPLACE " + node_ref(target) + " BY ";
  write_node(node, false);
  out_ += '\n';
}

void BtWriter::field_replace(const Node& target, std::size_t field, const FieldValue& value) {
  write_indent();
  out_ += "REPLACE " + node_ref(target) + "." + std::string(target.field_info(field).name) + " BY ";
  if (const auto* list = std::get_if<std::vector<NodePtr>>(&value)) {
    out_ += " [\n";  // sic: two blanks before the bracket
    ++indent_;
    for (const NodePtr& child : *list) write_node(child, true);
    --indent_;
    write_indent();
    out_ += "]\n";
  } else if (const auto* buffer = std::get_if<CommandBuffer>(&value)) {
    out_ += " {\n";
    ++indent_;
    if (options_.command_buffer) options_.command_buffer(*this, *buffer);
    --indent_;
    write_indent();
    out_ += "}\n";
  } else {
    write_value(value, &target);
    out_ += '\n';
  }
}

void BtWriter::indexed_replace(const Node& target, std::size_t field, MfPosition position, const FieldValue& value) {
  if (!is_multiple(target.field_info(field).type)) return;
  write_indent();
  out_ += "REPLACE ";
  write_position_target(target, field, position, "LAST");
  out_ += " BY ";
  write_value(value, &target);
  out_ += '\n';
}

// GPAC DumpXReplace; a value taken from another node's field, which GPAC's BT dump omits, is
// written as the BT parser reads it: "BY node.field".
void BtWriter::xreplace(const XReplace& command) {
  write_indent();
  out_ += "XREPLACE ";
  const Node& target = *command.target;
  if (command.index_node) {
    out_ += node_ref(target) + "." + std::string(target.field_info(command.field).name) + "[" +
            node_ref(*command.index_node) + "." + std::string(command.index_node->field_info(command.index_field).name) + "]";
  } else if (command.position) {
    write_position_target(target, command.field, *command.position, "LAST");
  } else {
    out_ += node_ref(target) + "." + std::string(target.field_info(command.field).name);
  }
  const Node& written = command.child ? *command.child : target;
  if (command.child) out_ += "." + std::string(command.child->field_info(command.child_field).name);
  out_ += " BY ";
  if (command.source) {
    out_ += node_ref(*command.source) + "." + std::string(command.source->field_info(command.source_field).name) + "\n";
  } else if (const auto* node = std::get_if<NodePtr>(&command.value)) {
    write_node(*node, false);
    out_ += '\n';
  } else {
    write_value(command.value, &written);
    out_ += '\n';
  }
}

void BtWriter::route_replace(const Route& route) {
  write_indent();
  out_ += "REPLACE ROUTE " + route_ref(route.id, route.name) + " BY ";
  Route ends = route;
  ends.id = 0;  // the new ends are written without DEF
  write_route(ends, RouteForm::Replace);
}

void BtWriter::proto_insert(const std::vector<ProtoPtr>& protos) {
  write_indent();
  out_ += "INSERTPROTO [\n";
  ++indent_;
  write_protos(protos);
  --indent_;
  write_indent();
  out_ += "]\n";
}

void BtWriter::proto_delete(const std::vector<std::uint32_t>& ids) {
  write_indent();
  out_ += "DELETEPROTO [";
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (i != 0) out_ += ' ';
    out_ += std::to_string(ids[i]);
  }
  out_ += "]\n";
}

void BtWriter::proto_delete_all() {
  write_indent();
  out_ += "DELETEPROTO ALL\n";
}

void BtWriter::global_qp(const NodePtr& node) {
  write_indent();
  out_ += "GLOBALQP ";
  write_node(node, false);
  out_ += '\n';
}

void BtWriter::multiple_replace(const Node& target, const std::vector<std::pair<std::size_t, FieldValue>>& fields) {
  if (fields.empty()) return;
  write_indent();
  out_ += "MULTIPLEREPLACE " + node_ref(target) + " {\n";
  ++indent_;
  for (const auto& [field, value] : fields) write_field(target, field, &value);
  --indent_;
  write_indent();
  out_ += "}\n";
}

void BtWriter::multiple_indexed_replace(const Node& target, std::size_t field,
                                        const std::vector<std::pair<std::int32_t, FieldValue>>& items) {
  if (items.empty()) return;
  write_indent();
  out_ += "MULTIPLEINDREPLACE " + node_ref(target) + "." + std::string(target.field_info(field).name) + " [\n";
  ++indent_;
  for (const auto& [position, value] : items) {
    write_indent();
    out_ += std::to_string(position) + " BY ";
    write_value(value, &target);
    out_ += '\n';
  }
  --indent_;
  write_indent();
  out_ += "]\n";
}

// --- dump framing ---

BtDumpFramer::BtDumpFramer(BtWriter& writer, unsigned bifs_streams, unsigned od_streams)
    : writer_(writer), first_bifs_(bifs_streams == 1), several_bifs_(bifs_streams > 1), several_od_(od_streams > 1) {}

void BtDumpFramer::begin_au(bool is_scene, std::uint64_t time, bool rap, std::uint16_t es_id) {
  if (!first_bifs_ || !is_scene) {
    std::string header = rap ? "RAP AT " : "AT ";
    header += std::to_string(time) + " ";
    if ((is_scene && several_bifs_) || (!is_scene && several_od_)) header += "IN " + std::to_string(es_id) + " ";
    writer_.raw(header + "{\n");
    ++au_indent_;
  }
  writer_.set_indent(au_indent_);
  skip_scene_replace_ = is_scene && first_bifs_;
  has_scene_replace_ = false;
  open_pseudo_ = false;
  commands_ = 0;
}

void BtDumpFramer::before_command(Command kind) {
  if (has_scene_replace_ && kind != Command::RouteInsert) {
    has_scene_replace_ = false;
    writer_.write_indent();
    writer_.raw("\nAT 0 {\n");
    writer_.set_indent(writer_.indent() + 1);
    open_pseudo_ = true;
  }
  if (kind == Command::SceneReplace) has_scene_replace_ = true;
}

void BtDumpFramer::after_command() {
  ++commands_;
  // GPAC clears the skip flag after the first command that is not a SceneReplace (and would
  // open another pseudo block if more commands followed: not reproduced, never seen).
  if (skip_scene_replace_ && !has_scene_replace_) skip_scene_replace_ = false;
}

void BtDumpFramer::end_au() {
  if (open_pseudo_) {
    writer_.set_indent(writer_.indent() - 1);
    writer_.write_indent();
    writer_.raw("}\n");
  }
  if (first_bifs_) {
    // GPAC ends the first AU with a bare "\n" (and, when that AU was an OD AU, never closes its
    // "AT" block nor lowers the indent: later blocks are indented one level more).
    first_bifs_ = false;
    writer_.raw("\n");
  } else {
    --au_indent_;
    writer_.raw("}\n\n");
  }
  writer_.set_indent(au_indent_);
}

std::vector<std::size_t> gpac_equal_key_order(const std::vector<bool>& is_scene) {
  std::vector<std::size_t> order;
  for (std::size_t stream = 0; stream < is_scene.size(); ++stream) {
    std::size_t at = order.size();
    if (is_scene[stream]) {
      for (std::size_t i = 0; i < order.size(); ++i) {
        if (!is_scene[order[i]] && (i == 0 || !is_scene[order[i - 1]])) {
          at = i;
          break;
        }
      }
    }
    order.insert(order.begin() + std::ptrdiff_t(at), stream);
  }
  return order;
}

// --- one-shot helpers ---

std::string write_bt_scene(const SceneGraph& graph, BtWriterOptions options) {
  if (!options.find_node) options.find_node = [&graph](std::uint32_t id) { return graph.find_by_id(id); };
  BtWriter writer(std::move(options));
  writer.write_scene(graph);
  return writer.take();
}

std::string write_bt_node(const NodePtr& node, int indent, BtWriterOptions options) {
  BtWriter writer(std::move(options));
  writer.set_indent(indent);
  writer.write_node(node, true);
  return writer.take();
}

}  // namespace m4f::bifs
