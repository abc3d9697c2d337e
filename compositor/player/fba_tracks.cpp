#include "compositor/player/fba_tracks.hpp"

#include <fmt/format.h>

namespace m4f::compositor {

namespace sys = systems;

namespace {
constexpr std::uint8_t kVisualStream = 0x04;  // 14496-1 Table 6
constexpr double kTimeTolerance = 1e-9;
}  // namespace

std::vector<std::uint32_t> find_fba_streams(const sys::demux::Demuxer& demuxer) {
  std::vector<std::uint32_t> found;
  for (const sys::demux::StreamInfo& stream : demuxer.streams()) {
    const auto& config = stream.esd.decoder_config;
    if (config.stream_type != kVisualStream || !config.decoder_specific_info) continue;
    if (visual::fba::FbaDecoder::open(*config.decoder_specific_info)) found.push_back(stream.es_id);
  }
  return found;
}

sys::Result<FbaTrackCursor> FbaTrackCursor::open(const std::string& path, std::uint32_t es_id, sys::Limits limits,
                                                 sys::Strictness strictness) {
  visual::fba::FbaDecoderOptions options;
  options.limits = limits;
  options.strictness = strictness;
  options.file = path;
  auto reader = visual::fba::FbaFileReader::open_file(path, options, es_id);
  if (!reader) return reader.error();
  return FbaTrackCursor(std::move(*reader), es_id);
}

sys::Result<const visual::fba::FbaFrame*> FbaTrackCursor::frame_at(double seconds) {
  while (!ended_) {
    if (!next_) {
      visual::fba::FbaFrame frame;
      auto more = reader_.next(frame);
      if (!more || !*more) {
        ended_ = true;
        if (!more) return more.error();
        break;
      }
      next_ = std::move(frame);
    }
    if (next_->time > seconds + kTimeTolerance) break;
    current_ = std::move(next_);
    next_.reset();
  }
  return current_ ? &*current_ : nullptr;
}

std::vector<std::string> FbaTrackCursor::take_warnings() {
  std::vector<std::string> out;
  const auto& all = reader_.decoder().warnings();
  for (; warnings_taken_ < all.size(); ++warnings_taken_) out.push_back(fmt::format("ES {}: {}", es_id_, all[warnings_taken_].describe()));
  return out;
}

}  // namespace m4f::compositor
