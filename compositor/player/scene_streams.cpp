#include "compositor/player/scene_streams.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <string_view>
#include <system_error>

namespace m4f::compositor {

namespace sys = systems;

namespace {
constexpr std::uint8_t kObjectDescriptorStream = 0x01;
constexpr std::uint8_t kSceneDescriptionStream = 0x03;
}  // namespace

sys::Result<SceneStreams> open_scene_streams(const sys::demux::Demuxer& demuxer, bifs::SceneGraph& graph,
                                             sys::ParseContext& context, SceneStreamChoice choice) {
  const auto is_scene = [](const sys::demux::StreamInfo& stream) {
    const auto& config = stream.esd.decoder_config;
    return config.stream_type == kSceneDescriptionStream && config.decoder_specific_info.has_value();
  };
  const bool root_lists_a_scene = std::any_of(demuxer.streams().begin(), demuxer.streams().end(),
                                              [&](const auto& stream) { return is_scene(stream) && stream.in_root_od; });
  SceneStreams out;
  for (const auto& stream : demuxer.streams()) {
    const auto& config = stream.esd.decoder_config;
    if (config.stream_type == kObjectDescriptorStream) {
      out.od_streams.push_back(stream.es_id);
      out.selected.push_back(stream.es_id);
    }
    if (!is_scene(stream)) continue;
    auto bifs_config = sys::od::parse_bifs_config(*config.decoder_specific_info, config.object_type_indication, context);
    if (!bifs_config) return bifs_config.error();
    if (!bifs_config->is_command_stream) {
      out.animation_streams.push_back(stream.es_id);
      continue;
    }
    const bool chosen = choice.kind == SceneStreamChoice::Kind::All ||
                        (choice.kind == SceneStreamChoice::Kind::Root && (stream.in_root_od || !root_lists_a_scene)) ||
                        (choice.kind == SceneStreamChoice::Kind::One && stream.es_id == choice.es_id);
    if (!chosen) continue;
    if (!out.first_config) out.first_config = *bifs_config;
    out.decoders[stream.es_id] = std::make_unique<bifs::Decoder>(*bifs_config, graph, context);
    out.selected.push_back(stream.es_id);
  }
  return out;
}

sys::Result<std::vector<sys::od::Command>> apply_od_access_unit(const sys::demux::Demuxer& demuxer,
                                                                const sys::demux::AccessUnit& unit,
                                                                sys::ParseContext& context, sys::demux::OdTable& table) {
  const sys::demux::StreamInfo* stream = demuxer.stream_by_es_id(unit.es_id);
  if (stream == nullptr) return sys::make_error(sys::Errc::Invalid, "an OD access unit of an unknown stream");
  const std::uint64_t bit_offset = unit.file_offset * 8;
  auto commands = sys::od::decode_od_commands(unit.bytes, context, bit_offset);
  if (!commands) return commands.error();
  auto resolved = demuxer.resolve_od_commands(*stream, std::move(*commands), bit_offset);
  if (!resolved) return resolved.error();
  table.apply(*resolved);
  return resolved;
}

std::optional<std::uint16_t> object_descriptor_id(const bifs::Url& url) {
  if (url.is_od) return url.od_id;
  std::string_view text = url.url;
  if (text.size() < 3 || std::tolower(static_cast<unsigned char>(text[0])) != 'o' ||
      std::tolower(static_cast<unsigned char>(text[1])) != 'd' || text[2] != ':')
    return std::nullopt;
  text.remove_prefix(3);
  std::uint16_t id = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), id);
  if (error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return id;
}

}  // namespace m4f::compositor
