#include "systems/sl/sl_packet.hpp"

#include <fmt/format.h>

#include "systems/core/bit_reader.hpp"
#include "systems/core/bit_writer.hpp"

namespace m4f::systems::sl {

Result<PacketHeader> decode_packet_header(std::span<const std::uint8_t> packet, const od::SlConfig& config,
                                          ParseContext& context, std::uint64_t base_bit_offset) {
  ScopedPath path(context, "SL_PacketHeader");
  if (auto problem = od::sl_length_problem(config)) {
    return context.error(Errc::Invalid, Error::kNoOffset, "SLConfig: " + problem->message);
  }
  BitReader in(packet, base_bit_offset);
  PacketHeader header;
  if (config.use_access_unit_start) header.access_unit_start = in.read_bit();
  if (config.use_access_unit_end) header.access_unit_end = in.read_bit();
  if (!config.use_access_unit_start && !config.use_access_unit_end) {
    header.access_unit_start = header.access_unit_end = true;
  }
  const bool ocr_flag = config.ocr_length > 0 && in.read_bit();
  if (config.use_idle) header.idle = in.read_bit();
  if (config.use_padding) {
    header.padding = in.read_bit();
    if (header.padding) header.padding_bits = unsigned(in.read(3));
  }
  if (!header.idle && (!header.padding || header.padding_bits != 0)) {
    if (config.packet_seq_num_length > 0) header.packet_sequence_number = std::uint32_t(in.read(config.packet_seq_num_length));
    if (config.degradation_priority_length > 0 && in.read_bit()) {
      header.degradation_priority = std::uint32_t(in.read(config.degradation_priority_length));
    }
    if (ocr_flag) header.object_clock_reference = in.read(config.ocr_length);
    if (header.access_unit_start) {
      if (config.use_random_access_point) header.random_access_point = in.read_bit();
      if (config.au_seq_num_length > 0) header.au_sequence_number = std::uint32_t(in.read(config.au_seq_num_length));
      bool dts_flag = false, cts_flag = false, bitrate_flag = false;
      if (config.use_timestamps) {
        dts_flag = in.read_bit();
        cts_flag = in.read_bit();
      }
      if (config.instant_bitrate_length > 0) bitrate_flag = in.read_bit();
      if (dts_flag) header.decoding_timestamp = in.read(config.timestamp_length);
      if (cts_flag) header.composition_timestamp = in.read(config.timestamp_length);
      if (config.au_length > 0) header.access_unit_length = std::uint32_t(in.read(config.au_length));
      if (bitrate_flag) header.instant_bitrate = std::uint32_t(in.read(config.instant_bitrate_length));
    }
  }
  if (in.failed()) {
    return context.error(Errc::Truncated, base_bit_offset,
                         fmt::format("packet of {} bytes is shorter than its SL header", packet.size()));
  }
  in.align();
  header.header_bytes = std::uint32_t(in.position() / 8);
  if (config.has_random_access_units_only) header.random_access_point = true;
  return header;
}

std::vector<std::uint8_t> encode_packet_header(const PacketHeader& header, const od::SlConfig& config) {
  BitWriter out;
  if (config.use_access_unit_start) out.write_bit(header.access_unit_start);
  if (config.use_access_unit_end) out.write_bit(header.access_unit_end);
  if (config.ocr_length > 0) out.write_bit(header.object_clock_reference.has_value());
  if (config.use_idle) out.write_bit(header.idle);
  if (config.use_padding) {
    out.write_bit(header.padding);
    if (header.padding) out.write(header.padding_bits, 3);
  }
  if (!header.idle && (!header.padding || header.padding_bits != 0)) {
    if (config.packet_seq_num_length > 0) out.write(header.packet_sequence_number.value_or(0), config.packet_seq_num_length);
    if (config.degradation_priority_length > 0) {
      out.write_bit(header.degradation_priority.has_value());
      if (header.degradation_priority) out.write(*header.degradation_priority, config.degradation_priority_length);
    }
    if (header.object_clock_reference && config.ocr_length > 0) out.write(*header.object_clock_reference, config.ocr_length);
    if (header.access_unit_start) {
      if (config.use_random_access_point) out.write_bit(header.random_access_point);
      if (config.au_seq_num_length > 0) out.write(header.au_sequence_number.value_or(0), config.au_seq_num_length);
      if (config.use_timestamps) {
        out.write_bit(header.decoding_timestamp.has_value());
        out.write_bit(header.composition_timestamp.has_value());
      }
      if (config.instant_bitrate_length > 0) out.write_bit(header.instant_bitrate.has_value());
      if (header.decoding_timestamp && config.use_timestamps) out.write(*header.decoding_timestamp, config.timestamp_length);
      if (header.composition_timestamp && config.use_timestamps) out.write(*header.composition_timestamp, config.timestamp_length);
      if (config.au_length > 0) out.write(header.access_unit_length.value_or(0), config.au_length);
      if (header.instant_bitrate && config.instant_bitrate_length > 0) out.write(*header.instant_bitrate, config.instant_bitrate_length);
    }
  }
  out.align();
  return out.take();
}

Result<std::optional<SlAccessUnit>> Depacketizer::push(std::span<const std::uint8_t> packet, ParseContext& context,
                                                       std::uint64_t base_bit_offset) {
  M4F_TRY_ASSIGN(auto header, decode_packet_header(packet, config_, context, base_bit_offset));
  if (header.idle || (header.padding && header.padding_bits == 0)) return std::optional<SlAccessUnit>();
  const auto payload = packet.subspan(header.header_bytes);
  std::optional<SlAccessUnit> finished;
  if (header.access_unit_start) {
    if (open_) {
      context.warn(base_bit_offset, "an access unit started before the previous one ended; the previous one is closed");
      finished = std::exchange(open_, std::nullopt);
    }
    SlAccessUnit unit;
    unit.random_access_point = header.random_access_point;
    if (header.decoding_timestamp) {
      unit.dts = *header.decoding_timestamp;
    } else if (header.composition_timestamp) {
      unit.dts = *header.composition_timestamp;
    } else if (last_dts_) {
      unit.dts = *last_dts_ + config_.access_unit_duration;
    } else {
      unit.dts = config_.has_start_timestamps ? config_.start_decoding_timestamp : 0;
    }
    if (header.composition_timestamp) {
      unit.cts = *header.composition_timestamp;
    } else if (header.decoding_timestamp) {
      unit.cts = unit.dts;
    } else if (last_cts_) {
      unit.cts = *last_cts_ + config_.composition_unit_duration;
    } else {
      unit.cts = config_.has_start_timestamps ? config_.start_composition_timestamp : unit.dts;
    }
    last_dts_ = unit.dts;
    last_cts_ = unit.cts;
    open_ = std::move(unit);
  } else if (!open_) {
    return context.error(Errc::Invalid, base_bit_offset, "a continuation packet with no access unit open");
  }
  if (open_->bytes.size() + payload.size() > limits_.max_access_unit_bytes) {
    return context.error(Errc::LimitExceeded, base_bit_offset, "access unit larger than the limit");
  }
  open_->bytes.insert(open_->bytes.end(), payload.begin(), payload.end());
  if (header.access_unit_end) {
    if (finished) {
      context.warn(base_bit_offset, "two access units ended by one packet; the earlier is returned");
      return finished;
    }
    return std::exchange(open_, std::nullopt);
  }
  return finished;
}

std::optional<SlAccessUnit> Depacketizer::flush() { return std::exchange(open_, std::nullopt); }

Result<std::optional<std::vector<std::uint8_t>>> FlexMuxReader::next_packet() {
  while (offset_ < source_->size()) {
    std::uint8_t head[2];
    if (source_->size() - offset_ < 2) {
      Error error = make_error(Errc::Truncated, "FlexMux packet header cut short", offset_ * 8, "FlexMux");
      error.file = source_->name();
      return error;
    }
    M4F_TRY(source_->read_at(offset_, head));
    const unsigned index = head[0];
    const unsigned length = head[1];
    if (index >= 239) {
      Error error = make_error(index == 239 ? Errc::Invalid : Errc::Unsupported,
                               index == 239 ? "FlexMux index 239 is reserved" : "FlexMux MuxCode mode is not supported",
                               offset_ * 8, "FlexMux");
      error.file = source_->name();
      return error;
    }
    if (source_->size() - offset_ - 2 < length) {
      Error error = make_error(Errc::Truncated, fmt::format("FlexMux packet of {} bytes runs past the end of the file", length),
                               offset_ * 8, "FlexMux");
      error.file = source_->name();
      return error;
    }
    const std::uint64_t payload_offset = offset_ + 2;
    offset_ = payload_offset + length;
    if (index != channel_) continue;
    std::vector<std::uint8_t> packet(length);
    M4F_TRY(source_->read_at(payload_offset, packet));
    return std::optional<std::vector<std::uint8_t>>(std::move(packet));
  }
  return std::optional<std::vector<std::uint8_t>>();
}

}  // namespace m4f::systems::sl
