#include "tests/integration/gpac_reports.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <limits>

#include <fmt/format.h>

namespace m4f::test {
namespace {

using systems::Errc;
using systems::Error;
using systems::Result;

Error parse_error(unsigned line, const std::string& message) {
  return systems::make_error(Errc::Invalid, fmt::format("line {}: {}", line, message));
}

// Decimal, or hexadecimal with 0x; the whole text must be the number and fit T.
template <class T>
std::optional<T> parse_uint(std::string_view text) {
  int base = 10;
  if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
    text.remove_prefix(2);
    base = 16;
  }
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value, base);
  if (text.empty() || error != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  if (value > std::numeric_limits<T>::max()) return std::nullopt;
  return T(value);
}

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

bool consume(std::string_view& text, std::string_view prefix) {
  if (!text.starts_with(prefix)) return false;
  text.remove_prefix(prefix.size());
  return true;
}

// The leading run of non-space characters, removed from `text`.
std::string_view take_word(std::string_view& text) {
  const auto end = std::min(text.find(' '), text.size());
  const std::string_view word = text.substr(0, end);
  text.remove_prefix(end);
  return word;
}

// "0xfe" right after `key` somewhere in `line`.
std::optional<std::uint8_t> hex_after(std::string_view line, std::string_view key) {
  const auto at = line.find(key);
  if (at == std::string_view::npos) return std::nullopt;
  std::string_view rest = line.substr(at + key.size());
  return parse_uint<std::uint8_t>(take_word(rest));
}

// "Visual PL: Advanced Simple Profile @ Level 5 (0xf5)": the last parenthesised value.
std::optional<std::uint8_t> last_parenthesised_hex(std::string_view line) {
  const auto open = line.rfind("(0x");
  if (open == std::string_view::npos) return std::nullopt;
  const auto close = line.find(')', open);
  if (close == std::string_view::npos) return std::nullopt;
  return parse_uint<std::uint8_t>(line.substr(open + 1, close - open - 1));
}

// Parses "# Track 3 Info - ID 20 - TimeScale 4000000".
std::optional<Mp4InfoTrack> parse_track_header(std::string_view rest) {
  Mp4InfoTrack track;
  const auto number = parse_uint<unsigned>(take_word(rest));
  if (!number || !consume(rest, " Info - ID ")) return std::nullopt;
  const auto id = parse_uint<std::uint32_t>(take_word(rest));
  if (!id || !consume(rest, " - TimeScale ")) return std::nullopt;
  const auto timescale = parse_uint<std::uint32_t>(take_word(rest));
  if (!timescale) return std::nullopt;
  track.number = *number;
  track.track_id = *id;
  track.timescale = *timescale;
  return track;
}

// Parses "SceneDescription Stream - ObjectTypeIndication 0x01" into the track.
bool parse_mpeg4_config(std::string_view rest, Mp4InfoTrack& track) {
  const auto dash = rest.find(" Stream - ObjectTypeIndication ");
  if (dash == std::string_view::npos) return false;
  track.stream_type_name = std::string(rest.substr(0, dash));
  std::string_view oti = rest.substr(dash + std::string_view(" Stream - ObjectTypeIndication ").size());
  track.object_type_indication = parse_uint<std::uint8_t>(take_word(oti));
  return track.object_type_indication.has_value();
}

}  // namespace

// ---- MP4Box -info ------------------------------------------------------------------------------

std::optional<std::uint8_t> stream_type_from_gpac_name(std::string_view name) {
  // GPAC's gf_stream_type_name(), 14496-1 Table 6.
  static constexpr std::array<std::pair<std::string_view, std::uint8_t>, 13> kNames{{
      {"ObjectDescriptor", 0x01}, {"ClockReference", 0x02}, {"SceneDescription", 0x03}, {"Visual", 0x04},
      {"Audio", 0x05}, {"MPEG7", 0x06}, {"IPMP", 0x07}, {"OCI", 0x08}, {"MPEGJ", 0x09}, {"Interaction", 0x0A},
      {"IPMPTool", 0x0B}, {"FontData", 0x0C}, {"Text", 0x0D},
  }};
  for (const auto& [gpac_name, value] : kNames) {
    if (gpac_name == name) return value;
  }
  return std::nullopt;
}

