// ISO base media file reader (ISO/IEC 14496-12, with the MPEG-4 parts of 14496-14).
// The moov box is read whole (bounded by Limits::max_header_bytes); sample data is read on
// demand, so a file of any size is demultiplexed in bounded memory.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "systems/core/byte_source.hpp"
#include "systems/core/parse_context.hpp"
#include "systems/mp4/movie.hpp"

namespace m4f::systems::mp4 {

struct SampleInfo {
  std::uint32_t index = 0;  // 0-based
  std::uint64_t offset = 0;
  std::uint32_t size = 0;
  std::int64_t dts = 0;     // media timescale
  std::int64_t cts = 0;
  std::uint32_t duration = 0;
  bool sync = true;
  std::uint32_t description_index = 1;
};

// Walks one track's samples in order in O(1) per step; seek() is O(log runs + chunk length).
class SampleCursor {
 public:
  SampleCursor() = default;
  explicit SampleCursor(const Track& track);
  bool done() const { return next_ >= table_->sample_count; }
  std::uint32_t position() const { return next_; }
  // The sample at position(), then advances.
  SampleInfo next();
  SampleInfo peek() const;
  void seek(std::uint32_t sample_index);

 private:
  const SampleTable* table_ = nullptr;
  std::uint32_t next_ = 0;
  std::size_t time_run_ = 0;
  std::uint32_t time_run_used_ = 0;
  std::int64_t dts_ = 0;
  std::size_t offset_run_ = 0;
  std::uint32_t offset_run_used_ = 0;
  std::size_t chunk_run_ = 0;
  std::uint64_t chunk_ = 0;  // 0-based chunk number
  std::uint32_t in_chunk_ = 0;
  std::uint64_t byte_offset_ = 0;
  std::size_t sync_index_ = 0;
};

class Mp4Reader {
 public:
  static Result<Mp4Reader> open(std::shared_ptr<ByteSource> source, Limits limits = {},
                                Strictness strictness = Strictness::Normal);
  static Result<Mp4Reader> open_file(const std::string& path, Limits limits = {},
                                     Strictness strictness = Strictness::Normal);

  const Movie& movie() const { return movie_; }
  const std::vector<Warning>& warnings() const { return warnings_; }
  const ByteSource& source() const { return *source_; }
  const Limits& limits() const { return limits_; }

  // Reads one sample's bytes into `out` (resized); errors name the track and sample.
  Result<void> read_sample(const Track& track, const SampleInfo& sample, std::vector<std::uint8_t>& out) const;

 private:
  Mp4Reader() = default;
  std::shared_ptr<ByteSource> source_;
  Limits limits_;
  Movie movie_;
  std::vector<Warning> warnings_;
};

// The 32-bit track references of an MP4 OD track's `mpod` box, indexed by ES_ID_Ref (1-based).
std::optional<std::uint32_t> resolve_es_id_ref(const Track& od_track, std::uint16_t ref_index);

}  // namespace m4f::systems::mp4
