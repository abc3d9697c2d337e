#include "systems/mp4/mp4_reader.hpp"

#include <algorithm>
#include <array>

#include <fmt/format.h>

#include "systems/core/bit_reader.hpp"
#include "systems/core/checked_math.hpp"

namespace m4f::systems::mp4 {
namespace {

constexpr std::uint64_t kBoxHeaderBits = 64;
constexpr std::uint64_t kMaxKeptEntryBytes = 65536;
constexpr std::size_t kMaxRecordedTopLevelBoxes = 4096;
// Times and durations stay below 2^62 ticks, so that sums and edit shifts cannot overflow int64.
constexpr std::int64_t kMaxTicks = std::int64_t{1} << 62;

// A box header inside a buffer, with its payload as a sub-span (ISO/IEC 14496-12 §4.2).
struct Box {
  BoxInfo info;
  std::span<const std::uint8_t> payload;
  std::uint64_t payload_bit_offset = 0;  // in the file
};

std::string box_name(std::uint32_t type) { return fourcc_to_string(type); }

// Reads a box header at `in`; the box must fit in what `in` has left. size 0 ("to the end") is
// accepted only where `allow_to_end` says so (top level).
Result<Box> read_box(BitReader& in, ParseContext& context, bool allow_to_end, std::uint64_t file_bytes_left) {
  const std::uint64_t start_bit = in.file_bit_offset();
  const std::uint64_t start_pos = in.position() / 8;
  if (in.bits_left() < kBoxHeaderBits) {
    return context.error(Errc::Truncated, start_bit,
                         fmt::format("{} bytes left, too few for a box header", in.bits_left() / 8));
  }
  Box box;
  std::uint64_t size = in.read(32);
  box.info.type = std::uint32_t(in.read(32));
  box.info.offset = start_bit / 8;
  std::uint32_t header = 8;
  if (size == 1) {
    if (in.bits_left() < 64) return context.error(Errc::Truncated, start_bit, fmt::format("box '{}': no room for its 64-bit size", box_name(box.info.type)));
    size = in.read(64);
    header = 16;
  } else if (size == 0) {
    if (!allow_to_end) {
      return context.error(Errc::Invalid, start_bit,
                           fmt::format("box '{}' has size 0 (to end of file), allowed only at top level", box_name(box.info.type)));
    }
    size = std::min(file_bytes_left, in.bits_left() / 8 + 8);
  }
  if (box.info.type == fourcc("uuid")) {
    if (in.bits_left() < 128) return context.error(Errc::Truncated, start_bit, "uuid box: no room for its user type");
    in.skip(128);
    header += 16;
  }
  if (size < header) {
    return context.error(Errc::Invalid, start_bit,
                         fmt::format("box '{}' has size {}, smaller than its {}-byte header", box_name(box.info.type), size, header));
  }
  const std::uint64_t available = in.bits_left() / 8 + header;
  if (size > available) {
    return context.error(Errc::Invalid, start_bit,
                         fmt::format("box '{}' of {} bytes runs past its parent ({} bytes left)", box_name(box.info.type), size, available));
  }
  box.info.size = size;
  box.info.header_size = header;
  const std::uint64_t payload_start = start_pos + header;
  box.payload = in.data().subspan(payload_start, size - header);
  box.payload_bit_offset = in.base_bit_offset() + payload_start * 8;
  in.seek((start_pos + size) * 8);
  return box;
}

class MoovParser {
 public:
  MoovParser(ParseContext& context, Movie& movie) : context_(context), movie_(movie) {}

  Result<void> parse_moov(const Box& moov) {
    return for_each_child(moov, [&](const Box& box) -> Result<void> {
      switch (box.info.type) {
        case fourcc("mvhd"): return parse_mvhd(box);
        case fourcc("iods"): return parse_iods(box);
        case fourcc("trak"): return parse_trak(box);
        case fourcc("udta"): return parse_udta(box);
        case fourcc("mvex"): movie_.fragmented = true; return {};
        case fourcc("meta"): case fourcc("free"): case fourcc("skip"): return {};
        default: return unknown(box);
      }
    });
  }

 private:
  template <class Handler>
  Result<void> for_each_child(const Box& parent, Handler&& handler, std::size_t skip_bytes = 0) {
    if (context_.depth() >= context_.limits().max_box_depth) {
      return context_.error(Errc::LimitExceeded, parent.payload_bit_offset,
                            fmt::format("boxes nested deeper than {}", context_.limits().max_box_depth));
    }
    if (skip_bytes > parent.payload.size()) {
      return context_.error(Errc::Truncated, parent.payload_bit_offset, "box too short for its fields");
    }
    BitReader in(parent.payload, parent.payload_bit_offset);
    in.skip(skip_bytes * 8);
    std::array<std::uint32_t, 8> seen_types{};
    std::array<unsigned, 8> seen_counts{};
    while (in.bits_left() > 0) {
      if (in.bits_left() < kBoxHeaderBits && std::all_of(parent.payload.end() - std::ptrdiff_t(in.bits_left() / 8),
                                                          parent.payload.end(), [](auto b) { return b == 0; })) {
        // Some writers end a container with a 32-bit zero terminator (14496-12 allows it in udta).
        break;
      }
      M4F_TRY_ASSIGN(auto box, read_box(in, context_, false, 0));
      unsigned ordinal = 1;
      for (std::size_t i = 0; i < seen_types.size(); ++i) {
        if (seen_types[i] == box.info.type) { ordinal = ++seen_counts[i]; break; }
        if (seen_types[i] == 0) { seen_types[i] = box.info.type; seen_counts[i] = 1; break; }
      }
      const std::string name = box_name(box.info.type);
      ScopedPath path(context_, box.info.type == fourcc("trak") ? fmt::format("trak[{}]", ordinal) : name);
      M4F_TRY(handler(box));
    }
    return {};
  }

