#include "visual/fba/fba_decoder.hpp"

#include <algorithm>
#include <limits>
#include <tuple>

#include <fmt/format.h>

#include "systems/core/bit_reader.hpp"
#include "visual/fba/arith_coder.hpp"

namespace m4f::visual::fba {

using systems::BitReader;
using systems::Errc;
using systems::Error;
using systems::Result;

namespace {

constexpr std::array<const char*, kSubFieldCount> kSubFieldNames = {
    "viseme_select1", "viseme_select2", "viseme_blend", "expression_select1",
    "expression_intensity1", "expression_select2", "expression_intensity2"};

// What the last intra plane set up for the planes that follow it.
struct Coding {
  bool ready = false;
  unsigned fap_quant = 0;
  std::array<FapMaskType, kGroupCount> mask_types{};
  std::array<bool, kFapCount> coded{};
  bool gender = false;
  std::array<bool, 4> new_minmax{};
  std::array<std::int32_t, kFapCount> p_lo{}, p_hi{};  // inter alphabets of q differences
  std::array<AdaptiveModel, kFapCount> p_models;
  std::array<AdaptiveModel, kSubFieldCount> sub_models;
  std::array<std::int64_t, kFapCount> prev{};  // reconstructed values
  std::array<int, kSubFieldCount> sub_prev{};     // sub-field q values
};

// A decoded plane, applied to the state by commit() only once it decoded whole.
struct Plane {
  FbaPlaneInfo info;
  std::array<std::int32_t, kFapCount> p_lo{}, p_hi{};
  std::array<std::int64_t, kFapCount> values{};
  std::array<int, kSubFieldCount> sub_q{};
  std::array<std::uint32_t, kFapCount> symbols{};
  std::array<std::uint32_t, kSubFieldCount> sub_symbols{};
  bool viseme_def = false, init_face = false, expression_def = false;
  std::uint64_t end = 0;
  std::vector<systems::Warning> warnings;
};

enum class Mode : std::uint8_t { Top, Planes, Resync };
enum class Step : std::uint8_t { Frame, Progress, NeedMore, End };

bool is_prefix(std::span<const std::uint8_t> data, std::size_t at) {
  return at + 3 <= data.size() && data[at] == 0 && data[at + 1] == 0 && data[at + 2] == 1;
}

std::size_t find_prefix(std::span<const std::uint8_t> data, std::size_t from) {
  for (std::size_t i = from; i + 3 <= data.size(); ++i) {
    if (is_prefix(data, i)) return i;
  }
  return data.size();
}

unsigned bit_at(std::span<const std::uint8_t> data, std::uint64_t at) { return (data[at >> 3] >> (7 - (at & 7))) & 1u; }

// next_start_code() from an unaligned position: a 0, then 1s to the byte boundary.
bool is_stuffing_to_boundary(std::span<const std::uint8_t> data, std::uint64_t pos) {
  if (bit_at(data, pos) != 0) return false;
  for (std::uint64_t at = pos + 1; (at & 7) != 0; ++at) {
    if (bit_at(data, at) != 1) return false;
  }
  return true;
}

}  // namespace

struct FbaDecoder::State {
  explicit State(FbaDecoderOptions opts)
      : options(std::move(opts)), context(options.limits, options.strictness, options.file),
        rate(options.default_frame_rate) {}

  FbaDecoderOptions options;
  systems::ParseContext context;
  FbaStreamInfo info;
  Mode mode = Mode::Top;
  Coding coding;

  // The values the bitstream set, for Retained and Interpolated FAPs.
  FapFrame last;
  std::array<bool, kFapCount> ever_set{};
  double rate;
  bool rate_known = false;
  double time = 0;
  std::uint64_t number = 0;
  double origin_time = 0;
  std::uint64_t origin_number = 0;
  std::uint64_t planes = 0;
  std::optional<double> next_time;  // the CTS of the AU being decoded, for its first plane
  std::optional<std::uint64_t> access_unit;

  // Raw input.
  std::vector<std::uint8_t> buffer;
  std::uint64_t pos = 0;       // bit position in buffer
  std::uint64_t base = 0;      // file bit offset of buffer[0]
  bool input_ended = false;
  bool ended = false;

  std::string plane_path() const {
    return access_unit ? fmt::format("AU {}/plane[{}]", *access_unit, planes) : fmt::format("plane[{}]", planes);
  }
  Error error(Errc code, std::uint64_t file_bit, std::string message, const std::string& path) {
    Error e = context.error(code, file_bit, std::move(message));
    e.context = path;
    return e;
  }
  void warn(std::uint64_t file_bit, std::string message, const std::string& path, std::vector<systems::Warning>* into = nullptr) {
    systems::Warning w{path, file_bit, std::move(message), 0, 0};
    if (into != nullptr) into->push_back(std::move(w));
    else {
      context.push(path);
      context.warn(file_bit, w.message);
      context.pop();
    }
  }