Result<Mp4Info> parse_mp4info(std::string_view text) {
  Mp4Info info;
  bool saw_movie = false;
  unsigned line_number = 0;
  while (!text.empty()) {
    const auto end = std::min(text.find('\n'), text.size());
    std::string_view line = trim(text.substr(0, end));
    text.remove_prefix(std::min(end + 1, text.size()));
    ++line_number;
    Mp4InfoTrack* track = info.tracks.empty() ? nullptr : &info.tracks.back();
    if (consume(line, "# Movie Info - ")) {
      const auto count = parse_uint<unsigned>(take_word(line));
      if (!count) return parse_error(line_number, "bad track count");
      info.track_count = *count;
      saw_movie = true;
    } else if (consume(line, "# Track ")) {
      auto parsed = parse_track_header(line);
      if (!parsed) return parse_error(line_number, "bad track header");
      info.tracks.push_back(*parsed);
    } else if (line.starts_with("File has root IOD")) {
      info.has_root_iod = true;
    } else if (line.starts_with("Scene PL ")) {
      info.scene_pl = hex_after(line, "Scene PL ");
      info.graphics_pl = hex_after(line, "Graphics PL ");
      info.od_pl = hex_after(line, "OD PL ");
      if (!info.scene_pl || !info.graphics_pl || !info.od_pl) return parse_error(line_number, "bad profile line");
    } else if (line.starts_with("Visual PL:")) {
      info.visual_pl = last_parenthesised_hex(line);
      if (!info.visual_pl) return parse_error(line_number, "bad visual profile line");
    } else if (line.starts_with("Audio PL:")) {
      info.audio_pl = last_parenthesised_hex(line);
      if (!info.audio_pl) return parse_error(line_number, "bad audio profile line");
    } else if (track == nullptr) {
      continue;
    } else if (consume(line, "Media Samples: ")) {
      track->sample_count = parse_uint<std::uint32_t>(take_word(line));
      if (!track->sample_count) return parse_error(line_number, "bad sample count");
    } else if (consume(line, "Media Type: ")) {
      const auto colon = line.find(':');
      if (colon == std::string_view::npos) return parse_error(line_number, "bad media type");
      track->handler = std::string(line.substr(0, colon));
      track->sample_entry = std::string(line.substr(colon + 1));
    } else if (consume(line, "MPEG-4 Config: ")) {
      if (!parse_mpeg4_config(line, *track)) return parse_error(line_number, "bad MPEG-4 Config line");
    } else if (line == "Track is present in Root OD") {
      track->in_root_od = true;
    }
  }
  if (!saw_movie) return parse_error(line_number, "no \"# Movie Info\" line");
  return info;
}

// ---- BT dump: tokens -----------------------------------------------------------------------------

std::vector<BtToken> tokenize_bt(std::string_view text) {
  std::vector<BtToken> tokens;
  unsigned line = 1;
  std::size_t line_start = 0;
  std::size_t i = 0;
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; };
  const auto is_special = [](char c) { return c == '{' || c == '}' || c == '[' || c == ']' || c == '"'; };
  while (i < text.size()) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      line_start = ++i;
      continue;
    }
    if (is_space(c)) {
      ++i;
      continue;
    }
    BtToken token;
    token.line = line;
    token.column = unsigned(i - line_start);
    if (c == '"') {
      ++i;
      while (i < text.size() && text[i] != '"') {
        if (text[i] == '\\' && i + 1 < text.size() && text[i + 1] == '"') {
          token.text += '"';
          i += 2;
          continue;
        }
        if (text[i] == '\n') {
          ++line;
          line_start = i + 1;
        }
        token.text += text[i++];
      }
      ++i;  // the closing quote (or past the end)
      token.kind = BtToken::Kind::String;
    } else if (is_special(c)) {
      token.kind = c == '{'   ? BtToken::Kind::OpenBrace
                   : c == '}' ? BtToken::Kind::CloseBrace
                   : c == '[' ? BtToken::Kind::OpenBracket
                              : BtToken::Kind::CloseBracket;
      token.text = std::string(1, c);
      ++i;
    } else {
      const std::size_t start = i;
      while (i < text.size() && !is_space(text[i]) && !is_special(text[i])) ++i;
      token.text = std::string(text.substr(start, i - start));
    }
    tokens.push_back(std::move(token));
  }
  return tokens;
}

