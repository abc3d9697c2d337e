// SFScript decoding; see script_coding.hpp. Syntax from GPAC src/bifs/script_dec.c
// (SFScript_Parse, ParseScriptField, SFS_*) and src/bifs/field_decode.c (node mask/list coding in
// PROTO bodies), checked against the corpus bit traces. The text layout reproduces GPAC's
// decoder output byte for byte, because dump.bt (rule 23 of BT_CONVENTIONS.md) prints it raw.
#include "bifs/decoder/script_coding.hpp"

#include <fmt/format.h>

#include <string_view>
#include <utility>

namespace m4f::bifs {
namespace {

using systems::BitReader;
using systems::Errc;
using systems::Error;
using systems::ParseContext;
using systems::Result;

// GPAC gf_get_bit_size: bits needed for values 0..max_value.
unsigned bit_size(std::uint64_t max_value) {
  unsigned bits = 0;
  while (bits < 32 && max_value > (std::uint64_t{1} << bits) - 1) ++bits;
  return bits;
}

// Statement codes on 3 bits and expression codes on 6 bits (GPAC script.h).
enum Statement : unsigned { kIf = 0, kFor = 1, kWhile = 2, kReturn = 3, kCompound = 4, kBreak = 5, kContinue = 6, kSwitch = 7 };
enum Expr : unsigned {
  kCurved = 0, kNegative, kNot, kOnesComp, kIncrement, kDecrement, kPostIncrement, kPostDecrement, kCondTest,
  kString, kNumber, kIdentifier, kFunctionCall, kNew, kMemberAccess, kMethodCall, kArrayDeref, kAssign,
  kPlusEq, kMinusEq, kMultiplyEq, kDivideEq, kModEq, kAndEq, kOrEq, kXorEq, kLShiftEq, kRShiftEq, kRShiftFillEq,
  kEq, kNe, kLt, kLe, kGt, kGe, kPlus, kMinus, kMultiply, kDivide, kMod, kLAnd, kLOr, kAnd, kOr, kXor,
  kLShift, kRShift, kRShiftFill, kBoolean, kVar, kFunctionAssign, kExprCount
};

// The infix spelling of the binary expression codes (GPAC SFS_Expression); nullptr otherwise.
const char* binary_operator(unsigned code) {
  switch (code) {
    case kAssign: return "=";
    case kPlusEq: return "+=";
    case kMinusEq: return "-=";
    case kMultiplyEq: return "*=";
    case kDivideEq: return "/=";
    case kModEq: return "%=";
    case kAndEq: return "&=";
    case kOrEq: return "|=";
    case kXorEq: return "^=";
    case kLShiftEq: return "<<=";
    case kRShiftEq: return ">>=";
    case kRShiftFillEq: return ">>>=";
    case kEq: return "==";
    case kNe: return "!=";
    case kLt: return "<";
    case kLe: return "<=";
    case kGt: return ">";
    case kGe: return ">=";
    case kPlus: return "+";
    case kMinus: return "-";
    case kMultiply: return "*";
    case kDivide: return "/";
    case kMod: return "%";
    case kLAnd: return "&&";
    case kLOr: return "||";
    case kAnd: return "&";
    case kOr: return "|";
    case kXor: return "^";
    case kLShift: return "<<";
    case kRShift: return ">>";
    case kRShiftFill: return ">>>";
    default: return nullptr;
  }
}

// Shared by the interface and the source parts: traced reads and error construction.
class Bits {
 public:
  Bits(BitReader& in, ParseContext& context, const TraceSink* trace) : in_(in), context_(context), trace_(trace) {}

  std::uint64_t read(unsigned bits, std::string_view element, std::string_view detail = {}) {
    const std::uint64_t position = in_.position();
    const std::uint64_t value = in_.read(bits);
    if (trace_ != nullptr && *trace_ && !in_.failed()) (*trace_)(TraceElement{position, bits, std::int64_t(value), element, detail});
    return value;
  }
  bool flag(std::string_view element, std::string_view detail = {}) { return read(1, element, detail) != 0; }

  // A NUL-terminated 8-bit string (GPAC gf_bifs_dec_name), always coded in scripts.
  Result<std::string> name(std::size_t max_length, std::string_view what) {
    std::string text;
    const std::uint64_t position = in_.position();
    while (true) {
      const auto c = char(in_.read(8));
      if (in_.failed()) return truncated(what);
      if (c == '\0') break;
      if (text.size() >= max_length) return error(Errc::LimitExceeded, fmt::format("{} longer than {} characters", what, max_length));
      text.push_back(c);
    }
    if (trace_ != nullptr && *trace_) {
      (*trace_)(TraceElement{position, unsigned(text.size() * 8), 0, "DEF", text});
      (*trace_)(TraceElement{position + text.size() * 8, 8, 0, "(name NUL)", {}});
    }
    return text;
  }

