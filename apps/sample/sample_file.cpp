#include "apps/sample/sample_file.hpp"

#include <algorithm>
#include <cmath>

#include "systems/core/fourcc.hpp"
#include "systems/mp4/mp4_writer.hpp"
#include "systems/od/bifs_config.hpp"
#include "systems/od/commands.hpp"
#include "visual/fba/fba_encoder.hpp"

namespace m4f::sample {

namespace od = systems::od;
namespace mp4 = systems::mp4;

const std::vector<std::uint8_t> kFaceSceneAccessUnit = {0xC0, 0x05, 0xA1, 0xCD, 0x00, 0x80, 0x00, 0x00, 0x19, 0x21, 0x00};
const std::vector<std::uint8_t> kFaceSceneBifsConfig = {0x08, 0x20};

namespace {

// A face that talks and blinks: the jaw, the lips (left equal to right, as the symmetry tool
// likes) and the eyelids, 25 frames a second.
visual::FapFrame talking_frame(unsigned index) {
  const double t = index / 25.0;
  const double speech = std::sin(2 * 3.14159265 * 3 * t);
  const auto units = [](double v) { return std::int32_t(std::lround(v)); };
  visual::FapFrame frame;
  frame.number = index;
  frame.set_value(3, units(400 * std::max(0.0, speech)));    // open_jaw
  frame.set_value(4, units(-60 * std::max(0.0, speech)));    // lower_t_midlip
  frame.set_value(5, units(-150 * std::max(0.0, speech)));   // raise_b_midlip
  frame.set_value(6, units(40 * std::sin(2 * 3.14159265 * 0.5 * t)));  // stretch_l_cornerlip
  frame.set_value(7, frame.value(6));
  const double blink = index % 75 < 4 ? 1.0 : 0.0;
  frame.set_value(19, units(1024 * blink));  // close_t_l_eyelid
  frame.set_value(20, frame.value(19));
  return frame;
}

od::EsDescriptor stream(std::uint8_t stream_type, std::uint8_t oti, std::vector<std::uint8_t> dsi) {
  od::EsDescriptor esd;
  esd.decoder_config.stream_type = stream_type;
  esd.decoder_config.object_type_indication = oti;
  esd.decoder_config.buffer_size_db = 1024;
  if (!dsi.empty()) esd.decoder_config.decoder_specific_info = std::move(dsi);
  return esd;
}

}  // namespace

systems::Result<void> write_sample_file(const std::string& path, const SampleFileOptions& options) {
  M4F_TRY_ASSIGN(auto writer, mp4::Mp4Writer::create(path));
  writer.set_profile_levels(od::ProfileLevels{0xFF, 0xFE, 0xFF, options.with_visual_track ? std::uint8_t(0x62) : std::uint8_t(0xFF), 0xFE});

  mp4::TrackConfig scene;
  scene.track_id = 1;
  scene.in_root_od = true;
  scene.esd = stream(0x03, 0x01, kFaceSceneBifsConfig);
  const std::size_t scene_track = writer.add_track(std::move(scene));

  mp4::TrackConfig objects;
  objects.track_id = 2;
  objects.in_root_od = true;
  objects.esd = stream(0x01, 0x01, {});
  objects.references.push_back({systems::fourcc("sync"), {1}});
  if (options.with_visual_track) objects.references.push_back({systems::fourcc("mpod"), {3}});
  const std::size_t od_track = writer.add_track(std::move(objects));

  M4F_TRY_ASSIGN(auto encoder, visual::fba::FbaEncoder::create(visual::fba::FbaEncoderOptions{}));
  std::size_t visual_track = 0;
  if (options.with_visual_track) {
    mp4::TrackConfig visual;
    visual.track_id = 3;
    visual.timescale = 25;
    visual.esd = stream(0x04, 0x20, encoder.decoder_specific_info());
    visual.references.push_back({systems::fourcc("sync"), {1}});
    visual_track = writer.add_track(std::move(visual));
  }

  M4F_TRY(writer.write_sample(scene_track, kFaceSceneAccessUnit, 1000, true));

  od::ObjectDescriptor face_stream;
  face_stream.tag = od::kMp4OdTag;
  face_stream.od_id = 10;
  if (options.with_visual_track) face_stream.es_id_refs = {1};
  else face_stream.url = "face.fba";
  const std::vector<od::Command> update = {od::ObjectDescriptorUpdate{{face_stream}}};
  M4F_TRY(writer.write_sample(od_track, od::encode_od_commands(update), 1000, true));
  for (unsigned i = 0; i < options.extra_samples; ++i) {
    const std::vector<od::Command> execute = {od::ObjectDescriptorExecute{{10}}};
    M4F_TRY(writer.write_sample(od_track, od::encode_od_commands(execute), 1000, false));
  }

  // The FBA stream of a talking face, one plane per AU (decision F16).
  std::vector<visual::FapFrame> frames;
  for (unsigned i = 0; options.with_visual_track && i < options.visual_samples; ++i) frames.push_back(talking_frame(i));
  M4F_TRY_ASSIGN(const auto packets, visual::fba::encode_all(encoder, frames));
  for (const auto& packet : packets) M4F_TRY(writer.write_sample(visual_track, packet.bytes, 1, packet.intra));
  return writer.finish();
}

}  // namespace m4f::sample
