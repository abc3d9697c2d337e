#include "visual/fba/fba_encoder.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "systems/core/bit_writer.hpp"
#include "visual/fba/arith_coder.hpp"
#include "visual/fba/fap_completion.hpp"

namespace m4f::visual::fba {

using systems::BitWriter;
using systems::Errc;
using systems::Result;

namespace {

constexpr unsigned kMaxIntraPeriod = 1024;

// Half away from zero, as the .fap reader rounds.
std::int64_t round_div(std::int64_t value, std::int64_t step) {
  const std::int64_t magnitude = (2 * (value < 0 ? -value : value) + step) / (2 * step);
  return value < 0 ? -magnitude : magnitude;
}

// The smallest new_minmax value whose alphabet side holds `need`; nullopt if none does.
std::optional<int> minmax_value(int need, unsigned fap_quant) {
  for (int v = 0; v <= kMaxNewMinmax; ++v) {
    if (alphabet_bound(v * kRangeDelta, fap_quant) >= need) return v;
  }
  return std::nullopt;
}

void write_start_code(BitWriter& out, std::uint8_t code) { out.write(0x00000100u | code, 32); }

void append_bits(BitWriter& out, std::span<const std::uint8_t> bytes, std::uint64_t bit_count) {
  for (std::size_t i = 0; bit_count > 0; ++i) {
    const auto take = unsigned(std::min<std::uint64_t>(8, bit_count));
    out.write(bytes[i] >> (8 - take), take);
    bit_count -= take;
  }
}

// next_start_code(): a 0, then 1s to the byte boundary; a whole 0x7F when aligned.
void write_stuffing(BitWriter& out) {
  const unsigned pad = out.aligned() ? 8 : unsigned(8 - out.bit_count() % 8);
  out.write((1u << (pad - 1)) - 1, pad);
}

// The coding decisions for one group of planes.
struct Plan {
  std::array<bool, kFapCount> coded{};
  std::array<FapMaskType, kGroupCount> types{};
  std::array<bool, 4> lists{};
  std::array<std::array<int, kFapCount>, 4> v{};  // new_minmax values, BoundList order
  std::array<std::int32_t, kFapCount> i_lo{}, i_hi{}, p_lo{}, p_hi{};
};

int coded_low_level(const Plan& plan) {
  int n = 0;
  for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) n += plan.coded[std::size_t(f - 1)] ? 1 : 0;
  return n;
}

// Bits of a list: 18 marker bits (one per four FAPs of groups 2..10) and 5 per coded FAP.
int list_bits(const Plan& plan) { return 18 + int(kNewMinmaxBits) * coded_low_level(plan); }

}  // namespace

Result<FbaEncoder> FbaEncoder::create(const FbaEncoderOptions& options) {
  auto invalid = [](std::string message) {
    return systems::make_error(Errc::Invalid, std::move(message), systems::Error::kNoOffset, "FBA encoder options");
  };
  if (options.fap_quant > kMaxFapQuant) return invalid(fmt::format("fap_quant {} is outside 0..31", options.fap_quant));
  if (options.intra_period < 1 || options.intra_period > kMaxIntraPeriod) {
    return invalid(fmt::format("intra period {} is outside 1..{}", options.intra_period, kMaxIntraPeriod));
  }
  const auto rate = nearest_frame_rate(options.source_frame_rate);
  if (!rate || std::fabs(rate->value() - options.source_frame_rate) > 1e-4 * options.source_frame_rate) {
    return invalid(fmt::format("a frame rate of {} Hz cannot be coded (frame_rate + sixteenths, optionally × 1000/1001)",
                               options.source_frame_rate));
  }
  if (options.coding_frame_rate &&
      (!(*options.coding_frame_rate > 0) || *options.coding_frame_rate > options.source_frame_rate)) {
    return invalid(fmt::format("coding frame rate {} Hz is not in (0, {}]", *options.coding_frame_rate, options.source_frame_rate));
  }
  return FbaEncoder(options, *rate);
}

std::vector<std::uint8_t> FbaEncoder::decoder_specific_info() const {
  BitWriter out;
  write_start_code(out, kVisualObjectSequenceStart);
  out.write(options_.profile_and_level, 8);
  write_start_code(out, kVisualObjectStart);
  out.write(0, 1);  // is_visual_object_identifier
  out.write(kFbaVisualObjectType, 4);
  write_stuffing(out);
  write_start_code(out, kFbaObjectStart);
  return out.take();
}

