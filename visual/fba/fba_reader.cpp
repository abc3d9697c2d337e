#include "visual/fba/fba_reader.hpp"

#include <array>

#include <fmt/format.h>

namespace m4f::visual::fba {

namespace {

constexpr std::uint8_t kVisualStreamType = 0x04;  // 14496-1 Table 6

systems::Error in_file(systems::Error error, const std::string& path) {
  if (error.file.empty()) error.file = path;
  return error;
}

}  // namespace

systems::Result<FbaFileReader> FbaFileReader::open_file(const std::string& path, FbaDecoderOptions options,
                                                        std::optional<std::uint32_t> es_id) {
  if (options.file.empty()) options.file = path;
  FbaFileReader reader;
  reader.frame_rate_ = options.default_frame_rate;
  auto source = systems::open_file_source(path);
  if (!source) return in_file(std::move(source).error(), path);
  std::array<std::uint8_t, 3> head{};
  const bool raw = (*source)->size() >= head.size() && (*source)->read_at(0, head) && head[0] == 0 && head[1] == 0 && head[2] == 1;
  if (raw) {
    if (es_id) return in_file(systems::make_error(systems::Errc::Invalid, "an ES_ID selects a track of an MP4 file; this is a raw FBA stream"), path);
    reader.stream_bits_ = (*source)->size() * 8;
    auto opened = FbaRawReader::open(std::move(*source), std::move(options));
    if (!opened) return in_file(std::move(opened).error(), path);
    reader.raw_.emplace(std::move(*opened));
    return reader;
  }
  auto movie = systems::mp4::Mp4Reader::open(std::move(*source), options.limits, options.strictness);
  if (!movie) return in_file(std::move(movie).error(), path);
  auto demuxer = systems::demux::Demuxer::open(std::move(*movie));
  if (!demuxer) return in_file(std::move(demuxer).error(), path);
  std::string refusals;
  for (const auto& stream : demuxer->streams()) {
    const auto& config = stream.esd.decoder_config;
    if (es_id ? stream.es_id != *es_id : config.stream_type != kVisualStreamType || !config.decoder_specific_info) continue;
    if (!config.decoder_specific_info) {
      return in_file(systems::make_error(systems::Errc::Invalid, fmt::format("ES {} has no DecoderSpecificInfo", stream.es_id)), path);
    }
    auto decoder = FbaDecoder::open(*config.decoder_specific_info, options);
    if (!decoder) {
      if (es_id) return in_file(std::move(decoder).error(), path);
      refusals += fmt::format("; ES {}: {}", stream.es_id, decoder.error().message);
      continue;
    }
    reader.es_id_ = stream.es_id;
    reader.track_decoder_.emplace(std::move(*decoder));
    break;
  }
  if (!reader.es_id_) {
    const std::string what = es_id ? fmt::format("no stream with ES_ID {}", *es_id) : "no visual stream opens as an FBA object" + refusals;
    return in_file(systems::make_error(systems::Errc::Invalid, what, systems::Error::kNoOffset, "moov"), path);
  }
  demuxer->select({*reader.es_id_});
  reader.demuxer_.emplace(std::move(*demuxer));
  return reader;
}

systems::Result<bool> FbaFileReader::next(FbaFrame& frame) {
  if (done_) return false;
  auto got = raw_ ? raw_->next(frame) : next_from_track(frame);
  if (!got || !*got) {
    done_ = true;
    return got;
  }
  if (frame.plane.frame_rate) frame_rate_ = frame.plane.frame_rate->value();
  return true;
}

systems::Result<bool> FbaFileReader::next_from_track(FbaFrame& frame) {
  while (decoded_.empty()) {
    systems::demux::AccessUnit unit;
    M4F_TRY_ASSIGN(const bool more, demuxer_->next(unit));
    if (!more) return false;
    stream_bits_ += unit.bytes.size() * 8;
    auto frames = track_decoder_->decode(unit.bytes, unit.cts_seconds(), unit.file_offset * 8);
    if (!frames) {
      systems::Error error = std::move(frames).error();
      error.context = fmt::format("ES {} AU {}{}{}", unit.es_id, unit.index, error.context.empty() ? "" : "/", error.context);
      return error;
    }
    decoded_.insert(decoded_.end(), std::make_move_iterator(frames->begin()), std::make_move_iterator(frames->end()));
  }
  frame = std::move(decoded_.front());
  decoded_.pop_front();
  return true;
}

}  // namespace m4f::visual::fba
