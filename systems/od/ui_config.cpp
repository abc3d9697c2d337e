#include "systems/od/ui_config.hpp"

#include <algorithm>
#include <cctype>

#include <fmt/format.h>

namespace m4f::systems::od {

bool is_string_sensor(const std::string& device_name) {
  static constexpr std::string_view kStringSensor = "StringSensor";
  return std::equal(device_name.begin(), device_name.end(), kStringSensor.begin(), kStringSensor.end(),
                    [](char a, char b) { return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b)); });
}

Result<UiConfig> parse_ui_config(std::span<const std::uint8_t> bytes, ParseContext& context, std::uint64_t base_bit_offset) {
  ScopedPath path(context, "UIConfig");
  const auto at = [&](std::size_t byte) { return base_bit_offset + 8 * std::uint64_t(byte); };
  if (bytes.empty()) return context.error(Errc::Truncated, at(0), "empty: no deviceNameLength");
  UiConfig config;
  const std::size_t name_length = bytes[0];
  if (name_length > bytes.size() - 1) {
    return context.error(Errc::Truncated, at(0),
                         fmt::format("deviceName of {} bytes runs past the UIConfig, which has {} left", name_length,
                                     bytes.size() - 1));
  }
  config.device_name.assign(reinterpret_cast<const char*>(bytes.data() + 1), name_length);
  std::size_t next = 1 + name_length;
  if (is_string_sensor(config.device_name) && next < bytes.size()) {
    if (bytes.size() - next < 2) {
      return context.error(Errc::Truncated, at(next), "StringSensor termChar without its delChar");
    }
    config.term_char = bytes[next];
    config.del_char = bytes[next + 1];
    next += 2;
  }
  config.ui_data.assign(bytes.begin() + std::ptrdiff_t(next), bytes.end());
  return config;
}

}  // namespace m4f::systems::od
