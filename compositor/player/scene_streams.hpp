// The decoders a terminal sets up for an MP4 file's scene (ISO/IEC 14496-1 §8.7 stream types,
// §9.3.5 BIFSConfig, §7.2.5 object descriptors): one bifs::Decoder per BIFS command stream, the
// OD streams, and the OD access units applied to an OD table. Shared by the player and by
// `m4face scene`.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "bifs/decoder/decoder.hpp"
#include "systems/demux/demuxer.hpp"
#include "systems/demux/od_table.hpp"

namespace m4f::compositor {

// Which BIFS command streams decode into the graph.
struct SceneStreamChoice {
  enum class Kind : std::uint8_t {
    All,    // every one, as MP4Box dumps a file
    Root,   // those the IOD lists (every one when it lists none), as a terminal shows the scene
    One,    // only `es_id` (the scene an Inline "od:N" names)
  };
  Kind kind = Kind::All;
  std::uint32_t es_id = 0;
};

struct SceneStreams {
  std::map<std::uint32_t, std::unique_ptr<bifs::Decoder>> decoders;  // by ES_ID
  std::vector<std::uint32_t> od_streams;
  std::vector<std::uint32_t> animation_streams;  // BIFS-Anim: not decoded
  std::optional<systems::od::BifsConfig> first_config;  // of the first chosen command stream
  std::vector<std::uint32_t> selected;  // the ES_IDs to read (OD and chosen streams), in file order
};

// Reads each BIFS stream's BIFSConfig (an Invalid one is an error) and makes its decoder over
// `graph`; `context` outlives the decoders.
systems::Result<SceneStreams> open_scene_streams(const systems::demux::Demuxer& demuxer, bifs::SceneGraph& graph,
                                                 systems::ParseContext& context, SceneStreamChoice choice = {});

// Decodes one OD access unit, turns its MP4 forms into 14496-1 ones and applies them to `table`;
// returns the commands applied.
systems::Result<std::vector<systems::od::Command>> apply_od_access_unit(const systems::demux::Demuxer& demuxer,
                                                                        const systems::demux::AccessUnit& unit,
                                                                        systems::ParseContext& context,
                                                                        systems::demux::OdTable& table);

// The OD an URL names: coded (isOD), or as text "od:N" (GPAC's and our text form); nullopt
// for any other URL.
std::optional<std::uint16_t> object_descriptor_id(const bifs::Url& url);

}  // namespace m4f::compositor
