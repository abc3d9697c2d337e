// Script node coding (bifs/decoder/script_coding.hpp): hand-made bit strings for the interface and
// the token-coded source, hostile inputs, and the corpus scenes' Script url items decoded from
// their AU at the offsets GPAC's bit trace (bits.txt) gives, compared with GPAC's dump.bt.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>

#include "bifs/decoder/script_coding.hpp"
#include "bifs/scene/scene_graph.hpp"
#include "systems/core/bit_writer.hpp"
#include "tests/support/corpus.hpp"

namespace m4f::bifs {
namespace {

namespace sys = m4f::systems;

unsigned bit_size(std::size_t max_value) {
  unsigned bits = 0;
  while (bits < 32 && max_value > (std::size_t{1} << bits) - 1) ++bits;
  return bits;
}

// Writes the script token coding the way GPAC's script_enc.c does, keeping the identifier table.
class ScriptWriter {
 public:
  explicit ScriptWriter(std::vector<std::string> identifiers = {}) : ids_(std::move(identifiers)) {}
  void bits(std::uint64_t value, unsigned count) { w_.write(value, count); }
  void bit(bool value) { w_.write_bit(value); }
  void name(std::string_view text) {
    for (char c : text) w_.write(std::uint8_t(c), 8);
    w_.write(0, 8);
  }
  // received:1 then the index, or the name for a new identifier.
  void ident(const std::string& id) {
    const auto found = std::find(ids_.begin(), ids_.end(), id);
    if (found != ids_.end()) {
      bit(true);
      bits(std::uint64_t(found - ids_.begin()), bit_size(ids_.size() - 1));
    } else {
      bit(false);
      name(id);
      ids_.push_back(id);
    }
  }
  void declare(const std::string& id) { ids_.push_back(id); }
  void expr(unsigned code) { bits(code, 6); }
  void integer(std::uint32_t value, unsigned nb) {
    expr(10);
    bit(true);
    bits(nb, 5);
    bits(value, nb);
  }
  void real(std::string_view symbols) {  // digits, '.', 'E', '-'
    expr(10);
    bit(false);
    for (char c : symbols) bits(c == '.' ? 10 : c == 'E' ? 11 : c == '-' ? 12 : unsigned(c - '0'), 4);
    bits(15, 4);
  }
  void identifier(const std::string& id) {
    expr(11);
    ident(id);
  }
  void string(std::string_view text) {
    expr(9);
    name(text);
  }
  std::vector<std::uint8_t> take() {
    // Trailing zeros let a test see where decoding stops without reading past the end.
    w_.align();
    return w_.take();
  }
  std::uint64_t bit_count() const { return w_.bit_count(); }