  Result<void> unknown(const Box& box) {
    if (context_.strict()) {
      context_.warn(box.payload_bit_offset - std::uint64_t{box.info.header_size} * 8,
                    fmt::format("unknown box '{}' ({} bytes) skipped", box_name(box.info.type), box.info.size));
    }
    return {};
  }

  // FullBox version and flags (14496-12 §4.2).
  struct Full { unsigned version; std::uint32_t flags; };
  Result<Full> full_header(BitReader& in) {
    Full full{unsigned(in.read(8)), std::uint32_t(in.read(24))};
    if (in.failed()) return context_.error(Errc::Truncated, in.file_bit_offset(), "FullBox header cut short");
    return full;
  }

  Result<void> fields_ok(const BitReader& in, const char* what) {
    if (in.failed()) return context_.error(Errc::Truncated, in.file_bit_offset(), fmt::format("{} cut short", what));
    return {};
  }

  // entry_count * entry_bytes must fit in the bytes left before anything is allocated.
  Result<std::uint32_t> entry_count(BitReader& in, std::uint64_t entry_bits, const char* what) {
    const auto count = std::uint32_t(in.read(32));
    M4F_TRY(fields_ok(in, what));
    const auto needed = checked_mul(count, entry_bits);
    if (!needed || *needed > in.bits_left()) {
      return context_.error(Errc::Invalid, in.file_bit_offset() - 32,
                            fmt::format("{} entry count {} needs {} bytes, the box has {}", what, count,
                                        needed ? *needed / 8 : ~std::uint64_t{0}, in.bits_left() / 8));
    }
    if (count > context_.limits().max_samples_per_track) {
      return context_.error(Errc::LimitExceeded, in.file_bit_offset() - 32,
                            fmt::format("{} entry count {} above the limit", what, count));
    }
    return count;
  }

  Result<void> parse_mvhd(const Box& box) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY_ASSIGN(auto full, full_header(in));
    MovieHeader& header = movie_.header;
    const unsigned width = full.version == 1 ? 64 : 32;
    header.creation_time = in.read(width);
    header.modification_time = in.read(width);
    header.timescale = std::uint32_t(in.read(32));
    header.duration = in.read(width);
    in.skip(32 + 16 + 80 + 288 + 192);
    header.next_track_id = std::uint32_t(in.read(32));
    M4F_TRY(fields_ok(in, "mvhd"));
    if (header.timescale == 0) {
      if (context_.strict()) return context_.error(Errc::Invalid, box.payload_bit_offset, "movie timescale is 0");
      context_.warn(box.payload_bit_offset, "movie timescale is 0");
    }
    have_mvhd_ = true;
    return {};
  }

  Result<void> parse_iods(const Box& box) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY(full_header(in));
    M4F_TRY_ASSIGN(movie_.iod, od::read_object_descriptor(in, context_));
    return {};
  }

  Result<void> parse_udta(const Box& box) {
    return for_each_child(box, [&](const Box& child) -> Result<void> {
      if (movie_.user_data_types.size() < 256) movie_.user_data_types.push_back(child.info.type);
      return {};
    });
  }

  Result<void> parse_trak(const Box& box) {
    if (movie_.tracks.size() >= context_.limits().max_tracks) {
      return context_.error(Errc::LimitExceeded, box.payload_bit_offset, "too many tracks");
    }
    Track track;
    seen_ = {};
    M4F_TRY(for_each_child(box, [&](const Box& child) -> Result<void> {
      switch (child.info.type) {
        case fourcc("tkhd"): seen_.tkhd = true; return parse_tkhd(child, track);
        case fourcc("tref"): return parse_tref(child, track);
        case fourcc("edts"): return for_each_child(child, [&](const Box& edit) -> Result<void> {
            if (edit.info.type == fourcc("elst")) return parse_elst(edit, track);
            return unknown(edit);
          });
        case fourcc("mdia"): seen_.mdia = true; return parse_mdia(child, track);
        case fourcc("udta"): case fourcc("meta"): case fourcc("free"): case fourcc("skip"): return {};
        default: return unknown(child);
      }
    }));
    M4F_TRY(check_track(box, track));
    movie_.tracks.push_back(std::move(track));
    return {};
  }

