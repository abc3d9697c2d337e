// A program outside the m4face tree: writes an MP4 and a .fap text with the installed library
// and reads them back, then clears an offscreen frame and writes it as raw RGBA.
#include <cstdio>

#include "compositor/backend/offscreen_context.hpp"
#include "compositor/output/raw_sink.hpp"
#include "systems/demux/demuxer.hpp"
#include "systems/mp4/mp4_writer.hpp"
#include "visual/fap/fap_file.hpp"

int main(int argc, char** argv) {
  namespace sys = m4f::systems;
  if (argc != 2) return 2;
  auto writer = sys::mp4::Mp4Writer::create(argv[1]);
  if (!writer) return 1;
  sys::mp4::TrackConfig config;
  config.track_id = 1;
  config.in_root_od = true;
  config.esd.decoder_config.stream_type = 3;
  config.esd.decoder_config.object_type_indication = 1;
  const auto track = writer->add_track(config);
  const std::uint8_t sample[] = {1, 2, 3};
  if (!writer->write_sample(track, sample, 1000, true) || !writer->finish()) return 1;
  auto demuxer = sys::demux::Demuxer::open_file(argv[1]);
  if (!demuxer) {
    std::fprintf(stderr, "%s\n", demuxer.error().describe().c_str());
    return 1;
  }
  sys::demux::AccessUnit unit;
  auto more = demuxer->next(unit);
  if (!more || !*more || unit.bytes.size() != 3 || unit.es_id != 1) return 1;
  std::printf("consumer: read ES %u, %zu bytes\n", unit.es_id, unit.bytes.size());

  m4f::visual::FapSequence sequence;
  sequence.frames.emplace_back().set_value(3, 120);
  auto text = m4f::visual::format_fap(sequence);
  if (!text) return 1;
  auto back = m4f::visual::read_fap(sys::memory_source(std::vector<std::uint8_t>(text->begin(), text->end())));
  if (!back || back->frames != sequence.frames) return 1;
  std::printf("consumer: read %zu FAP frame, open_jaw %d\n", back->frames.size(), back->frames[0].value(3));

  namespace comp = m4f::compositor;
  auto context = comp::create_offscreen_context({comp::Backend::OsMesa, 4, 2});
  if (!context) {
    std::fprintf(stderr, "%s\n", context.error().describe().c_str());
    return 1;
  }
  const comp::GlApi& gl = *(*context)->gl();
  gl.ClearColor(1, 0, 0, 1);
  gl.Clear(GL_COLOR_BUFFER_BIT);
  auto rgba = (*context)->read_rgba();
  auto sink = comp::open_raw_rgba_file(std::string(argv[1]) + ".rgba");
  if (!rgba || !sink || !(*sink)->write({4, 2, *rgba, 0.0}) || !(*sink)->finish() || (*rgba)[0] != 255) return 1;
  std::printf("consumer: cleared a 4x2 frame with %s\n", (*context)->info().version.c_str());
  return 0;
}
