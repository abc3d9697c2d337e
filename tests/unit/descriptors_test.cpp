// Descriptor framing and layouts of ISO/IEC 14496-1 §7.2.6 / 14496-14 §3.1.2, against byte
// strings worked out by hand from ../shared/spec/systems.md §1-§2.
#include <gtest/gtest.h>

#include "systems/od/decoder_specific_info.hpp"
#include "systems/od/descriptors.hpp"
#include "systems/od/ui_config.hpp"

namespace m4f::systems::od {
namespace {

// ES_Descriptor as an MP4 esds holds it: ES_ID 0, BIFS v1 config, SL predefined 2.
const std::vector<std::uint8_t> kSceneEsd = {0x03, 0x1D, 0x00, 0x00, 0x00,                                // ES_ID, flags
                                             0x04, 0x15, 0x01, 0x0D, 0x00, 0x00, 0x15,                    // OTI 1, type 3, buffer 21
                                             0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,              // bitrates
                                             0x05, 0x06, 0x08, 0x28, 0x0C, 0x80, 0x0C, 0x80,              // BIFSConfig
                                             0x06, 0x01, 0x02};                                           // SL predefined 2

TEST(Descriptors, DecodesAnEsdsEsDescriptor) {
  ParseContext context;
  auto esd = parse_es_descriptor(kSceneEsd, context);
  ASSERT_TRUE(esd) << esd.error().describe();
  EXPECT_EQ(esd->es_id, 0);
  EXPECT_FALSE(esd->depends_on_es_id);
  EXPECT_EQ(esd->decoder_config.object_type_indication, 0x01);
  EXPECT_EQ(esd->decoder_config.stream_type, 0x03);
  EXPECT_FALSE(esd->decoder_config.up_stream);
  EXPECT_EQ(esd->decoder_config.buffer_size_db, 21u);
  ASSERT_TRUE(esd->decoder_config.decoder_specific_info);
  EXPECT_EQ(esd->decoder_config.decoder_specific_info->size(), 6u);
  EXPECT_EQ(esd->sl_config.predefined, 2);
  EXPECT_TRUE(esd->sl_config.use_timestamps);
  EXPECT_TRUE(context.warnings().empty());
}

TEST(Descriptors, WritesTheShortestFormAndRoundTrips) {
  ParseContext context;
  auto esd = parse_es_descriptor(kSceneEsd, context);
  ASSERT_TRUE(esd);
  EXPECT_EQ(encode_es_descriptor(*esd), kSceneEsd);
}

TEST(Descriptors, AcceptsPaddedFourByteSizes) {
  std::vector<std::uint8_t> padded = {0x03, 0x80, 0x80, 0x80, 0x1D};
  padded.insert(padded.end(), kSceneEsd.begin() + 2, kSceneEsd.end());
  ParseContext context;
  auto esd = parse_es_descriptor(padded, context);
  ASSERT_TRUE(esd) << esd.error().describe();
  EXPECT_EQ(esd->decoder_config.buffer_size_db, 21u);
}

TEST(Descriptors, SizeHeaderEncodings) {
  for (std::uint32_t size : {0u, 127u, 128u, 16383u, 16384u, 2097151u, 2097152u, 268435455u}) {
    BitWriter out;
    write_descriptor_header(out, 0x05, size);
    const std::size_t expected_bytes = size < (1u << 7) ? 2 : size < (1u << 14) ? 3 : size < (1u << 21) ? 4 : 5;
    EXPECT_EQ(out.bytes().size(), expected_bytes) << size;
    BitReader in(out.bytes());
    ParseContext context;
    auto header = read_descriptor_header(in, context);
    ASSERT_TRUE(header);
    EXPECT_EQ(header->size, size);
    EXPECT_EQ(header->payload_bit_offset, expected_bytes * 8);
  }
}

TEST(Descriptors, RejectsFiveByteSizes) {
  const std::uint8_t bytes[] = {0x05, 0x80, 0x80, 0x80, 0x80, 0x01};
  BitReader in(bytes, 80);
  ParseContext context;
  auto header = read_descriptor_header(in, context);
  ASSERT_FALSE(header);
  EXPECT_EQ(header.error().code, Errc::Invalid);
  EXPECT_EQ(header.error().bit_offset, 80u);
}

TEST(Descriptors, ChildPastParentIsInvalid) {
  std::vector<std::uint8_t> bad = kSceneEsd;
  bad[6] = 0x40;  // DecoderConfigDescriptor claims 64 bytes
  ParseContext context({}, Strictness::Normal, "x.mp4");
  auto esd = parse_es_descriptor(bad, context, 8 * 100);
  ASSERT_FALSE(esd);
  EXPECT_EQ(esd.error().code, Errc::Invalid);
  EXPECT_NE(esd.error().describe().find("ES_Descriptor/DecoderConfigDescriptor"), std::string::npos)
      << esd.error().describe();
  EXPECT_NE(esd.error().describe().find("byte 107"), std::string::npos) << esd.error().describe();
}

TEST(Descriptors, Mp4IodWithEsIdIncs) {
  const std::vector<std::uint8_t> iod = {0x10, 0x13, 0x00, 0x4F, 0x01, 0xFE, 0xFF, 0x62, 0xFE, 0x0E, 0x04,
                                         0x00, 0x00, 0x00, 0x01, 0x0E, 0x04, 0x00, 0x00, 0x00, 0x02};
  ParseContext context;
  auto decoded = parse_object_descriptor(iod, context);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(decoded->tag, kMp4IodTag);
  EXPECT_TRUE(decoded->is_initial());
  EXPECT_EQ(decoded->od_id, 1);
  ASSERT_TRUE(decoded->profile_levels);
  EXPECT_EQ(decoded->profile_levels->od, 0x01);
  EXPECT_EQ(decoded->profile_levels->scene, 0xFE);
  EXPECT_EQ(decoded->profile_levels->audio, 0xFF);
  EXPECT_EQ(decoded->profile_levels->visual, 0x62);
  EXPECT_EQ(decoded->es_id_incs, (std::vector<std::uint32_t>{1, 2}));
  EXPECT_EQ(encode_object_descriptor(*decoded), iod);
}

TEST(Descriptors, EsDescriptorOptionalFieldsRoundTrip) {
  EsDescriptor esd;
  esd.es_id = 0x1234;
  esd.stream_priority = 17;
  esd.depends_on_es_id = 7;
  esd.url = "stream.fba";
  esd.ocr_es_id = 9;
  esd.decoder_config.object_type_indication = 0x20;
  esd.decoder_config.stream_type = 0x04;
  esd.decoder_config.up_stream = true;
  esd.decoder_config.buffer_size_db = 0xABCDEF;
  esd.decoder_config.max_bitrate = 64000;
  esd.decoder_config.avg_bitrate = 32000;
  esd.decoder_config.decoder_specific_info = std::vector<std::uint8_t>{0x00, 0x00, 0x01, 0xB0, 0x62};
  esd.decoder_config.extensions.push_back(RawDescriptor{kProfileLevelIndicationIndexTag, {0x01}});
  esd.sl_config = SlConfig::from_predefined(0);
  esd.sl_config.use_access_unit_start = true;
  esd.sl_config.use_random_access_point = true;
  esd.sl_config.timestamp_resolution = 90000;
  esd.sl_config.timestamp_length = 33;
  esd.sl_config.au_seq_num_length = 16;
  esd.sl_config.duration_flag = true;
  esd.sl_config.time_scale = 25;
  esd.sl_config.access_unit_duration = 1;
  esd.sl_config.composition_unit_duration = 1;
  esd.language = LanguageDescriptor{0x656E67};  // "eng"
  esd.extensions.push_back(RawDescriptor{0x0D, {'G', 'P', 'A', 'C'}});
  const auto bytes = encode_es_descriptor(esd);
  ParseContext context;
  auto decoded = parse_es_descriptor(bytes, context);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(*decoded, esd);
}

TEST(Descriptors, SlConfigLengthsAreRangeChecked) {
  EsDescriptor esd;
  esd.decoder_config.stream_type = 3;
  esd.sl_config = SlConfig::from_predefined(0);
  esd.sl_config.timestamp_length = 65;
  const auto bytes = encode_es_descriptor(esd);
  ParseContext context;
  auto decoded = parse_es_descriptor(bytes, context);
  ASSERT_FALSE(decoded);
  EXPECT_EQ(decoded.error().code, Errc::Invalid);
  EXPECT_NE(decoded.error().message.find("timeStampLength"), std::string::npos);
}

TEST(Descriptors, PredefinedSlConfigs) {
  const SlConfig null_header = SlConfig::from_predefined(1);
  EXPECT_FALSE(null_header.use_timestamps);
  EXPECT_EQ(null_header.timestamp_resolution, 1000u);
  EXPECT_EQ(null_header.timestamp_length, 32);
  const SlConfig mp4 = SlConfig::from_predefined(2);
  EXPECT_TRUE(mp4.use_timestamps);
  EXPECT_EQ(mp4.timestamp_length, 0);
  EXPECT_FALSE(mp4.use_random_access_point);
}

TEST(Descriptors, NestingBeyondTheLimitIsLimitExceeded) {
  // IPMP-free way to nest: ObjectDescriptor inside an unknown OD child is skipped raw, so build
  // the depth with the limit itself: a limit of 1 stops at the ES_Descriptor inside an OD.
  ObjectDescriptor od;
  od.od_id = 5;
  EsDescriptor esd;
  esd.decoder_config.stream_type = 4;
  od.es_descriptors.push_back(esd);
  const auto bytes = encode_object_descriptor(od);
  Limits limits;
  limits.max_descriptor_depth = 1;
  ParseContext context(limits);
  auto decoded = parse_object_descriptor(bytes, context);
  ASSERT_FALSE(decoded);
  EXPECT_EQ(decoded.error().code, Errc::LimitExceeded);
}

TEST(DecoderSpecificInfo, VisualHeadersOfAnFbaStream) {
  const std::vector<std::uint8_t> dsi = {0x00, 0x00, 0x01, 0xB0, 0x62, 0x00, 0x00, 0x01, 0xB5, 0x23};
  ParseContext context;
  auto info = decode_decoder_specific_info(0x04, 0x20, dsi, context);
  ASSERT_TRUE(info) << info.error().describe();
  ASSERT_TRUE(info->has_value());
  const DecodedInfo& decoded = **info;
  EXPECT_EQ(decoded.kind, "VisualConfig");
  const auto field = [&](const std::string& name) -> const InfoField* {
    for (const auto& f : decoded.fields) if (f.name == name) return &f;
    return nullptr;
  };
  ASSERT_NE(field("profile_and_level_indication"), nullptr);
  EXPECT_EQ(std::get<std::int64_t>(field("profile_and_level_indication")->value), 0x62);
  EXPECT_EQ(std::get<std::string>(field("profile_and_level")->value), "Simple Facial Animation L2");
  EXPECT_EQ(std::get<std::int64_t>(field("visual_object_type")->value), 4);
}

TEST(DecoderSpecificInfo, AudioSpecificConfig) {
  const std::vector<std::uint8_t> dsi = {0x12, 0x10};  // AAC LC, 44100 Hz, stereo
  ParseContext context;
  auto info = decode_decoder_specific_info(0x05, 0x40, dsi, context);
  ASSERT_TRUE(info && info->has_value());
  EXPECT_EQ((*info)->kind, "AudioSpecificConfig");
  EXPECT_EQ(std::get<std::int64_t>((*info)->fields[0].value), 2);
  EXPECT_EQ(std::get<std::int64_t>((*info)->fields[2].value), 44100);
  EXPECT_EQ(std::get<std::int64_t>((*info)->fields[3].value), 2);
}

TEST(DecoderSpecificInfo, UnknownStreamsAreLeftForHex) {
  ParseContext context;
  const std::uint8_t bytes[] = {1, 2, 3};
  auto info = decode_decoder_specific_info(0x04, 0x21, bytes, context);
  ASSERT_TRUE(info);
  EXPECT_FALSE(info->has_value());
}

TEST(Descriptors, OciDescriptorsOfAnObjectDescriptor) {
  // OD 10; SegmentDescriptor 3 s + 3 s "green"; LanguageDescriptor "fre"; an OCI tag (0x41,
  // KeyWordDescriptor) kept raw.
  const std::vector<std::uint8_t> od = {0x01, 0x23, 0x02, 0x9F,
                                        0x4B, 0x16, 0x40, 0x08, 0, 0, 0, 0, 0, 0, 0x40, 0x08, 0, 0, 0, 0, 0, 0,
                                        0x05, 'g', 'r', 'e', 'e', 'n',
                                        0x43, 0x03, 'f', 'r', 'e',
                                        0x41, 0x02, 0xAA, 0xBB};
  ParseContext context;
  auto decoded = parse_object_descriptor(od, context);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  ASSERT_EQ(decoded->oci_descriptors.size(), 3u);
  const auto* segment = std::get_if<SegmentDescriptor>(&decoded->oci_descriptors[0]);
  ASSERT_NE(segment, nullptr);
  EXPECT_EQ(segment->start_time, 3.0);
  EXPECT_EQ(segment->duration, 3.0);
  EXPECT_EQ(segment->name, "green");
  const auto* language = std::get_if<LanguageDescriptor>(&decoded->oci_descriptors[1]);
  ASSERT_NE(language, nullptr);
  EXPECT_EQ(language->letters(), "fre");
  const auto* raw = std::get_if<RawDescriptor>(&decoded->oci_descriptors[2]);
  ASSERT_NE(raw, nullptr);
  EXPECT_EQ(raw->tag, 0x41);
  EXPECT_TRUE(decoded->extensions.empty());
  EXPECT_EQ(encode_object_descriptor(*decoded), od);
}

TEST(Descriptors, LanguageDescriptorOfAnEsDescriptor) {
  std::vector<std::uint8_t> esd = kSceneEsd;
  esd.insert(esd.end(), {0x43, 0x03, 'e', 'n', 'g'});
  esd[1] = std::uint8_t(esd.size() - 2);
  ParseContext context;
  auto decoded = parse_es_descriptor(esd, context);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  ASSERT_TRUE(decoded->language);
  EXPECT_EQ(decoded->language->code, 0x656E67u);
  EXPECT_TRUE(decoded->extensions.empty());
  EXPECT_EQ(encode_es_descriptor(*decoded), esd);
}

TEST(Descriptors, BadOciDescriptorsAreErrorsAtTheirByte) {
  ParseContext context;
  // LanguageDescriptor of 2 bytes (at byte 4, payload at byte 6).
  const std::vector<std::uint8_t> short_language = {0x01, 0x06, 0x02, 0x9F, 0x43, 0x02, 'e', 'n'};
  auto language = parse_object_descriptor(short_language, context);
  ASSERT_FALSE(language);
  EXPECT_EQ(language.error().code, Errc::Invalid);
  EXPECT_EQ(language.error().bit_offset, 6u * 8);

  // SegmentDescriptor of 10 bytes: its fixed fields need 17.
  std::vector<std::uint8_t> short_segment = {0x01, 0x0E, 0x02, 0x9F, 0x4B, 0x0A};
  short_segment.resize(short_segment.size() + 10, 0);
  auto fixed = parse_object_descriptor(short_segment, context);
  ASSERT_FALSE(fixed);
  EXPECT_EQ(fixed.error().code, Errc::Truncated);
  EXPECT_EQ(fixed.error().bit_offset, 6u * 8);
  EXPECT_EQ(fixed.error().context, "ObjectDescriptor/SegmentDescriptor");

  // SegmentDescriptor whose name says 9 bytes and has 2 (the length byte at byte 22).
  std::vector<std::uint8_t> long_name = {0x01, 0x17, 0x02, 0x9F, 0x4B, 0x13};
  long_name.resize(long_name.size() + 16, 0);
  long_name.insert(long_name.end(), {0x09, 'r', 'e'});
  auto name = parse_object_descriptor(long_name, context);
  ASSERT_FALSE(name);
  EXPECT_EQ(name.error().code, Errc::Truncated);
  EXPECT_EQ(name.error().bit_offset, 22u * 8);
}

TEST(UiConfig, KeySensorHasOnlyItsDeviceName) {
  const std::vector<std::uint8_t> dsi = {9, 'K', 'e', 'y', 'S', 'e', 'n', 's', 'o', 'r'};
  ParseContext context;
  auto config = parse_ui_config(dsi, context);
  ASSERT_TRUE(config) << config.error().describe();
  EXPECT_EQ(config->device_name, "KeySensor");
  EXPECT_FALSE(config->term_char);
  EXPECT_TRUE(config->ui_data.empty());
}

TEST(UiConfig, StringSensorCharactersThenDeviceData) {
  // "stringsensor" in any case; termChar '\r', delChar 0x08, then two bytes of device data.
  const std::vector<std::uint8_t> dsi = {12, 's', 't', 'r', 'i', 'n', 'g', 'S', 'E', 'N', 'S', 'O', 'R', 0x0D, 0x08, 0xAB, 0xCD};
  ParseContext context;
  auto config = parse_ui_config(dsi, context);
  ASSERT_TRUE(config) << config.error().describe();
  EXPECT_EQ(config->term_char, 0x0D);
  EXPECT_EQ(config->del_char, 0x08);
  EXPECT_EQ(config->ui_data, (std::vector<std::uint8_t>{0xAB, 0xCD}));
}

TEST(UiConfig, OtherDevicesKeepTheirBytesAsData) {
  const std::vector<std::uint8_t> dsi = {3, 'M', 'i', 'c', 0x01, 0x02};
  ParseContext context;
  auto config = parse_ui_config(dsi, context);
  ASSERT_TRUE(config);
  EXPECT_FALSE(config->term_char);
  EXPECT_EQ(config->ui_data, (std::vector<std::uint8_t>{0x01, 0x02}));
}

TEST(UiConfig, TruncationsAreErrorsAtTheirByte) {
  ParseContext context;
  auto empty = parse_ui_config({}, context, 800);
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, Errc::Truncated);
  EXPECT_EQ(empty.error().bit_offset, 800u);

