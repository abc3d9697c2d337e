// Decoded FBA frames from a file of either form: a raw FBA stream (.fba) or the FBA track of an
// MP4 file (a visual stream whose DecoderSpecificInfo opens an FBA object, decision F16). The
// form is told from the first bytes: a raw stream begins with a start code prefix.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "systems/demux/demuxer.hpp"
#include "visual/fba/fba_decoder.hpp"

namespace m4f::visual::fba {

class FbaFileReader {
 public:
  // `es_id` picks the track of an MP4 file; without it, the first track that opens as FBA.
  static systems::Result<FbaFileReader> open_file(const std::string& path, FbaDecoderOptions options = {},
                                                  std::optional<std::uint32_t> es_id = std::nullopt);

  // The next frame in time order; false at the end. After an error the frames already
  // returned stand; the reader is then done.
  systems::Result<bool> next(FbaFrame& frame);

  bool is_mp4() const { return demuxer_.has_value(); }
  std::optional<std::uint32_t> es_id() const { return es_id_; }
  const FbaDecoder& decoder() const { return raw_ ? raw_->decoder() : *track_decoder_; }
  // The rate of the last plane that sent one, else the options' default.
  double frame_rate() const { return frame_rate_; }
  // The bits a bit rate counts: of an MP4 track, the AUs read so far; of a raw stream, the file.
  std::uint64_t stream_bits() const { return stream_bits_; }

 private:
  FbaFileReader() = default;
  systems::Result<bool> next_from_track(FbaFrame& frame);

  std::optional<FbaRawReader> raw_;
  std::optional<systems::demux::Demuxer> demuxer_;
  std::optional<FbaDecoder> track_decoder_;
  std::optional<std::uint32_t> es_id_;
  std::deque<FbaFrame> decoded_;  // the rest of the current AU's frames
  double frame_rate_ = 25;
  std::uint64_t stream_bits_ = 0;
  bool done_ = false;
};

}  // namespace m4f::visual::fba