FbaRawWriter::FbaRawWriter(const FbaEncoder& encoder) { out_.write_bytes(encoder.decoder_specific_info()); }

std::vector<std::uint8_t> FbaRawWriter::append(const FbaPacket& packet) {
  if (packet.start_code) {
    write_stuffing(out_);
    write_start_code(out_, kFbaObjectPlaneStart);
  }
  append_bits(out_, packet.plane, packet.plane_bits);
  return whole_bytes();
}

std::vector<std::uint8_t> FbaRawWriter::finish() {
  write_stuffing(out_);
  write_start_code(out_, kVisualObjectSequenceEnd);
  return out_.take();
}

// Everything but the bits of a partial last byte, which stay for the next plane.
std::vector<std::uint8_t> FbaRawWriter::whole_bytes() {
  const auto partial = unsigned(out_.bit_count() % 8);
  std::vector<std::uint8_t> bytes = out_.take();
  if (partial != 0) {
    const std::uint8_t last = bytes.back();
    bytes.pop_back();
    out_.write(last >> (8 - partial), partial);
  }
  return bytes;
}

Result<FbaEncoder::Entry> FbaEncoder::quantise(const FapFrame& frame, std::uint64_t index) {
  Entry entry;
  entry.index = index;
  const unsigned fq = options_.fap_quant;
  const int widest = widest_bound(fq);
  for (int f = 1; f <= kFapCount; ++f) entry.present[std::size_t(f - 1)] = frame.state(f) != FapState::Unset;
  for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
    const auto i = std::size_t(f - 1);
    if (!entry.present[i]) continue;
    const std::int64_t step = fap_step(f, fq);
    std::int64_t q = step != 0 ? round_div(frame.value(f), step) : frame.value(f);
    if (q > widest || q < -widest) {
      if (!options_.clamp) {
        const std::int64_t limit = widest * (step != 0 ? step : 1);
        return systems::make_error(Errc::Invalid,
                                   fmt::format("FAP {} {}: {} is outside what fap_quant {} can code ({}..{}); clamping is off", f,
                                               fap_info(f)->name, frame.value(f), fq, -limit, limit),
                                   systems::Error::kNoOffset, fmt::format("frame[{}]", index));
      }
      q = q > 0 ? widest : -widest;
      ++stats_.clamped_values;
    }
    entry.q[i] = std::int32_t(q);
  }
  auto scaled = [fq](int value) { return fq > 0 ? int(round_div(value, fq)) : value; };
  const VisemeParams& v = frame.viseme();
  entry.sub_q = {v.select1, v.select2, scaled(v.blend), 0, 0, 0, 0};
  const ExpressionParams& e = frame.expression();
  entry.sub_q[3] = e.select1;
  entry.sub_q[4] = scaled(e.intensity1);
  entry.sub_q[5] = e.select2;
  entry.sub_q[6] = scaled(e.intensity2);
  entry.viseme_def = v.define;
  entry.init_face = e.init_face;
  entry.expression_def = e.define;
  return entry;
}

bool FbaEncoder::fits(const Entry& entry) const {
  if (group_.empty()) return true;
  if (group_.size() >= options_.intra_period || entry.present != group_.front().present) return false;
  const int widest = widest_bound(options_.fap_quant);
  const Entry& last = group_.back();
  for (std::size_t i = kFirstLowLevelFap - 1; i < kFapCount; ++i) {
    const std::int64_t d = std::int64_t{entry.q[i]} - last.q[i];
    if (entry.present[i] && (d > widest || d < -widest)) return false;
  }
  return true;
}

Result<std::vector<FbaPacket>> FbaEncoder::encode(const FapFrame& frame) {
  const std::uint64_t index = next_index_++;
  ++stats_.frames_in;
  if (options_.coding_frame_rate) {
    // Keep the first frame of each coding-rate period.
    const auto slot = std::int64_t(std::floor(double(index) * *options_.coding_frame_rate / options_.source_frame_rate + 1e-9));
    if (slot == last_coded_slot_) {
      ++stats_.frames_skipped;
      return std::vector<FbaPacket>{};
    }
    last_coded_slot_ = slot;
  }
  M4F_TRY_ASSIGN(Entry entry, quantise(frame, index));
  std::vector<FbaPacket> packets;
  if (!fits(entry)) packets = encode_group();
  group_.push_back(entry);
  return packets;
}

