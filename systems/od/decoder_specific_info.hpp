// Decoding of DecoderSpecificInfo payloads we understand, into named fields for display:
// BIFSConfig (scene streams), the MPEG-4 Visual configuration headers (14496-2 clause 6.2.2:
// VisualObjectSequence, VisualObject, VideoObjectLayer up to its size) and the MPEG-4 Audio
// AudioSpecificConfig (14496-3 clause 1.6.2.1, first fields), and the UIConfig of InputSensor
// streams.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "systems/core/parse_context.hpp"
#include "systems/od/bifs_config.hpp"
#include "systems/od/ui_config.hpp"

namespace m4f::systems::od {

struct InfoField {
  std::string name;
  std::variant<std::int64_t, bool, std::string> value;
};

struct DecodedInfo {
  std::string kind;  // "BIFSConfig", "BIFSv2Config", "VisualConfig", "AudioSpecificConfig", "UIConfig"
  std::vector<InfoField> fields;
};

// nullopt: no decoder for this stream (the caller shows hex). An Error: a decoder exists and the
// bytes are wrong.
Result<std::optional<DecodedInfo>> decode_decoder_specific_info(std::uint8_t stream_type, std::uint8_t object_type_indication,
                                                                std::span<const std::uint8_t> bytes, ParseContext& context,
                                                                std::uint64_t base_bit_offset = 0);

DecodedInfo describe_bifs_config(const BifsConfig& config);
// uiData as lower-case hex, as the JSON output writes bytes.
DecodedInfo describe_ui_config(const UiConfig& config);

// Names for stream types and object type indications (14496-1 Tables 5 and 6).
const char* stream_type_name(std::uint8_t stream_type);
const char* object_type_name(std::uint8_t object_type_indication);
// 14496-2 Table G-1 values we know (face and FBA profiles among them), else nullptr.
const char* visual_profile_level_name(std::uint8_t indication);

}  // namespace m4f::systems::od