  Result<Step> step(std::span<const std::uint8_t> data, std::uint64_t& at, bool at_end, std::uint64_t base_bits, FbaFrame& frame);
  Result<Step> top_step(std::span<const std::uint8_t> data, std::uint64_t& at, bool at_end, std::uint64_t base_bits);
  Result<Step> plane_step(std::span<const std::uint8_t> data, std::uint64_t& at, bool at_end, std::uint64_t base_bits, FbaFrame& frame);
  Result<Plane> decode_plane(std::span<const std::uint8_t> data, std::uint64_t boundary, std::uint64_t start, bool start_code,
                             bool at_end, std::uint64_t base_bits) const;
  void commit(Plane& plane, FbaFrame& frame);
};

Result<Step> FbaDecoder::State::step(std::span<const std::uint8_t> data, std::uint64_t& at, bool at_end, std::uint64_t base_bits,
                                     FbaFrame& frame) {
  if (mode == Mode::Resync) {
    // After a plane that could not be decoded: the next byte-aligned start code.
    const std::size_t found = find_prefix(data, std::size_t((at + 7) / 8));
    if (found == data.size()) {
      if (at_end) {
        at = std::uint64_t{data.size()} * 8;
        return Step::End;
      }
      // Keep the last two bytes: they may begin a start code.
      at = std::max<std::uint64_t>(at, std::uint64_t{data.size() >= 2 ? data.size() - 2 : 0} * 8);
      return Step::NeedMore;
    }
    at = std::uint64_t{found} * 8;
    mode = Mode::Top;
    return Step::Progress;
  }
  return mode == Mode::Top ? top_step(data, at, at_end, base_bits) : plane_step(data, at, at_end, base_bits, frame);
}

// visual_object_sequence, user_data, visual_object and the start of fba_object (§2, §4).
Result<Step> FbaDecoder::State::top_step(std::span<const std::uint8_t> data, std::uint64_t& at, bool at_end,
                                         std::uint64_t base_bits) {
  const std::size_t from = std::size_t((at + 7) / 8);
  const std::size_t found = find_prefix(data, from);
  if (found + 4 > data.size()) {
    if (!at_end) return Step::NeedMore;
    if (std::any_of(data.begin() + std::ptrdiff_t(std::min(from, data.size())), data.end(), [](std::uint8_t b) { return b != 0; })) {
      if (context.strict()) return error(Errc::Invalid, base_bits + from * 8, "bytes after the last start code", "stream");
      warn(base_bits + from * 8, "bytes after the last start code ignored", "stream");
    }
    at = data.size() * 8;
    return Step::End;
  }
  if (std::any_of(data.begin() + std::ptrdiff_t(from), data.begin() + std::ptrdiff_t(found), [](std::uint8_t b) { return b != 0; })) {
    if (context.strict()) return error(Errc::Invalid, base_bits + from * 8, "bytes before a start code", "stream");
    warn(base_bits + from * 8, fmt::format("{} bytes before a start code skipped", found - from), "stream");
  }
  const std::uint8_t code = data[found + 3];
  const std::uint64_t code_bit = base_bits + found * 8;
  const std::size_t after = found + 4;
  switch (code) {
    case kVisualObjectSequenceStart:
      if (after + 1 > data.size()) {
        if (!at_end) return Step::NeedMore;
        return error(Errc::Truncated, base_bits + data.size() * 8, "the stream ends inside profile_and_level_indication", "visual_object_sequence");
      }
      info.profile_and_level = data[after];
      info.sequence_end = false;
      at = (after + 1) * 8;
      return Step::Progress;
    case kVisualObjectSequenceEnd:
      info.sequence_end = true;
      info.fba_object = false;
      at = after * 8;
      return Step::Progress;
    case kUserDataStart: {
      const std::size_t next = find_prefix(data, after);
      if (next == data.size() && !at_end) return Step::NeedMore;
      at = std::min(next, data.size()) * 8;
      return Step::Progress;
    }
    case kVisualObjectStart: {
      if (after + 3 > data.size() && !at_end) return Step::NeedMore;
      const std::string path = "visual_object";
      BitReader in(data, base_bits);
      in.seek(after * 8);
      if (in.read_bit()) {
        const auto verid = std::uint8_t(in.read(4));
        const auto priority = std::uint8_t(in.read(3));
        if (!in.failed() && verid == 0) return error(Errc::Invalid, in.file_bit_offset() - 7, "visual_object_verid 0 is not allowed", path);
        if (!in.failed() && priority == 0) warn(in.file_bit_offset() - 3, "visual_object_priority 0 is reserved", path);
        info.visual_object_verid = verid;
        info.visual_object_priority = priority;
      }
      const auto type = unsigned(in.read(4));
      if (in.failed()) return error(Errc::Truncated, base_bits + data.size() * 8, "the stream ends inside the visual object header", path);
      if (type != kFbaVisualObjectType) {
        return error(Errc::Unsupported, in.file_bit_offset() - 4,
                     fmt::format("visual_object_type {} is not an FBA object (0100)", type), path);
      }
      // next_start_code(): a 0 and 1s up to the byte boundary.
      if (!in.aligned()) {
        if (!is_stuffing_to_boundary(data, in.position())) {
          if (context.strict()) return error(Errc::Invalid, in.file_bit_offset(), "next_start_code() stuffing is not 0 then 1s", path);
          warn(in.file_bit_offset(), "next_start_code() stuffing is not 0 then 1s", path);
        }
        in.align();
      }
      info.visual_object = true;
      at = in.position();
      return Step::Progress;
    }
    case kLegacyFbaObjectStart:
    case kLegacyFbaObjectPlaneStart:
      if (!context.permissive()) {
        return error(Errc::Unsupported, code_bit,
                     fmt::format("legacy start code 0x000001{:02X} of pre-standard FBA streams (read in Permissive mode only)", code),
                     "stream");
      }
      [[fallthrough]];
    case kFbaObjectStart:
    case kFbaObjectPlaneStart:
      if (code == kFbaObjectStart || code == kLegacyFbaObjectStart) {
        info.fba_object = true;
        at = after * 8;
      } else {
        at = found * 8;  // the plane reads its own start code
      }
      mode = Mode::Planes;
      return Step::Progress;
    default:
      return error(Errc::Unsupported, code_bit, fmt::format("start code 0x000001{:02X} is not part of an FBA stream", code), "stream");
  }
}

Result<Step> FbaDecoder::State::plane_step(std::span<const std::uint8_t> data, std::uint64_t& at, bool at_end,
                                           std::uint64_t base_bits, FbaFrame& frame) {
  const std::uint64_t size_bits = std::uint64_t{data.size()} * 8;
  if (at >= size_bits) return at_end ? Step::End : Step::NeedMore;
  // Is there a start code at the next byte-aligned position, after next_start_code() stuffing?
  // (§3: the plane start code is optional; decision F16 accepts it without the stuffing byte.)
  std::array<std::uint64_t, 2> candidates{};
  int count = 0;
  if ((at & 7) == 0) {
    if (data[at / 8] == kStuffingByte) candidates[count++] = at + 8;
    candidates[count++] = at;
  } else if (is_stuffing_to_boundary(data, at)) {
    candidates[count++] = (at + 7) & ~std::uint64_t{7};
  }
  for (int i = 0; i < count; ++i) {
    const std::size_t byte = std::size_t(candidates[i] / 8);
    if (byte + 4 > data.size()) {
      if (!at_end) return Step::NeedMore;
      const bool start_code_begun = byte < data.size() && data[byte] == 0 && (byte + 1 >= data.size() || data[byte + 1] == 0) &&
                                    (byte + 2 >= data.size() || data[byte + 2] == 1);
      if (start_code_begun && !access_unit) {
        return error(Errc::Truncated, base_bits + size_bits, "the data end inside a start code", plane_path());
      }
      continue;
    }
    if (!is_prefix(data, byte)) continue;
    const std::uint8_t code = data[byte + 3];
    const bool plane_code = code == kFbaObjectPlaneStart || (code == kLegacyFbaObjectPlaneStart && context.permissive());
    if (!plane_code) {
      at = candidates[i];
      mode = Mode::Top;
      return Step::Progress;
    }
    count = -1 - i;  // the plane starts with its start code at candidates[i]
    break;
  }
  const bool start_code = count < 0;
  const std::uint64_t start = start_code ? candidates[std::size_t(-1 - count)] : at;
  if (!start_code && at_end) {
    // The end of an AU: nothing, or next_start_code() stuffing, or zero padding.
    const std::uint64_t rest = size_bits - at;
    const bool stuffing = (at & 7) != 0 ? rest < 8 && is_stuffing_to_boundary(data, at) : rest == 8 && data[at / 8] == kStuffingByte;
    bool zeros = rest < 8;
    for (std::uint64_t b = at; zeros && b < size_bits; ++b) zeros = bit_at(data, b) == 0;
    if (stuffing || zeros) {
      if (zeros && !stuffing && context.strict()) warn(base_bits + at, "zero bits, not next_start_code() stuffing, end the data", plane_path());
      at = size_bits;
      return Step::End;
    }
  }
  const std::uint64_t first = start + (start_code ? 32 : 0);
  if (first >= size_bits) {
    if (!at_end) return Step::NeedMore;
    return error(Errc::Truncated, base_bits + size_bits, "the data end after a plane start code", plane_path());
  }
  if (bit_at(data, first) == 0 && !coding.ready) {
    // An inter plane needs the masks and models of an intra plane (§13.1).
    if (context.strict()) return error(Errc::Invalid, base_bits + first, "an inter plane before the first intra plane", plane_path());
    warn(base_bits + first, "inter plane before an intra plane dropped", plane_path());
    mode = Mode::Resync;
    at = first + 1;
    return Step::Progress;
  }
  if (planes >= options.limits.max_frames) {
    return error(Errc::LimitExceeded, base_bits + start, fmt::format("more than {} planes", options.limits.max_frames), plane_path());
  }
  auto plane = decode_plane(data, at, start, start_code, at_end, base_bits);
  if (!plane) {
    if (plane.error().code == Errc::Truncated && !at_end) return Step::NeedMore;
    coding.ready = false;  // the next plane must be intra
    mode = Mode::Resync;
    at = first;
    return std::move(plane).error();
  }
  at = plane->end;
  commit(*plane, frame);
  return Step::Frame;
}

Result<Plane> FbaDecoder::State::decode_plane(std::span<const std::uint8_t> data, std::uint64_t boundary, std::uint64_t start,
                                              bool start_code, bool at_end, std::uint64_t base_bits) const {
  Plane plane;
  FbaPlaneInfo& p = plane.info;
  const std::string path = plane_path();
  BitReader in(data, base_bits);
  in.seek(start + (start_code ? 32 : 0));
  p.start_code = start_code;
  p.bit_offset = base_bits + boundary;
  const std::uint64_t end_bit = base_bits + std::uint64_t{data.size()} * 8;
  auto truncated = [&](std::string_view where) {
    Error e = context.error(Errc::Truncated, end_bit, fmt::format("the data end inside {}", where));
    e.context = path;
    return e;
  };
  auto fail = [&](Errc code, std::uint64_t file_bit, std::string message, const std::string& where) {
    Error e = context.error(code, file_bit, std::move(message));
    e.context = where.empty() ? path : path + "/" + where;
    return e;
  };
  auto marker = [&](const std::string& where) -> Result<void> {
    const std::uint64_t bit = in.file_bit_offset();
    if (in.read_bit() || in.failed()) return {};
    if (context.strict()) return fail(Errc::Invalid, bit, "marker_bit is 0", where);
    plane.warnings.push_back({path + "/" + where, bit, "marker_bit is 0", 0, 0});
    return {};
  };

  // Header (§4).
  p.intra = in.read_bit();
  const std::uint64_t mask_bit = in.file_bit_offset();
  const auto object_mask = unsigned(in.read(2));
  if (in.failed()) return truncated("the plane header");
  if (object_mask == 0) return fail(Errc::Invalid, mask_bit, "fba_object_mask 00: neither FAP nor BAP data", "header");
  if ((object_mask & 2) != 0) return fail(Errc::Unsupported, mask_bit, "BAP data (fba_object_mask 1x)", "header");
  if (p.intra) {
    if (in.read_bit()) {
      FbaFrameRate sent;
      sent.integer = std::uint8_t(in.read(8));
      sent.sixteenths = std::uint8_t(in.read(4));
      sent.drop = in.read_bit();
      if (!in.failed() && sent.integer == 0 && sent.sixteenths == 0) {
        return fail(Errc::Invalid, in.file_bit_offset() - 13, "frame_rate 0", "header");
      }
      p.frame_rate = sent;
    }
    if (in.read_bit()) {
      FbaTimeCode code;
      code.hours = std::uint8_t(in.read(5));
      code.minutes = std::uint8_t(in.read(6));
      M4F_TRY(marker("header/time_code"));
      code.seconds = std::uint8_t(in.read(6));
      p.time_code = code;
    }
  }
  if (in.read_bit()) {
    // number_of_frames_to_skip: 4-bit chunks, another follows a 1111 (§4).
    for (;;) {
      const auto chunk = unsigned(in.read(4));
      if (in.failed()) break;
      p.skipped_frames += chunk;
      if (chunk != 15) break;
      if (p.skipped_frames > options.limits.max_frames) {
        return fail(Errc::LimitExceeded, in.file_bit_offset(), "number_of_frames_to_skip is larger than Limits::max_frames", "header");
      }
    }
  }
  if (in.failed()) return truncated("the plane header");

  // Intra FAP header (§5, §6).
  const Coding& c = coding;
  unsigned fap_quant = c.fap_quant;
  std::array<bool, kFapCount> coded = c.coded;
  std::array<std::int32_t, kFapCount> i_lo{}, i_hi{};
  if (p.intra) {
    fap_quant = unsigned(in.read(5));
    coded = {};
    for (int g = 0; g < kGroupCount; ++g) {
      const FapGroupInfo& group = kFapGroups[std::size_t(g)];
      M4F_TRY(marker(fmt::format("group {}", g + 1)));
      const auto type = FapMaskType(in.read(2));
      p.mask_types[std::size_t(g)] = type;
      for (int f = group.first_fap; f <= group.last_fap; ++f) {
        const bool bit = type == FapMaskType::All || ((type == FapMaskType::Retain || type == FapMaskType::Interpolate) && in.read_bit());
        coded[std::size_t(f - 1)] = bit;
      }
      if (in.failed()) return truncated(fmt::format("the mask of group {}", g + 1));
    }
    p.suggested_gender = in.read_bit();
    const std::uint64_t type_bit = in.file_bit_offset();
    const auto coding_type = unsigned(in.read(kFbaObjectCodingTypeBits));
    if (in.failed()) return truncated("the intra plane header");
    if (coding_type == 1) return fail(Errc::Unsupported, type_bit, "FBA segment (DCT) mode", "header");
    if (coding_type != 0) return fail(Errc::Unsupported, type_bit, fmt::format("fba_object_coding_type {}", coding_type), "header");
    for (auto& flag : p.new_minmax) flag = in.read_bit();
    std::array<std::array<int, kFapCount>, 4> bounds{};
    for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
      const FapInfo& fap = *fap_info(f);
      bounds[0][std::size_t(f - 1)] = fap.i_max;
      bounds[1][std::size_t(f - 1)] = -fap.i_min;
      bounds[2][std::size_t(f - 1)] = fap.p_max;
      bounds[3][std::size_t(f - 1)] = -fap.p_min;
    }
    static constexpr std::array<const char*, 4> kListNames = {"i_max", "i_min", "p_max", "p_min"};
    for (std::size_t list = 0; list < 4; ++list) {
      if (!p.new_minmax[list]) continue;
      for (int g = 1; g < kGroupCount; ++g) {  // group 1 has no bounds
        const FapGroupInfo& group = kFapGroups[std::size_t(g)];
        for (int f = group.first_fap; f <= group.last_fap; ++f) {
          if ((f - group.first_fap) % 4 == 0) M4F_TRY(marker(fmt::format("new_minmax/{}/group {}", kListNames[list], g + 1)));
          if (coded[std::size_t(f - 1)]) bounds[list][std::size_t(f - 1)] = int(in.read(kNewMinmaxBits)) * kRangeDelta;
        }
      }
    }
    if (in.failed()) return truncated("new_minmax");
    for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
      const auto i = std::size_t(f - 1);
      i_hi[i] = alphabet_bound(bounds[0][i], fap_quant);
      i_lo[i] = -alphabet_bound(bounds[1][i], fap_quant);
      plane.p_hi[i] = alphabet_bound(bounds[2][i], fap_quant);
      plane.p_lo[i] = -alphabet_bound(bounds[3][i], fap_quant);
    }
  } else {
    p.mask_types = c.mask_types;
    p.suggested_gender = c.gender;
    p.new_minmax = {};
  }
  p.fap_quant = fap_quant;
  p.coded = coded;

  // One arithmetic segment: reset, symbols, then the rewind of §10.
  bool unchecked_tail = false;
  auto end_segment = [&](const ArithDecoder& decoder, const char* what) -> Result<void> {
    const ArithDecoder::End end = decoder.finish();
    // A segment's last bits decide its last symbols: with more data to come, a segment that
    // read past the end waits for it. An AU may end right after its last segment; a raw stream
    // that does so may have been cut inside it, which the plane's end checks.
    if (end.past_end || (end.read_past_end && !at_end)) return truncated(what);
    if (end.read_past_end && !access_unit) unchecked_tail = true;
    if (end.missing_stuffing) {
      return fail(Errc::Invalid, base_bits + *end.missing_stuffing, "a 0 where the stuffing 1 after 22 zeros is due", what);
    }
    in.seek(end.position);
    return {};
  };
  auto sub_field = [&](ArithDecoder& decoder, int field) -> std::pair<std::uint32_t, int> {
    const int max = subfield_max(field, fap_quant);
    if (p.intra) {
      const std::uint32_t s = decoder.decode(UniformModel(std::uint32_t(max) + 1));
      return {s, int(s)};
    }
    const std::uint32_t s = decoder.decode(c.sub_models[std::size_t(field)]);
    return {s, c.sub_prev[std::size_t(field)] + int(s) - max};
  };
  auto check_sub_fields = [&](int first, int final, std::uint64_t at, const char* where) -> Result<void> {
    for (int field = first; field <= final; ++field) {
      const int q = plane.sub_q[std::size_t(field)];
      const int max = subfield_max(field, fap_quant);
      if (q < 0 || q > max) {
        return fail(Errc::Invalid, at, fmt::format("{} {} is outside 0..{}", kSubFieldNames[std::size_t(field)], q, max), where);
      }
    }
    return {};
  };
  // FAP 1 and FAP 2 (§8, §8.1).
  if (coded[0]) {
    const std::uint64_t at = in.file_bit_offset();
    ArithDecoder decoder(data, in.position());
    for (int field = 0; field < 3; ++field) std::tie(plane.sub_symbols[std::size_t(field)], plane.sub_q[std::size_t(field)]) = sub_field(decoder, field);
    M4F_TRY(end_segment(decoder, "FAP 1 viseme"));
    M4F_TRY(check_sub_fields(0, 2, at, "FAP 1 viseme"));
    plane.viseme_def = in.read_bit();
  }
  if (coded[1]) {
    const std::uint64_t at = in.file_bit_offset();
    ArithDecoder decoder(data, in.position());
    for (int field = 3; field < 7; ++field) std::tie(plane.sub_symbols[std::size_t(field)], plane.sub_q[std::size_t(field)]) = sub_field(decoder, field);
    M4F_TRY(end_segment(decoder, "FAP 2 expression"));
    M4F_TRY(check_sub_fields(3, 6, at, "FAP 2 expression"));
    plane.init_face = in.read_bit();
    plane.expression_def = in.read_bit();
  }
  if (in.failed()) return truncated("FAP 1 / FAP 2");

  // FAPs 3..68: one segment, even when empty (§8).
  const std::uint64_t low_at = in.file_bit_offset();
  ArithDecoder decoder(data, in.position());
  for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
    const auto i = std::size_t(f - 1);
    if (!coded[i]) continue;
    const std::int64_t step = fap_step(f, fap_quant);
    std::int64_t value = 0;
    if (p.intra) {
      const std::uint32_t s = decoder.decode(UniformModel(std::uint32_t(i_hi[i] - i_lo[i] + 1)));
      const std::int64_t q = std::int64_t{s} + i_lo[i];
      value = step != 0 ? q * step : q;
    } else {
      const std::uint32_t s = decoder.decode(c.p_models[i]);
      plane.symbols[i] = s;
      const std::int64_t d = std::int64_t{s} + c.p_lo[i];
      value = c.prev[i] + (step != 0 ? d * step : d);
    }
    plane.values[i] = value;
  }
  M4F_TRY(end_segment(decoder, "low-level FAPs"));
  for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
    const auto i = std::size_t(f - 1);
    if (coded[i] && (plane.values[i] > std::numeric_limits<std::int32_t>::max() || plane.values[i] <= std::numeric_limits<std::int32_t>::min())) {
      return fail(Errc::Invalid, low_at, fmt::format("FAP {} {}: the value {} leaves the 32-bit range", f, fap_info(f)->name, plane.values[i]),
                  "low-level FAPs");
    }
  }
  plane.end = in.position();
  p.bits = base_bits + plane.end - p.bit_offset;
  if (unchecked_tail) {
    // The raw stream ends without the start code after this plane (decision F26): zeros read
    // past a cut can decode as symbols, so only a plane that ends in exactly its
    // next_start_code() stuffing is kept, with a warning, and not in Strict mode.
    const std::uint64_t size_bits = std::uint64_t{data.size()} * 8;
    const bool stuffing_to_end = (plane.end & 7) == 0 ? size_bits == plane.end + 8 && data[plane.end / 8] == kStuffingByte
                                                      : size_bits == ((plane.end + 7) & ~std::uint64_t{7}) && is_stuffing_to_boundary(data, plane.end);
    if (!stuffing_to_end || context.strict()) return truncated("low-level FAPs (the stream ends without a start code after the plane)");
    plane.warnings.push_back({path, end_bit, "the stream ends without a start code after this plane: its last symbols are unchecked", 0, 0});
  }
  return plane;
}

