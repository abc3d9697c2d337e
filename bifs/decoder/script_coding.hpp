// Decoding of the Script node's url items (SFScript): the declared interface (eventIn/eventOut/
// field with type, name and default value) and the token-coded "javascript:" source that BIFS
// carries instead of text (ISO/IEC 14496-1 §9 SFScript / "Script field coding"; the standard's
// text was not available: the syntax follows GPAC gpac/gpac:src/bifs/script_dec.c and
// script_enc.c at d34570e3 (the MP4Box that wrote the corpus) and is pinned by the corpus bit
// traces ../shared/fixtures/bifs/testsuite/*/bits.txt. [high] for everything the corpus shows.)
//
// The Script node itself is coded like any other node (mask or list over its 3 DEF fields url,
// directOutput, mustEvaluate; PROTO IS bits as usual). Only each url item is special, and each
// item repeats the whole interface: decode_script_value() is that item. decode_script_node() is
// the whole node body for callers that do not frame the fields themselves.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bifs/decoder/decoder.hpp"  // TraceSink
#include "bifs/scene/field_value.hpp"
#include "bifs/scene/node.hpp"
#include "systems/core/bit_reader.hpp"
#include "systems/core/parse_context.hpp"
#include "systems/core/result.hpp"

namespace m4f::bifs {

// Bounds of the script coding (GPAC has fixed buffers and truncates instead; we refuse).
inline constexpr std::size_t kMaxScriptFields = 65536;           // declared fields per item
inline constexpr std::size_t kMaxScriptNameLength = 65536;       // field names, identifiers
inline constexpr std::size_t kMaxScriptStringLength = 1u << 20;  // string literals
inline constexpr std::size_t kMaxScriptTextLength = 64u << 20;   // the whole source text
inline constexpr unsigned kMaxScriptExpressionDepth = 500;       // GPAC MAX_EXPR_STACK
inline constexpr unsigned kMaxScriptStatementDepth = 256;        // nested statement blocks

// Callbacks into the main decoder, which owns node IDs, DEF/USE, quantisation and the field
// value coding.
struct ScriptDecodeHooks {
  // Reads the default value of a declared `field` (GPAC gf_bifs_dec_field on the script field):
  // coded exactly as a node field value of `type` (bifs.md §5.2; MF with its isPredictive/
  // reserved/isList header; SFNode/MFNode children in SFWorldNode). `field_index` is the node
  // field index the declared field has (or gets right after this call). Required when a
  // declared field has a default value.
  std::function<systems::Result<FieldValue>(FieldType type, std::size_t field_index)> read_field_value;
  // Set inside a PROTO body: the number of the PROTO's interface fields. Each declared field then
  // starts with an isedField bit (and decode_script_node reads the IS bits of the node fields).
  std::optional<std::uint32_t> proto_field_count;
  // Binds node field `field_index` IS proto field `proto_field`; required when
  // proto_field_count is set.
  std::function<systems::Result<void>(std::size_t field_index, std::uint32_t proto_field)> bind_is;
  // GPAC's memory-decoder layout (dec_memory_mode, what MP4Box dumps): a newline after
  // "javascript:" and between statements, one blank per nesting level, a blank before a
  // function body. False gives GPAC's player layout (no newlines, indents or those blanks).
  bool pretty = true;
  // decode_script_node only: BIFS v2 usePredictiveMFField (an isPredictive bit before the url).
  bool use_predictive_mf = false;
  // Optional: told of every syntax element read here, named as in GPAC's encoder trace.
  TraceSink trace;
};

// One SFScript value (a Script url item) at the reader's position: the declared fields, added to
// `script` (spec().script_coding) with add_script_field, and the source text. A field that the
// node already declares with the same name, type and event kind (a second url item repeats the
// interface) is reused and its value replaced when a default is coded; any other clash is Invalid.
systems::Result<ScriptSource> decode_script_value(systems::BitReader& in, Node& script, const ScriptDecodeHooks& hooks,
                                                  systems::ParseContext& context);

// The token-coded source part of an SFScript, from the bit after the interface's reserved bit:
// the function list, to the text GPAC prints ("javascript:\n" + functions + "\n" when pretty).
// `identifiers` seeds the identifier table (GPAC: the declared field names, in order).
systems::Result<std::string> decode_script_source(systems::BitReader& in, std::vector<std::string> identifiers,
                                                  bool pretty, systems::ParseContext& context,
                                                  const TraceSink* trace = nullptr);

// The Script node body, from the isMask bit right after the node's DEF part: mask or list coding
// over the DEF fields (url, directOutput, mustEvaluate), url as an MFScript whose items are
// decode_script_value(), and IS bits inside a PROTO body. Leaves the reader after the node.
systems::Result<void> decode_script_node(systems::BitReader& in, Node& script, const ScriptDecodeHooks& hooks,
                                         systems::ParseContext& context);

}  // namespace m4f::bifs