std::optional<std::vector<std::uint8_t>> decode_percent_hex(std::string_view text) {
  std::vector<std::uint8_t> bytes;
  while (!text.empty()) {
    unsigned byte = 0;
    if (text.size() < 3 || text[0] != '%') return std::nullopt;
    const auto [end, error] = std::from_chars(text.data() + 1, text.data() + 3, byte, 16);
    if (error != std::errc{} || end != text.data() + 3) return std::nullopt;
    bytes.push_back(std::uint8_t(byte));
    text.remove_prefix(3);
  }
  return bytes;
}

const char* gpac_command_name(GpacOdCommand::Kind kind) {
  switch (kind) {
    case GpacOdCommand::Kind::ObjectDescriptorUpdate: return "UPDATE OD";
    case GpacOdCommand::Kind::ObjectDescriptorRemove: return "REMOVE OD";
    case GpacOdCommand::Kind::EsDescriptorUpdate: return "UPDATE ESD";
    case GpacOdCommand::Kind::EsDescriptorRemove: return "REMOVE ESD";
    case GpacOdCommand::Kind::Other: break;
  }
  return "other OD command";
}

// ---- BT dump: descriptors ------------------------------------------------------------------------

namespace {

// A descriptor as GPAC prints it, before we give the fields a meaning: `Name { key value ...
// key Child { ... } key [ Child { ... } ... ] }`.
struct DumpNode;
struct DumpField {
  std::string key;
  unsigned line = 0;
  std::optional<std::string> value;  // a scalar
  std::vector<DumpNode> nodes;       // a child descriptor (one) or a list
  bool is_list = false;
};
struct DumpNode {
  std::string name;
  unsigned line = 0;
  std::vector<DumpField> fields;