void FbaDecoder::State::commit(Plane& plane, FbaFrame& frame) {
  const FbaPlaneInfo& p = plane.info;
  Coding& c = coding;
  if (p.intra) {
    c.ready = true;
    c.fap_quant = p.fap_quant;
    c.mask_types = p.mask_types;
    c.coded = p.coded;
    c.gender = p.suggested_gender;
    c.new_minmax = p.new_minmax;
    c.p_lo = plane.p_lo;
    c.p_hi = plane.p_hi;
    for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
      const auto i = std::size_t(f - 1);
      if (c.coded[i]) c.p_models[i].reset(std::uint32_t(c.p_hi[i] - c.p_lo[i] + 1));
    }
    for (int field = 0; field < kSubFieldCount; ++field) c.sub_models[std::size_t(field)].reset(std::uint32_t(2 * subfield_max(field, p.fap_quant) + 1));
  } else {
    for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
      const auto i = std::size_t(f - 1);
      if (c.coded[i]) c.p_models[i].update(plane.symbols[i]);
    }
    for (int field = 0; field < kSubFieldCount; ++field) {
      if (c.coded[field < 3 ? 0 : 1]) c.sub_models[std::size_t(field)].update(plane.sub_symbols[std::size_t(field)]);
    }
  }
  for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
    const auto i = std::size_t(f - 1);
    if (c.coded[i]) c.prev[i] = plane.values[i];
  }
  for (int field = 0; field < kSubFieldCount; ++field) {
    if (c.coded[field < 3 ? 0 : 1]) c.sub_prev[std::size_t(field)] = plane.sub_q[std::size_t(field)];
  }
  for (auto& w : plane.warnings) {
    context.push(w.context);
    context.warn(w.bit_offset, w.message);
    context.pop();
  }

  // Timing (§11; decision F21 for skip_frames). Times count from the plane where the rate
  // last changed, so they do not drift.
  const double previous_rate = rate;
  if (p.frame_rate) {
    rate = p.frame_rate->value();
    rate_known = true;
  } else if (p.intra && !rate_known && planes == 0) {
    warn(p.bit_offset, fmt::format("no frame rate in the first intra plane: {} Hz assumed", rate), plane_path());
  }
  if (planes == 0 || rate != previous_rate) {
    origin_time = planes == 0 ? 0 : time;
    origin_number = planes == 0 ? 0 : number;
  }
  number = planes == 0 ? p.skipped_frames : number + 1 + std::uint64_t{p.skipped_frames};
  time = origin_time + double(number - origin_number) / rate;
  if (next_time) {
    // An AU's time is the track's.
    time = origin_time = *next_time;
    origin_number = number;
    next_time.reset();
  }
  ++planes;

  // The frame: Set where coded, otherwise as the group's mask type says (fap-semantics.md §7).
  FapFrame out;
  out.number = number;
  auto uncoded_state = [&](int fap) {
    const FapMaskType type = c.mask_types[std::size_t(fap_info(fap)->group - 1)];
    if (type == FapMaskType::Interpolate) return FapState::Interpolated;
    return ever_set[std::size_t(fap - 1)] ? FapState::Retained : FapState::Unset;
  };
  const int blend_scale = p.fap_quant > 0 ? int(p.fap_quant) : 1;
  if (c.coded[0]) {
    VisemeParams v;
    v.select1 = std::uint8_t(plane.sub_q[0]);
    v.select2 = std::uint8_t(plane.sub_q[1]);
    v.blend = std::uint8_t(std::min(kBlendMax, plane.sub_q[2] * blend_scale));  // decision F20
    v.define = plane.viseme_def;
    last.set_viseme(v);
    ever_set[0] = true;
    out.set_viseme(v);
  } else if (const FapState s = uncoded_state(kVisemeFap); s != FapState::Unset) {
    out.set_viseme(last.viseme(), s);
  }
  if (c.coded[1]) {
    ExpressionParams e;
    e.select1 = std::uint8_t(plane.sub_q[3]);
    e.intensity1 = std::uint8_t(std::min(kBlendMax, plane.sub_q[4] * blend_scale));
    e.select2 = std::uint8_t(plane.sub_q[5]);
    e.intensity2 = std::uint8_t(std::min(kBlendMax, plane.sub_q[6] * blend_scale));
    e.init_face = plane.init_face;
    e.define = plane.expression_def;
    last.set_expression(e);
    ever_set[1] = true;
    out.set_expression(e);
  } else if (const FapState s = uncoded_state(kExpressionFap); s != FapState::Unset) {
    out.set_expression(last.expression(), s);
  }
  for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
    const auto i = std::size_t(f - 1);
    if (c.coded[i]) {
      last.set_value(f, std::int32_t(plane.values[i]));
      ever_set[i] = true;
      out.set_value(f, std::int32_t(plane.values[i]));
    } else if (const FapState s = uncoded_state(f); s != FapState::Unset) {
      out.set_value(f, last.value(f), s);
    }
  }
  frame.faps = out;
  frame.time = time;
  frame.plane = p;
}