 private:
  sys::BitWriter w_;
  std::vector<std::string> ids_;
};

// function initialize() { var a,b; a=n+1.5*2; if (a>=3) {b='x';} else b=a.length;
// for (i=0;i<3;i++){print(i);} n=Math.max(a,-b); } with n a declared field.
void write_sample_function(ScriptWriter& s) {
  s.bit(true);  // hasFunction
  s.ident("initialize");
  s.bit(false);  // hasArgument
  s.bit(true);   // isCompoundStatement
  // var a,b;
  s.bit(true);
  s.bits(4, 3);
  s.expr(49);
  s.bit(true);
  s.ident("a");
  s.bit(true);
  s.ident("b");
  s.bit(false);
  s.bit(false);  // hasExpression
  // a=n+1.5*2;
  s.bit(true);
  s.bits(4, 3);
  s.expr(17);
  s.identifier("a");
  s.expr(35);
  s.identifier("n");
  s.expr(37);
  s.real("1.5");
  s.integer(2, 2);
  s.bit(false);
  // if (a>=3) {b='x';} else b=a.length;
  s.bit(true);
  s.bits(0, 3);
  s.expr(34);
  s.identifier("a");
  s.integer(3, 2);
  s.bit(false);
  s.bit(true);  // compound block
  s.bit(true);
  s.bits(4, 3);
  s.expr(17);
  s.identifier("b");
  s.string("x");
  s.bit(false);
  s.bit(false);  // no more statements
  s.bit(true);   // hasELSEStatement
  s.bit(false);  // single statement
  s.bits(4, 3);
  s.expr(17);
  s.identifier("b");
  s.expr(14);
  s.identifier("a");
  s.ident("length");
  s.bit(false);
  // for (i=0;i<3;i++){print(i);}
  s.bit(true);
  s.bits(1, 3);
  s.bit(true);
  s.expr(17);
  s.identifier("i");
  s.integer(0, 0);
  s.bit(false);
  s.bit(true);
  s.expr(31);
  s.identifier("i");
  s.integer(3, 2);
  s.bit(false);
  s.bit(true);
  s.expr(6);
  s.identifier("i");
  s.bit(false);
  s.bit(true);  // compound block
  s.bit(true);
  s.bits(4, 3);
  s.expr(12);
  s.ident("print");
  s.bit(true);
  s.identifier("i");
  s.bit(false);
  s.bit(false);
  s.bit(false);
  // n=Math.max(a,-b);
  s.bit(true);
  s.bits(4, 3);
  s.expr(17);
  s.identifier("n");
  s.expr(15);
  s.identifier("Math");
  s.ident("max");
  s.bit(true);
  s.identifier("a");
  s.bit(true);
  s.expr(1);
  s.identifier("b");
  s.bit(false);
  s.bit(false);
  s.bit(false);  // hasStatement: end of the body
}

const std::string kSampleText =
    "javascript:\nfunction initialize() {\n var a,b;\n a=n+1.5*2;\n if (a>=3) {\n  b='x';\n }\n else b=a.length;\n"
    " for (i=0;i<3;i++){\n  print(i);\n }\n n=Math.max(a,-b);\n}\n\n";

sys::Result<std::string> decode_source(const std::vector<std::uint8_t>& bytes, std::vector<std::string> ids,
                                       bool pretty = true, std::uint64_t* end = nullptr) {
  sys::BitReader in(bytes);
  sys::ParseContext context;
  auto text = decode_script_source(in, std::move(ids), pretty, context);
  if (end != nullptr) *end = in.position();
  return text;
}

TEST(ScriptSource, StatementsAndExpressions) {
  ScriptWriter s({"n"});
  write_sample_function(s);
  s.bit(false);  // hasFunction
  const std::uint64_t bits = s.bit_count();
  std::uint64_t end = 0;
  auto text = decode_source(s.take(), {"n"}, true, &end);
  ASSERT_TRUE(text) << text.error().describe();
  EXPECT_EQ(*text, kSampleText);
  EXPECT_EQ(end, bits);
}

TEST(ScriptSource, PlayerLayoutHasNoNewlines) {
  ScriptWriter s({"n"});
  write_sample_function(s);
  s.bit(false);
  auto text = decode_source(s.take(), {"n"}, false);
  ASSERT_TRUE(text) << text.error().describe();
  EXPECT_EQ(*text,
            "javascript:function initialize(){var a,b;a=n+1.5*2;if (a>=3) {b='x';}else b=a.length;"
            "for (i=0;i<3;i++){print(i);}n=Math.max(a,-b);}");
}

// function f(x) {return x ? new Date()  : true;} — a one-statement body, return, ?:, new, boolean,
// then while/break, negative real, and an anonymous function assigned to a member.
TEST(ScriptSource, ReturnConditionalNewWhileFunctionAssign) {
  ScriptWriter s;
  s.bit(true);
  s.ident("f");
  s.bit(true);
  s.ident("x");
  s.bit(false);
  s.bit(false);  // not compound: {statement}
  s.bits(3, 3);
  s.bit(true);  // returnValue
  s.expr(8);
  s.identifier("x");
  s.expr(13);
  s.ident("Date");
  s.bit(false);
  s.expr(48);
  s.bit(true);
  s.bit(false);  // hasExpression
  s.bit(true);   // second function
  s.ident("g");
  s.bit(false);
  s.bit(true);
  s.bit(true);  // while (x<-2.5E-1){break;}
  s.bits(2, 3);
  s.expr(31);
  s.identifier("x");
  s.real("-2.5E-1");
  s.bit(false);
  s.bit(true);
  s.bit(true);
  s.bits(5, 3);
  s.bit(false);
  s.bit(true);  // x.cb=function (){};
  s.bits(4, 3);
  s.expr(17);
  s.expr(14);
  s.identifier("x");
  s.ident("cb");
  s.expr(50);
  s.bit(false);
  s.bit(true);
  s.bit(false);
  s.bit(false);
  s.bit(false);
  s.bit(false);
  auto text = decode_source(s.take(), {});
  ASSERT_TRUE(text) << text.error().describe();
  EXPECT_EQ(*text,
            "javascript:\nfunction f(x) {return x ? new Date()  : true;\n}\n"
            "function g() {\n while (x<-2.5E-1){\n  break;\n }\n x.cb=function (){\n };\n}\n\n");
}

TEST(ScriptSource, SwitchAsGpacLaysItOut) {
  ScriptWriter s({"v"});
  s.bit(true);
  s.ident("h");
  s.bit(false);
  s.bit(true);
  s.bit(true);
  s.bits(7, 3);  // switch (v)
  s.identifier("v");
  s.bit(false);
  s.bits(2, 5);  // case values on 2 bits
  s.bits(1, 2);
  s.bit(true);  // {return;}
  s.bit(true);
  s.bits(3, 3);
  s.bit(false);
  s.bit(false);
  s.bit(false);  // no more cases
  s.bit(true);   // default: {break;}
  s.bit(true);
  s.bit(true);
  s.bits(5, 3);
  s.bit(false);
  s.bit(false);  // end of the body
  s.bit(false);
  auto text = decode_source(s.take(), {"v"});
  ASSERT_TRUE(text) << text.error().describe();
  // The same layout as the corpus (bifs-all dump.bt).
  EXPECT_EQ(*text, "javascript:\nfunction h() {\n switch (v){\n case 1:\n {\n  return;\n\n }\ndefault:\n{\n  break;\n }}\n}\n\n");
}

TEST(ScriptSource, IntegerOfThirtyOneBitsAndOperators) {
  ScriptWriter s({"v"});
  s.bit(true);
  s.ident("k");
  s.bit(false);
  s.bit(false);
  s.bits(4, 3);  // v>>>=v<<2|~v^!v&v%3-(v/2);
  s.expr(28);
  s.identifier("v");
  s.expr(43);
  s.expr(45);
  s.identifier("v");
  s.integer(2, 2);
  s.expr(44);
  s.expr(3);
  s.identifier("v");
  s.expr(42);
  s.expr(2);
  s.identifier("v");
  s.expr(36);
  s.expr(39);
  s.identifier("v");
  s.integer(0x7FFFFFFF, 31);
  s.expr(0);
  s.expr(38);
  s.identifier("v");
  s.integer(2, 2);
  s.bit(false);
  s.bit(false);
  s.bit(false);
  auto text = decode_source(s.take(), {"v"});
  ASSERT_TRUE(text) << text.error().describe();
  EXPECT_EQ(*text, "javascript:\nfunction k() {v>>>=v<<2|~v^!v&v%2147483647-(v/2);}\n\n");
}

// ---- hostile input ----

TEST(ScriptSource, ZerosEndAsTruncatedNotALoop) {
  ScriptWriter s;
  s.bit(true);
  s.ident("f");
  s.bit(false);
  s.bit(false);
  s.bits(4, 3);
  s.expr(10);
  s.bit(false);  // a real number whose end symbol never comes
  auto bytes = s.take();
  auto text = decode_source(bytes, {});
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().code, sys::Errc::Truncated);
}

TEST(ScriptSource, NestingBeyondTheLimit) {
  ScriptWriter s;
  s.bit(true);
  s.ident("f");
  s.bit(false);
  s.bit(false);
  s.bits(4, 3);
  for (unsigned i = 0; i < kMaxScriptExpressionDepth + 10; ++i) s.expr(1);  // -(-(-(...
  s.integer(1, 1);
  auto text = decode_source(s.take(), {});
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().code, sys::Errc::LimitExceeded);