  Result<void> parse_tkhd(const Box& box, Track& track) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY_ASSIGN(auto full, full_header(in));
    const unsigned width = full.version == 1 ? 64 : 32;
    track.flags = full.flags;
    in.skip(2 * width);
    const std::uint64_t track_id_offset = in.file_bit_offset();
    track.track_id = std::uint32_t(in.read(32));
    in.skip(32);
    track.duration = in.read(width);
    in.skip(64);
    track.layer = std::int16_t(in.read(16));
    track.alternate_group = std::int16_t(in.read(16));
    in.skip(16 + 16 + 6 * 32);
    track.translation_x = std::int32_t(std::uint32_t(in.read(32))) >> 16;
    track.translation_y = std::int32_t(std::uint32_t(in.read(32))) >> 16;
    in.skip(32);
    track.width = std::uint32_t(in.read(32));
    track.height = std::uint32_t(in.read(32));
    M4F_TRY(fields_ok(in, "tkhd"));
    if (track.track_id == 0) return context_.error(Errc::Invalid, track_id_offset, "track_ID 0 is not allowed");
    return {};
  }

  Result<void> parse_tref(const Box& box, Track& track) {
    return for_each_child(box, [&](const Box& child) -> Result<void> {
      if (child.payload.size() % 4 != 0) {
        return context_.error(Errc::Invalid, child.payload_bit_offset,
                              fmt::format("{} bytes of track IDs, not a multiple of 4", child.payload.size()));
      }
      TrackReference ref;
      ref.type = child.info.type;
      BitReader in(child.payload, child.payload_bit_offset);
      for (std::size_t i = 0; i < child.payload.size() / 4; ++i) ref.track_ids.push_back(std::uint32_t(in.read(32)));
      track.references.push_back(std::move(ref));
      return {};
    });
  }

  Result<void> parse_elst(const Box& box, Track& track) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY_ASSIGN(auto full, full_header(in));
    const unsigned width = full.version == 1 ? 64 : 32;
    M4F_TRY_ASSIGN(auto count, entry_count(in, 2 * width + 32, "elst"));
    track.edits.reserve(count);
    for (std::uint32_t i = 0; i < count; ++i) {
      EditEntry edit;
      edit.segment_duration = in.read(width);
      const std::uint64_t media_time = in.read(width);
      edit.media_time = width == 32 ? std::int64_t(std::int32_t(std::uint32_t(media_time))) : std::int64_t(media_time);
      if (edit.media_time < -1 || edit.media_time > kMaxTicks) {
        return context_.error(Errc::Invalid, in.file_bit_offset() - width,
                              fmt::format("entry {}: media_time {} is neither -1 (empty edit) nor a media time", i, edit.media_time));
      }
      if (edit.segment_duration > std::uint64_t(kMaxTicks)) {
        return context_.error(Errc::Invalid, in.file_bit_offset() - 2 * width,
                              fmt::format("entry {}: segment_duration {} is out of range", i, edit.segment_duration));
      }
      edit.rate_integer = std::int16_t(in.read(16));
      edit.rate_fraction = std::int16_t(in.read(16));
      track.edits.push_back(edit);
    }
    return fields_ok(in, "elst");
  }

  Result<void> parse_mdia(const Box& box, Track& track) {
    return for_each_child(box, [&](const Box& child) -> Result<void> {
      switch (child.info.type) {
        case fourcc("mdhd"): seen_.mdhd = true; return parse_mdhd(child, track);
        case fourcc("hdlr"): seen_.hdlr = true; return parse_hdlr(child, track);
        case fourcc("minf"): seen_.minf = true; return parse_minf(child, track);
        case fourcc("udta"): case fourcc("free"): case fourcc("skip"): return {};
        default: return unknown(child);
      }
    });
  }

  Result<void> parse_mdhd(const Box& box, Track& track) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY_ASSIGN(auto full, full_header(in));
    const unsigned width = full.version == 1 ? 64 : 32;
    in.skip(2 * width);
    track.timescale = std::uint32_t(in.read(32));
    track.media_duration = in.read(width);
    in.skip(1);
    std::string language;
    for (int i = 0; i < 3; ++i) language += char(0x60 + in.read(5));
    track.language = language;
    M4F_TRY(fields_ok(in, "mdhd"));
    if (track.timescale == 0) return context_.error(Errc::Invalid, box.payload_bit_offset, "media timescale is 0");
    return {};
  }

  Result<void> parse_hdlr(const Box& box, Track& track) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY(full_header(in));
    in.skip(32);
    track.handler_type = std::uint32_t(in.read(32));
    in.skip(96);
    M4F_TRY(fields_ok(in, "hdlr"));
    const auto rest = box.payload.subspan(std::size_t(in.position() / 8));
    const auto end = std::find(rest.begin(), rest.end(), std::uint8_t{0});
    track.handler_name.assign(rest.begin(), end);
    return {};
  }

  Result<void> parse_minf(const Box& box, Track& track) {
    return for_each_child(box, [&](const Box& child) -> Result<void> {
      switch (child.info.type) {
        case fourcc("vmhd"): track.media_header = MediaHeaderKind::Video; return {};
        case fourcc("smhd"): track.media_header = MediaHeaderKind::Sound; return {};
        case fourcc("nmhd"): track.media_header = MediaHeaderKind::Null; return {};
        case fourcc("hmhd"): track.media_header = MediaHeaderKind::Hint; return {};
        case fourcc("sthd"): track.media_header = MediaHeaderKind::Subtitle; return {};
        case fourcc("gmhd"): track.media_header = MediaHeaderKind::Other; return {};
        case fourcc("dinf"): return for_each_child(child, [&](const Box& entry) -> Result<void> {
            if (entry.info.type == fourcc("dref")) return parse_dref(entry);
            return unknown(entry);
          });
        case fourcc("stbl"): seen_.stbl = true; return parse_stbl(child, track);
        case fourcc("free"): case fourcc("skip"): return {};
        default: return unknown(child);
      }
    });
  }

  Result<void> parse_dref(const Box& box) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY(full_header(in));
    M4F_TRY_ASSIGN(auto count, entry_count(in, 96, "dref"));
    std::uint32_t entries = 0;
    M4F_TRY(for_each_child(box, [&](const Box& entry) -> Result<void> {
      ++entries;
      BitReader fields(entry.payload, entry.payload_bit_offset);
      M4F_TRY_ASSIGN(auto full, full_header(fields));
      // Flag 1 means "media in this file"; other references are reported, never followed.
      if ((full.flags & 1u) == 0) context_.warn(entry.payload_bit_offset, "media in another file is not read");
      return {};
    }, 8));
    if (entries != count && context_.strict()) {
      context_.warn(box.payload_bit_offset, fmt::format("dref says {} entries, holds {}", count, entries));
    }
    return {};
  }

  Result<void> parse_stbl(const Box& box, Track& track) {
    M4F_TRY(for_each_child(box, [&](const Box& child) -> Result<void> {
      switch (child.info.type) {
        case fourcc("stsd"): seen_.stsd = true; return parse_stsd(child, track);
        case fourcc("stts"): seen_.stts = true; return parse_stts(child, track);
        case fourcc("ctts"): return parse_ctts(child, track);
        case fourcc("stsc"): seen_.stsc = true; return parse_stsc(child, track);
        case fourcc("stsz"): seen_.stsz = true; return parse_stsz(child, track);
        case fourcc("stz2"): seen_.stsz = true; return parse_stz2(child, track);
        case fourcc("stco"): seen_.stco = true; return parse_chunk_offsets(child, track, 32);
        case fourcc("co64"): seen_.stco = true; return parse_chunk_offsets(child, track, 64);
        case fourcc("stss"): return parse_stss(child, track);
        // Known, not needed for demultiplexing.
        case fourcc("stsh"): case fourcc("stdp"): case fourcc("sdtp"): case fourcc("sbgp"): case fourcc("sgpd"):
        case fourcc("subs"): case fourcc("saiz"): case fourcc("saio"): case fourcc("padb"): case fourcc("cslg"):
          return {};
        default: return unknown(child);
      }
    }));
    return {};
  }

  Result<void> parse_stsd(const Box& box, Track& track) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY(full_header(in));
    M4F_TRY_ASSIGN(auto count, entry_count(in, 64, "stsd"));
    M4F_TRY(for_each_child(box, [&](const Box& entry) -> Result<void> { return parse_sample_entry(entry, track); }, 8));
    if (track.sample_entries.size() != count) {
      const std::string message = fmt::format("stsd says {} entries, holds {}", count, track.sample_entries.size());
      if (context_.strict()) return context_.error(Errc::Invalid, box.payload_bit_offset, message);
      context_.warn(box.payload_bit_offset, message);
    }
    return {};
  }

  // SampleEntry (14496-12 §8.5.2), VisualSampleEntry / AudioSampleEntry fields, then child boxes.
  Result<void> parse_sample_entry(const Box& box, Track& track) {
    SampleEntry entry;
    entry.format = box.info.type;
    BitReader in(box.payload, box.payload_bit_offset);
    in.skip(48);
    entry.data_reference_index = std::uint16_t(in.read(16));
    std::size_t fields = 8;
    if (track.handler_type == fourcc("vide")) {
      in.skip(128);
      entry.width = std::uint16_t(in.read(16));
      entry.height = std::uint16_t(in.read(16));
      fields = 8 + 70;
    } else if (track.handler_type == fourcc("soun")) {
      in.skip(64);
      entry.channel_count = std::uint16_t(in.read(16));
      entry.sample_size = std::uint16_t(in.read(16));
      in.skip(32);
      entry.sample_rate = std::uint32_t(in.read(32)) >> 16;
      fields = 8 + 20;
    }
    M4F_TRY(fields_ok(in, "sample entry"));
    const bool has_child_boxes = entry.format == fourcc("mp4s") || entry.format == fourcc("mp4v") ||
                                 entry.format == fourcc("mp4a") || track.handler_type == fourcc("vide") ||
                                 track.handler_type == fourcc("soun");
    if (has_child_boxes && box.payload.size() > fields) {
      M4F_TRY(for_each_child(box, [&](const Box& child) -> Result<void> {
        if (child.info.type == fourcc("esds")) {
          BitReader esds(child.payload, child.payload_bit_offset);
          M4F_TRY(full_header(esds));
          M4F_TRY_ASSIGN(entry.esd, od::read_es_descriptor(esds, context_));
          return {};
        }
        if (child.info.type == fourcc("avcC") || child.info.type == fourcc("hvcC") || child.info.type == fourcc("av1C")) {
          entry.codec_configuration_type = child.info.type;
          entry.codec_configuration.emplace(child.payload.begin(), child.payload.end());
        } else if (child.info.type == fourcc("btrt")) {
          BitReader rate(child.payload, child.payload_bit_offset);
          SampleEntry::BitRate bit_rate;
          bit_rate.buffer_size_db = std::uint32_t(rate.read(32));
          bit_rate.max_bitrate = std::uint32_t(rate.read(32));
          bit_rate.avg_bitrate = std::uint32_t(rate.read(32));
          M4F_TRY(fields_ok(rate, "btrt"));
          entry.bit_rate = bit_rate;
        }
        return {};
      }, fields));
    }
    if (!entry.esd && box.info.size <= kMaxKeptEntryBytes) {
      const auto start = box.payload.data() - box.info.header_size;
      entry.entry_box.assign(start, start + box.info.size);
    }
    if ((entry.format == fourcc("mp4s") || entry.format == fourcc("mp4v") || entry.format == fourcc("mp4a")) && !entry.esd) {
      const std::string message = fmt::format("'{}' sample entry without esds", box_name(entry.format));
      if (context_.strict()) return context_.error(Errc::Invalid, box.payload_bit_offset, message);
      context_.warn(box.payload_bit_offset, message);
    }
    track.sample_entries.push_back(std::move(entry));
    return {};
  }

  Result<void> parse_stts(const Box& box, Track& track) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY(full_header(in));
    M4F_TRY_ASSIGN(auto count, entry_count(in, 64, "stts"));
    auto& runs = track.samples.time_to_sample;
    runs.reserve(count);
    for (std::uint32_t i = 0; i < count; ++i) {
      SampleTable::TimeRun run;
      run.count = std::uint32_t(in.read(32));
      run.delta = std::uint32_t(in.read(32));
      if (run.count > 0) runs.push_back(run);
    }
    return fields_ok(in, "stts");
  }

  Result<void> parse_ctts(const Box& box, Track& track) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY_ASSIGN(auto full, full_header(in));
    M4F_TRY_ASSIGN(auto count, entry_count(in, 64, "ctts"));
    auto& runs = track.samples.composition_offsets;
    runs.reserve(count);
    for (std::uint32_t i = 0; i < count; ++i) {
      SampleTable::OffsetRun run;
      run.count = std::uint32_t(in.read(32));
      const auto raw = std::uint32_t(in.read(32));
      run.offset = full.version == 0 ? std::int64_t(raw) : std::int64_t(std::int32_t(raw));  // |offset| < 2^32
      if (run.count > 0) runs.push_back(run);
    }
    return fields_ok(in, "ctts");
  }

  Result<void> parse_stsc(const Box& box, Track& track) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY(full_header(in));
    M4F_TRY_ASSIGN(auto count, entry_count(in, 96, "stsc"));
    auto& runs = track.samples.sample_to_chunk;
    runs.reserve(count);
    for (std::uint32_t i = 0; i < count; ++i) {
      const std::uint64_t at = in.file_bit_offset();
      SampleTable::ChunkRun run;
      run.first_chunk = std::uint32_t(in.read(32));
      run.samples_per_chunk = std::uint32_t(in.read(32));
      run.description_index = std::uint32_t(in.read(32));
      if (run.first_chunk == 0 || (!runs.empty() && run.first_chunk <= runs.back().first_chunk)) {
        return context_.error(Errc::Invalid, at, fmt::format("entry {}: first_chunk {} does not increase from 1", i, run.first_chunk));
      }
      if (run.samples_per_chunk == 0) {
        return context_.error(Errc::Invalid, at, fmt::format("entry {}: samples_per_chunk is 0", i));
      }
      runs.push_back(run);
    }
    return fields_ok(in, "stsc");
  }

  Result<void> parse_stsz(const Box& box, Track& track) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY(full_header(in));
    const auto constant = std::uint32_t(in.read(32));
    M4F_TRY(fields_ok(in, "stsz"));
    if (constant != 0) {
      const auto count = std::uint32_t(in.read(32));
      M4F_TRY(fields_ok(in, "stsz"));
      if (count > context_.limits().max_samples_per_track) {
        return context_.error(Errc::LimitExceeded, in.file_bit_offset() - 32, fmt::format("{} samples, above the limit", count));
      }
      track.samples.constant_size = constant;
      track.samples.sample_count = count;
      return {};
    }
    M4F_TRY_ASSIGN(auto count, entry_count(in, 32, "stsz"));
    track.samples.sample_count = count;
    track.samples.sizes.resize(count);
    for (auto& size : track.samples.sizes) size = std::uint32_t(in.read(32));
    return fields_ok(in, "stsz");
  }

  Result<void> parse_stz2(const Box& box, Track& track) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY(full_header(in));
    in.skip(24);
    const auto field_size = unsigned(in.read(8));
    M4F_TRY(fields_ok(in, "stz2"));
    if (field_size != 4 && field_size != 8 && field_size != 16) {
      return context_.error(Errc::Invalid, in.file_bit_offset() - 8, fmt::format("field_size {} is not 4, 8 or 16", field_size));
    }
    M4F_TRY_ASSIGN(auto count, entry_count(in, field_size, "stz2"));
    track.samples.sample_count = count;
    track.samples.sizes.resize(count);
    for (auto& size : track.samples.sizes) size = std::uint32_t(in.read(field_size));
    return fields_ok(in, "stz2");
  }

  Result<void> parse_chunk_offsets(const Box& box, Track& track, unsigned width) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY(full_header(in));
    M4F_TRY_ASSIGN(auto count, entry_count(in, width, width == 32 ? "stco" : "co64"));
    track.samples.chunk_offsets.resize(count);
    for (auto& offset : track.samples.chunk_offsets) offset = in.read(width);
    return fields_ok(in, "chunk offsets");
  }

  Result<void> parse_stss(const Box& box, Track& track) {
    BitReader in(box.payload, box.payload_bit_offset);
    M4F_TRY(full_header(in));
    M4F_TRY_ASSIGN(auto count, entry_count(in, 32, "stss"));
    std::vector<std::uint32_t> sync(count);
    for (std::uint32_t i = 0; i < count; ++i) {
      sync[i] = std::uint32_t(in.read(32));
      if (sync[i] == 0 || (i > 0 && sync[i] <= sync[i - 1])) {
        return context_.error(Errc::Invalid, in.file_bit_offset() - 32,
                              fmt::format("entry {}: sample number {} does not increase from 1", i, sync[i]));
      }
    }
    M4F_TRY(fields_ok(in, "stss"));
    track.samples.sync_samples = std::move(sync);
    return {};
  }

  // Cross-box checks, so that the cursor never indexes outside a table.
  Result<void> check_track(const Box& box, Track& track) {
    const auto missing = [&](const char* name) {
      return context_.error(Errc::Invalid, box.payload_bit_offset, fmt::format("track has no '{}' box", name));
    };
    if (!seen_.tkhd) return missing("tkhd");
    if (!seen_.mdia) return missing("mdia");
    if (!seen_.mdhd) return missing("mdhd");
    if (!seen_.hdlr) return missing("hdlr");
    if (!seen_.minf) return missing("minf");
    if (!seen_.stbl) return missing("stbl");
    if (!seen_.stsd) return missing("stsd");
    if (!seen_.stts) return missing("stts");
    if (!seen_.stsc) return missing("stsc");
    if (!seen_.stsz) return missing("stsz");
    if (!seen_.stco) return missing("stco");
    if (movie_.track_by_id(track.track_id) != nullptr) {
      return context_.error(Errc::Invalid, box.payload_bit_offset, fmt::format("track_ID {} used twice", track.track_id));
    }
    SampleTable& table = track.samples;
    const auto mismatch = [&](std::string message) -> Result<void> {
      if (context_.strict()) return context_.error(Errc::Invalid, box.payload_bit_offset, std::move(message));
      context_.warn(box.payload_bit_offset, message + "; reading the samples all tables cover");
      return {};
    };
    std::uint64_t timed = 0;
    UInt128 ticks = 0;
    for (const auto& run : table.time_to_sample) {
      timed += run.count;
      ticks += UInt128{run.count} * run.delta;
    }
    if (ticks > UInt128(kMaxTicks)) {
      return context_.error(Errc::Invalid, box.payload_bit_offset, "the sample durations add up to more than 2^62 ticks");
    }
    if (timed != table.sample_count) {
      M4F_TRY(mismatch(fmt::format("stts covers {} samples, stsz has {}", timed, table.sample_count)));
      table.sample_count = std::uint32_t(std::min<std::uint64_t>(timed, table.sample_count));
    }
    if (!table.composition_offsets.empty()) {
      std::uint64_t offsets = 0;
      for (const auto& run : table.composition_offsets) offsets += run.count;
      if (offsets < table.sample_count) {
        M4F_TRY(mismatch(fmt::format("ctts covers {} samples of {}", offsets, table.sample_count)));
        table.sample_count = std::uint32_t(offsets);
      }
    }
    std::uint64_t chunked = 0;
    const std::uint64_t chunks = table.chunk_offsets.size();
    for (std::size_t i = 0; i < table.sample_to_chunk.size(); ++i) {
      const auto& run = table.sample_to_chunk[i];
      if (run.description_index == 0 || run.description_index > track.sample_entries.size()) {
        return context_.error(Errc::Invalid, box.payload_bit_offset,
                              fmt::format("stsc entry {} names sample description {}, stsd has {}", i,
                                          run.description_index, track.sample_entries.size()));
      }
      const std::uint64_t end =
          i + 1 < table.sample_to_chunk.size() ? std::min<std::uint64_t>(table.sample_to_chunk[i + 1].first_chunk - 1, chunks) : chunks;
      if (run.first_chunk - 1 >= end) {
        if (run.first_chunk - 1 >= chunks) break;
        continue;
      }
      chunked += (end - (run.first_chunk - 1)) * run.samples_per_chunk;
    }
    if (chunked < table.sample_count) {
      M4F_TRY(mismatch(fmt::format("the chunks hold {} samples, the track has {}", chunked, table.sample_count)));
      table.sample_count = std::uint32_t(chunked);
    }
    if (table.sync_samples && !table.sync_samples->empty() && table.sync_samples->back() > table.sample_count &&
        context_.strict()) {
      context_.warn(box.payload_bit_offset, "stss names samples past the end of the track");
    }
    return {};
  }

  struct Seen {
    bool tkhd = false, mdia = false, mdhd = false, hdlr = false, minf = false, stbl = false, stsd = false,
         stts = false, stsc = false, stsz = false, stco = false;
  };

  ParseContext& context_;
  Movie& movie_;
  Seen seen_;
  bool have_mvhd_ = false;

 public:
  bool have_mvhd() const { return have_mvhd_; }
};

}  // namespace