FbaDecoder::FbaDecoder(FbaDecoderOptions options) : state_(std::make_unique<State>(std::move(options))) {}
FbaDecoder::FbaDecoder(std::unique_ptr<State> state) : state_(std::move(state)) {}
FbaDecoder::FbaDecoder(FbaDecoder&&) noexcept = default;
FbaDecoder& FbaDecoder::operator=(FbaDecoder&&) noexcept = default;
FbaDecoder::~FbaDecoder() = default;

Result<FbaDecoder> FbaDecoder::open(std::span<const std::uint8_t> dsi, FbaDecoderOptions options) {
  auto state = std::make_unique<State>(std::move(options));
  state->context.push("DecoderSpecificInfo");
  std::uint64_t at = 0;
  for (;;) {
    if (state->mode != Mode::Top) break;
    M4F_TRY_ASSIGN(const Step step, state->top_step(dsi, at, true, 0));
    if (step == Step::End) break;
  }
  state->context.pop();
  if (!state->info.visual_object && !state->info.fba_object) {
    return state->error(Errc::Invalid, 0, "no visual_object header of an FBA object in the DecoderSpecificInfo", "DecoderSpecificInfo");
  }
  if (state->mode == Mode::Planes && at < std::uint64_t{dsi.size()} * 8) {
    return state->error(Errc::Unsupported, at, "planes in the DecoderSpecificInfo", "DecoderSpecificInfo");
  }
  state->mode = Mode::Planes;
  state->access_unit = 0;
  return FbaDecoder(std::move(state));
}