  ScriptWriter blocks;
  blocks.bit(true);
  blocks.ident("f");
  blocks.bit(false);
  for (unsigned i = 0; i < kMaxScriptStatementDepth + 10; ++i) {  // while (1) while (1) ...
    blocks.bit(false);
    blocks.bits(2, 3);
    blocks.integer(1, 1);
    blocks.bit(false);
  }
  text = decode_source(blocks.take(), {});
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().code, sys::Errc::LimitExceeded);
}

TEST(ScriptSource, UndefinedCodesAreInvalid) {
  ScriptWriter s;
  s.bit(true);
  s.ident("f");
  s.bit(false);
  s.bit(false);
  s.bits(4, 3);
  s.expr(51);
  auto text = decode_source(s.take(), {});
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().code, sys::Errc::Invalid);

  ScriptWriter ref({"a", "b", "c"});
  ref.bit(true);
  ref.bit(true);  // received identifier 3 of 3
  ref.bits(3, 2);
  text = decode_source(ref.take(), {"a", "b", "c"});
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().code, sys::Errc::Invalid);

  ScriptWriter none;
  none.bit(true);
  none.bit(true);  // a reference with no identifier at all
  text = decode_source(none.take(), {});
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().code, sys::Errc::Invalid);
}

TEST(ScriptSource, LongStringLiteralIsLimited) {
  ScriptWriter s;
  s.bit(true);
  s.ident("f");
  s.bit(false);
  s.bit(false);
  s.bits(4, 3);
  s.expr(9);
  for (std::size_t i = 0; i <= kMaxScriptStringLength; ++i) s.bits('a', 8);
  auto text = decode_source(s.take(), {});
  ASSERT_FALSE(text);
  EXPECT_EQ(text.error().code, sys::Errc::LimitExceeded);
}