  const std::vector<std::uint8_t> short_name = {9, 'K', 'e', 'y'};
  auto name = parse_ui_config(short_name, context, 800);
  ASSERT_FALSE(name);
  EXPECT_EQ(name.error().code, Errc::Truncated);
  EXPECT_EQ(name.error().bit_offset, 800u);
  EXPECT_EQ(name.error().context, "UIConfig");

  const std::vector<std::uint8_t> lone_term_char = {12, 'S', 't', 'r', 'i', 'n', 'g', 'S', 'e', 'n', 's', 'o', 'r', 0x0D};
  auto chars = parse_ui_config(lone_term_char, context, 800);
  ASSERT_FALSE(chars);
  EXPECT_EQ(chars.error().code, Errc::Truncated);
  EXPECT_EQ(chars.error().bit_offset, 800u + 13 * 8);
}

TEST(DecoderSpecificInfo, InteractionStreamsDecodeAsUiConfig) {
  const std::vector<std::uint8_t> dsi = {9, 'K', 'e', 'y', 'S', 'e', 'n', 's', 'o', 'r'};
  ParseContext context;
  auto info = decode_decoder_specific_info(0x0A, 0x00, dsi, context);
  ASSERT_TRUE(info && info->has_value());
  EXPECT_EQ((*info)->kind, "UIConfig");
  ASSERT_EQ((*info)->fields.size(), 1u);
  EXPECT_EQ((*info)->fields[0].name, "deviceName");
  EXPECT_EQ(std::get<std::string>((*info)->fields[0].value), "KeySensor");
}

}  // namespace
}  // namespace m4f::systems::od
