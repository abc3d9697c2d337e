// JSON and text forms of the systems-layer structures, shared by the subcommands.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "systems/od/commands.hpp"
#include "systems/od/decoder_specific_info.hpp"

namespace m4f::app {

std::string hex(std::span<const std::uint8_t> bytes);

nlohmann::ordered_json to_json(const systems::od::SlConfig& config);
nlohmann::ordered_json to_json(const systems::od::EsDescriptor& esd);
nlohmann::ordered_json to_json(const systems::od::ObjectDescriptor& descriptor);
nlohmann::ordered_json to_json(const systems::od::Command& command);
nlohmann::ordered_json to_json(const systems::od::DecodedInfo& info);

// One-line summaries for the text output.
std::string describe(const systems::od::SlConfig& config);
std::string describe(const systems::od::DecodedInfo& info);
std::string describe(const systems::od::EsDescriptor& esd);
// Several lines, each prefixed by `indent`.
std::string describe(const systems::od::Command& command, const std::string& indent);

}  // namespace m4f::app