// Random bits never crash, hang or grow without bound: every buffer ends in a result.
TEST(ScriptSource, RandomInputEndsInAResult) {
  std::uint32_t state = 12345;
  const auto next = [&] {
    state = state * 1103515245u + 12345u;
    return std::uint8_t(state >> 23);
  };
  SceneGraph graph;
  ScriptDecodeHooks hooks;
  hooks.read_field_value = [](FieldType type, std::size_t) -> sys::Result<FieldValue> { return empty_value(type); };
  for (int round = 0; round < 3000; ++round) {
    std::vector<std::uint8_t> bytes(1 + round % 97);
    for (auto& b : bytes) b = next();
    if (round % 3 == 0) bytes[0] |= 0x80;  // isList with a better chance to reach the source
    sys::ParseContext context;
    sys::BitReader in(bytes);
    NodePtr script = *graph.create_node("Script");
    auto value = decode_script_value(in, *script, hooks, context);
    if (!value) {
      EXPECT_FALSE(value.error().message.empty());
    }
    sys::BitReader source_in(bytes);
    auto text = decode_script_source(source_in, {"a", "b"}, true, context);
    if (text) {
      EXPECT_LE(text->size(), kMaxScriptTextLength);
    }
  }
}

// ---- the interface (declared fields) ----

struct Fixture {
  SceneGraph graph;
  NodePtr script = *graph.create_node("Script");
  sys::ParseContext context;
  ScriptDecodeHooks hooks;
  Fixture() {
    hooks.read_field_value = [this](FieldType type, std::size_t) -> sys::Result<FieldValue> {
      // The values the tests code: SFInt32 on 32 bits, SFBool on 1, an MFString as a one-string vector.
      if (type == FieldType::SFInt32) return FieldValue(std::int32_t(std::uint32_t(in->read(32))));
      if (type == FieldType::SFBool) return FieldValue(in->read_bit());
      if (type == FieldType::SFNode) return FieldValue(NodePtr());
      return empty_value(type);
    };
  }
  sys::BitReader* in = nullptr;
};

void write_field(ScriptWriter& s, unsigned event, FieldType type, std::string_view name) {
  s.bits(event, 2);
  s.bits(std::uint8_t(type), 6);
  s.name(name);
}

TEST(ScriptInterface, ListOfDeclaredFields) {
  // Field names join the identifier table, in order: act n t txt.
  ScriptWriter t({"act", "n", "t", "txt"});
  t.bit(true);
  t.bit(false);
  write_field(t, 1, FieldType::SFTime, "act");
  t.bit(false);
  write_field(t, 0, FieldType::SFInt32, "n");
  t.bit(true);
  t.bits(std::uint32_t(-7), 32);
  t.bit(false);
  write_field(t, 0, FieldType::SFNode, "t");
  t.bit(false);
  t.bit(false);
  write_field(t, 2, FieldType::MFString, "txt");
  t.bit(true);
  t.bit(true);
  t.bit(true);
  t.ident("go");
  t.bit(true);
  t.ident("v");
  t.bit(false);
  t.bit(false);
  t.bits(4, 3);
  t.expr(17);
  t.identifier("n");
  t.identifier("v");
  t.bit(false);
  t.bit(false);
  const std::uint64_t bits = t.bit_count();
  const auto bytes = t.take();

  Fixture f;
  std::vector<std::string> elements;
  f.hooks.trace = [&](const TraceElement& e) { elements.emplace_back(e.element); };
  sys::BitReader in(bytes);
  f.in = &in;
  auto value = decode_script_value(in, *f.script, f.hooks, f.context);
  ASSERT_TRUE(value) << value.error().describe();
  EXPECT_EQ(value->text, "javascript:\nfunction go(v) {n=v;}\n\n");
  ASSERT_FALSE(elements.empty());
  EXPECT_EQ(elements.front(), "Script::isList");
  EXPECT_EQ(elements.back(), "hasFunction");
  EXPECT_EQ(in.position(), bits);
  const auto& fields = f.script->script_fields();
  ASSERT_EQ(fields.size(), 4u);
  EXPECT_EQ(fields[0].name, "act");
  EXPECT_EQ(fields[0].event, EventKind::EventIn);
  EXPECT_EQ(fields[0].type, FieldType::SFTime);
  EXPECT_EQ(fields[1].event, EventKind::Field);
  EXPECT_EQ(fields[3].event, EventKind::EventOut);
  EXPECT_EQ(fields[3].type, FieldType::MFString);
  ASSERT_TRUE(f.script->get_if<std::int32_t>("n"));
  EXPECT_EQ(*f.script->get_if<std::int32_t>("n"), -7);
  EXPECT_EQ(std::get<std::int32_t>(fields[1].default_value), -7);
  EXPECT_EQ(f.script->field_count(), 3u + 4u);
}