  const DumpField* find(std::string_view key) const {
    for (const auto& field : fields) {
      if (field.key == key) return &field;
    }
    return nullptr;
  }
};

// Descriptors GPAC's BT dump opens and never closes (their dumpers end with EndSubElement, which
// writes nothing outside XMT).
bool left_open_by_gpac(std::string_view name) {
  static constexpr std::array<std::string_view, 11> kNames{
      "DefaultDescriptor",    "OCICreationDateDescriptor", "ProfileLevelIndicationIndexDescriptor",
      "RatingDescriptor",     "RegistrationDescriptor",    "SupplementaryContentIdentification",
      "IPI_DescrPointer",     "ExtensionProfileLevelDescriptor", "MediaTimeDescriptor",
      "BaseODCommand",        "IPMP_DescriptorRemove"};
  return std::find(kNames.begin(), kNames.end(), name) != kNames.end();
}

// ---- field access, with GPAC's omitted defaults ----

template <class T>
Result<T> number_field(const DumpNode& node, std::string_view key) {
  const DumpField* field = node.find(key);
  if (field == nullptr) return T{0};
  const auto value = field->value ? parse_uint<T>(*field->value) : std::nullopt;
  if (!value) return parse_error(field->line, fmt::format("{}.{} is not a number", node.name, key));
  return *value;
}

template <class T>
Result<T> required_number_field(const DumpNode& node, std::string_view key) {
  if (node.find(key) == nullptr) return parse_error(node.line, fmt::format("{} has no {}", node.name, key));
  return number_field<T>(node, key);
}

Result<bool> bool_field(const DumpNode& node, std::string_view key) {
  const DumpField* field = node.find(key);
  if (field == nullptr) return false;
  if (field->value == "true") return true;
  if (field->value == "false") return false;
  return parse_error(field->line, fmt::format("{}.{} is not a boolean", node.name, key));
}

std::optional<std::string> string_field(const DumpNode& node, std::string_view key) {
  const DumpField* field = node.find(key);
  if (field == nullptr || !field->value) return std::nullopt;
  return field->value;
}

const DumpNode* child_field(const DumpNode& node, std::string_view key) {
  const DumpField* field = node.find(key);
  if (field == nullptr || field->is_list || field->nodes.empty()) return nullptr;
  return &field->nodes.front();
}

const std::vector<DumpNode>* list_field(const DumpNode& node, std::string_view key) {
  const DumpField* field = node.find(key);
  if (field == nullptr || !field->is_list) return nullptr;
  return &field->nodes;
}

// ---- typed descriptors ----

Result<GpacDecoderSpecificInfo> to_decoder_specific_info(const DumpNode& node) {
  GpacDecoderSpecificInfo info;
  info.name = node.name;
  if (node.name == "BIFSConfig" || node.name == "BIFSv2Config") {
    info.kind = GpacDecoderSpecificInfo::Kind::Bifs;
    GpacBifsConfig& bifs = info.bifs;
    bifs.version = node.name == "BIFSConfig" ? 1 : 2;
    M4F_TRY_ASSIGN(bifs.use_3d_mesh_coding, bool_field(node, "use3DMeshCoding"));
    M4F_TRY_ASSIGN(bifs.use_predictive_mf_field, bool_field(node, "usePredictiveMFField"));
    M4F_TRY_ASSIGN(bifs.node_id_bits, number_field<unsigned>(node, "nodeIDbits"));
    M4F_TRY_ASSIGN(bifs.route_id_bits, number_field<unsigned>(node, "routeIDbits"));
    M4F_TRY_ASSIGN(bifs.proto_id_bits, number_field<unsigned>(node, "protoIDbits"));
    M4F_TRY_ASSIGN(bifs.is_command_stream, bool_field(node, "isCommandStream"));
    M4F_TRY_ASSIGN(bifs.pixel_metric, bool_field(node, "pixelMetric"));
    M4F_TRY_ASSIGN(bifs.pixel_width, number_field<unsigned>(node, "pixelWidth"));
    M4F_TRY_ASSIGN(bifs.pixel_height, number_field<unsigned>(node, "pixelHeight"));
  } else if (node.name == "DecoderSpecificInfo") {
    info.kind = GpacDecoderSpecificInfo::Kind::Bytes;
    if (const auto text = string_field(node, "info")) {
      auto bytes = decode_percent_hex(*text);
      if (!bytes) return parse_error(node.line, "DecoderSpecificInfo.info is not %XX bytes");
      info.bytes = std::move(*bytes);
    }
  } else if (node.name == "UIConfig") {
    info.kind = GpacDecoderSpecificInfo::Kind::UiConfig;
    info.device_name = string_field(node, "deviceName").value_or("");
  } else {
    info.kind = GpacDecoderSpecificInfo::Kind::Other;
  }
  return info;
}

Result<GpacSlConfig> to_sl_config(const DumpNode& node) {
  GpacSlConfig sl;
  if (node.find("predefined") != nullptr) {
    M4F_TRY_ASSIGN(sl.predefined, number_field<unsigned>(node, "predefined"));
  }
  M4F_TRY_ASSIGN(sl.use_access_unit_start, bool_field(node, "useAccessUnitStartFlag"));
  M4F_TRY_ASSIGN(sl.use_access_unit_end, bool_field(node, "useAccessUnitEndFlag"));
  M4F_TRY_ASSIGN(sl.use_random_access_point, bool_field(node, "useRandomAccessPointFlag"));
  M4F_TRY_ASSIGN(sl.use_padding, bool_field(node, "usePaddingFlag"));
  M4F_TRY_ASSIGN(sl.use_timestamps, bool_field(node, "useTimeStampsFlag"));
  M4F_TRY_ASSIGN(sl.use_idle, bool_field(node, "useIdleFlag"));
  M4F_TRY_ASSIGN(sl.duration_flag, bool_field(node, "durationFlag"));
  M4F_TRY_ASSIGN(sl.timestamp_resolution, number_field<std::uint32_t>(node, "timeStampResolution"));
  M4F_TRY_ASSIGN(sl.ocr_resolution, number_field<std::uint32_t>(node, "OCRResolution"));
  M4F_TRY_ASSIGN(sl.timestamp_length, number_field<unsigned>(node, "timeStampLength"));
  M4F_TRY_ASSIGN(sl.ocr_length, number_field<unsigned>(node, "OCRLength"));
  M4F_TRY_ASSIGN(sl.au_length, number_field<unsigned>(node, "AU_Length"));
  M4F_TRY_ASSIGN(sl.instant_bitrate_length, number_field<unsigned>(node, "instantBitrateLength"));
  M4F_TRY_ASSIGN(sl.degradation_priority_length, number_field<unsigned>(node, "degradationPriorityLength"));
  M4F_TRY_ASSIGN(sl.au_seq_num_length, number_field<unsigned>(node, "AU_SeqNumLength"));
  M4F_TRY_ASSIGN(sl.packet_seq_num_length, number_field<unsigned>(node, "packetSeqNumLength"));
  return sl;
}

Result<GpacEsDescriptor> to_es_descriptor(const DumpNode& node) {
  if (node.name != "ES_Descriptor") return parse_error(node.line, fmt::format("{} where an ES_Descriptor was expected", node.name));
  GpacEsDescriptor esd;
  esd.line = node.line;
  M4F_TRY_ASSIGN(esd.es_id, required_number_field<std::uint16_t>(node, "ES_ID"));
  M4F_TRY_ASSIGN(esd.stream_priority, number_field<unsigned>(node, "streamPriority"));
  M4F_TRY_ASSIGN(esd.depends_on_es_id, number_field<std::uint16_t>(node, "dependsOn_ES_ID"));
  M4F_TRY_ASSIGN(esd.ocr_es_id, number_field<std::uint16_t>(node, "OCR_ES_ID"));
  esd.url = string_field(node, "URLstring");
  if (const DumpNode* config = child_field(node, "decConfigDescr")) {
    M4F_TRY_ASSIGN(esd.object_type_indication, required_number_field<std::uint8_t>(*config, "objectTypeIndication"));
    M4F_TRY_ASSIGN(esd.stream_type, number_field<std::uint8_t>(*config, "streamType"));
    M4F_TRY_ASSIGN(esd.up_stream, number_field<unsigned>(*config, "upStream"));
    M4F_TRY_ASSIGN(esd.buffer_size_db, number_field<std::uint32_t>(*config, "bufferSizeDB"));
    M4F_TRY_ASSIGN(esd.max_bitrate, number_field<std::uint32_t>(*config, "maxBitrate"));
    M4F_TRY_ASSIGN(esd.avg_bitrate, number_field<std::uint32_t>(*config, "avgBitrate"));
    if (const DumpNode* info = child_field(*config, "decSpecificInfo")) {
      M4F_TRY_ASSIGN(esd.decoder_specific_info, to_decoder_specific_info(*info));
    }
  }
  if (const DumpNode* sl = child_field(node, "slConfigDescr")) {
    M4F_TRY_ASSIGN(esd.sl_config, to_sl_config(*sl));
  }
  return esd;
}

Result<std::vector<GpacEsDescriptor>> to_es_descriptors(const std::vector<DumpNode>* nodes) {
  std::vector<GpacEsDescriptor> out;
  if (nodes == nullptr) return out;
  for (const auto& node : *nodes) {
    M4F_TRY_ASSIGN(auto esd, to_es_descriptor(node));
    out.push_back(std::move(esd));
  }
  return out;
}

// The values of `key` in each element of a list such as `esDescrInc [ ES_ID_Inc { trackID 3 } ]`.
Result<std::vector<std::uint32_t>> list_numbers(const DumpNode& node, std::string_view list, std::string_view key) {
  std::vector<std::uint32_t> out;
  if (const auto* items = list_field(node, list)) {
    for (const auto& item : *items) {
      M4F_TRY_ASSIGN(auto value, required_number_field<std::uint32_t>(item, key));
      out.push_back(value);
    }
  }
  return out;
}

Result<GpacObjectDescriptor> to_object_descriptor(const DumpNode& node) {
  static constexpr std::array<std::string_view, 4> kNames{"ObjectDescriptor", "MP4ObjectDescriptor",
                                                          "InitialObjectDescriptor", "MP4InitialObjectDescriptor"};
  if (std::find(kNames.begin(), kNames.end(), node.name) == kNames.end()) {
    return parse_error(node.line, fmt::format("{} where an object descriptor was expected", node.name));
  }
  GpacObjectDescriptor od;
  od.line = node.line;
  od.name = node.name;
  M4F_TRY_ASSIGN(od.od_id, required_number_field<std::uint16_t>(node, "objectDescriptorID"));
  od.url = string_field(node, "URLstring");
  M4F_TRY_ASSIGN(od.include_inline_profile_level, bool_field(node, "includeInlineProfileLevelFlag"));
  M4F_TRY_ASSIGN(od.od_pl, number_field<std::uint8_t>(node, "ODProfileLevelIndication"));
  M4F_TRY_ASSIGN(od.scene_pl, number_field<std::uint8_t>(node, "sceneProfileLevelIndication"));
  M4F_TRY_ASSIGN(od.audio_pl, number_field<std::uint8_t>(node, "audioProfileLevelIndication"));
  M4F_TRY_ASSIGN(od.visual_pl, number_field<std::uint8_t>(node, "visualProfileLevelIndication"));
  M4F_TRY_ASSIGN(od.graphics_pl, number_field<std::uint8_t>(node, "graphicsProfileLevelIndication"));
  M4F_TRY_ASSIGN(od.es_descriptors, to_es_descriptors(list_field(node, "esDescr")));
  M4F_TRY_ASSIGN(od.es_id_incs, list_numbers(node, "esDescrInc", "trackID"));
  M4F_TRY_ASSIGN(od.es_id_refs, list_numbers(node, "esDescrRef", "trackRef"));
  return od;
}

// ---- the parser ----

struct BlockHeader {
  std::uint64_t time = 0;
  std::optional<std::uint32_t> stream_es_id;
  bool random_access = false;
  std::size_t length = 0;  // in tokens, the brace included
};

class DumpParser {
 public:
  explicit DumpParser(std::vector<BtToken> tokens) : tokens_(std::move(tokens)) {}

