// UIConfig, the DecoderSpecificInfo of InputSensor streams (streamType 0x0A, Interaction), as
// ISO/IEC 14496-1 defines it for InputSensor (the text was not available, so no clause number is
// confirmed) [medium: one source, GPAC's odf_dump.c DumpRawUIConfig and gf_odf_encode_ui_config]:
//   deviceNameLength : 8 ; deviceName[deviceNameLength] ;
//   StringSensor only, when bytes remain: termChar : 8 ; delChar : 8 ;
//   device-specific data up to the end.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "systems/core/parse_context.hpp"
#include "systems/core/result.hpp"

namespace m4f::systems::od {

struct UiConfig {
  std::string device_name;
  std::optional<std::uint8_t> term_char;  // StringSensor only
  std::optional<std::uint8_t> del_char;
  std::vector<std::uint8_t> ui_data;
  bool operator==(const UiConfig&) const = default;
};

// Case-insensitive, as GPAC compares device names.
bool is_string_sensor(const std::string& device_name);

Result<UiConfig> parse_ui_config(std::span<const std::uint8_t> bytes, ParseContext& context,
                                 std::uint64_t base_bit_offset = 0);

}  // namespace m4f::systems::od