TEST(ScriptInterface, VectorOfDeclaredFieldsAndARepeatedItem) {
  const auto item = [] {
    ScriptWriter s;
    s.bit(false);  // vector
    s.bits(2, 4);
    s.bits(2, 2);
    write_field(s, 0, FieldType::SFBool, "on");
    s.bit(true);
    s.bit(true);
    write_field(s, 1, FieldType::MFInt32, "set");
    s.bit(true);   // reserved
    s.bit(false);  // no function
    return s;
  };
  ScriptWriter twice = item();
  // The second url item repeats the interface with another default.
  twice.bit(false);
  twice.bits(2, 4);
  twice.bits(1, 2);
  write_field(twice, 0, FieldType::SFBool, "on");
  twice.bit(true);
  twice.bit(false);
  twice.bit(true);
  twice.bit(false);
  const auto bytes = twice.take();
  Fixture f;
  sys::BitReader in(bytes);
  f.in = &in;
  auto first = decode_script_value(in, *f.script, f.hooks, f.context);
  ASSERT_TRUE(first) << first.error().describe();
  EXPECT_EQ(first->text, "javascript:\n\n");
  EXPECT_EQ(*f.script->get_if<bool>("on"), true);
  auto second = decode_script_value(in, *f.script, f.hooks, f.context);
  ASSERT_TRUE(second) << second.error().describe();
  EXPECT_EQ(f.script->script_fields().size(), 2u);
  EXPECT_EQ(*f.script->get_if<bool>("on"), false);
}

TEST(ScriptInterface, BadDeclarations) {
  for (const auto& [event, type] : {std::pair{3u, 0u}, std::pair{0u, 20u}, std::pair{1u, 63u}}) {
    ScriptWriter s;
    s.bit(true);
    s.bit(false);
    s.bits(event, 2);
    s.bits(type, 6);
    s.name("x");
    s.bit(false);
    s.bit(true);
    const auto bytes = s.take();
    Fixture f;
    sys::BitReader in(bytes);
    f.in = &in;
    auto value = decode_script_value(in, *f.script, f.hooks, f.context);
    ASSERT_FALSE(value);
    EXPECT_EQ(value.error().code, sys::Errc::Invalid) << event << " " << type;
  }
  // Same name, other type.
  ScriptWriter s;
  s.bit(true);
  s.bit(false);
  write_field(s, 0, FieldType::SFBool, "x");
  s.bit(false);
  s.bit(false);
  write_field(s, 1, FieldType::SFTime, "x");
  s.bit(true);
  s.bit(true);
  s.bit(false);
  const auto bytes = s.take();
  Fixture f;
  sys::BitReader in(bytes);
  f.in = &in;
  auto value = decode_script_value(in, *f.script, f.hooks, f.context);
  ASSERT_FALSE(value);
  EXPECT_EQ(value.error().code, sys::Errc::Invalid);

  // A vector count the bits cannot hold, and an endless list of zeros.
  ScriptWriter big;
  big.bit(false);
  big.bits(15, 4);
  big.bits(0x7FFF, 15);
  const auto big_bytes = big.take();
  sys::BitReader big_in(big_bytes);
  value = decode_script_value(big_in, *f.script, f.hooks, f.context);
  ASSERT_FALSE(value);
  EXPECT_EQ(value.error().code, sys::Errc::Invalid);
  const std::vector<std::uint8_t> ones(64, 0x80);  // a field whose name never ends
  sys::BitReader zero_in(ones);
  value = decode_script_value(zero_in, *f.script, f.hooks, f.context);
  ASSERT_FALSE(value);
}