SampleCursor::SampleCursor(const Track& track) : table_(&track.samples) { seek(0); }

void SampleCursor::seek(std::uint32_t sample_index) {
  const SampleTable& t = *table_;
  next_ = std::min(sample_index, t.sample_count);
  time_run_ = 0;
  time_run_used_ = 0;
  dts_ = 0;
  std::uint32_t skipped = 0;
  while (time_run_ < t.time_to_sample.size() && skipped + t.time_to_sample[time_run_].count <= next_) {
    skipped += t.time_to_sample[time_run_].count;
    dts_ += std::int64_t(t.time_to_sample[time_run_].count) * t.time_to_sample[time_run_].delta;
    ++time_run_;
  }
  if (time_run_ < t.time_to_sample.size()) {
    time_run_used_ = next_ - skipped;
    dts_ += std::int64_t(time_run_used_) * t.time_to_sample[time_run_].delta;
  }
  offset_run_ = 0;
  offset_run_used_ = 0;
  skipped = 0;
  while (offset_run_ < t.composition_offsets.size() && skipped + t.composition_offsets[offset_run_].count <= next_) {
    skipped += t.composition_offsets[offset_run_].count;
    ++offset_run_;
  }
  offset_run_used_ = next_ - skipped;
  // Chunk of the sample: walk the stsc runs (their count is small), then sum sizes in the chunk.
  chunk_run_ = 0;
  std::uint64_t first_sample = 0;
  chunk_ = 0;
  in_chunk_ = 0;
  for (; chunk_run_ < t.sample_to_chunk.size(); ++chunk_run_) {
    const auto& run = t.sample_to_chunk[chunk_run_];
    const std::uint64_t run_chunks = chunk_run_ + 1 < t.sample_to_chunk.size()
                                         ? std::uint64_t(t.sample_to_chunk[chunk_run_ + 1].first_chunk) - run.first_chunk
                                         : std::uint64_t(t.chunk_offsets.size()) - (run.first_chunk - 1);
    const std::uint64_t run_samples = run_chunks * run.samples_per_chunk;
    if (next_ < first_sample + run_samples || chunk_run_ + 1 == t.sample_to_chunk.size()) {
      const std::uint64_t within = next_ - first_sample;
      chunk_ = run.first_chunk - 1 + within / run.samples_per_chunk;
      in_chunk_ = std::uint32_t(within % run.samples_per_chunk);
      break;
    }
    first_sample += run_samples;
  }
  byte_offset_ = chunk_ < t.chunk_offsets.size() ? t.chunk_offsets[chunk_] : 0;
  for (std::uint32_t i = next_ - in_chunk_; i < next_; ++i) byte_offset_ += t.size_of(i);
  sync_index_ = 0;
  if (t.sync_samples) {
    sync_index_ = std::size_t(std::lower_bound(t.sync_samples->begin(), t.sync_samples->end(), next_ + 1) -
                              t.sync_samples->begin());
  }
}