  Result<GpacBtDump> run() {
    GpacBtDump dump;
    if ((is_word(0, "InitialObjectDescriptor") || is_word(0, "MP4InitialObjectDescriptor")) && is(1, BtToken::Kind::OpenBrace)) {
      M4F_TRY_ASSIGN(auto node, parse_node());
      M4F_TRY_ASSIGN(dump.iod, to_object_descriptor(node));
    }
    std::optional<BlockHeader> block;
    unsigned depth = 0;  // inside the current block
    while (pos_ < tokens_.size()) {
      if (auto header = block_header()) {
        block = header;
        depth = 0;
        pos_ += header->length;
        continue;
      }
      const BtToken& token = tokens_[pos_];
      if (!block) {  // the scene of the first BIFS AU, printed without a block, and its ROUTEs
        ++pos_;
        continue;
      }
      switch (token.kind) {
        case BtToken::Kind::OpenBrace:
        case BtToken::Kind::OpenBracket:
          ++depth;
          break;
        case BtToken::Kind::CloseBrace:
          if (depth == 0) block.reset();
          else --depth;
          break;
        case BtToken::Kind::CloseBracket:
          if (depth > 0) --depth;
          break;
        case BtToken::Kind::String:
          break;
        case BtToken::Kind::Word:
          if (depth == 0 && starts_od_command()) {
            M4F_TRY_ASSIGN(auto command, parse_command());
            command.time = block->time;
            command.stream_es_id = block->stream_es_id;
            command.random_access = block->random_access;
            dump.od_commands.push_back(std::move(command));
            continue;
          }
          break;
      }
      ++pos_;  // BIFS commands and their scene text
    }
    return dump;
  }