TEST(ScriptInterface, IsFieldInsideAProto) {
  ScriptWriter s;
  s.bit(true);
  s.bit(false);
  write_field(s, 1, FieldType::SFBool, "go");
  s.bit(true);  // isedField
  s.bits(2, 2); // proto field 2 of 3
  s.bit(false);
  write_field(s, 0, FieldType::SFInt32, "n");
  s.bit(false);  // not IS
  s.bit(true);
  s.bits(5, 32);
  s.bit(true);
  s.bit(true);
  s.bit(false);
  const auto bytes = s.take();
  Fixture f;
  std::vector<std::pair<std::size_t, std::uint32_t>> bound;
  f.hooks.proto_field_count = 3;
  f.hooks.bind_is = [&](std::size_t field, std::uint32_t proto_field) -> sys::Result<void> {
    bound.emplace_back(field, proto_field);
    return {};
  };
  sys::BitReader in(bytes);
  f.in = &in;
  auto value = decode_script_value(in, *f.script, f.hooks, f.context);
  ASSERT_TRUE(value) << value.error().describe();
  ASSERT_EQ(bound.size(), 1u);
  EXPECT_EQ(bound[0], (std::pair<std::size_t, std::uint32_t>{3, 2}));
  EXPECT_EQ(*f.script->get_if<std::int32_t>("n"), 5);
}

TEST(ScriptNode, MaskAndListCoding) {
  // isMask, url in list mode with one item, directOutput true, mustEvaluate absent.
  ScriptWriter s;
  s.bit(true);
  s.bit(true);
  s.bit(false);  // reserved
  s.bit(true);   // isList
  s.bit(false);  // end
  s.bit(true);   // Script::isList
  s.bit(true);   // no fields
  s.bit(true);   // reserved
  s.bit(false);  // no function
  s.bit(true);   // end
  s.bit(true);   // directOutput present
  s.bit(true);
  s.bit(false);  // mustEvaluate absent
  // List coding: field 2 (mustEvaluate) = true, then end.
  s.bit(false);  // isMask
  s.bit(false);  // end
  s.bits(2, 2);
  s.bit(true);
  s.bit(true);
  const std::uint64_t bits = s.bit_count();
  const auto bytes = s.take();
  Fixture f;
  sys::BitReader in(bytes);
  f.in = &in;
  auto node = decode_script_node(in, *f.script, f.hooks, f.context);
  ASSERT_TRUE(node) << node.error().describe();
  const auto& url = f.script->get<std::vector<ScriptSource>>(0);
  ASSERT_EQ(url.size(), 1u);
  EXPECT_EQ(url[0].text, "javascript:\n\n");
  EXPECT_TRUE(f.script->get<bool>(1));
  EXPECT_FALSE(f.script->get<bool>(2));
  NodePtr other = *f.graph.create_node("Script");
  node = decode_script_node(in, *other, f.hooks, f.context);
  ASSERT_TRUE(node) << node.error().describe();
  EXPECT_TRUE(other->get<bool>(2));
  EXPECT_EQ(in.position(), bits);
}

TEST(ScriptNode, IsBitsInsideAProtoBody) {
  ScriptWriter s;
  s.bit(false);  // list coding
  s.bit(false);  // end
  s.bit(true);   // isedField: ALL id 1 (directOutput) IS proto field 1
  s.bits(1, 2);
  s.bits(1, 1);
  s.bit(false);
  s.bit(false);  // not IS: DEF id 0, the url
  s.bits(0, 2);
  s.bit(false);  // reserved
  s.bit(true);   // isList
  s.bit(false);
  s.bit(true);  // item: Script::isList, end
  s.bit(true);
  s.bit(true);   // reserved
  s.bit(false);  // hasFunction
  s.bit(true);   // end of the url list
  s.bit(true);   // end of the fields
  const std::uint64_t bits = s.bit_count();
  const auto bytes = s.take();
  Fixture f;
  std::vector<std::pair<std::size_t, std::uint32_t>> bound;
  f.hooks.proto_field_count = 2;
  f.hooks.bind_is = [&](std::size_t field, std::uint32_t proto_field) -> sys::Result<void> {
    bound.emplace_back(field, proto_field);
    return {};
  };
  sys::BitReader in(bytes);
  f.in = &in;
  auto node = decode_script_node(in, *f.script, f.hooks, f.context);
  ASSERT_TRUE(node) << node.error().describe();
  EXPECT_EQ(in.position(), bits);
  ASSERT_EQ(bound.size(), 1u);
  EXPECT_EQ(bound[0], (std::pair<std::size_t, std::uint32_t>{1, 1}));
  EXPECT_EQ(f.script->get<std::vector<ScriptSource>>(0).size(), 1u);
}

// ---- corpus: GPAC's bit trace gives where each Script's url item starts ----

struct TraceLine {
  std::uint64_t offset = 0;
  std::string element;
  unsigned width = 0;
  std::int64_t value = 0;
  std::string au;  // e.g. "au/001.bifs"
};

