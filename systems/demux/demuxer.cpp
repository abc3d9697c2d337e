#include "systems/demux/demuxer.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "systems/core/bit_writer.hpp"
#include "systems/core/checked_math.hpp"

namespace m4f::systems::demux {

namespace {

// 3GPP timed text carried as MPEG-4 streaming text (14496-17): the TextConfig GPAC builds from a
// tx3g track, sample descriptions out of band, numbered 129 + their 1-based stsd index (GPAC).
std::vector<std::uint8_t> text_config(const mp4::Movie& movie, const mp4::Track& track) {
  constexpr unsigned kSampleIndexOffset = 129;
  bool has_video = false;
  for (const auto& other : movie.tracks) has_video |= other.handler_type == fourcc("vide");
  BitWriter out;
  out.write(0x10, 8);  // Base3GPPFormat
  out.write(0x10, 8);  // MPEGExtendedFormat
  out.write(0x10, 8);  // profileLevel
  out.write(track.timescale, 24);
  out.write(0, 1);     // no alternative formats
  out.write(2, 2);     // sample descriptions out of band only
  out.write(1, 1);     // sample descriptions follow
  out.write_bit(has_video);
  out.write(0, 3);
  out.write(std::uint16_t(track.layer), 8);
  out.write(track.width >> 16, 16);
  out.write(track.height >> 16, 16);
  out.write(track.sample_entries.size(), 8);
  for (std::size_t i = 0; i < track.sample_entries.size(); ++i) {
    out.write(kSampleIndexOffset + i + 1, 8);
    out.write_bytes(track.sample_entries[i].entry_box);
  }
  if (has_video) {
    out.write(0, 32);
    out.write(std::uint16_t(track.translation_x), 16);
    out.write(std::uint16_t(track.translation_y), 16);
  }
  return out.take();
}

// Tracks whose sample entry has no esds get the descriptor a terminal would build from the
// entry's own configuration box, as GPAC does (avc1/hvc1, tx3g).
void describe_entry_without_esds(const mp4::Movie& movie, const mp4::Track& track, const mp4::SampleEntry& entry,
                                 od::EsDescriptor& esd) {
  od::DecoderConfig& config = esd.decoder_config;
  if (entry.codec_configuration_type == fourcc("avcC")) {
    config.stream_type = 0x04;
    config.object_type_indication = 0x21;
    config.decoder_specific_info = entry.codec_configuration;
  } else if (entry.codec_configuration_type == fourcc("hvcC")) {
    config.stream_type = 0x04;
    config.object_type_indication = 0x23;
    config.decoder_specific_info = entry.codec_configuration;
  } else if (entry.format == fourcc("tx3g") || entry.format == fourcc("text")) {
    config.stream_type = 0x0D;
    config.object_type_indication = 0x08;
    config.decoder_specific_info = text_config(movie, track);
  }
  if (entry.bit_rate) {
    config.buffer_size_db = entry.bit_rate->buffer_size_db;
    config.max_bitrate = entry.bit_rate->max_bitrate;
    config.avg_bitrate = entry.bit_rate->avg_bitrate;
  }
}

}  // namespace

namespace {

// The OCR stream of a track as GPAC resolves it (isomedia GetESD): follow tref/sync while it
// leads somewhere; a chain that ends without a sync reference, or loops back, falls back to the
// movie's default clock, which is the first track resolved that way. A track whose clock is
// itself has no OCR_ES_ID.
std::optional<std::uint16_t> resolve_ocr(const mp4::Movie& movie, const mp4::Track& track, std::optional<std::uint32_t>& default_clock) {
  const auto sync_of = [](const mp4::Track& t) -> const std::vector<std::uint32_t>* {
    const auto* sync = t.reference(fourcc("sync"));
    return sync != nullptr && !sync->track_ids.empty() ? &sync->track_ids : nullptr;
  };
  std::optional<std::uint32_t> ocr;
  if (const auto* sync = sync_of(track)) {
    ocr = sync->front();
    const mp4::Track* clock = movie.track_by_id(*ocr);
    for (std::size_t steps = 0; clock != nullptr && steps <= movie.tracks.size(); ++steps) {
      const auto* next = sync_of(*clock);
      if (next == nullptr) {
        clock = nullptr;
        break;
      }
      if (next->front() == 0 || next->front() == clock->track_id) break;  // an explicit clock
      if (clock->track_id == track.track_id) {  // a loop
        clock = nullptr;
        break;
      }
      clock = movie.track_by_id(next->front());
    }
    if (clock != nullptr) return std::uint16_t(*ocr);
  }
  if (!default_clock) default_clock = ocr ? *ocr : track.track_id;
  if (*default_clock == track.track_id) return std::nullopt;
  return std::uint16_t(*default_clock);
}

}  // namespace

od::EsDescriptor rebuild_es_descriptor(const mp4::Movie& movie, const mp4::Track& track,
                                       std::optional<std::uint32_t>& default_clock) {
  od::EsDescriptor esd;
  if (const auto* entry = track.first_entry()) {
    if (entry->esd) esd = *entry->esd;
    else describe_entry_without_esds(movie, track, *entry, esd);
  }
  esd.es_id = std::uint16_t(track.track_id);
  if (const auto* dpnd = track.reference(fourcc("dpnd")); dpnd != nullptr && !dpnd->track_ids.empty()) {
    esd.depends_on_es_id = std::uint16_t(dpnd->track_ids.front());
  }
  esd.ocr_es_id = resolve_ocr(movie, track, default_clock);
  if (track.language.size() == 3 && track.language != "und") {
    const auto letter = [&](int i) { return std::uint32_t(static_cast<unsigned char>(track.language[std::size_t(i)])); };
    esd.language = od::LanguageDescriptor{(letter(0) << 16) | (letter(1) << 8) | letter(2)};
  }
  if (esd.sl_config.predefined == 2) {
    od::SlConfig sl = od::SlConfig::from_predefined(0);
    sl.use_access_unit_start = true;
    sl.use_access_unit_end = true;
    sl.use_timestamps = true;
    sl.timestamp_resolution = track.timescale;
    sl.timestamp_length = 32;
    const auto& sync_samples = track.samples.sync_samples;
    sl.use_random_access_point = sync_samples && !sync_samples->empty();
    sl.has_random_access_units_only = !sync_samples;
    esd.sl_config = sl;
  }
  return esd;
}

Result<Demuxer> Demuxer::open_file(const std::string& path, Limits limits, Strictness strictness) {
  M4F_TRY_ASSIGN(auto reader, mp4::Mp4Reader::open_file(path, limits, strictness));
  return open(std::move(reader));
}

Result<Demuxer> Demuxer::open(mp4::Mp4Reader reader) {
  Demuxer demuxer(std::move(reader));
  const mp4::Movie& movie = demuxer.reader_.movie();
  std::vector<std::uint32_t> root;
  if (movie.iod) root = movie.iod->es_id_incs;
  // The root OD's tracks are resolved first, so the default clock is theirs (as in GPAC).
  std::optional<std::uint32_t> default_clock;
  for (auto track_id : root) {
    if (const mp4::Track* track = movie.track_by_id(track_id)) (void)resolve_ocr(movie, *track, default_clock);
  }
  for (std::size_t i = 0; i < movie.tracks.size(); ++i) {
    const mp4::Track& track = movie.tracks[i];
    StreamInfo stream;
    stream.es_id = track.track_id;
    stream.track_index = i;
    stream.esd = rebuild_es_descriptor(movie, track, default_clock);
    stream.in_root_od = std::find(root.begin(), root.end(), track.track_id) != root.end();
    demuxer.streams_.push_back(std::move(stream));
    Lane lane;
    lane.cursor = mp4::SampleCursor(track);
    // Edit list: an initial empty edit delays the track; the first media edit starts it at its
    // media_time. Other edits (rate changes, repeats) are not applied to AU times. The reader
    // bounds every term by 2^62 ticks; the sum is checked here.
    Int128 empty = 0;
    Int128 shift = 0;
    for (const auto& edit : track.edits) {
      if (edit.media_time == -1) {
        if (movie.header.timescale != 0) empty += Int128(edit.segment_duration) * track.timescale / movie.header.timescale;
        continue;
      }
      shift = empty - edit.media_time;
      break;
    }
    constexpr Int128 kMaxShift = Int128{1} << 62;
    if (shift > kMaxShift || shift < -kMaxShift) {
      Error error = make_error(Errc::Invalid, "the edit list shifts the track by more than 2^62 ticks", Error::kNoOffset,
                               fmt::format("moov/trak[{}]/edts/elst", i + 1));
      error.file = demuxer.reader_.source().name();
      return error;
    }
    lane.presentation_shift = std::int64_t(shift);
    demuxer.lanes_.push_back(std::move(lane));
  }
  return demuxer;
}

const StreamInfo* Demuxer::stream_by_es_id(std::uint32_t es_id) const {
  for (const auto& stream : streams_) if (stream.es_id == es_id) return &stream;
  return nullptr;
}

const StreamInfo* Demuxer::stream_by_track_id(std::uint32_t track_id) const {
  for (const auto& stream : streams_) {
    if (movie().tracks[stream.track_index].track_id == track_id) return &stream;
  }
  return nullptr;
}

std::optional<od::ObjectDescriptor> Demuxer::initial_object_descriptor() const {
  if (!movie().iod) return std::nullopt;
  od::ObjectDescriptor iod = *movie().iod;
  if (iod.tag == od::kMp4IodTag) iod.tag = od::kInitialObjectDescriptorTag;
  for (auto track_id : iod.es_id_incs) {
    if (const auto* stream = stream_by_track_id(track_id)) iod.es_descriptors.push_back(stream->esd);
  }
  iod.es_id_incs.clear();
  return iod;
}

void Demuxer::select(std::vector<std::uint32_t> es_ids) {
  for (std::size_t i = 0; i < lanes_.size(); ++i) {
    lanes_[i].selected = es_ids.empty() || std::find(es_ids.begin(), es_ids.end(), streams_[i].es_id) != es_ids.end();
  }
}

Result<bool> Demuxer::next(AccessUnit& unit) {
  std::optional<std::size_t> best;
  std::int64_t best_dts = 0;
  std::uint32_t best_scale = 1;
  for (std::size_t i = 0; i < lanes_.size(); ++i) {
    Lane& lane = lanes_[i];
    if (!lane.selected || lane.cursor.done()) continue;
    const std::uint32_t scale = movie().tracks[i].timescale;
    const std::int64_t dts = lane.cursor.peek().dts + lane.presentation_shift;
    // dts / scale < best_dts / best_scale, exactly.
    if (!best || Int128(dts) * best_scale < Int128(best_dts) * scale) {
      best = i;
      best_dts = dts;
      best_scale = scale;
    }
  }
  if (!best) return false;
  M4F_TRY(read_lane(*best, unit));
  return true;
}

std::optional<std::int64_t> Demuxer::next_dts(std::uint32_t es_id) const {
  const StreamInfo* stream = stream_by_es_id(es_id);
  if (stream == nullptr) return std::nullopt;
  const Lane& lane = lanes_[stream->track_index];
  if (lane.cursor.done()) return std::nullopt;
  return lane.cursor.peek().dts + lane.presentation_shift;
}

std::optional<std::int64_t> Demuxer::last_dts(std::uint32_t es_id) const {
  const StreamInfo* stream = stream_by_es_id(es_id);
  if (stream == nullptr) return std::nullopt;
  const mp4::Track& track = movie().tracks[stream->track_index];
  if (track.samples.sample_count == 0) return std::nullopt;
  mp4::SampleCursor cursor(track);
  cursor.seek(track.samples.sample_count - 1);
  return cursor.peek().dts + lanes_[stream->track_index].presentation_shift;
}

Result<bool> Demuxer::next_of(std::uint32_t es_id, AccessUnit& unit) {
  const StreamInfo* stream = stream_by_es_id(es_id);
  if (stream == nullptr || lanes_[stream->track_index].cursor.done()) return false;
  M4F_TRY(read_lane(stream->track_index, unit));
  return true;
}

Result<void> Demuxer::read_lane(std::size_t index, AccessUnit& unit) {
  Lane& lane = lanes_[index];
  const mp4::Track& track = movie().tracks[index];
  const mp4::SampleInfo sample = lane.cursor.next();
  M4F_TRY(reader_.read_sample(track, sample, unit.bytes));
  unit.es_id = streams_[index].es_id;
  unit.track_id = track.track_id;
  unit.index = sample.index;
  unit.dts = sample.dts + lane.presentation_shift;
  unit.cts = sample.cts + lane.presentation_shift;
  unit.timescale = track.timescale;
  unit.random_access_point = sample.sync;
  unit.file_offset = sample.offset;
  return {};
}

void Demuxer::seek(double seconds) {
  for (std::size_t i = 0; i < lanes_.size(); ++i) {
    Lane& lane = lanes_[i];
    const mp4::Track& track = movie().tracks[i];
    const auto target = std::int64_t(seconds * track.timescale) - lane.presentation_shift;
    // Binary search on DTS over sample indices; the cursor's seek is cheap enough for that.
    std::uint32_t low = 0, high = track.samples.sample_count;
    while (low < high) {
      const std::uint32_t mid = low + (high - low) / 2;
      lane.cursor.seek(mid);
      if (lane.cursor.peek().dts <= target) low = mid + 1;
      else high = mid;
    }
    std::uint32_t index = low == 0 ? 0 : low - 1;
    if (const auto& sync = track.samples.sync_samples) {
      const auto it = std::upper_bound(sync->begin(), sync->end(), index + 1);
      index = it == sync->begin() ? 0 : *(it - 1) - 1;
    }
    lane.cursor.seek(index);
  }
}

Result<od::EsDescriptor> Demuxer::es_for_ref(const StreamInfo& od_stream, std::uint16_t ref, std::uint64_t au_bit_offset) const {
  const mp4::Track& od_track = movie().tracks[od_stream.track_index];
  const auto track_id = mp4::resolve_es_id_ref(od_track, ref);
  const StreamInfo* target = track_id ? stream_by_track_id(*track_id) : nullptr;
  if (target == nullptr) {
    Error error = make_error(Errc::Invalid,
                             track_id ? fmt::format("ES_ID_Ref {} names track {}, which the file does not have", ref, *track_id)
                                      : fmt::format("ES_ID_Ref {} is outside the track's mpod list", ref),
                             au_bit_offset, fmt::format("track {} (OD stream)", od_track.track_id));
    error.file = reader_.source().name();
    return error;
  }
  return target->esd;
}

Result<std::vector<od::Command>> Demuxer::resolve_od_commands(const StreamInfo& od_stream, std::vector<od::Command> commands,
                                                             std::uint64_t au_bit_offset) const {
  const mp4::Track& od_track = movie().tracks[od_stream.track_index];
  for (auto& command : commands) {
    if (auto* update = std::get_if<od::ObjectDescriptorUpdate>(&command)) {
      for (auto& descriptor : update->descriptors) {
        for (auto ref : descriptor.es_id_refs) {
          M4F_TRY_ASSIGN(auto esd, es_for_ref(od_stream, ref, au_bit_offset));
          descriptor.es_descriptors.push_back(std::move(esd));
        }
        descriptor.es_id_refs.clear();
        if (descriptor.tag == od::kMp4OdTag) descriptor.tag = od::kObjectDescriptorTag;
      }
    } else if (auto* es_update = std::get_if<od::EsDescriptorUpdate>(&command)) {
      for (auto ref : es_update->es_id_refs) {
        M4F_TRY_ASSIGN(auto esd, es_for_ref(od_stream, ref, au_bit_offset));
        es_update->descriptors.push_back(std::move(esd));
      }
      es_update->es_id_refs.clear();
    } else if (auto* remove = std::get_if<od::EsDescriptorRemove>(&command); remove != nullptr && remove->by_reference) {
      for (auto& id : remove->es_ids) {
        const auto track_id = mp4::resolve_es_id_ref(od_track, id);
        if (!track_id) {
          Error error = make_error(Errc::Invalid, fmt::format("ES_DescriptorRemoveRef index {} is outside the mpod list", id),
                                   au_bit_offset, fmt::format("track {} (OD stream)", od_track.track_id));
          error.file = reader_.source().name();
          return error;
        }
        id = std::uint16_t(*track_id);
      }
      remove->by_reference = false;
    }
  }
  return commands;
}

}  // namespace m4f::systems::demux
