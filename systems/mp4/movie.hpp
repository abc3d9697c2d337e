// The structures of an ISO base media file (ISO/IEC 14496-12) as m4face reads and writes them:
// ftyp, moov/mvhd/iods (14496-14 §5.5), trak/tkhd/tref/edts/mdia/mdhd/hdlr/minf/stbl.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "systems/core/fourcc.hpp"
#include "systems/od/descriptors.hpp"

namespace m4f::systems::mp4 {

struct BoxInfo {
  std::uint32_t type = 0;
  std::uint64_t offset = 0;
  std::uint64_t size = 0;
  std::uint32_t header_size = 0;
};

struct FileType {
  std::uint32_t major_brand = 0;
  std::uint32_t minor_version = 0;
  std::vector<std::uint32_t> compatible_brands;
};

struct MovieHeader {
  std::uint64_t creation_time = 0;
  std::uint64_t modification_time = 0;
  std::uint32_t timescale = 0;
  std::uint64_t duration = 0;
  std::uint32_t next_track_id = 0;
};

struct EditEntry {
  std::uint64_t segment_duration = 0;  // movie timescale
  std::int64_t media_time = 0;         // media timescale; -1 = empty edit
  std::int16_t rate_integer = 1;
  std::int16_t rate_fraction = 0;
};

struct TrackReference {
  std::uint32_t type = 0;  // mpod, dpnd, sync, ipir, …
  std::vector<std::uint32_t> track_ids;
};

enum class MediaHeaderKind { None, Video, Sound, Null, Hint, Subtitle, Other };

struct SampleEntry {
  std::uint32_t format = 0;  // mp4s, mp4v, mp4a, avc1, tx3g, …
  std::uint16_t data_reference_index = 0;
  std::optional<od::EsDescriptor> esd;
  std::uint16_t width = 0, height = 0;                          // visual entries
  std::uint16_t channel_count = 0, sample_size = 0;             // audio entries
  std::uint32_t sample_rate = 0;                                // audio, integer part of 16.16
  std::optional<std::vector<std::uint8_t>> codec_configuration;  // avcC payload and the like
  std::uint32_t codec_configuration_type = 0;
  struct BitRate { std::uint32_t buffer_size_db = 0, max_bitrate = 0, avg_bitrate = 0; };
  std::optional<BitRate> bit_rate;  // btrt (14496-12 §8.5.2.2)
  std::vector<std::uint8_t> entry_box;  // the whole entry, header included, for entries without esds
};

struct SampleTable {
  struct TimeRun { std::uint32_t count = 0; std::uint32_t delta = 0; };
  struct OffsetRun { std::uint32_t count = 0; std::int64_t offset = 0; };
  struct ChunkRun { std::uint32_t first_chunk = 0; std::uint32_t samples_per_chunk = 0; std::uint32_t description_index = 0; };

  std::uint32_t sample_count = 0;
  std::vector<TimeRun> time_to_sample;
  std::vector<OffsetRun> composition_offsets;
  std::vector<ChunkRun> sample_to_chunk;
  std::uint32_t constant_size = 0;  // nonzero: every sample has this size and `sizes` is empty
  std::vector<std::uint32_t> sizes;
  std::vector<std::uint64_t> chunk_offsets;
  std::optional<std::vector<std::uint32_t>> sync_samples;  // 1-based; absent = every sample is sync

  std::uint32_t size_of(std::uint32_t index) const { return constant_size != 0 ? constant_size : sizes[index]; }
};

struct Track {
  std::uint32_t track_id = 0;
  std::uint32_t flags = 0;  // tkhd flags: 1 enabled, 2 in movie, 4 in preview
  std::uint64_t duration = 0;  // movie timescale
  std::uint32_t width = 0, height = 0;  // 16.16 fixed point
  std::int16_t layer = 0;
  std::int32_t translation_x = 0, translation_y = 0;  // tkhd matrix, integer part
  std::int16_t alternate_group = 0;
  std::uint32_t handler_type = 0;
  std::string handler_name;
  std::uint32_t timescale = 0;
  std::uint64_t media_duration = 0;
  std::string language;  // ISO 639-2/T
  MediaHeaderKind media_header = MediaHeaderKind::None;
  std::vector<EditEntry> edits;
  std::vector<TrackReference> references;
  std::vector<SampleEntry> sample_entries;
  SampleTable samples;

  const TrackReference* reference(std::uint32_t type) const {
    for (const auto& ref : references) if (ref.type == type) return &ref;
    return nullptr;
  }
  const SampleEntry* first_entry() const { return sample_entries.empty() ? nullptr : &sample_entries.front(); }
};

struct Movie {
  std::optional<FileType> file_type;
  MovieHeader header;
  std::optional<od::ObjectDescriptor> iod;
  std::vector<Track> tracks;
  std::vector<BoxInfo> top_level_boxes;
  std::vector<std::uint32_t> user_data_types;  // child box types of moov/udta
  bool fragmented = false;                     // mvex present; fragments are not read

  const Track* track_by_id(std::uint32_t track_id) const {
    for (const auto& track : tracks) if (track.track_id == track_id) return &track;
    return nullptr;
  }
};

}  // namespace m4f::systems::mp4