std::vector<TraceLine> read_trace(const std::filesystem::path& path) {
  std::ifstream file(path);
  std::vector<TraceLine> lines;
  const std::regex au_line(R"(^--- AU \d+: (\S+) )");
  const std::regex element_line(R"(^\s*(\d+) (\(name NUL\)|\S+)\s+(\d+)\s+(\S*))");
  std::string line, au;
  std::smatch match;
  while (std::getline(file, line)) {
    if (std::regex_search(line, match, au_line)) {
      au = match[1];
      continue;
    }
    if (!std::regex_search(line, match, element_line)) continue;
    TraceLine entry{std::stoull(match[1]), match[2], unsigned(std::stoul(match[3])), 0, au};
    const std::string value = match[4];
    if (!value.empty() && (std::isdigit(static_cast<unsigned char>(value[0])) || value[0] == '-')) {
      entry.value = std::strtoll(value.c_str(), nullptr, 10);
    }
    lines.push_back(std::move(entry));
  }
  return lines;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(file), {}};
}

// Where the next declared field (or the end of the interface) starts after a default value at
// line `i`: the decoder's field coding is not ours to test here, so the hook skips the value.
// In list mode the interface's end flag comes first; in vector mode an MF value's own end flag
// can precede the next eventType, so only eventType (or the reserved bit) marks the boundary.
std::uint64_t after_default(const std::vector<TraceLine>& lines, std::size_t i, bool list_mode) {
  const auto element = [&](std::size_t k) { return k < lines.size() ? lines[k].element : std::string(); };
  for (std::size_t k = i; k < lines.size(); ++k) {
    const std::string& e = lines[k].element;
    if (list_mode) {
      if (e == "end" && (element(k + 1) == "eventType" || (element(k + 1) == "reserved" && element(k + 2) == "hasFunction"))) return lines[k].offset;
    } else {
      if (e == "eventType" && element(k + 1) == "fieldType") return lines[k].offset;
      if (e == "reserved" && element(k + 1) == "hasFunction") return lines[k].offset;
    }
  }
  return ~std::uint64_t{0};
}

struct DumpScript {
  std::string url;
  std::vector<std::string> fields;  // "eventIn SFTime act"
  bool direct_output = false, must_evaluate = false;
};

DumpScript dump_script(const std::string& dump) {
  DumpScript out;
  const auto start = dump.find("Script {\n");
  if (start == std::string::npos) return out;
  const auto url = dump.find("url [\"javascript:", start);
  if (url == std::string::npos) return out;
  const auto text_start = url + 6;
  out.url = dump.substr(text_start, dump.find('"', text_start) - text_start);
  std::istringstream lines(dump.substr(start, url - start));
  std::string line;
  const std::regex field(R"(^\s*(eventIn|eventOut|field) (\S+) (\S+))");
  std::smatch match;
  while (std::getline(lines, line)) {
    if (std::regex_search(line, match, field)) out.fields.push_back(match[1].str() + " " + match[2].str() + " " + match[3].str());
    if (line.find("directOutput true") != std::string::npos) out.direct_output = true;
    if (line.find("mustEvaluate true") != std::string::npos) out.must_evaluate = true;
  }
  return out;
}

std::string describe(const FieldDecl& decl) {
  const char* event = decl.event == EventKind::EventIn ? "eventIn" : decl.event == EventKind::EventOut ? "eventOut" : "field";
  return std::string(event) + " " + std::string(field_type_name(decl.type)) + " " + decl.name;
}