SampleInfo SampleCursor::peek() const {
  SampleCursor copy = *this;
  return copy.next();
}

SampleInfo SampleCursor::next() {
  const SampleTable& t = *table_;
  SampleInfo info;
  info.index = next_;
  info.size = t.size_of(next_);
  info.offset = byte_offset_;
  info.dts = dts_;
  info.duration = time_run_ < t.time_to_sample.size() ? t.time_to_sample[time_run_].delta : 0;
  info.cts = dts_ + (offset_run_ < t.composition_offsets.size() ? t.composition_offsets[offset_run_].offset : 0);
  info.description_index = chunk_run_ < t.sample_to_chunk.size() ? t.sample_to_chunk[chunk_run_].description_index : 1;
  if (t.sync_samples) {
    info.sync = sync_index_ < t.sync_samples->size() && (*t.sync_samples)[sync_index_] == next_ + 1;
    if (info.sync) ++sync_index_;
  }
  // Advance every run.
  ++next_;
  dts_ += info.duration;
  if (time_run_ < t.time_to_sample.size() && ++time_run_used_ == t.time_to_sample[time_run_].count) {
    ++time_run_;
    time_run_used_ = 0;
  }
  if (offset_run_ < t.composition_offsets.size() && ++offset_run_used_ == t.composition_offsets[offset_run_].count) {
    ++offset_run_;
    offset_run_used_ = 0;
  }
  byte_offset_ += info.size;
  if (chunk_run_ < t.sample_to_chunk.size() && ++in_chunk_ == t.sample_to_chunk[chunk_run_].samples_per_chunk) {
    in_chunk_ = 0;
    ++chunk_;
    if (chunk_run_ + 1 < t.sample_to_chunk.size() && chunk_ + 1 >= t.sample_to_chunk[chunk_run_ + 1].first_chunk) ++chunk_run_;
    byte_offset_ = chunk_ < t.chunk_offsets.size() ? t.chunk_offsets[chunk_] : 0;
  }
  return info;
}