  Error error(Errc code, std::string message) const { return context_.error(code, in_.file_bit_offset(), std::move(message)); }
  Error truncated(std::string_view what) const {
    return error(Errc::Truncated, fmt::format("the access unit ends inside {}", what));
  }
  BitReader& in() { return in_; }
  ParseContext& context() { return context_; }

 private:
  BitReader& in_;
  ParseContext& context_;
  const TraceSink* trace_;
};

// The token-coded source (GPAC SFS_* functions). Each function appends its text; the first error
// stops the walk (GPAC's LastError), so every function starts with a check.
class SourceParser {
 public:
  SourceParser(Bits& bits, std::vector<std::string> identifiers, bool pretty)
      : bits_(bits), identifiers_(std::move(identifiers)), pretty_(pretty) {}

  Result<std::string> run() {
    add("javascript:");
    line();
    // hasFunction: "function name(args) {body}" per function.
    while (ok() && bits_.flag("hasFunction")) {
      if (!check_input("a script function")) break;
      add("function ");
      identifier();
      arguments(false);
      space();
      statement_block(true);
      line();
    }
    if (ok() && bits_.in().failed()) fail(bits_.truncated("a script"));
    if (!ok()) return std::move(*error_);
    line();
    if (!ok()) return std::move(*error_);
    return std::move(text_);
  }

 private:
  bool ok() const { return !error_.has_value(); }
  void fail(Error error) {
    if (!error_) error_ = std::move(error);
  }
  // The reader yields zeros past the end; every loop stops on that.
  bool check_input(std::string_view what) {
    if (bits_.in().failed()) fail(bits_.truncated(what));
    return ok();
  }

  void add(std::string_view piece) {
    if (!ok()) return;
    if (text_.size() + piece.size() > kMaxScriptTextLength) {
      fail(bits_.error(Errc::LimitExceeded, fmt::format("script text longer than {} bytes", kMaxScriptTextLength)));
      return;
    }
    text_.append(piece);
  }
  // GPAC's new_line / SFS_Indent / SFS_Space exist only in memory-decoder mode.
  void line() {
    if (pretty_) add("\n");
  }
  void indent() {
    if (pretty_) add(std::string(indent_, ' '));
  }
  void space() {
    if (pretty_) add(" ");
  }

  void identifier() {
    if (!ok()) return;
    if (bits_.flag("received")) {
      // An index into the names seen so far, on just enough bits for them.
      if (identifiers_.empty()) {
        fail(bits_.error(Errc::Invalid, "script identifier reference with no identifier defined"));
        return;
      }
      const auto index = bits_.read(bit_size(identifiers_.size() - 1), "identifierCode");
      if (!check_input("a script identifier")) return;
      if (index >= identifiers_.size()) {
        fail(bits_.error(Errc::Invalid, fmt::format("script identifier {} of {}", index, identifiers_.size())));
        return;
      }
      add(identifiers_[index]);
      return;
    }
    auto name = bits_.name(kMaxScriptNameLength, "a script identifier");
    if (!name) return fail(std::move(name).error());
    add(*name);
    identifiers_.push_back(std::move(*name));
  }

  // "(a,b)" for functions, "a,b" after "var ".
  void arguments(bool is_var) {
    if (!ok()) return;
    if (!is_var) add("(");
    bool more = bits_.flag("hasArgument");
    while (more && check_input("script arguments")) {
      identifier();
      more = ok() && bits_.flag("hasArgument");
      if (more) add(",");
    }
    if (!is_var) add(")");
  }

  void statement_block(bool function_body) {
    if (!ok()) return;
    if (statement_depth_ >= kMaxScriptStatementDepth) {
      fail(bits_.error(Errc::LimitExceeded, fmt::format("script statements nested deeper than {}", kMaxScriptStatementDepth)));
      return;
    }
    ++statement_depth_;
    if (bits_.flag("isCompoundStatement")) {
      add("{");
      ++indent_;
      while (ok() && bits_.flag("hasStatement")) {
        if (!check_input("a script block")) break;
        line();
        indent();
        statement();
      }
      --indent_;
      line();
      indent();
      add("}");
    } else if (function_body) {
      add("{");
      statement();
      add("}");
    } else {
      statement();
    }
    --statement_depth_;
  }

