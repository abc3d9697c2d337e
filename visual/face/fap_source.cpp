#include "visual/face/fap_source.hpp"

#include <fstream>
#include <utility>

namespace m4f::visual::face {

namespace {

// A .fap file is text; an FBA stream opens with a start code and an MP4 file with a box header,
// both of which hold bytes below 0x09 in their first eight.
bool looks_binary(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  char head[8] = {};
  file.read(head, sizeof head);
  for (std::streamsize i = 0; i < file.gcount(); ++i) {
    if (static_cast<unsigned char>(head[i]) < 0x09) return true;
  }
  return false;
}

}  // namespace

systems::Result<FapSource> FapSource::open_file(const std::string& path, std::optional<std::uint32_t> es_id) {
  FapSource source;
  if (looks_binary(path)) {
    auto stream = fba::FbaFileReader::open_file(path, {}, es_id);
    if (!stream) return std::move(stream).error();
    source.stream_.emplace(std::move(*stream));
  } else {
    auto text = FapFileReader::open_file(path);
    if (!text) return std::move(text).error();
    source.text_.emplace(std::move(*text));
  }
  return source;
}

systems::Result<bool> FapSource::next(TimedFapFrame& frame) {
  if (text_) {
    auto more = text_->next(frame.faps);
    if (!more || !*more) return more;
    frame.time = double(index_++) / text_->header().frame_rate;
    return true;
  }
  fba::FbaFrame decoded;
  auto more = stream_->next(decoded);
  if (!more || !*more) return more;
  frame.faps = std::move(decoded.faps);
  frame.time = decoded.time;
  return true;
}

double FapSource::frame_rate() const { return text_ ? text_->header().frame_rate : stream_->frame_rate(); }

std::optional<std::uint64_t> FapSource::declared_frames() const {
  if (text_ && text_->header().present) return text_->header().frame_count;
  return std::nullopt;
}

std::vector<systems::Warning> FapSource::warnings() const { return text_ ? text_->warnings() : std::vector<systems::Warning>{}; }

}  // namespace m4f::visual::face