Result<Mp4Reader> Mp4Reader::open(std::shared_ptr<ByteSource> source, Limits limits, Strictness strictness) {
  Mp4Reader reader;
  reader.source_ = std::move(source);
  reader.limits_ = limits;
  ParseContext context(limits, strictness, reader.source_->name());
  Movie& movie = reader.movie_;
  const std::uint64_t file_size = reader.source_->size();
  std::uint64_t offset = 0;
  bool have_moov = false;
  bool have_mvhd = false;
  std::uint64_t moov_offset = 0;
  while (offset < file_size) {
    std::array<std::uint8_t, 32> head{};
    const std::uint64_t head_size = std::min<std::uint64_t>(head.size(), file_size - offset);
    M4F_TRY(reader.source_->read_at(offset, std::span(head).first(head_size)));
    BitReader in(std::span<const std::uint8_t>(head).first(head_size), offset * 8);
    // The header is parsed from its first bytes; the payload size is checked against the file.
    std::uint64_t size = in.read(32);
    const auto type = std::uint32_t(in.read(32));
    std::uint32_t header = 8;
    if (in.failed()) {
      return context.error(Errc::Truncated, offset * 8, fmt::format("{} bytes at the end of the file, too few for a box header", file_size - offset));
    }
    ScopedPath path(context, box_name(type));
    if (size == 1) {
      size = in.read(64);
      header = 16;
      if (in.failed()) return context.error(Errc::Truncated, offset * 8, fmt::format("box '{}': no room for its 64-bit size", box_name(type)));
    } else if (size == 0) {
      size = file_size - offset;
    }
    if (size < header) {
      return context.error(Errc::Invalid, offset * 8, fmt::format("box '{}' has size {}, smaller than its {}-byte header", box_name(type), size, header));
    }
    if (size > file_size - offset) {
      return context.error(Errc::Truncated, offset * 8,
                           fmt::format("box '{}' of {} bytes runs past the end of the file ({} bytes left)", box_name(type), size,
                                       file_size - offset));
    }
    if (movie.top_level_boxes.size() < kMaxRecordedTopLevelBoxes) movie.top_level_boxes.push_back(BoxInfo{type, offset, size, header});
    if (type == fourcc("moov")) {
      if (have_moov) return context.error(Errc::Invalid, offset * 8, "a second moov box");
      if (size > limits.max_header_bytes) {
        return context.error(Errc::LimitExceeded, offset * 8,
                             fmt::format("moov of {} bytes is larger than the limit of {}", size, limits.max_header_bytes));
      }
      std::vector<std::uint8_t> bytes(size);
      M4F_TRY(reader.source_->read_at(offset, bytes));
      BitReader whole(bytes, offset * 8);
      M4F_TRY_ASSIGN(auto moov, read_box(whole, context, true, size));
      MoovParser parser(context, movie);
      M4F_TRY(parser.parse_moov(moov));
      have_mvhd = parser.have_mvhd();
      have_moov = true;
      moov_offset = offset;
    } else if (type == fourcc("ftyp")) {
      if (size > 4096) return context.error(Errc::LimitExceeded, offset * 8, "ftyp larger than 4096 bytes");
      std::vector<std::uint8_t> bytes(size - header);
      M4F_TRY(reader.source_->read_at(offset + header, bytes));
      BitReader fields(bytes, (offset + header) * 8);
      FileType file_type;
      file_type.major_brand = std::uint32_t(fields.read(32));
      file_type.minor_version = std::uint32_t(fields.read(32));
      if (fields.failed()) return context.error(Errc::Truncated, (offset + header) * 8, "ftyp shorter than 8 bytes");
      while (fields.bits_left() >= 32) file_type.compatible_brands.push_back(std::uint32_t(fields.read(32)));
      movie.file_type = std::move(file_type);
    } else if (type == fourcc("moof") || type == fourcc("mfra") || type == fourcc("sidx")) {
      movie.fragmented = true;
    } else if (type != fourcc("mdat") && type != fourcc("free") && type != fourcc("skip") && type != fourcc("wide") &&
               type != fourcc("udta") && type != fourcc("meta") && type != fourcc("pdin") && type != fourcc("uuid") &&
               context.strict()) {
      context.warn(offset * 8, fmt::format("unknown top-level box '{}' ({} bytes) skipped", box_name(type), size));
    }
    offset += size;
  }
  if (!have_moov) return context.error(Errc::Invalid, file_size * 8, "no moov box before the end of the file");
  if (!have_mvhd) return context.error(Errc::Invalid, moov_offset * 8, "moov has no mvhd box");
  if (movie.fragmented) {
    context.warn(Error::kNoOffset, "movie fragments are not read: only the samples described in moov are used");
  }
  reader.warnings_ = context.take_warnings();
  return reader;
}