  void statement() {
    if (!ok()) return;
    const auto code = unsigned(bits_.read(3, "statementType"));
    if (!check_input("a script statement")) return;
    switch (code) {
      case kIf:
        add("if (");
        compound_expression();
        add(") ");
        statement_block(false);
        if (ok() && bits_.flag("hasELSEStatement")) {
          line();
          indent();
          add("else ");
          statement_block(false);
        }
        break;
      case kFor:
        add("for (");
        optional_expression();
        add(";");
        optional_expression();
        add(";");
        optional_expression();
        add(")");
        statement_block(false);
        break;
      case kWhile:
        add("while (");
        compound_expression();
        add(")");
        statement_block(false);
        break;
      case kReturn:
        add("return");
        if (ok() && bits_.flag("returnValue")) {
          add(" ");
          compound_expression();
        }
        add(";");
        line();
        break;
      case kCompound:
        compound_expression();
        add(";");
        break;
      case kBreak: add("break;"); break;
      case kContinue: add("continue;"); break;
      case kSwitch: switch_statement(); break;
    }
  }

  void switch_statement() {
    add("switch (");
    compound_expression();
    add(")");
    add("{");
    line();
    const auto bits = unsigned(bits_.read(5, "caseNbBits"));
    do {
      if (!check_input("a script switch")) return;
      indent();
      add("case ");
      add(fmt::format("{}", std::int32_t(std::uint32_t(bits_.read(bits, "value")))));
      add(":");
      line();
      indent();
      statement_block(false);
      line();
    } while (ok() && bits_.flag("hasMoreCases"));
    if (ok() && bits_.flag("hasDefault")) {
      add("default:");
      line();
      statement_block(false);
    }
    add("}");
  }

  // "a,b,c": GPAC recurses on the comma; a loop keeps the stack flat.
  void compound_expression() {
    if (!ok()) return;
    expression();
    while (ok() && bits_.flag("hasExpression")) {
      if (!check_input("a script expression list")) return;
      add(",");
      expression();
    }
  }

  void optional_expression() {
    if (ok() && bits_.flag("hasCompoundExpression")) compound_expression();
  }

  void params() {
    if (!ok()) return;
    bool more = bits_.flag("hasParam");
    while (more && check_input("script parameters")) {
      expression();
      more = ok() && bits_.flag("hasParam");
      if (more) add(",");
    }
  }

  void expression() {
    if (!ok()) return;
    const auto code = unsigned(bits_.read(6, "expressionType"));
    if (!check_input("a script expression")) return;
    if (expression_depth_ >= kMaxScriptExpressionDepth) {
      fail(bits_.error(Errc::LimitExceeded, fmt::format("script expressions nested deeper than {}", kMaxScriptExpressionDepth)));
      return;
    }
    ++expression_depth_;
    if (const char* op = binary_operator(code)) {
      expression();
      add(op);
      expression();
    } else {
      unary_or_primary(code);
    }
    --expression_depth_;
  }

  void unary_or_primary(unsigned code) {
    switch (code) {
      case kCurved:
        add("(");
        compound_expression();
        add(")");
        break;
      case kNegative: add("-"); expression(); break;
      case kNot: add("!"); expression(); break;
      case kOnesComp: add("~"); expression(); break;
      case kIncrement: add("++"); expression(); break;
      case kDecrement: add("--"); expression(); break;
      case kPostIncrement: expression(); add("++"); break;
      case kPostDecrement: expression(); add("--"); break;
      case kCondTest:
        expression();
        add(" ? ");
        expression();
        add(" : ");
        expression();
        break;
      case kString: {
        auto text = bits_.name(kMaxScriptStringLength, "a script string");
        if (!text) return fail(std::move(text).error());
        add("'");
        add(*text);
        add("'");
        break;
      }
      case kNumber: number(); break;
      case kIdentifier: identifier(); break;
      case kFunctionCall:
        identifier();
        add("(");
        params();
        add(")");
        break;
      case kNew:  // GPAC writes a blank after the closing parenthesis
        add("new ");
        identifier();
        add("(");
        params();
        add(") ");
        break;
      case kMemberAccess:
        expression();
        add(".");
        identifier();
        break;
      case kMethodCall:
        expression();
        add(".");
        identifier();
        add("(");
        params();
        add(")");
        break;
      case kArrayDeref:
        expression();
        add("[");
        compound_expression();
        add("]");
        break;
      case kBoolean: add(bits_.flag("value") ? "true" : "false"); break;
      case kVar:
        add("var ");
        arguments(true);
        break;
      case kFunctionAssign:  // an anonymous function: "function (args){body}"
        add("function ");
        arguments(false);
        statement_block(true);
        break;
      default:
        fail(bits_.error(Errc::Invalid, fmt::format("script expression type {} is not defined", code)));
        break;
    }
  }