Result<std::vector<FbaFrame>> FbaDecoder::decode(std::span<const std::uint8_t> access_unit, double time, std::uint64_t file_bit_offset) {
  State& s = *state_;
  std::vector<FbaFrame> frames;
  if (!s.access_unit) s.access_unit = 0;
  s.mode = Mode::Planes;
  s.next_time = time;
  std::uint64_t at = 0;
  FbaFrame frame;
  auto finish = [&]() { ++*s.access_unit; s.next_time.reset(); };
  for (;;) {
    auto step = s.step(access_unit, at, true, file_bit_offset, frame);
    if (!step) {
      finish();
      return std::move(step).error();
    }
    if (*step == Step::Frame) frames.push_back(frame);
    if (*step == Step::End) break;
    if (s.mode == Mode::Resync) break;  // an AU's rest is dropped with its plane
  }
  finish();
  return frames;
}

void FbaDecoder::feed(std::span<const std::uint8_t> chunk) {
  State& s = *state_;
  // Drop what was read; a resync keeps the last bytes of a possible start code.
  const std::size_t done = std::size_t(s.pos / 8);
  if (done > 0) {
    s.buffer.erase(s.buffer.begin(), s.buffer.begin() + std::ptrdiff_t(done));
    s.pos -= std::uint64_t{done} * 8;
    s.base += std::uint64_t{done} * 8;
  }
  s.buffer.insert(s.buffer.end(), chunk.begin(), chunk.end());
}