Result<std::vector<FbaPacket>> FbaEncoder::finish() {
  auto packets = encode_group();
  if (stats_.clamped_values > 0) {
    warnings_.push_back({"FBA encoder", systems::Error::kNoOffset,
                         fmt::format("{} values clamped to what fap_quant {} can code", stats_.clamped_values, options_.fap_quant), 0, 0});
  }
  return packets;
}

namespace {

// Writes the FAP data of one plane (§8): FAP 1, FAP 2, then FAPs 3..68. `models` and
// `sub_models` are the inter models, adapted as they code.
struct PlaneCoder {
  const Plan& plan;
  unsigned fap_quant;
  std::array<AdaptiveModel, kFapCount>* models;
  std::array<AdaptiveModel, kSubFieldCount>* sub_models;

  template <class Entry>
  void sub_fields(BitWriter& out, const Entry& entry, const Entry* previous, int first, int last) const {
    ArithEncoder coder(out);
    for (int field = first; field <= last; ++field) {
      const int max = subfield_max(field, fap_quant);
      const int q = entry.sub_q[std::size_t(field)];
      if (previous == nullptr) {
        coder.encode(UniformModel(std::uint32_t(max) + 1), std::uint32_t(q));
      } else {
        AdaptiveModel& model = (*sub_models)[std::size_t(field)];
        const auto s = std::uint32_t(q - previous->sub_q[std::size_t(field)] + max);
        coder.encode(model, s);
        model.update(s);
      }
    }
    coder.flush();
  }

  template <class Entry>
  void low_level(BitWriter& out, const Entry& entry, const Entry* previous) const {
    ArithEncoder coder(out);
    for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
      const auto i = std::size_t(f - 1);
      if (!plan.coded[i]) continue;
      if (previous == nullptr) {
        coder.encode(UniformModel(std::uint32_t(plan.i_hi[i] - plan.i_lo[i] + 1)), std::uint32_t(entry.q[i] - plan.i_lo[i]));
      } else {
        AdaptiveModel& model = (*models)[i];
        const auto s = std::uint32_t(entry.q[i] - previous->q[i] - plan.p_lo[i]);
        coder.encode(model, s);
        model.update(s);
      }
    }
    coder.flush();
  }
};

void reset_models(const Plan& plan, unsigned fap_quant, std::array<AdaptiveModel, kFapCount>& models,
                  std::array<AdaptiveModel, kSubFieldCount>& sub_models) {
  for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
    const auto i = std::size_t(f - 1);
    if (plan.coded[i]) models[i].reset(std::uint32_t(plan.p_hi[i] - plan.p_lo[i] + 1));
  }
  for (int field = 0; field < kSubFieldCount; ++field) sub_models[std::size_t(field)].reset(std::uint32_t(2 * subfield_max(field, fap_quant) + 1));
}

}  // namespace

