#include "systems/od/decoder_specific_info.hpp"

#include <fmt/format.h>

#include "systems/core/bit_reader.hpp"
#include "systems/od/ui_config.hpp"

namespace m4f::systems::od {
namespace {

constexpr std::uint32_t kVisualObjectSequenceStart = 0xB0;
constexpr std::uint32_t kVisualObjectStart = 0xB5;
constexpr std::uint32_t kFbaObjectStart = 0xBA;
constexpr std::size_t kMaxStartCodesShown = 64;

void add(DecodedInfo& info, std::string name, std::int64_t value) { info.fields.push_back({std::move(name), value}); }
void add_bool(DecodedInfo& info, std::string name, bool value) { info.fields.push_back({std::move(name), value}); }
void add_text(DecodedInfo& info, std::string name, std::string value) {
  info.fields.push_back({std::move(name), std::move(value)});
}

const char* visual_object_type_name(unsigned type) {
  switch (type) {
    case 1: return "video";
    case 2: return "still texture";
    case 3: return "mesh";
    case 4: return "FBA (face)";
    case 5: return "3D mesh";
    default: return "reserved";
  }
}

// VideoObjectLayer header up to the picture size (14496-2 §6.2.3); stops quietly at what it
// does not need, since display is its only purpose.
void decode_video_object_layer(BitReader in, DecodedInfo& info) {
  in.skip(1);  // random_accessible_vol
  add(info, "video_object_type_indication", std::int64_t(in.read(8)));
  unsigned verid = 1;
  if (in.read_bit()) {
    verid = unsigned(in.read(4));
    in.skip(3);
  }
  if (in.read(4) == 15) in.skip(16);  // aspect_ratio_info: extended PAR
  if (in.read_bit()) {                // vol_control_parameters
    in.skip(3);
    if (in.read_bit()) in.skip(79);   // vbv_parameters
  }
  const unsigned shape = unsigned(in.read(2));
  if (shape == 3 && verid != 1) in.skip(4);
  in.skip(1);
  const unsigned resolution = unsigned(in.read(16));
  in.skip(1);
  if (in.read_bit()) {
    unsigned bits = 1;
    while ((1u << bits) < resolution) ++bits;
    in.skip(bits);
  }
  add(info, "vop_time_increment_resolution", resolution);
  if (shape == 0) {
    in.skip(1);
    const auto width = std::int64_t(in.read(13));
    in.skip(1);
    const auto height = std::int64_t(in.read(13));
    if (!in.failed()) {
      add(info, "width", width);
      add(info, "height", height);
    }
  }
}

Result<DecodedInfo> decode_visual_config(std::span<const std::uint8_t> bytes, ParseContext& context, std::uint64_t base_bit_offset) {
  DecodedInfo info;
  info.kind = "VisualConfig";
  std::vector<std::string> codes;
  bool saw_start_code = false;
  for (std::size_t i = 0; i + 3 < bytes.size(); ++i) {
    if (bytes[i] != 0 || bytes[i + 1] != 0 || bytes[i + 2] != 1) continue;
    saw_start_code = true;
    const unsigned code = bytes[i + 3];
    if (codes.size() < kMaxStartCodesShown) codes.push_back(fmt::format("{:02X}", code));
    BitReader in(bytes.subspan(i + 4));
    if (code == kVisualObjectSequenceStart) {
      const auto level = unsigned(in.read(8));
      add(info, "profile_and_level_indication", level);
      if (const char* name = visual_profile_level_name(std::uint8_t(level))) add_text(info, "profile_and_level", name);
    } else if (code == kVisualObjectStart) {
      if (in.read_bit()) {
        add(info, "visual_object_verid", std::int64_t(in.read(4)));
        add(info, "visual_object_priority", std::int64_t(in.read(3)));
      }
      const auto type = unsigned(in.read(4));
      add(info, "visual_object_type", type);
      add_text(info, "visual_object_type_name", visual_object_type_name(type));
    } else if (code >= 0x20 && code <= 0x2F) {
      decode_video_object_layer(in, info);
    } else if (code == kFbaObjectStart) {
      add_bool(info, "fba_object_start_code", true);
    }
    i += 3;
  }
  if (!saw_start_code) {
    return context.error(Errc::Invalid, base_bit_offset, "no start code in the MPEG-4 Visual decoder configuration");
  }
  std::string joined;
  for (const auto& code : codes) {
    if (!joined.empty()) joined += ' ';
    joined += code;
  }
  add_text(info, "start_codes", joined);
  return info;
}

Result<DecodedInfo> decode_audio_specific_config(std::span<const std::uint8_t> bytes, ParseContext& context,
                                                 std::uint64_t base_bit_offset) {
  static constexpr std::int64_t kSamplingFrequencies[] = {96000, 88200, 64000, 48000, 44100, 32000, 24000,
                                                          22050, 16000, 12000, 11025, 8000,  7350};
  BitReader in(bytes, base_bit_offset);
  DecodedInfo info;
  info.kind = "AudioSpecificConfig";
  auto object_type = std::int64_t(in.read(5));
  if (object_type == 31) object_type = 32 + std::int64_t(in.read(6));
  add(info, "audioObjectType", object_type);
  const auto index = unsigned(in.read(4));
  add(info, "samplingFrequencyIndex", index);
  if (index == 15) {
    add(info, "samplingFrequency", std::int64_t(in.read(24)));
  } else if (index < std::size(kSamplingFrequencies)) {
    add(info, "samplingFrequency", kSamplingFrequencies[index]);
  }
  add(info, "channelConfiguration", std::int64_t(in.read(4)));
  if (in.failed()) return context.error(Errc::Truncated, in.file_bit_offset(), "AudioSpecificConfig cut short");
  return info;
}

}  // namespace

DecodedInfo describe_ui_config(const UiConfig& config) {
  DecodedInfo info;
  info.kind = "UIConfig";
  add_text(info, "deviceName", config.device_name);
  if (config.term_char) add_text(info, "termChar", std::string(1, char(*config.term_char)));
  if (config.del_char) add_text(info, "delChar", std::string(1, char(*config.del_char)));
  if (!config.ui_data.empty()) {
    std::string hex;
    for (auto byte : config.ui_data) hex += fmt::format("{:02x}", byte);
    add_text(info, "uiData", hex);
  }
  return info;
}

DecodedInfo describe_bifs_config(const BifsConfig& config) {
  DecodedInfo info;
  info.kind = config.version == 1 ? "BIFSConfig" : "BIFSv2Config";
  if (config.version == 2) {
    add_bool(info, "use3DMeshCoding", config.use_3d_mesh_coding);
    add_bool(info, "usePredictiveMFField", config.use_predictive_mf_field);
  }
  add(info, "nodeIDbits", config.node_id_bits);
  add(info, "routeIDbits", config.route_id_bits);
  if (config.version == 2) add(info, "protoIDbits", config.proto_id_bits);
  add_bool(info, "isCommandStream", config.is_command_stream);
  if (config.is_command_stream) {
    add_bool(info, "pixelMetric", config.pixel_metric);
    add_bool(info, "hasSize", config.has_size);
    if (config.has_size) {
      add(info, "pixelWidth", config.pixel_width);
      add(info, "pixelHeight", config.pixel_height);
    }
  } else {
    add_bool(info, "randomAccess", config.random_access);
    std::string ids;
    for (auto id : config.animated_node_ids) {
      if (!ids.empty()) ids += ' ';
      ids += std::to_string(id);
    }
    add_text(info, "animationMaskNodeIDs", ids);
  }
  return info;
}

Result<std::optional<DecodedInfo>> decode_decoder_specific_info(std::uint8_t stream_type, std::uint8_t object_type_indication,
                                                                std::span<const std::uint8_t> bytes, ParseContext& context,
                                                                std::uint64_t base_bit_offset) {
  ScopedPath path(context, "DecoderSpecificInfo");
  if (stream_type == 0x03 && (object_type_indication == 0x01 || object_type_indication == 0x02)) {
    M4F_TRY_ASSIGN(auto config, parse_bifs_config(bytes, object_type_indication, context, base_bit_offset));
    return std::optional<DecodedInfo>(describe_bifs_config(config));
  }
  if (stream_type == 0x0A) {  // every Interaction stream, whatever its OTI, as GPAC
    M4F_TRY_ASSIGN(auto config, parse_ui_config(bytes, context, base_bit_offset));
    return std::optional<DecodedInfo>(describe_ui_config(config));
  }
  if (stream_type == 0x04 && object_type_indication == 0x20) {
    M4F_TRY_ASSIGN(auto info, decode_visual_config(bytes, context, base_bit_offset));
    return std::optional<DecodedInfo>(std::move(info));
  }
  if (stream_type == 0x05 && object_type_indication == 0x40) {
    M4F_TRY_ASSIGN(auto info, decode_audio_specific_config(bytes, context, base_bit_offset));
    return std::optional<DecodedInfo>(std::move(info));
  }
  return std::optional<DecodedInfo>();
}

const char* stream_type_name(std::uint8_t stream_type) {
  switch (stream_type) {
    case 0x01: return "ObjectDescriptor";
    case 0x02: return "ClockReference";
    case 0x03: return "SceneDescription";
    case 0x04: return "Visual";
    case 0x05: return "Audio";
    case 0x06: return "MPEG7";
    case 0x07: return "IPMP";
    case 0x08: return "ObjectContentInfo";
    case 0x09: return "MPEGJ";
    case 0x0A: return "Interaction";
    case 0x0B: return "IPMPTool";
    case 0x0C: return "FontData";
    case 0x0D: return "StreamingText";
    default: return stream_type >= 0x20 && stream_type <= 0x3F ? "UserPrivate" : "Reserved";
  }
}

const char* object_type_name(std::uint8_t oti) {
  switch (oti) {
    case 0x01: return "Systems v1 (BIFS/OD)";
    case 0x02: return "Systems v2 (BIFS/OD)";
    case 0x03: return "InputSensor";
    case 0x04: return "Extended BIFS";
    case 0x05: return "AFX";
    case 0x06: return "Font";
    case 0x07: return "Synthesized texture";
    case 0x08: return "Streaming text";
    case 0x09: return "LASeR";
    case 0x0A: return "SAF";
    case 0x20: return "MPEG-4 Visual";
    case 0x21: return "AVC";
    case 0x40: return "MPEG-4 Audio";
    case 0x60: return "MPEG-2 Visual Simple";
    case 0x61: return "MPEG-2 Visual Main";
    case 0x62: return "MPEG-2 Visual SNR";
    case 0x63: return "MPEG-2 Visual Spatial";
    case 0x64: return "MPEG-2 Visual High";
    case 0x65: return "MPEG-2 Visual 4:2:2";
    case 0x66: return "MPEG-2 AAC Main";
    case 0x67: return "MPEG-2 AAC LC";
    case 0x68: return "MPEG-2 AAC SSR";
    case 0x69: return "MPEG-2 Audio";
    case 0x6A: return "MPEG-1 Visual";
    case 0x6B: return "MPEG-1 Audio";
    case 0x6C: return "JPEG";
    case 0x6D: return "PNG";
    case 0x6E: return "JPEG 2000";
    case 0xFF: return "none";
    default: return "unknown";
  }
}

const char* visual_profile_level_name(std::uint8_t indication) {
  switch (indication) {
    case 0x01: return "Simple L1";
    case 0x02: return "Simple L2";
    case 0x03: return "Simple L3";
    case 0x08: return "Simple L0";
    case 0x61: return "Simple Facial Animation L1";
    case 0x62: return "Simple Facial Animation L2";
    case 0x63: return "Simple FBA L1";
    case 0x64: return "Simple FBA L2";
    case 0x71: return "Basic Animated Texture L1";
    case 0x72: return "Basic Animated Texture L2";
    case 0x81: return "Hybrid L1";
    case 0x82: return "Hybrid L2";
    case 0xF0: return "Advanced Simple L0";
    case 0xF1: return "Advanced Simple L1";
    case 0xF2: return "Advanced Simple L2";
    case 0xF3: return "Advanced Simple L3";
    case 0xF4: return "Advanced Simple L4";
    case 0xF5: return "Advanced Simple L5";
    case 0xFE: return "no profile specified";
    case 0xFF: return "no capability required";
    default: return nullptr;
  }
}

}  // namespace m4f::systems::od
