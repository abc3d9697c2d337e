// SL packet headers (14496-1 §7.3.2.4; ../shared/spec/systems.md §4) and FlexMux simple mode.
#include <gtest/gtest.h>

#include "systems/sl/sl_packet.hpp"

namespace m4f::systems::sl {
namespace {

od::SlConfig full_config() {
  od::SlConfig config = od::SlConfig::from_predefined(0);
  config.use_access_unit_start = true;
  config.use_access_unit_end = true;
  config.use_random_access_point = true;
  config.use_padding = true;
  config.use_timestamps = true;
  config.timestamp_resolution = 1000;
  config.timestamp_length = 33;
  config.ocr_length = 20;
  config.au_length = 16;
  config.degradation_priority_length = 4;
  config.au_seq_num_length = 5;
  config.packet_seq_num_length = 7;
  config.instant_bitrate_length = 10;
  return config;
}

TEST(SlPacket, HeaderBitLayout) {
  // AUstart, AUend, OCRflag=0, padding=0, seq 7 bits, degPrio flag 0, RAP 1, AU seq 5 bits,
  // DTS and CTS flags, bitrate flag 0, DTS 33, CTS 33, AU length 16.
  od::SlConfig config = full_config();
  PacketHeader header;
  header.packet_sequence_number = 0x55;
  header.random_access_point = true;
  header.au_sequence_number = 3;
  header.decoding_timestamp = 0x1FFFFFFFFull;
  header.composition_timestamp = 40;
  header.access_unit_length = 500;
  const auto bytes = encode_packet_header(header, config);
  // 1+1+1+1 + 7 + 1 + 1 + 5 + 1+1+1 + 33 + 33 + 16 = 103 bits -> 13 bytes.
  EXPECT_EQ(bytes.size(), 13u);
  EXPECT_EQ(bytes[0] >> 4, 0b1100);
  ParseContext context;
  std::vector<std::uint8_t> packet = bytes;
  packet.push_back(0xAB);
  auto decoded = decode_packet_header(packet, config, context);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(decoded->packet_sequence_number, 0x55u);
  EXPECT_TRUE(decoded->random_access_point);
  EXPECT_EQ(decoded->au_sequence_number, 3u);
  EXPECT_EQ(decoded->decoding_timestamp, 0x1FFFFFFFFull);
  EXPECT_EQ(decoded->composition_timestamp, 40u);
  EXPECT_EQ(decoded->access_unit_length, 500u);
  EXPECT_EQ(decoded->header_bytes, 13u);
}

TEST(SlPacket, NullHeaderHasNoBits) {
  ParseContext context;
  const std::uint8_t payload[] = {0x12};
  auto decoded = decode_packet_header(payload, od::SlConfig::from_predefined(1), context);
  ASSERT_TRUE(decoded);
  EXPECT_EQ(decoded->header_bytes, 0u);
  EXPECT_TRUE(decoded->access_unit_start);
  EXPECT_TRUE(decoded->access_unit_end);
}

TEST(SlPacket, TruncatedHeader) {
  ParseContext context;
  const std::uint8_t packet[] = {0xC0};
  auto decoded = decode_packet_header(packet, full_config(), context, 8 * 50);
  ASSERT_FALSE(decoded);
  EXPECT_EQ(decoded.error().code, Errc::Truncated);
  EXPECT_EQ(decoded.error().bit_offset, 400u);
}

TEST(SlPacket, DepacketizerJoinsFragments) {
  od::SlConfig config = full_config();
  config.ocr_length = 0;
  Depacketizer depacketizer(config, Limits{});
  ParseContext context;
  const auto packet = [&](bool start, bool end, std::optional<std::uint64_t> dts, std::vector<std::uint8_t> payload) {
    PacketHeader header;
    header.access_unit_start = start;
    header.access_unit_end = end;
    header.random_access_point = start;
    header.decoding_timestamp = dts;
    auto bytes = encode_packet_header(header, config);
    bytes.insert(bytes.end(), payload.begin(), payload.end());
    return bytes;
  };
  auto first = depacketizer.push(packet(true, false, 100, {1, 2}), context);
  ASSERT_TRUE(first);
  EXPECT_FALSE(first->has_value());
  auto second = depacketizer.push(packet(false, true, std::nullopt, {3}), context);
  ASSERT_TRUE(second);
  ASSERT_TRUE(second->has_value());
  EXPECT_EQ((*second)->bytes, (std::vector<std::uint8_t>{1, 2, 3}));
  EXPECT_EQ((*second)->dts, 100u);
  EXPECT_EQ((*second)->cts, 100u);
  EXPECT_TRUE((*second)->random_access_point);
  auto orphan = depacketizer.push(packet(false, true, std::nullopt, {9}), context);
  EXPECT_FALSE(orphan);
}

TEST(SlPacket, FlexMuxSimpleModeSelectsTheChannel) {
  const std::vector<std::uint8_t> file = {0x00, 0x02, 0xAA, 0xBB, 0x01, 0x01, 0xCC, 0x00, 0x01, 0xDD};
  FlexMuxReader reader(memory_source(file, "mux.fmx"), 0);
  auto one = reader.next_packet();
  ASSERT_TRUE(one && one->has_value());
  EXPECT_EQ(**one, (std::vector<std::uint8_t>{0xAA, 0xBB}));
  auto two = reader.next_packet();
  ASSERT_TRUE(two && two->has_value());
  EXPECT_EQ(**two, (std::vector<std::uint8_t>{0xDD}));
  auto end = reader.next_packet();
  ASSERT_TRUE(end);
  EXPECT_FALSE(end->has_value());
}

TEST(SlPacket, FlexMuxTruncatedPacket) {
  const std::vector<std::uint8_t> file = {0x00, 0x05, 0xAA};
  FlexMuxReader reader(memory_source(file, "mux.fmx"), 0);
  auto packet = reader.next_packet();
  ASSERT_FALSE(packet);
  EXPECT_EQ(packet.error().code, Errc::Truncated);
  EXPECT_NE(packet.error().describe().find("mux.fmx: byte 0"), std::string::npos) << packet.error().describe();
}

}  // namespace
}  // namespace m4f::systems::sl