std::vector<FbaPacket> FbaEncoder::encode_group() {
  std::vector<FbaPacket> packets;
  if (group_.empty()) return packets;
  const unsigned fq = options_.fap_quant;
  Plan plan;
  plan.coded = group_.front().present;
  std::array<bool, kGroupCount> interpolate{};
  if (options_.left_right_symmetry) {
    for (const auto& [left, right] : kLeftRightPairs) {
      const auto l = std::size_t(left - 1), r = std::size_t(right - 1);
      if (!plan.coded[l] || !plan.coded[r]) continue;
      bool equal = true;
      for (const Entry& e : group_) equal = equal && e.q[l] == e.q[r];
      if (!equal) continue;
      plan.coded[r] = false;
      interpolate[std::size_t(fap_info(right)->group - 1)] = true;
      stats_.symmetric_faps += group_.size();
    }
  }
  for (int g = 0; g < kGroupCount; ++g) {
    const FapGroupInfo& group = kFapGroups[std::size_t(g)];
    int count = 0;
    for (int f = group.first_fap; f <= group.last_fap; ++f) count += plan.coded[std::size_t(f - 1)] ? 1 : 0;
    plan.types[std::size_t(g)] = interpolate[std::size_t(g)] ? FapMaskType::Interpolate
                                 : count == 0                ? FapMaskType::None
                                 : count == group.size()     ? FapMaskType::All
                                                             : FapMaskType::Retain;
  }

  // Bounds: what the data need on each side, for the intra plane and the inter differences.
  std::array<std::array<int, kFapCount>, 4> need{};
  for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
    const auto i = std::size_t(f - 1);
    if (!plan.coded[i]) continue;
    need[0][i] = std::max(0, group_.front().q[i]);
    need[1][i] = std::max(0, -group_.front().q[i]);
    for (std::size_t t = 1; t < group_.size(); ++t) {
      const int d = group_[t].q[i] - group_[t - 1].q[i];
      need[2][i] = std::max(need[2][i], d);
      need[3][i] = std::max(need[3][i], -d);
    }
  }
  auto default_bound = [](int f, std::size_t list) {
    const FapInfo& fap = *fap_info(f);
    return list == 0 ? fap.i_max : list == 1 ? -fap.i_min : list == 2 ? fap.p_max : -fap.p_min;
  };
  // Sets the alphabets of list pair (max, min) from `send`; false if the defaults cannot hold the data.
  auto apply = [&](std::size_t max_list, bool send_max, bool send_min) {
    for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
      const auto i = std::size_t(f - 1);
      if (!plan.coded[i]) continue;
      for (const std::size_t list : {max_list, max_list + 1}) {
        const bool send = list == max_list ? send_max : send_min;
        int bound = 0;
        if (send) {
          plan.v[list][i] = *minmax_value(need[list][i], fq);
          bound = alphabet_bound(plan.v[list][i] * kRangeDelta, fq);
        } else {
          bound = alphabet_bound(default_bound(f, list), fq);
          if (bound < need[list][i]) return false;
        }
        auto& hi = max_list == 0 ? plan.i_hi : plan.p_hi;
        auto& lo = max_list == 0 ? plan.i_lo : plan.p_lo;
        if (list == max_list) hi[i] = bound;
        else lo[i] = -bound;
      }
    }
    plan.lists[max_list] = send_max;
    plan.lists[max_list + 1] = send_min;
    return true;
  };
  std::array<AdaptiveModel, kFapCount> models;
  std::array<AdaptiveModel, kSubFieldCount> sub_models;
  const PlaneCoder coder{plan, fq, &models, &sub_models};
  // Each pair of lists is sent when the data need it, or when it saves bits on this group.
  for (const std::size_t max_list : {std::size_t{0}, std::size_t{2}}) {
    if (max_list == 2 && group_.size() == 1) {
      apply(2, false, false);  // no inter plane follows: the inter lists would only cost
      continue;
    }
    std::optional<std::pair<std::uint64_t, int>> best;
    for (int choice = 0; choice < 4; ++choice) {
      if (!apply(max_list, (choice & 1) != 0, (choice & 2) != 0)) continue;
      BitWriter scratch;
      if (max_list == 0) {
        coder.low_level(scratch, group_.front(), static_cast<const Entry*>(nullptr));
      } else {
        reset_models(plan, fq, models, sub_models);
        for (std::size_t t = 1; t < group_.size(); ++t) coder.low_level(scratch, group_[t], &group_[t - 1]);
      }
      const std::uint64_t bits = scratch.bit_count() + std::uint64_t(((choice & 1) + (choice >> 1)) * list_bits(plan));
      if (!best || bits < best->first) best = {bits, choice};
    }
    apply(max_list, (best->second & 1) != 0, (best->second & 2) != 0);
  }

  reset_models(plan, fq, models, sub_models);
  for (std::size_t t = 0; t < group_.size(); ++t) {
    const Entry& entry = group_[t];
    const Entry* previous = t == 0 ? nullptr : &group_[t - 1];
    const bool intra = t == 0;
    BitWriter out;
    out.write(intra ? 1 : 0, 1);
    out.write(1, 2);  // fba_object_mask: FAPs only
    if (intra) {
      out.write(1, 1);  // is_frame_rate, in every intra plane (decision F22)
      out.write(rate_.integer, 8);
      out.write(rate_.sixteenths, 4);
      out.write(rate_.drop ? 1 : 0, 1);
      out.write(options_.time_code ? 1 : 0, 1);
      if (options_.time_code) {
        const auto seconds = std::uint64_t(double(entry.index) / options_.source_frame_rate);
        out.write((seconds / 3600) % 32, 5);
        out.write((seconds / 60) % 60, 6);
        out.write(1, 1);
        out.write(seconds % 60, 6);
      }
    }
    std::uint64_t skip = last_coded_ ? entry.index - *last_coded_ - 1 : entry.index;
    out.write(skip > 0 ? 1 : 0, 1);
    if (skip > 0) {
      for (; skip >= 15; skip -= 15) out.write(15, 4);
      out.write(skip, 4);
    }
    last_coded_ = entry.index;
    if (intra) {
      out.write(fq, 5);
      for (int g = 0; g < kGroupCount; ++g) {
        const FapGroupInfo& group = kFapGroups[std::size_t(g)];
        const FapMaskType type = plan.types[std::size_t(g)];
        out.write(1, 1);  // marker_bit
        out.write(unsigned(type), 2);
        if (type == FapMaskType::Retain || type == FapMaskType::Interpolate) {
          for (int f = group.first_fap; f <= group.last_fap; ++f) out.write(plan.coded[std::size_t(f - 1)] ? 1 : 0, 1);
        }
      }
      out.write(0, 1);                          // fba_suggested_gender
      out.write(0, kFbaObjectCodingTypeBits);  // frame-based
      for (const bool list : plan.lists) out.write(list ? 1 : 0, 1);
      for (std::size_t list = 0; list < 4; ++list) {
        if (!plan.lists[list]) continue;
        for (int g = 1; g < kGroupCount; ++g) {
          const FapGroupInfo& group = kFapGroups[std::size_t(g)];
          for (int f = group.first_fap; f <= group.last_fap; ++f) {
            if ((f - group.first_fap) % 4 == 0) out.write(1, 1);
            if (plan.coded[std::size_t(f - 1)]) out.write(unsigned(plan.v[list][std::size_t(f - 1)]), kNewMinmaxBits);
          }
        }
      }
    }
    if (plan.coded[0]) {
      coder.sub_fields(out, entry, previous, 0, 2);
      out.write(entry.viseme_def ? 1 : 0, 1);
    }
    if (plan.coded[1]) {
      coder.sub_fields(out, entry, previous, 3, 6);
      out.write(entry.init_face ? 1 : 0, 1);
      out.write(entry.expression_def ? 1 : 0, 1);
    }
    coder.low_level(out, entry, previous);
    FbaPacket packet;
    packet.plane_bits = out.bit_count();
    packet.plane = out.take();
    packet.start_code = intra || options_.start_code_every_plane;
    BitWriter unit;
    if (packet.start_code) write_start_code(unit, kFbaObjectPlaneStart);
    append_bits(unit, packet.plane, packet.plane_bits);
    write_stuffing(unit);
    packet.bytes = unit.take();
    packet.frame_index = entry.index;
    packet.time = double(entry.index) / options_.source_frame_rate;
    packet.intra = intra;
    ++stats_.frames_coded;
    ++(intra ? stats_.intra_planes : stats_.inter_planes);
    stats_.plane_bits += packet.plane_bits;
    stats_.packet_bits += std::uint64_t{packet.bytes.size()} * 8;
    packets.push_back(std::move(packet));
  }
  group_.clear();
  return packets;
}

