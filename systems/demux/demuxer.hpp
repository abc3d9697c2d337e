// The demultiplexer: access units of every track of an MP4 file in decoding order, with the
// ES_ID mapping of ISO/IEC 14496-14 §3 (ES_ID = track_ID, tref dpnd/sync for dependence and
// OCR, mpod for ES_ID_Ref) and the rebuilding of full ES_Descriptors that a terminal needs.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "systems/mp4/mp4_reader.hpp"
#include "systems/od/commands.hpp"

namespace m4f::systems::demux {

struct AccessUnit {
  std::uint32_t es_id = 0;
  std::uint32_t track_id = 0;
  std::uint32_t index = 0;      // 0-based sample number in its track
  std::int64_t dts = 0;         // in `timescale` ticks, edit list applied
  std::int64_t cts = 0;
  std::uint32_t timescale = 1;
  bool random_access_point = false;
  std::uint64_t file_offset = 0;  // of the AU's first byte
  std::vector<std::uint8_t> bytes;

  double dts_seconds() const { return double(dts) / timescale; }
  double cts_seconds() const { return double(cts) / timescale; }
};

struct StreamInfo {
  std::uint32_t es_id = 0;
  std::size_t track_index = 0;  // into Movie::tracks
  od::EsDescriptor esd;         // rebuilt from the track: ES_ID, dependence, OCR, SL filled in
  bool in_root_od = false;
};

class Demuxer {
 public:
  static Result<Demuxer> open(mp4::Mp4Reader reader);
  static Result<Demuxer> open_file(const std::string& path, Limits limits = {}, Strictness strictness = Strictness::Normal);

  const mp4::Mp4Reader& reader() const { return reader_; }
  const mp4::Movie& movie() const { return reader_.movie(); }
  const std::vector<StreamInfo>& streams() const { return streams_; }
  const StreamInfo* stream_by_es_id(std::uint32_t es_id) const;
  const StreamInfo* stream_by_track_id(std::uint32_t track_id) const;

  // The IOD of the file with its ES_ID_Inc replaced by the ES_Descriptors of those tracks.
  std::optional<od::ObjectDescriptor> initial_object_descriptor() const;

  // Restricts next() to these ES_IDs (empty: every stream).
  void select(std::vector<std::uint32_t> es_ids);
  // The next AU in decoding order across the selected streams; false at the end.
  Result<bool> next(AccessUnit& unit);
  // Per-stream reading, for dumps that order AUs otherwise than by decoding time: the DTS
  // (edit list applied, in the stream's ticks) of a stream's next and last AU (none when the
  // stream has no AU left / none at all), and its next AU (false at its end).
  std::optional<std::int64_t> next_dts(std::uint32_t es_id) const;
  std::optional<std::int64_t> last_dts(std::uint32_t es_id) const;
  Result<bool> next_of(std::uint32_t es_id, AccessUnit& unit);
  // Positions each selected stream at its last random access point at or before `seconds`.
  void seek(double seconds);

  // Turns the MP4 forms in OD commands read from `od_stream` (MP4_OD with ES_ID_Ref,
  // ES_DescriptorRemoveRef) into the forms of 14496-1 (ObjectDescriptor with ES_Descriptors,
  // ES_DescriptorRemove), as a terminal sees them. Unresolvable references are errors, located
  // at `au_bit_offset` (the AU's position in the file) when given.
  Result<std::vector<od::Command>> resolve_od_commands(const StreamInfo& od_stream, std::vector<od::Command> commands,
                                                       std::uint64_t au_bit_offset = Error::kNoOffset) const;

 private:
  explicit Demuxer(mp4::Mp4Reader reader) : reader_(std::move(reader)) {}
  struct Lane {
    mp4::SampleCursor cursor;
    std::int64_t presentation_shift = 0;
    bool selected = true;
  };
  Result<void> read_lane(std::size_t lane, AccessUnit& unit);
  Result<od::EsDescriptor> es_for_ref(const StreamInfo& od_stream, std::uint16_t ref, std::uint64_t au_bit_offset) const;

  mp4::Mp4Reader reader_;
  std::vector<StreamInfo> streams_;
  std::vector<Lane> lanes_;  // one per track
};

// A 14496-1 ES_Descriptor for a track, as GPAC rebuilds it on reading (systems.md §7):
// ES_ID = track_ID, dependsOn from tref/dpnd, OCR_ES_ID from tref/sync or else the movie's
// default clock (`default_clock`: the first track so resolved; see resolve_ocr), SL predefined 2
// expanded (AU start/end and timestamps at the media timescale; useRandomAccessPointFlag when
// stss lists a sample, hasRandomAccessUnitsOnlyFlag when there is no stss), and, for entries
// without esds, the configuration of avcC/hvcC/btrt or a 3GPP TextConfig.
od::EsDescriptor rebuild_es_descriptor(const mp4::Movie& movie, const mp4::Track& track,
                                       std::optional<std::uint32_t>& default_clock);

}  // namespace m4f::systems::demux