Result<Mp4Reader> Mp4Reader::open_file(const std::string& path, Limits limits, Strictness strictness) {
  M4F_TRY_ASSIGN(auto source, open_file_source(path));
  return open(std::move(source), limits, strictness);
}

Result<void> Mp4Reader::read_sample(const Track& track, const SampleInfo& sample, std::vector<std::uint8_t>& out) const {
  const auto fail = [&](Errc code, std::string message) {
    Error error = make_error(code, std::move(message), sample.offset * 8,
                             fmt::format("track {} sample {}", track.track_id, sample.index + 1));
    error.file = source_->name();
    return error;
  };
  if (sample.size > limits_.max_access_unit_bytes) {
    return fail(Errc::LimitExceeded, fmt::format("sample of {} bytes is larger than the limit of {}", sample.size,
                                                 limits_.max_access_unit_bytes));
  }
  if (!range_fits(sample.offset, sample.size, source_->size())) {
    return fail(Errc::Truncated, fmt::format("sample of {} bytes at byte {} runs past the end of the file ({} bytes)", sample.size,
                                             sample.offset, source_->size()));
  }
  out.resize(sample.size);
  auto read = source_->read_at(sample.offset, out);
  if (!read) return fail(read.error().code, read.error().message);
  return {};
}

std::optional<std::uint32_t> resolve_es_id_ref(const Track& od_track, std::uint16_t ref_index) {
  const TrackReference* mpod = od_track.reference(fourcc("mpod"));
  if (mpod == nullptr || ref_index == 0 || ref_index > mpod->track_ids.size()) return std::nullopt;
  return mpod->track_ids[ref_index - 1];
}

}  // namespace m4f::systems::mp4
