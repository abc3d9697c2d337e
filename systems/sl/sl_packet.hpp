// Sync layer packets: the SL packet header of ISO/IEC 14496-1 clause 7.3.2.4, configured by an
// SLConfigDescriptor (../shared/spec/systems.md §4 [high]), AU reassembly from packets, and the
// FlexMux simple mode (14496-1 clause 7.4.2.2) as the framing of a raw SL-packetized file.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "systems/core/byte_source.hpp"
#include "systems/core/parse_context.hpp"
#include "systems/od/descriptors.hpp"

namespace m4f::systems::sl {

struct PacketHeader {
  bool access_unit_start = true;
  bool access_unit_end = true;
  bool idle = false;
  bool padding = false;
  unsigned padding_bits = 0;
  std::optional<std::uint32_t> packet_sequence_number;
  std::optional<std::uint32_t> degradation_priority;
  std::optional<std::uint64_t> object_clock_reference;
  bool random_access_point = false;
  std::optional<std::uint32_t> au_sequence_number;
  std::optional<std::uint64_t> decoding_timestamp;
  std::optional<std::uint64_t> composition_timestamp;
  std::optional<std::uint32_t> access_unit_length;
  std::optional<std::uint32_t> instant_bitrate;
  std::uint32_t header_bytes = 0;  // payload starts here
};

Result<PacketHeader> decode_packet_header(std::span<const std::uint8_t> packet, const od::SlConfig& config,
                                          ParseContext& context, std::uint64_t base_bit_offset = 0);

// Writes a header for `header` under `config`; the inverse of decode_packet_header.
std::vector<std::uint8_t> encode_packet_header(const PacketHeader& header, const od::SlConfig& config);

struct SlAccessUnit {
  std::uint64_t dts = 0;  // in timestamp_resolution ticks
  std::uint64_t cts = 0;
  bool random_access_point = false;
  std::vector<std::uint8_t> bytes;
};

// Joins SL packets into access units. Timestamps missing from a packet are carried on from the
// previous AU by accessUnitDuration when the config gives one.
class Depacketizer {
 public:
  Depacketizer(od::SlConfig config, Limits limits) : config_(config), limits_(limits) {}
  // Feeds one packet; returns an AU when this packet ended one.
  Result<std::optional<SlAccessUnit>> push(std::span<const std::uint8_t> packet, ParseContext& context,
                                           std::uint64_t base_bit_offset = 0);
  // The AU still open at the end of the stream, if any.
  std::optional<SlAccessUnit> flush();
  const od::SlConfig& config() const { return config_; }

 private:
  od::SlConfig config_;
  Limits limits_;
  std::optional<SlAccessUnit> open_;
  std::optional<std::uint64_t> last_dts_;
  std::optional<std::uint64_t> last_cts_;
};

// A file of FlexMux simple-mode packets: index (8 bits, 0..238), length (8 bits), one SL packet.
// Packets whose index is not `channel` are skipped; MuxCode mode (index 240..255) is Unsupported.
class FlexMuxReader {
 public:
  FlexMuxReader(std::shared_ptr<ByteSource> source, std::uint8_t channel) : source_(std::move(source)), channel_(channel) {}
  // Next SL packet of the channel, or nullopt at the end of the file.
  Result<std::optional<std::vector<std::uint8_t>>> next_packet();
  std::uint64_t offset() const { return offset_; }

 private:
  std::shared_ptr<ByteSource> source_;
  std::uint8_t channel_;
  std::uint64_t offset_ = 0;
};

}  // namespace m4f::systems::sl