 private:
  const BtToken* at(std::size_t offset = 0) const {
    return pos_ + offset < tokens_.size() ? &tokens_[pos_ + offset] : nullptr;
  }
  bool is(std::size_t offset, BtToken::Kind kind) const {
    const BtToken* token = at(offset);
    return token != nullptr && token->kind == kind;
  }
  bool is_word(std::size_t offset, std::string_view text) const {
    const BtToken* token = at(offset);
    return token != nullptr && token->kind == BtToken::Kind::Word && token->text == text;
  }
  unsigned line() const { return pos_ < tokens_.size() ? tokens_[pos_].line : (tokens_.empty() ? 0 : tokens_.back().line); }

  // `[RAP] AT <time> [IN <es_id>] {` with its first word at the start of a line, as GPAC writes
  // every AU header; `INSERT AT ...` inside BIFS commands never is.
  std::optional<BlockHeader> block_header() const {
    BlockHeader header;
    std::size_t i = 0;
    const BtToken* first = at(0);
    if (first == nullptr || first->kind != BtToken::Kind::Word || first->column != 0) return std::nullopt;
    if (is_word(0, "RAP")) {
      header.random_access = true;
      i = 1;
    }
    if (!is_word(i, "AT") || at(i + 1) == nullptr) return std::nullopt;
    const auto time = parse_uint<std::uint64_t>(at(i + 1)->text);
    if (!time) return std::nullopt;
    header.time = *time;
    i += 2;
    if (is_word(i, "IN") && at(i + 1) != nullptr) {
      header.stream_es_id = parse_uint<std::uint32_t>(at(i + 1)->text);
      if (!header.stream_es_id) return std::nullopt;
      i += 2;
    }
    if (!is(i, BtToken::Kind::OpenBrace)) return std::nullopt;
    header.length = i + 1;
    return header;
  }