  // isInteger ? (nbBits:5, value:nbBits) : 4-bit symbols 0-9 . E - until 15 (GPAC SFS_GetNumber).
  void number() {
    if (!ok()) return;
    if (bits_.flag("isInteger")) {
      const auto bits = unsigned(bits_.read(5, "nbBitsInteger"));
      const auto value = std::uint32_t(bits_.read(bits, "value"));
      if (!check_input("a script number")) return;
      add(fmt::format("{}", std::int32_t(value)));  // GPAC prints the u32 with %d
      return;
    }
    while (true) {
      const auto symbol = unsigned(bits_.read(4, "floatChar"));
      if (!check_input("a script number")) return;
      if (symbol == 15) break;
      if (symbol <= 9) add(std::string(1, char('0' + symbol)));
      else if (symbol == 10) add(".");
      else if (symbol == 11) add("E");
      else if (symbol == 12) add("-");
      // 13 and 14 print nothing in GPAC; the length is bounded by the text limit.
      if (!ok()) return;
    }
  }

  Bits& bits_;
  std::vector<std::string> identifiers_;
  bool pretty_;
  std::string text_;
  unsigned indent_ = 0;
  unsigned expression_depth_ = 0;
  unsigned statement_depth_ = 0;
  std::optional<Error> error_;
};

Result<EventKind> event_kind(unsigned code) {
  switch (code) {  // GPAC GF_SG_SCRIPT_TYPE_FIELD / EVENT_IN / EVENT_OUT
    case 0: return EventKind::Field;
    case 1: return EventKind::EventIn;
    case 2: return EventKind::EventOut;
  }
  return make_error(Errc::Invalid, "script field event type 3 is not defined");
}

// GPAC gf_get_bit_size(count - 1) in u32: a PROTO with no field gives 32 bits.
unsigned proto_field_bits(std::uint32_t count) { return count == 0 ? 32u : bit_size(count - 1); }

bool is_field_type(unsigned code) { return (code & (kMultiple - 1)) < kSingleTypeCount && code < 2 * kMultiple; }

// One declared field (GPAC ParseScriptField): eventType:2 fieldType:6 name, [isedField:1
// [protoField]], [hasInitialValue:1 value] for `field` only.
Result<void> script_field(Bits& bits, Node& script, const ScriptDecodeHooks& hooks, std::vector<std::string>& identifiers) {
  const auto event_code = unsigned(bits.read(2, "eventType"));
  const auto type_code = unsigned(bits.read(6, "fieldType"));
  M4F_TRY_ASSIGN(std::string name, bits.name(kMaxScriptNameLength, "a script field name"));
  auto event = event_kind(event_code);
  if (!event) return bits.error(Errc::Invalid, event.error().message);
  if (!is_field_type(type_code)) return bits.error(Errc::Invalid, fmt::format("script field type {} is not defined", type_code));
  const auto type = FieldType(type_code);
  systems::ScopedPath path(bits.context(), name);
  identifiers.push_back(name);

  // A later url item repeats the interface: reuse a matching declaration.
  const std::optional<std::size_t> existing = script.field_index(name);
  if (existing) {
    const FieldInfo info = script.field_info(*existing);
    if (info.spec != nullptr || info.type != type || info.event != *event) {
      return bits.error(Errc::Invalid, fmt::format("script field '{}' is declared twice with different kinds", name));
    }
  }
  const std::size_t index = existing ? *existing : script.field_count();

  std::optional<std::uint32_t> proto_field;
  if (hooks.proto_field_count && bits.flag("isedField")) {
    proto_field = std::uint32_t(bits.read(proto_field_bits(*hooks.proto_field_count), "protoField"));
    if (bits.in().failed()) return bits.truncated("a script field");
    if (*proto_field >= *hooks.proto_field_count) {
      return bits.error(Errc::Invalid, fmt::format("IS of proto field {} of {}", *proto_field, *hooks.proto_field_count));
    }
  }
  std::optional<FieldValue> value;
  if (!proto_field && *event == EventKind::Field && bits.flag("hasInitialValue")) {
    if (bits.in().failed()) return bits.truncated("a script field");
    if (!hooks.read_field_value) detail::precondition_failed("ScriptDecodeHooks::read_field_value is not set");
    M4F_TRY_ASSIGN(value, hooks.read_field_value(type, index));
    if (type_of(*value) != type) {
      detail::precondition_failed(fmt::format("read_field_value returned {} for {}", field_type_name(type_of(*value)), field_type_name(type)));
    }
  }
  if (bits.in().failed()) return bits.truncated("a script field");

  if (!existing) {
    FieldDecl decl;
    decl.name = name;
    decl.type = type;
    decl.event = *event;
    decl.default_value = value ? std::move(*value) : empty_value(type);
    auto added = script.add_script_field(std::move(decl));
    if (!added) return bits.error(added.error().code, added.error().message);
  } else if (value) {
    auto stored = script.set(index, std::move(*value));
    if (!stored) return bits.error(stored.error().code, stored.error().message);
  }
  if (proto_field) {
    if (!hooks.bind_is) detail::precondition_failed("ScriptDecodeHooks::bind_is is needed inside PROTO bodies");
    return hooks.bind_is(index, *proto_field);
  }
  if (bits.in().failed()) return bits.truncated("a script field");
  return {};
}

}  // namespace

Result<std::string> decode_script_source(BitReader& in, std::vector<std::string> identifiers, bool pretty,
                                         ParseContext& context, const TraceSink* trace) {
  Bits bits(in, context, trace);
  return SourceParser(bits, std::move(identifiers), pretty).run();
}

Result<ScriptSource> decode_script_value(BitReader& in, Node& script, const ScriptDecodeHooks& hooks, ParseContext& context) {
  if (script.is_proto_instance() || !script.spec().script_coding) {
    detail::precondition_failed(fmt::format("decode_script_value on {}, not a Script", script.type_name()));
  }
  Bits bits(in, context, &hooks.trace);
  std::vector<std::string> identifiers;
  // Script::isList ? (end:1, field)* up to end = 1 : (nbBits:4, count:nbBits, field × count).
  if (bits.flag("Script::isList")) {
    for (std::size_t count = 0; !bits.flag("end"); ++count) {
      if (in.failed()) return bits.truncated("the script fields");
      if (count >= kMaxScriptFields) return bits.error(Errc::LimitExceeded, fmt::format("more than {} script fields", kMaxScriptFields));
      M4F_TRY(script_field(bits, script, hooks, identifiers));
    }
  } else {
    const auto nb_bits = unsigned(bits.read(4, "nbBits"));
    const auto count = bits.read(nb_bits, "count");
    if (in.failed()) return bits.truncated("the script fields");
    // Each field takes at least 16 bits (event, type, the name's NUL).
    if (count * 16 > in.bits_left()) return bits.error(Errc::Invalid, fmt::format("{} script fields exceed the bits left", count));
    for (std::uint64_t i = 0; i < count; ++i) M4F_TRY(script_field(bits, script, hooks, identifiers));
  }
  bits.read(1, "reserved");  // GPAC reads and ignores it; its encoder writes 1
  if (in.failed()) return bits.truncated("the script fields");
  M4F_TRY_ASSIGN(std::string text, SourceParser(bits, std::move(identifiers), hooks.pretty).run());
  return ScriptSource{std::move(text)};
}

Result<void> decode_script_node(BitReader& in, Node& script, const ScriptDecodeHooks& hooks, ParseContext& context) {
  if (script.is_proto_instance() || !script.spec().script_coding) {
    detail::precondition_failed(fmt::format("decode_script_node on {}, not a Script", script.type_name()));
  }
  Bits bits(in, context, &hooks.trace);
  const NodeSpec& spec = script.spec();
  const bool in_proto = hooks.proto_field_count.has_value();
  const unsigned proto_bits = in_proto ? proto_field_bits(*hooks.proto_field_count) : 0u;

  const auto bind = [&](std::size_t field, std::uint64_t proto_field) -> Result<void> {
    if (in.failed()) return bits.truncated("an IS field");
    if (proto_field >= *hooks.proto_field_count) {
      return bits.error(Errc::Invalid, fmt::format("IS of proto field {} of {}", proto_field, *hooks.proto_field_count));
    }
    if (!hooks.bind_is) detail::precondition_failed("ScriptDecodeHooks::bind_is is needed inside PROTO bodies");
    return hooks.bind_is(field, std::uint32_t(proto_field));
  };

  // url: [isPredictive:1] reserved:1 isList:1, then list (end:1 item)* or vector (nbBits:5 count item×count).
  const auto url = [&](const FieldSpec& field) -> Result<void> {
    systems::ScopedPath path(context, std::string(field.name));
    if (hooks.use_predictive_mf && bits.flag("isPredictive")) {
      return bits.error(Errc::Unsupported, "predictive MF field coding is not decoded yet");
    }
    if (bits.flag("reserved")) return bits.error(Errc::Invalid, "the reserved bit of an MF field is set");
    std::vector<ScriptSource> items;
    const auto item = [&]() -> Result<void> {
      systems::ScopedPath item_path(context, fmt::format("[{}]", items.size()));
      M4F_TRY_ASSIGN(ScriptSource source, decode_script_value(in, script, hooks, context));
      items.push_back(std::move(source));
      return {};
    };
    if (bits.flag("isList")) {
      while (!bits.flag("end")) {
        if (in.failed()) return bits.truncated("an MF list");
        if (items.size() >= context.limits().max_field_array_length) return bits.error(Errc::LimitExceeded, "MF field longer than the limit");
        M4F_TRY(item());
      }
    } else {
      const auto nb_bits = unsigned(bits.read(5, "nbBits"));
      const auto count = bits.read(nb_bits, "count");
      if (in.failed()) return bits.truncated("an MF vector header");
      if (count > in.bits_left()) return bits.error(Errc::Invalid, fmt::format("MF count {} exceeds the bits left", count));
      for (std::uint64_t i = 0; i < count; ++i) M4F_TRY(item());
    }
    if (in.failed()) return bits.truncated("an MF field");
    auto stored = script.set(field.all_id, FieldValue(std::move(items)));
    if (!stored) return bits.error(stored.error().code, stored.error().message);
    return {};
  };
  const auto value = [&](const FieldSpec& field) -> Result<void> {
    if (field.type == FieldType::MFScript) return url(field);
    if (field.type != FieldType::SFBool) detail::precondition_failed("Script table fields are url, directOutput, mustEvaluate");
    const bool flag_value = bits.flag("SFBool", field.name);
    if (in.failed()) return bits.truncated("a Script field");
    auto stored = script.set(field.all_id, FieldValue(flag_value));
    if (!stored) return bits.error(stored.error().code, stored.error().message);
    return {};
  };

  if (bits.flag("isMask")) {
    // GPAC gf_bifs_dec_node_mask: DEF fields, or ALL fields inside a PROTO (the same three for
    // Script), each with an isedField bit there.
    const std::size_t count = in_proto ? spec.fields.size() : spec.def_count;
    for (std::size_t i = 0; i < count; ++i) {
      if (!bits.flag("Mask")) continue;
      const FieldSpec& field = in_proto ? spec.fields[i] : *spec.field_by_def(std::uint16_t(i));
      if (in_proto && bits.flag("isedField")) {
        M4F_TRY(bind(field.all_id, bits.read(proto_bits, "protoField")));
        continue;
      }
      M4F_TRY(value(field));
    }
  } else {
    // GPAC gf_bifs_dec_node_list: (end:1 [isedField:1 (ALL id, protoField) | DEF id value])*.
    // The ALL width is taken once, before the url adds declared fields (GPAC numBitsALL).
    const std::size_t all_count = script.field_count();
    const unsigned all_bits = bit_size(all_count - 1);
    for (std::size_t count = 0; !bits.flag("end"); ++count) {
      if (in.failed()) return bits.truncated("a field list");
      if (count >= kMaxScriptFields) return bits.error(Errc::LimitExceeded, "Script field list longer than the limit");
      if (in_proto && bits.flag("isedField")) {
        const auto all_id = bits.read(all_bits, "nodeField");
        const auto proto_field = bits.read(proto_bits, "protoField");
        if (all_id >= all_count) return bits.error(Errc::Invalid, fmt::format("Script has no field {}", all_id));
        M4F_TRY(bind(std::size_t(all_id), proto_field));
        continue;
      }
      const auto def_id = bits.read(spec.def_bits, "field");
      if (in.failed()) return bits.truncated("a field list");
      const FieldSpec* field = def_id < spec.def_count ? spec.field_by_def(std::uint16_t(def_id)) : nullptr;
      if (field == nullptr) return bits.error(Errc::Invalid, fmt::format("Script has no DEF field {}", def_id));
      M4F_TRY(value(*field));
    }
  }
  if (in.failed()) return bits.truncated("Script fields");
  return {};
}

}  // namespace m4f::bifs
