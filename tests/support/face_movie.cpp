#include "tests/support/face_movie.hpp"

#include <algorithm>
#include <optional>

#include <fmt/format.h>

#include "bifs/encoder/encoder.hpp"
#include "bifs/text/bt_parser.hpp"
#include "systems/core/fourcc.hpp"
#include "systems/mp4/mp4_writer.hpp"
#include "systems/od/bifs_config.hpp"
#include "systems/od/commands.hpp"
#include "visual/fba/fba_encoder.hpp"

namespace m4f::test {

namespace sys = systems;
namespace od = systems::od;
namespace mp4 = systems::mp4;

namespace {

od::EsDescriptor stream(std::uint8_t stream_type, std::uint8_t oti, std::vector<std::uint8_t> dsi) {
  od::EsDescriptor esd;
  esd.decoder_config.stream_type = stream_type;
  esd.decoder_config.object_type_indication = oti;
  esd.decoder_config.buffer_size_db = 1024;
  if (!dsi.empty()) esd.decoder_config.decoder_specific_info = std::move(dsi);
  return esd;
}

}  // namespace

sys::Result<void> write_face_movie(const std::filesystem::path& path, const FaceMovieSpec& spec) {
  bifs::SceneGraph graph;
  M4F_TRY_ASSIGN(bifs::SceneContent content, bifs::parse_text_scene(spec.scene, graph, "face movie scene"));
  content.use_names = true;
  M4F_TRY(graph.replace_scene(std::move(content)));
  const od::BifsConfig config = bifs::bifs_config_for(graph);
  M4F_TRY_ASSIGN(const auto scene_unit, bifs::encode_scene_replace(graph, config));

  M4F_TRY_ASSIGN(auto writer, mp4::Mp4Writer::create(path.string()));
  writer.set_profile_levels(od::ProfileLevels{0xFF, 0xFE, 0xFF, 0x62, 0xFE});
  mp4::TrackConfig scene;
  scene.track_id = 1;
  scene.in_root_od = true;
  scene.esd = stream(0x03, 0x01, od::encode_bifs_config(config));
  const std::size_t scene_track = writer.add_track(std::move(scene));

  std::vector<std::uint32_t> declared;  // the mpod list: ES_ID_Ref k names declared[k − 1]
  od::ObjectDescriptorUpdate update;
  for (const FbaTrackSpec& track : spec.fba_tracks) {
    if (!track.od_id) continue;
    declared.push_back(track.es_id);
    od::ObjectDescriptor descriptor;
    descriptor.tag = od::kMp4OdTag;
    descriptor.od_id = *track.od_id;
    descriptor.es_id_refs = {std::uint16_t(declared.size())};
    update.descriptors.push_back(std::move(descriptor));
  }
  std::optional<std::size_t> od_track;  // only when an OD is declared
  if (!declared.empty()) {
    mp4::TrackConfig objects;
    objects.track_id = 2;
    objects.in_root_od = true;
    objects.esd = stream(0x01, 0x01, {});
    objects.references.push_back({sys::fourcc("sync"), {1}});
    objects.references.push_back({sys::fourcc("mpod"), declared});
    od_track = writer.add_track(std::move(objects));
  }

  struct Coded {
    std::size_t track;
    std::vector<visual::fba::FbaPacket> packets;
    std::int32_t offset;
    unsigned per_unit;
  };
  std::vector<Coded> coded;
  for (const FbaTrackSpec& track : spec.fba_tracks) {
    if (track.es_id <= 2 || track.frame_rate == 0)
      return sys::make_error(sys::Errc::Invalid, fmt::format("FBA track {}: ES_IDs 1 and 2 are taken, the rate must be > 0", track.es_id));
    visual::fba::FbaEncoderOptions options;
    options.fap_quant = 0;  // lossless: the decoded values are the given ones
    options.source_frame_rate = track.frame_rate;
    M4F_TRY_ASSIGN(auto encoder, visual::fba::FbaEncoder::create(options));
    mp4::TrackConfig visual;
    visual.track_id = track.es_id;
    visual.timescale = track.frame_rate;  // one tick per frame
    visual.esd = stream(0x04, 0x20, encoder.decoder_specific_info());
    visual.references.push_back({sys::fourcc("sync"), {1}});
    const std::size_t index = writer.add_track(std::move(visual));
    M4F_TRY_ASSIGN(auto packets, visual::fba::encode_all(encoder, track.frames));
    if (!packets.empty() && packets.front().frame_index != 0)
      return sys::make_error(sys::Errc::Invalid, fmt::format("FBA track {}: the encoder skipped the first frame", track.es_id));
    coded.push_back({index, std::move(packets), std::int32_t(track.start_frame), std::max(1u, track.frames_per_access_unit)});
  }

  M4F_TRY(writer.write_sample(scene_track, scene_unit, 1000, true));
  if (od_track) M4F_TRY(writer.write_sample(*od_track, od::encode_od_commands(std::vector<od::Command>{update}), 1000, true));
  for (const Coded& track : coded) {
    for (std::size_t i = 0; i < track.packets.size(); i += track.per_unit) {
      const std::size_t end = std::min(track.packets.size(), i + track.per_unit);
      std::vector<std::uint8_t> unit;
      for (std::size_t k = i; k < end; ++k) unit.insert(unit.end(), track.packets[k].bytes.begin(), track.packets[k].bytes.end());
      const std::uint64_t first = track.packets[i].frame_index;
      const std::uint64_t next = end < track.packets.size() ? track.packets[end].frame_index : track.packets[end - 1].frame_index + 1;
      M4F_TRY(writer.write_sample(track.track, unit, std::uint32_t(next - first), track.packets[i].intra, track.offset));
    }
  }
  return writer.finish();
}

visual::FapFrame counting_frame(unsigned index, int seed) {
  visual::FapFrame frame;
  frame.number = index;
  const int i = int(index);
  frame.set_value(3, 10 * i + seed);
  frame.set_value(19, -(i + seed));
  frame.set_value(48, 3 * i - seed);
  visual::VisemeParams viseme;
  viseme.select1 = std::uint8_t(index % 15);
  viseme.select2 = std::uint8_t(unsigned(seed) % 15);
  viseme.blend = std::uint8_t(index % 64);
  frame.set_viseme(viseme);
  return frame;
}

}  // namespace m4f::test
