// OD commands of ISO/IEC 14496-1 §7.2.5, byte strings from ../shared/spec/systems.md §3.
#include <gtest/gtest.h>

#include "systems/od/commands.hpp"

namespace m4f::systems::od {
namespace {

TEST(OdCommands, ObjectDescriptorUpdateWithUrl) {
  // MP4_OD 10 with URL "a.mp4" in an ObjectDescriptorUpdate.
  const std::vector<std::uint8_t> au = {0x01, 0x0A, 0x11, 0x08, 0x02, 0xBF, 0x05, 'a', '.', 'm', 'p', '4'};
  ParseContext context;
  auto commands = decode_od_commands(au, context);
  ASSERT_TRUE(commands) << commands.error().describe();
  ASSERT_EQ(commands->size(), 1u);
  const auto& update = std::get<ObjectDescriptorUpdate>((*commands)[0]);
  ASSERT_EQ(update.descriptors.size(), 1u);
  EXPECT_EQ(update.descriptors[0].tag, kMp4OdTag);
  EXPECT_EQ(update.descriptors[0].od_id, 10);
  EXPECT_EQ(update.descriptors[0].url, "a.mp4");
  EXPECT_EQ(encode_od_commands(*commands), au);
}

TEST(OdCommands, ObjectDescriptorRemoveUsesTenBitIds) {
  const std::vector<std::uint8_t> au = {0x02, 0x03, 0x02, 0x81, 0x40};  // OD 10 and 20
  ParseContext context;
  auto commands = decode_od_commands(au, context);
  ASSERT_TRUE(commands);
  EXPECT_EQ(std::get<ObjectDescriptorRemove>((*commands)[0]).od_ids, (std::vector<std::uint16_t>{10, 20}));
  EXPECT_EQ(encode_od_commands(*commands), au);
}

TEST(OdCommands, EsDescriptorRemove) {
  const std::vector<std::uint8_t> au = {0x04, 0x06, 0x02, 0x80, 0x00, 0x14, 0x00, 0x1E};
  ParseContext context;
  auto commands = decode_od_commands(au, context);
  ASSERT_TRUE(commands);
  const auto& remove = std::get<EsDescriptorRemove>((*commands)[0]);
  EXPECT_EQ(remove.od_id, 10);
  EXPECT_FALSE(remove.by_reference);
  EXPECT_EQ(remove.es_ids, (std::vector<std::uint16_t>{20, 30}));
  EXPECT_EQ(encode_od_commands(*commands), au);
}

TEST(OdCommands, EsDescriptorUpdateIsReadAtBitTen) {
  EsDescriptor esd;
  esd.es_id = 30;
  esd.decoder_config.stream_type = 4;
  esd.decoder_config.object_type_indication = 0x20;
  const std::vector<Command> commands = {EsDescriptorUpdate{10, {esd}, {}}};
  const auto au = encode_od_commands(commands);
  // tag, size, then ODID 10 (0000001010) followed directly by the ES_Descriptor tag 0x03.
  ASSERT_GE(au.size(), 5u);
  EXPECT_EQ(au[2], 0x02);
  EXPECT_EQ(au[3], 0x80 | (0x03 >> 2));
  EXPECT_EQ(au[4] >> 6, 0x03 & 0x3);
  ParseContext context;
  auto decoded = decode_od_commands(au, context);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  const auto& update = std::get<EsDescriptorUpdate>((*decoded)[0]);
  EXPECT_EQ(update.od_id, 10);
  ASSERT_EQ(update.descriptors.size(), 1u);
  EXPECT_EQ(update.descriptors[0], esd);
}

TEST(OdCommands, SeveralCommandsInOneAccessUnit) {
  ObjectDescriptor od;
  od.tag = kMp4OdTag;
  od.od_id = 3;
  od.es_id_refs = {1, 2};
  const std::vector<Command> commands = {ObjectDescriptorUpdate{{od}}, ObjectDescriptorRemove{{4}},
                                         EsDescriptorRemove{3, {1}, true}, ObjectDescriptorExecute{{3}},
                                         OtherCommand{0x06, {0x01, 0x02}}};
  const auto au = encode_od_commands(commands);
  ParseContext context;
  auto decoded = decode_od_commands(au, context);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(*decoded, commands);
}

TEST(OdCommands, CommandSizePastTheAccessUnit) {
  const std::vector<std::uint8_t> first = {0x02, 0x02, 0x02, 0x80};
  std::vector<std::uint8_t> au = first;
  au.insert(au.end(), {0x02, 0x09, 0x02, 0x80});  // claims 9 bytes, has 2
  {
    ParseContext normal;
    auto commands = decode_od_commands(au, normal, 8 * 1000);
    ASSERT_TRUE(commands);
    EXPECT_EQ(commands->size(), 1u);
    ASSERT_EQ(normal.warnings().size(), 1u);
    EXPECT_NE(normal.warnings()[0].describe().find("byte 1004"), std::string::npos) << normal.warnings()[0].describe();
  }
  ParseContext strict({}, Strictness::Strict);
  auto commands = decode_od_commands(au, strict, 8 * 1000);
  ASSERT_FALSE(commands);
  EXPECT_EQ(commands.error().code, Errc::Invalid);
  EXPECT_EQ(commands.error().bit_offset, 8u * 1004);
  EXPECT_NE(commands.error().context.find("command[1]/ObjectDescriptorRemove"), std::string::npos);
}

TEST(OdCommands, TrailingZeroPaddingIsAccepted) {
  const std::vector<std::uint8_t> au = {0x02, 0x02, 0x02, 0x80, 0x00, 0x00};
  ParseContext context;
  auto commands = decode_od_commands(au, context);
  ASSERT_TRUE(commands);
  EXPECT_EQ(commands->size(), 1u);
}

TEST(OdCommands, ForbiddenTagIsInvalid) {
  const std::vector<std::uint8_t> au = {0xFF, 0x01, 0x00};
  ParseContext context;
  auto commands = decode_od_commands(au, context);
  ASSERT_FALSE(commands);
  EXPECT_EQ(commands.error().code, Errc::Invalid);
}

}  // namespace
}  // namespace m4f::systems::od