  bool starts_od_command() const {
    if (is_word(0, "UPDATE")) return is_word(1, "OD") || is_word(1, "ESD") || is_word(1, "IPMPD");
    if (is_word(0, "REMOVE")) return is_word(1, "OD") || is_word(1, "ESD");
    return (is_word(0, "BaseODCommand") || is_word(0, "IPMP_DescriptorRemove")) && is(1, BtToken::Kind::OpenBrace);
  }

  Result<void> expect_word(std::string_view text) {
    if (!is_word(0, text)) return parse_error(line(), fmt::format("expected `{}`", text));
    ++pos_;
    return {};
  }

  template <class T>
  Result<T> expect_number() {
    const BtToken* token = at();
    const auto value = token != nullptr && token->kind == BtToken::Kind::Word ? parse_uint<T>(token->text) : std::nullopt;
    if (!value) return parse_error(line(), "expected a number");
    ++pos_;
    return *value;
  }

  // `[ 10 20 ]` (REMOVE OD, REMOVE ESD).
  Result<std::vector<std::uint16_t>> parse_id_list() {
    if (!is(0, BtToken::Kind::OpenBracket)) return parse_error(line(), "expected `[`");
    ++pos_;
    std::vector<std::uint16_t> ids;
    while (!is(0, BtToken::Kind::CloseBracket)) {
      M4F_TRY_ASSIGN(auto id, expect_number<std::uint16_t>());
      ids.push_back(id);
    }
    ++pos_;
    return ids;
  }

  // `Name { fields }`. GPAC writes one field per line, so a scalar value is on its key's line;
  // a key alone on its line has an empty value (`data` of an empty DefaultDescriptor).
  Result<DumpNode> parse_node() {
    DumpNode node;
    node.name = at()->text;
    node.line = at()->line;
    pos_ += 2;
    const bool closed = !left_open_by_gpac(node.name);
    while (const BtToken* token = at()) {
      if (token->kind == BtToken::Kind::CloseBrace) {
        if (closed) ++pos_;
        return node;
      }
      // A list's `]` or its next element: this descriptor was left open.
      if (token->kind == BtToken::Kind::CloseBracket) return node;
      if (token->kind == BtToken::Kind::Word && is(1, BtToken::Kind::OpenBrace)) return node;
      if (token->kind != BtToken::Kind::Word) return parse_error(token->line, fmt::format("unexpected `{}` in {}", token->text, node.name));
      DumpField field;
      field.key = token->text;
      field.line = token->line;
      ++pos_;
      const BtToken* value = at();
      const bool same_line = value != nullptr && value->line == field.line;
      if (closed && same_line && value->kind == BtToken::Kind::OpenBracket) {
        field.is_list = true;
        M4F_TRY_ASSIGN(field.nodes, parse_node_list());
      } else if (closed && same_line && value->kind == BtToken::Kind::Word && is(1, BtToken::Kind::OpenBrace)) {
        M4F_TRY_ASSIGN(auto child, parse_node());
        field.nodes.push_back(std::move(child));
      } else if (same_line && (value->kind == BtToken::Kind::Word || value->kind == BtToken::Kind::String) &&
                 !is(1, BtToken::Kind::OpenBrace)) {
        field.value = value->text;
        ++pos_;
      }
      node.fields.push_back(std::move(field));
    }
    return node;  // the end of the file
  }