void FbaDecoder::end_of_input() { state_->input_ended = true; }

Result<bool> FbaDecoder::next(FbaFrame& frame) {
  State& s = *state_;
  while (!s.ended) {
    auto step = s.step(s.buffer, s.pos, s.input_ended, s.base, frame);
    if (!step) return std::move(step).error();
    switch (*step) {
      case Step::Frame: return true;
      case Step::Progress: continue;
      case Step::End: s.ended = true; return false;
      case Step::NeedMore:
        if (s.buffer.size() > s.options.limits.max_access_unit_bytes) {
          return s.error(Errc::LimitExceeded, s.base + s.pos,
                         fmt::format("more than {} bytes without the end of a plane or header", s.options.limits.max_access_unit_bytes),
                         s.plane_path());
        }
        return false;
    }
  }
  return false;
}

const FbaStreamInfo& FbaDecoder::info() const { return state_->info; }
const std::vector<systems::Warning>& FbaDecoder::warnings() const { return state_->context.warnings(); }
std::uint64_t FbaDecoder::planes_decoded() const { return state_->planes; }

Result<FbaRawReader> FbaRawReader::open(std::shared_ptr<systems::ByteSource> source, FbaDecoderOptions options) {
  if (options.file.empty()) options.file = source->name();
  return FbaRawReader(std::move(source), FbaDecoder(std::move(options)));
}

