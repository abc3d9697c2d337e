// The FBA tracks of an MP4 file as the player reads them: visual streams whose
// DecoderSpecificInfo opens an FBA object (docs/DECISIONS.md F16), decoded forward, frame by
// frame, to give the frame due at a time (14496-1 §7.3: an AU is due at its composition time;
// the frames after the first of an AU follow at the stream's frame rate).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "systems/core/limits.hpp"
#include "systems/core/parse_context.hpp"
#include "systems/demux/demuxer.hpp"
#include "visual/fba/fba_reader.hpp"

namespace m4f::compositor {

// The ES_IDs of the streams that open as FBA (stream type 4 with a DSI the FBA decoder
// accepts), in file order.
std::vector<std::uint32_t> find_fba_streams(const systems::demux::Demuxer& demuxer);

// One FBA track. Memory holds the frame due, the next one and the rest of the AU being read.
class FbaTrackCursor {
 public:
  static systems::Result<FbaTrackCursor> open(const std::string& path, std::uint32_t es_id, systems::Limits limits,
                                              systems::Strictness strictness);

  // Decodes forward to the latest frame whose time is at most `seconds` (within a nanosecond, so
  // that k / rate computed by the caller meets frame k) and returns it; nullptr before the first
  // frame. Times must not go back (reopen the track instead). After an error the frame reached
  // stays; the track then ends.
  systems::Result<const visual::fba::FbaFrame*> frame_at(double seconds);

  std::uint32_t es_id() const { return es_id_; }
  // The decoder's warnings since the last call, with the ES named.
  std::vector<std::string> take_warnings();

 private:
  FbaTrackCursor(visual::fba::FbaFileReader reader, std::uint32_t es_id) : reader_(std::move(reader)), es_id_(es_id) {}
  visual::fba::FbaFileReader reader_;
  std::uint32_t es_id_ = 0;
  std::optional<visual::fba::FbaFrame> current_, next_;
  bool ended_ = false;
  std::size_t warnings_taken_ = 0;
};

}  // namespace m4f::compositor
