#include "tests/support/scene_file.hpp"

#include <map>
#include <memory>
#include <vector>

#include "systems/demux/demuxer.hpp"

namespace m4f::test {

namespace sys = m4f::systems;

std::optional<sys::Error> decode_scene_file(const std::filesystem::path& path, bifs::SceneGraph& graph,
                                            const SceneFileOptions& options) {
  auto demuxer = sys::demux::Demuxer::open_file(path.string());
  if (!demuxer) return demuxer.error();
  sys::ParseContext context({}, sys::Strictness::Normal, path.string());
  std::map<std::uint32_t, std::unique_ptr<bifs::Decoder>> decoders;
  std::vector<std::uint32_t> selected;
  for (const auto& stream : demuxer->streams()) {
    const auto& config = stream.esd.decoder_config;
    if (config.stream_type == 0x01 && options.ods != nullptr) {
      selected.push_back(stream.es_id);
      continue;
    }
    if (config.stream_type != 0x03 || !config.decoder_specific_info) continue;
    auto bifs_config = sys::od::parse_bifs_config(*config.decoder_specific_info, config.object_type_indication, context);
    if (!bifs_config) return bifs_config.error();
    if (!bifs_config->is_command_stream) continue;
    auto decoder = std::make_unique<bifs::Decoder>(*bifs_config, graph, context);
    decoder->set_quant_options(options.quant);
    decoders[stream.es_id] = std::move(decoder);
    selected.push_back(stream.es_id);
  }
  demuxer->select(selected);
  sys::demux::AccessUnit unit;
  std::map<std::uint32_t, std::uint32_t> counts;
  while (true) {
    auto more = demuxer->next(unit);
    if (!more) return more.error();
    if (!*more || (options.until && unit.cts_seconds() > *options.until)) break;
    const auto decoder = decoders.find(unit.es_id);
    if (decoder == decoders.end()) {
      auto commands = sys::od::decode_od_commands(unit.bytes, context);
      if (!commands) return commands.error();
      auto resolved = demuxer->resolve_od_commands(*demuxer->stream_by_es_id(unit.es_id), std::move(*commands));
      if (!resolved) return resolved.error();
      options.ods->apply(*resolved);
      continue;
    }
    auto decoded = decoder->second->decode_access_unit(unit.bytes, ++counts[unit.es_id]);
    if (!decoded) return decoded.error();
  }
  return std::nullopt;
}

}  // namespace m4f::test