Result<std::vector<FbaPacket>> encode_all(FbaEncoder& encoder, std::span<const FapFrame> frames) {
  std::vector<FbaPacket> packets;
  for (const FapFrame& frame : frames) {
    M4F_TRY_ASSIGN(auto coded, encoder.encode(frame));
    packets.insert(packets.end(), std::make_move_iterator(coded.begin()), std::make_move_iterator(coded.end()));
  }
  M4F_TRY_ASSIGN(auto rest, encoder.finish());
  packets.insert(packets.end(), std::make_move_iterator(rest.begin()), std::make_move_iterator(rest.end()));
  return packets;
}

Result<std::vector<std::uint8_t>> encode_raw_fba(std::span<const FapFrame> frames, const FbaEncoderOptions& options,
                                                 FbaEncoderStats* stats) {
  M4F_TRY_ASSIGN(auto encoder, FbaEncoder::create(options));
  M4F_TRY_ASSIGN(const auto packets, encode_all(encoder, frames));
  FbaRawWriter writer(encoder);
  std::vector<std::uint8_t> bytes;
  auto put = [&bytes](const std::vector<std::uint8_t>& more) { bytes.insert(bytes.end(), more.begin(), more.end()); };
  for (const auto& packet : packets) put(writer.append(packet));
  put(writer.finish());
  if (stats != nullptr) *stats = encoder.stats();
  return bytes;
}

}  // namespace m4f::visual::fba
