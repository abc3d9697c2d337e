#include "systems/mp4/mp4_writer.hpp"

#include <cerrno>
#include <cstring>

#include <fmt/format.h>

#include "systems/core/bit_writer.hpp"
#include "systems/core/fourcc.hpp"

namespace m4f::systems::mp4 {
namespace {

// Box builder: big-endian fields into a byte vector, with the size patched at close.
class BoxBuilder {
 public:
  std::size_t open(std::uint32_t type) {
    const std::size_t at = out_.size();
    u32(0);
    u32(type);
    return at;
  }
  std::size_t open_full(std::uint32_t type, unsigned version = 0, std::uint32_t flags = 0) {
    const std::size_t at = open(type);
    u32((std::uint32_t(version) << 24) | flags);
    return at;
  }
  void close(std::size_t at) {
    const auto size = std::uint32_t(out_.size() - at);
    for (int i = 0; i < 4; ++i) out_[at + std::size_t(i)] = std::uint8_t(size >> (24 - 8 * i));
  }
  void u8(std::uint32_t v) { out_.push_back(std::uint8_t(v)); }
  void u16(std::uint32_t v) { u8(v >> 8); u8(v); }
  void u32(std::uint32_t v) { u16(v >> 16); u16(v); }
  void u64(std::uint64_t v) { u32(std::uint32_t(v >> 32)); u32(std::uint32_t(v)); }
  void zeros(std::size_t n) { out_.insert(out_.end(), n, 0); }
  void bytes(std::span<const std::uint8_t> b) { out_.insert(out_.end(), b.begin(), b.end()); }
  void matrix() {
    for (std::uint32_t v : {0x00010000u, 0u, 0u, 0u, 0x00010000u, 0u, 0u, 0u, 0x40000000u}) u32(v);
  }
  std::vector<std::uint8_t>& data() { return out_; }

 private:
  std::vector<std::uint8_t> out_;
};

struct Handler { std::uint32_t type; const char* name; };

Handler handler_for(std::uint8_t stream_type) {
  switch (stream_type) {
    case 0x01: return {fourcc("odsm"), "m4face OD handler"};
    case 0x02: return {fourcc("crsm"), "m4face clock reference handler"};
    case 0x03: return {fourcc("sdsm"), "m4face scene description handler"};
    case 0x04: return {fourcc("vide"), "m4face visual handler"};
    case 0x05: return {fourcc("soun"), "m4face audio handler"};
    default: return {fourcc("sdsm"), "m4face private stream handler"};
  }
}

}  // namespace

Result<Mp4Writer> Mp4Writer::create(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) {
    Error error = make_error(Errc::Io, fmt::format("cannot create: {}", std::strerror(errno)));
    error.file = path;
    return error;
  }
  Mp4Writer writer(file, path);
  BoxBuilder head;
  const auto ftyp = head.open(fourcc("ftyp"));
  head.u32(fourcc("mp42"));
  head.u32(1);
  head.u32(fourcc("isom"));
  head.u32(fourcc("mp42"));
  head.u32(fourcc("mp41"));
  head.close(ftyp);
  writer.mdat_start_ = head.data().size();
  head.u32(1);  // mdat with a 64-bit size, patched at finish()
  head.u32(fourcc("mdat"));
  head.u64(0);
  M4F_TRY(writer.put(head.data()));
  return writer;
}

Mp4Writer::Mp4Writer(Mp4Writer&& other) noexcept
    : file_(std::exchange(other.file_, nullptr)),
      path_(std::move(other.path_)),
      position_(other.position_),
      mdat_start_(other.mdat_start_),
      last_track_(other.last_track_),
      tracks_(std::move(other.tracks_)),
      profile_levels_(other.profile_levels_),
      finished_(other.finished_) {}

Mp4Writer::~Mp4Writer() {
  if (file_ != nullptr) std::fclose(file_);
}

Result<void> Mp4Writer::put(std::span<const std::uint8_t> bytes) {
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    Error error = make_error(Errc::Io, fmt::format("write failed: {}", std::strerror(errno)), position_ * 8);
    error.file = path_;
    return error;
  }
  position_ += bytes.size();
  return {};
}

std::size_t Mp4Writer::add_track(TrackConfig config) {
  config.esd.es_id = 0;
  config.esd.depends_on_es_id.reset();
  config.esd.ocr_es_id.reset();
  config.esd.sl_config = od::SlConfig::from_predefined(2);
  tracks_.push_back(TrackState{std::move(config), {}, {}, {}, {}, {}, {}});
  return tracks_.size() - 1;
}