Result<FbaRawReader> FbaRawReader::open_file(const std::string& path, FbaDecoderOptions options) {
  M4F_TRY_ASSIGN(auto source, systems::open_file_source(path));
  if (options.file.empty()) options.file = path;
  return open(std::move(source), std::move(options));
}

Result<bool> FbaRawReader::next(FbaFrame& frame) {
  constexpr std::uint64_t kChunk = 64 * 1024;
  for (;;) {
    M4F_TRY_ASSIGN(const bool got, decoder_.next(frame));
    if (got) return true;
    if (offset_ >= source_->size()) {
      if (input_ended_) return false;
      decoder_.end_of_input();
      input_ended_ = true;
      continue;
    }
    std::vector<std::uint8_t> chunk(std::size_t(std::min(kChunk, source_->size() - offset_)));
    M4F_TRY(source_->read_at(offset_, chunk));
    offset_ += chunk.size();
    decoder_.feed(chunk);
  }
}

namespace {
Result<FbaSequence> read_all(FbaRawReader reader) {
  FbaSequence sequence;
  FbaFrame frame;
  for (;;) {
    M4F_TRY_ASSIGN(const bool more, reader.next(frame));
    if (!more) break;
    sequence.frames.push_back(frame);
  }
  sequence.info = reader.decoder().info();
  sequence.warnings = reader.decoder().warnings();
  return sequence;
}
}  // namespace

Result<FbaSequence> read_raw_fba(const std::string& path, FbaDecoderOptions options) {
  M4F_TRY_ASSIGN(auto reader, FbaRawReader::open_file(path, std::move(options)));
  return read_all(std::move(reader));
}

Result<FbaSequence> decode_raw_fba(std::span<const std::uint8_t> bytes, FbaDecoderOptions options) {
  M4F_TRY_ASSIGN(auto reader, FbaRawReader::open(systems::memory_source(std::vector<std::uint8_t>(bytes.begin(), bytes.end()),
                                                                        options.file.empty() ? "<memory>" : options.file),
                                                 options));
  return read_all(std::move(reader));
}

}  // namespace m4f::visual::fba
