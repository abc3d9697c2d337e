#include "systems/demux/report.hpp"

#include <fmt/format.h>

namespace m4f::systems::demux {
namespace {

void fill_sample_statistics(const mp4::Track& track, StreamReport& report) {
  const mp4::SampleTable& table = track.samples;
  report.sample_count = table.sample_count;
  report.sync_sample_count = table.sync_samples ? std::uint32_t(table.sync_samples->size()) : table.sample_count;
  report.timescale = track.timescale;
  for (std::uint32_t i = 0; i < table.sample_count; ++i) {
    const std::uint32_t size = table.size_of(i);
    report.total_bytes += size;
    report.max_sample_bytes = std::max(report.max_sample_bytes, size);
  }
  std::uint64_t ticks = 0;
  std::uint64_t counted = 0;
  for (const auto& run : table.time_to_sample) {
    const std::uint64_t count = std::min<std::uint64_t>(run.count, table.sample_count - counted);
    ticks += count * run.delta;
    counted += count;
  }
  report.duration_s = track.timescale != 0 ? double(ticks) / track.timescale : 0.0;
  report.bitrate_bps = report.duration_s > 0 ? double(report.total_bytes) * 8.0 / report.duration_s : 0.0;
}

}  // namespace

Result<FileReport> build_report(const Demuxer& demuxer, ParseContext& context) {
  FileReport report;
  const mp4::Movie& movie = demuxer.movie();
  report.path = demuxer.reader().source().name();
  report.file_size = demuxer.reader().source().size();
  report.iod = movie.iod;
  report.warnings = demuxer.reader().warnings();
  for (const auto& stream : demuxer.streams()) {
    const mp4::Track& track = movie.tracks[stream.track_index];
    StreamReport out;
    out.es_id = stream.es_id;
    out.track_id = track.track_id;
    out.handler_type = track.handler_type;
    out.track = &track;
    out.in_root_od = stream.in_root_od;
    if (const auto* entry = track.first_entry()) {
      out.sample_entry = entry->format;
      out.has_esd = entry->esd.has_value();
      if (entry->esd) out.stored_sl_config = entry->esd->sl_config;
    }
    out.esd = stream.esd;
    const od::DecoderConfig& config = out.esd.decoder_config;
    if (out.has_esd && config.decoder_specific_info) {
      ScopedPath path(context, fmt::format("moov/trak[{}]/mdia/minf/stbl/stsd/{}/esds/ES_Descriptor/DecoderConfigDescriptor",
                                           stream.track_index + 1, fourcc_to_string(out.sample_entry)));
      auto decoded = od::decode_decoder_specific_info(config.stream_type, config.object_type_indication,
                                                      *config.decoder_specific_info, context,
                                                      config.decoder_specific_info_bit_offset);
      if (decoded) out.decoded_info = std::move(*decoded);
      else out.decoded_info_error = decoded.error().describe();
    }
    fill_sample_statistics(track, out);
    report.streams.push_back(std::move(out));
  }
  std::vector<std::uint8_t> bytes;
  for (const auto& stream : demuxer.streams()) {
    if (stream.esd.decoder_config.stream_type != 0x01) continue;
    const mp4::Track& track = movie.tracks[stream.track_index];
    mp4::SampleCursor cursor(track);
    while (!cursor.done()) {
      const mp4::SampleInfo sample = cursor.next();
      OdAccessUnitReport unit;
      unit.es_id = stream.es_id;
      unit.index = sample.index;
      unit.dts_s = double(sample.dts) / track.timescale;
      unit.cts_s = double(sample.cts) / track.timescale;
      unit.random_access_point = sample.sync;
      auto read = demuxer.reader().read_sample(track, sample, bytes);
      if (!read) {
        unit.error = read.error().describe();
      } else {
        ScopedPath path(context, fmt::format("track {} OD AU {}", track.track_id, sample.index + 1));
        auto commands = od::decode_od_commands(bytes, context, sample.offset * 8);
        if (!commands) {
          unit.error = commands.error().describe();
        } else {
          auto resolved = demuxer.resolve_od_commands(stream, std::move(*commands), sample.offset * 8);
          if (resolved) unit.commands = std::move(*resolved);
          else unit.error = resolved.error().describe();
        }
      }
      report.od_access_units.push_back(std::move(unit));
    }
  }
  for (auto& warning : context.take_warnings()) report.warnings.push_back(std::move(warning));
  return report;
}

}  // namespace m4f::systems::demux
