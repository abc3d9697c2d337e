// Writes MPEG-4 systems files (ISO/IEC 14496-14): samples are streamed into one mdat as they
// arrive, and moov (with iods, esds and tref) follows at finish(), so memory holds only the
// sample tables.
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "systems/core/result.hpp"
#include "systems/od/descriptors.hpp"

namespace m4f::systems::mp4 {

struct TrackConfig {
  std::uint32_t track_id = 0;
  std::uint32_t timescale = 1000;
  od::EsDescriptor esd;  // decoder config; ES_ID and SL are set as 14496-14 asks (0 and predefined 2)
  std::vector<std::pair<std::uint32_t, std::vector<std::uint32_t>>> references;  // e.g. {mpod, {3}}
  std::uint16_t width = 0, height = 0;  // visual tracks
  bool in_root_od = false;              // listed by ES_ID_Inc in the iods
};

class Mp4Writer {
 public:
  static Result<Mp4Writer> create(const std::string& path);
  Mp4Writer(Mp4Writer&& other) noexcept;
  Mp4Writer& operator=(Mp4Writer&&) = delete;
  Mp4Writer(const Mp4Writer&) = delete;
  ~Mp4Writer();

  void set_profile_levels(const od::ProfileLevels& levels) { profile_levels_ = levels; }
  // Returns the track's index for write_sample.
  std::size_t add_track(TrackConfig config);
  // duration is in the track's timescale; samples of one track come in decoding order.
  Result<void> write_sample(std::size_t track, std::span<const std::uint8_t> bytes, std::uint32_t duration, bool sync,
                            std::int32_t composition_offset = 0);
  Result<void> finish();

 private:
  struct TrackState {
    TrackConfig config;
    std::vector<std::uint32_t> sizes;
    std::vector<std::uint32_t> durations;
    std::vector<std::int32_t> composition_offsets;
    std::vector<std::uint32_t> sync_samples;
    std::vector<std::uint64_t> chunk_offsets;
    std::vector<std::uint32_t> chunk_sample_counts;
  };
  Mp4Writer(std::FILE* file, std::string path) : file_(file), path_(std::move(path)) {}
  Result<void> put(std::span<const std::uint8_t> bytes);
  std::vector<std::uint8_t> build_moov() const;

  std::FILE* file_ = nullptr;
  std::string path_;
  std::uint64_t position_ = 0;
  std::uint64_t mdat_start_ = 0;
  std::optional<std::size_t> last_track_;
  std::vector<TrackState> tracks_;
  od::ProfileLevels profile_levels_{0xFF, 0xFE, 0xFF, 0xFF, 0xFE};
  bool finished_ = false;
};

}  // namespace m4f::systems::mp4