  // `[ Name { ... } Name { ... } ]`.
  Result<std::vector<DumpNode>> parse_node_list() {
    const unsigned start = line();
    ++pos_;
    std::vector<DumpNode> nodes;
    while (const BtToken* token = at()) {
      if (token->kind == BtToken::Kind::CloseBracket) {
        ++pos_;
        return nodes;
      }
      if (token->kind != BtToken::Kind::Word || !is(1, BtToken::Kind::OpenBrace)) {
        return parse_error(token->line, fmt::format("unexpected `{}` in a descriptor list", token->text));
      }
      M4F_TRY_ASSIGN(auto node, parse_node());
      nodes.push_back(std::move(node));
    }
    return parse_error(start, "unterminated descriptor list");
  }

  Result<GpacOdCommand> parse_command() {
    GpacOdCommand command;
    command.line = line();
    using Kind = GpacOdCommand::Kind;
    if (is_word(0, "UPDATE") && is_word(1, "OD")) {
      command.kind = Kind::ObjectDescriptorUpdate;
      pos_ += 2;
      if (!is(0, BtToken::Kind::OpenBracket)) return parse_error(line(), "expected `[` after UPDATE OD");
      M4F_TRY_ASSIGN(auto nodes, parse_node_list());
      for (const auto& node : nodes) {
        M4F_TRY_ASSIGN(auto od, to_object_descriptor(node));
        command.descriptors.push_back(std::move(od));
      }
    } else if (is_word(0, "UPDATE") && is_word(1, "ESD")) {
      command.kind = Kind::EsDescriptorUpdate;
      pos_ += 2;
      M4F_TRY(expect_word("in"));
      M4F_TRY_ASSIGN(command.od_id, expect_number<std::uint16_t>());
      M4F_TRY(expect_word("esDescr"));
      if (!is(0, BtToken::Kind::OpenBracket)) return parse_error(line(), "expected `[` after esDescr");
      M4F_TRY_ASSIGN(auto nodes, parse_node_list());
      M4F_TRY_ASSIGN(command.es_descriptors, to_es_descriptors(&nodes));
    } else if (is_word(0, "REMOVE") && is_word(1, "OD")) {
      command.kind = Kind::ObjectDescriptorRemove;
      pos_ += 2;
      M4F_TRY_ASSIGN(command.ids, parse_id_list());
    } else if (is_word(0, "REMOVE") && is_word(1, "ESD")) {
      command.kind = Kind::EsDescriptorRemove;
      pos_ += 2;
      M4F_TRY(expect_word("FROM"));
      M4F_TRY_ASSIGN(command.od_id, expect_number<std::uint16_t>());
      M4F_TRY_ASSIGN(command.ids, parse_id_list());
    } else if (is_word(0, "UPDATE")) {  // UPDATE IPMPD [ ... ]
      command.kind = Kind::Other;
      command.other_name = "UPDATE IPMPD";
      pos_ += 2;
      if (!is(0, BtToken::Kind::OpenBracket)) return parse_error(line(), "expected `[` after UPDATE IPMPD");
      M4F_TRY(parse_node_list());
    } else {  // BaseODCommand, IPMP_DescriptorRemove
      command.kind = Kind::Other;
      command.other_name = at()->text;
      M4F_TRY(parse_node());
    }
    return command;
  }

  std::vector<BtToken> tokens_;
  std::size_t pos_ = 0;
};

}  // namespace

Result<GpacBtDump> parse_bt_dump(std::string_view text) { return DumpParser(tokenize_bt(text)).run(); }

}  // namespace m4f::test