Result<void> Mp4Writer::write_sample(std::size_t track, std::span<const std::uint8_t> bytes, std::uint32_t duration,
                                     bool sync, std::int32_t composition_offset) {
  TrackState& state = tracks_.at(track);
  if (last_track_ != track) {
    state.chunk_offsets.push_back(position_);
    state.chunk_sample_counts.push_back(0);
    last_track_ = track;
  }
  ++state.chunk_sample_counts.back();
  state.sizes.push_back(std::uint32_t(bytes.size()));
  state.durations.push_back(duration);
  state.composition_offsets.push_back(composition_offset);
  if (sync) state.sync_samples.push_back(std::uint32_t(state.sizes.size()));
  return put(bytes);
}

std::vector<std::uint8_t> Mp4Writer::build_moov() const {
  BoxBuilder b;
  std::uint64_t movie_duration_ms = 0;
  for (const auto& t : tracks_) {
    std::uint64_t total = 0;
    for (auto d : t.durations) total += d;
    movie_duration_ms = std::max(movie_duration_ms, total * 1000 / t.config.timescale);
  }
  const auto moov = b.open(fourcc("moov"));
  const auto mvhd = b.open_full(fourcc("mvhd"));
  b.u32(0);
  b.u32(0);
  b.u32(1000);
  b.u32(std::uint32_t(movie_duration_ms));
  b.u32(0x00010000);
  b.u16(0x0100);
  b.zeros(10);
  b.matrix();
  b.zeros(24);
  std::uint32_t next_id = 1;
  for (const auto& t : tracks_) next_id = std::max(next_id, t.config.track_id + 1);
  b.u32(next_id);
  b.close(mvhd);

  od::ObjectDescriptor iod;
  iod.tag = od::kMp4IodTag;
  iod.od_id = 1;
  iod.profile_levels = profile_levels_;
  for (const auto& t : tracks_) if (t.config.in_root_od) iod.es_id_incs.push_back(t.config.track_id);
  const auto iods = b.open_full(fourcc("iods"));
  b.bytes(od::encode_object_descriptor(iod));
  b.close(iods);

  for (const auto& t : tracks_) {
    const auto& config = t.config;
    std::uint64_t media_duration = 0;
    for (auto d : t.durations) media_duration += d;
    const Handler handler = handler_for(config.esd.decoder_config.stream_type);
    const auto trak = b.open(fourcc("trak"));
    const auto tkhd = b.open_full(fourcc("tkhd"), 0, 1);
    b.u32(0);
    b.u32(0);
    b.u32(config.track_id);
    b.u32(0);
    b.u32(std::uint32_t(media_duration * 1000 / config.timescale));
    b.zeros(8);
    b.u16(0);
    b.u16(0);
    b.u16(handler.type == fourcc("soun") ? 0x0100 : 0);
    b.u16(0);
    b.matrix();
    b.u32(std::uint32_t(config.width) << 16);
    b.u32(std::uint32_t(config.height) << 16);
    b.close(tkhd);
    if (!config.references.empty()) {
      const auto tref = b.open(fourcc("tref"));
      for (const auto& [type, ids] : config.references) {
        const auto ref = b.open(type);
        for (auto id : ids) b.u32(id);
        b.close(ref);
      }
      b.close(tref);
    }
    const auto mdia = b.open(fourcc("mdia"));
    const auto mdhd = b.open_full(fourcc("mdhd"));
    b.u32(0);
    b.u32(0);
    b.u32(config.timescale);
    b.u32(std::uint32_t(media_duration));
    b.u16(0x55C4);  // "und"
    b.u16(0);
    b.close(mdhd);
    const auto hdlr = b.open_full(fourcc("hdlr"));
    b.u32(0);
    b.u32(handler.type);
    b.zeros(12);
    b.bytes({reinterpret_cast<const std::uint8_t*>(handler.name), std::strlen(handler.name) + 1});
    b.close(hdlr);
    const auto minf = b.open(fourcc("minf"));
    if (handler.type == fourcc("vide")) {
      const auto vmhd = b.open_full(fourcc("vmhd"), 0, 1);
      b.zeros(8);
      b.close(vmhd);
    } else if (handler.type == fourcc("soun")) {
      const auto smhd = b.open_full(fourcc("smhd"));
      b.zeros(4);
      b.close(smhd);
    } else {
      b.close(b.open_full(fourcc("nmhd")));
    }
    const auto dinf = b.open(fourcc("dinf"));
    const auto dref = b.open_full(fourcc("dref"));
    b.u32(1);
    b.close(b.open_full(fourcc("url "), 0, 1));
    b.close(dref);
    b.close(dinf);
    const auto stbl = b.open(fourcc("stbl"));
    const auto stsd = b.open_full(fourcc("stsd"));
    b.u32(1);
    const std::uint32_t format = handler.type == fourcc("vide") ? fourcc("mp4v")
                                 : handler.type == fourcc("soun") ? fourcc("mp4a") : fourcc("mp4s");
    const auto entry = b.open(format);
    b.zeros(6);
    b.u16(1);
    if (format == fourcc("mp4v")) {
      b.zeros(16);
      b.u16(config.width);
      b.u16(config.height);
      b.u32(0x00480000);
      b.u32(0x00480000);
      b.u32(0);
      b.u16(1);
      b.zeros(32);
      b.u16(0x0018);
      b.u16(0xFFFF);
    } else if (format == fourcc("mp4a")) {
      b.zeros(8);
      b.u16(2);
      b.u16(16);
      b.u32(0);
      b.u32(config.timescale << 16);
    }
    const auto esds = b.open_full(fourcc("esds"));
    b.bytes(od::encode_es_descriptor(config.esd));
    b.close(esds);
    b.close(entry);
    b.close(stsd);

    const auto stts = b.open_full(fourcc("stts"));
    std::vector<std::pair<std::uint32_t, std::uint32_t>> runs;
    for (auto d : t.durations) {
      if (!runs.empty() && runs.back().second == d) ++runs.back().first;
      else runs.emplace_back(1, d);
    }
    b.u32(std::uint32_t(runs.size()));
    for (auto [count, delta] : runs) { b.u32(count); b.u32(delta); }
    b.close(stts);

    bool any_offset = false;
    for (auto o : t.composition_offsets) any_offset |= o != 0;
    if (any_offset) {
      const auto ctts = b.open_full(fourcc("ctts"), 1);
      std::vector<std::pair<std::uint32_t, std::int32_t>> offsets;
      for (auto o : t.composition_offsets) {
        if (!offsets.empty() && offsets.back().second == o) ++offsets.back().first;
        else offsets.emplace_back(1, o);
      }
      b.u32(std::uint32_t(offsets.size()));
      for (auto [count, offset] : offsets) { b.u32(count); b.u32(std::uint32_t(offset)); }
      b.close(ctts);
    }

    const auto stsc = b.open_full(fourcc("stsc"));
    std::vector<std::pair<std::uint32_t, std::uint32_t>> chunk_runs;  // first chunk, samples per chunk
    for (std::size_t i = 0; i < t.chunk_sample_counts.size(); ++i) {
      if (chunk_runs.empty() || chunk_runs.back().second != t.chunk_sample_counts[i]) {
        chunk_runs.emplace_back(std::uint32_t(i + 1), t.chunk_sample_counts[i]);
      }
    }
    b.u32(std::uint32_t(chunk_runs.size()));
    for (auto [first, count] : chunk_runs) { b.u32(first); b.u32(count); b.u32(1); }
    b.close(stsc);

    const auto stsz = b.open_full(fourcc("stsz"));
    b.u32(0);
    b.u32(std::uint32_t(t.sizes.size()));
    for (auto size : t.sizes) b.u32(size);
    b.close(stsz);

    bool needs_64 = false;
    for (auto offset : t.chunk_offsets) needs_64 |= offset > 0xFFFFFFFFull;
    const auto stco = b.open_full(needs_64 ? fourcc("co64") : fourcc("stco"));
    b.u32(std::uint32_t(t.chunk_offsets.size()));
    for (auto offset : t.chunk_offsets) {
      if (needs_64) b.u64(offset);
      else b.u32(std::uint32_t(offset));
    }
    b.close(stco);

    if (t.sync_samples.size() != t.sizes.size()) {
      const auto stss = b.open_full(fourcc("stss"));
      b.u32(std::uint32_t(t.sync_samples.size()));
      for (auto s : t.sync_samples) b.u32(s);
      b.close(stss);
    }
    b.close(stbl);
    b.close(minf);
    b.close(mdia);
    b.close(trak);
  }
  b.close(moov);
  return std::move(b.data());
}

Result<void> Mp4Writer::finish() {
  if (finished_) return {};
  finished_ = true;
  const std::uint64_t mdat_size = position_ - mdat_start_;
  M4F_TRY(put(build_moov()));
  std::uint8_t size_bytes[8];
  for (int i = 0; i < 8; ++i) size_bytes[i] = std::uint8_t(mdat_size >> (56 - 8 * i));
  if (std::fseek(file_, long(mdat_start_ + 8), SEEK_SET) != 0 || std::fwrite(size_bytes, 1, 8, file_) != 8 ||
      std::fclose(file_) != 0) {
    file_ = nullptr;
    Error error = make_error(Errc::Io, fmt::format("finishing the file failed: {}", std::strerror(errno)));
    error.file = path_;
    return error;
  }
  file_ = nullptr;
  return {};
}

}  // namespace m4f::systems::mp4