// Decodes the Script of one scene; returns a failure description or "".
std::string check_scene(const std::filesystem::path& dir) {
  const auto lines = read_trace(dir / "bits.txt");
  const auto item = std::find_if(lines.begin(), lines.end(), [](const TraceLine& l) { return l.element == "Script::isList"; });
  if (item == lines.end()) return "no Script::isList in bits.txt";
  const auto item_index = std::size_t(item - lines.begin());
  std::size_t mask_index = item_index;
  while (mask_index > 0 && lines[mask_index].element != "isMask") --mask_index;
  bool in_proto = false;
  unsigned proto_width = 0;
  std::size_t interface_end = item_index;
  while (interface_end < lines.size() && !(lines[interface_end].element == "reserved" && interface_end + 1 < lines.size() &&
                                           lines[interface_end + 1].element == "hasFunction")) {
    if (lines[interface_end].element == "isedField") in_proto = true;
    if (lines[interface_end].element == "protoField") proto_width = lines[interface_end].width;
    ++interface_end;
  }
  for (std::size_t k = mask_index; k < item_index; ++k) in_proto |= lines[k].element == "isedField";

  const auto au_text = read_text(dir / item->au);
  const std::vector<std::uint8_t> au(au_text.begin(), au_text.end());
  sys::BitReader in(au);
  SceneGraph graph;
  NodePtr script = *graph.create_node("Script");
  sys::ParseContext context;
  ScriptDecodeHooks hooks;
  sys::BitReader* current = &in;
  hooks.read_field_value = [&](FieldType type, std::size_t) -> sys::Result<FieldValue> {
    const auto at = std::find_if(lines.begin(), lines.end(), [&](const TraceLine& l) { return l.au == item->au && l.offset >= current->position(); });
    current->seek(after_default(lines, std::size_t(at - lines.begin()), item->value == 1));
    return empty_value(type);
  };
  if (in_proto) {
    hooks.proto_field_count = 1u << proto_width;
    hooks.bind_is = [](std::size_t, std::uint32_t) -> sys::Result<void> { return {}; };
  }
  const bool whole_node = !in_proto && lines[mask_index].value == 1;
  std::string text;
  if (whole_node) {
    in.seek(lines[mask_index].offset);
    auto node = decode_script_node(in, *script, hooks, context);
    if (!node) return node.error().describe();
    const auto& url = script->get<std::vector<ScriptSource>>(0);
    if (url.size() != 1) return "url has " + std::to_string(url.size()) + " items";
    text = url[0].text;
    // The node must end right after its last mask bit (and SFBool).
    sys::BitReader item_in(au);
    item_in.seek(item->offset);
    current = &item_in;
    SceneGraph scratch;
    NodePtr copy = *scratch.create_node("Script");
    auto value = decode_script_value(item_in, *copy, hooks, context);
    if (!value) return value.error().describe();
    auto k = std::size_t(std::find_if(lines.begin(), lines.end(), [&](const TraceLine& l) { return l.au == item->au && l.offset == item_in.position(); }) - lines.begin());
    if (k < lines.size() && lines[k].element == "end") ++k;
    for (int field = 0; field < 2 && k < lines.size() && lines[k].element == "Mask"; ++field) k += lines[k].value == 1 ? 2 : 1;
    const std::uint64_t expected_end = k < lines.size() && lines[k].au == item->au ? lines[k].offset : au.size() * 8;
    if (in.position() != expected_end) {
      return "the node ends at bit " + std::to_string(in.position()) + ", the trace at " + std::to_string(expected_end);
    }
  } else {
    in.seek(item->offset);
    auto value = decode_script_value(in, *script, hooks, context);
    if (!value) return value.error().describe();
    text = value->text;
  }
  const DumpScript expected = dump_script(read_text(dir / "dump.bt"));
  if (text != expected.url) return "text differs:\n--- decoded\n" + text + "\n--- dump.bt\n" + expected.url;
  std::vector<std::string> fields;
  for (const FieldDecl& decl : script->script_fields()) fields.push_back(describe(decl));
  if (fields != expected.fields) {
    std::string message = "declared fields differ:";
    for (const auto& f : fields) message += " [" + f + "]";
    message += " vs";
    for (const auto& f : expected.fields) message += " [" + f + "]";
    return message;
  }
  if (whole_node && (script->get<bool>(1) != expected.direct_output || script->get<bool>(2) != expected.must_evaluate)) {
    return "directOutput/mustEvaluate differ";
  }
  return {};
}

TEST(ScriptCorpus, NamedScenesDecodeToTheirDump) {
  M4F_REQUIRE_CORPUS(root);
  for (const char* scene : {"bifs-script-char-to-int", "bifs-all", "bifs-script-proto", "bifs-game-minesweeper"}) {
    const auto dir = root / "bifs" / "testsuite" / scene;
    ASSERT_TRUE(std::filesystem::is_directory(dir)) << dir;
    EXPECT_EQ(check_scene(dir), "") << scene;
  }
}

TEST(ScriptCorpus, EveryScriptSceneDecodesToItsDump) {
  M4F_REQUIRE_CORPUS(root);
  std::size_t scenes = 0, passed = 0;
  std::vector<std::filesystem::path> dirs;
  for (const auto& entry : std::filesystem::directory_iterator(root / "bifs" / "testsuite")) dirs.push_back(entry.path());
  std::sort(dirs.begin(), dirs.end());
  for (const auto& dir : dirs) {
    if (read_text(dir / "source.bt").find("Script {") == std::string::npos) continue;
    if (!std::filesystem::exists(dir / "bits.txt") || read_text(dir / "bits.txt").find("Script::isList") == std::string::npos) continue;
    ++scenes;
    const std::string failure = check_scene(dir);
    if (failure.empty()) ++passed;
    EXPECT_EQ(failure, "") << dir.filename();
  }
  std::cout << "corpus scripts: " << passed << " of " << scenes << " scenes decode to their dump.bt\n";
  EXPECT_GE(scenes, 3u);
}

}  // namespace
}  // namespace m4f::bifs
