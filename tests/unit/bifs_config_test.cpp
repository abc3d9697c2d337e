// BIFSConfig / BIFSv2Config layouts (../shared/spec/bifs.md §2).
#include <gtest/gtest.h>

#include "systems/od/bifs_config.hpp"

namespace m4f::systems::od {
namespace {

TEST(BifsConfig, VersionOneWithSize) {
  const std::vector<std::uint8_t> bytes = {0x08, 0x28, 0x0C, 0x80, 0x0C, 0x80};
  ParseContext context;
  auto config = parse_bifs_config(bytes, 0x01, context);
  ASSERT_TRUE(config) << config.error().describe();
  EXPECT_EQ(config->version, 1u);
  EXPECT_EQ(config->node_id_bits, 1u);
  EXPECT_EQ(config->route_id_bits, 0u);
  EXPECT_TRUE(config->is_command_stream);
  EXPECT_FALSE(config->pixel_metric);
  EXPECT_TRUE(config->has_size);
  EXPECT_EQ(config->pixel_width, 400u);
  EXPECT_EQ(config->pixel_height, 400u);
  EXPECT_EQ(encode_bifs_config(*config), bytes);
}

TEST(BifsConfig, IsmaVersionTwo) {
  // mp4v2's ISMA BIFSv2Config (data/bifs/isma_bifs_vectors.txt) [high].
  const std::vector<std::uint8_t> bytes = {0x00, 0x00, 0x60};
  ParseContext context;
  auto config = parse_bifs_config(bytes, 0x02, context);
  ASSERT_TRUE(config) << config.error().describe();
  EXPECT_EQ(config->version, 2u);
  EXPECT_EQ(config->node_id_bits, 0u);
  EXPECT_EQ(config->proto_id_bits, 0u);
  EXPECT_TRUE(config->is_command_stream);
  EXPECT_TRUE(config->pixel_metric);
  EXPECT_FALSE(config->has_size);
  EXPECT_EQ(encode_bifs_config(*config), bytes);
}

TEST(BifsConfig, WrongOtiFallsBackLikeGpacOutsideStrict) {
  const std::vector<std::uint8_t> bytes = {0x00, 0x00, 0x60};
  ParseContext normal;
  auto config = parse_bifs_config(bytes, 0x01, normal);
  ASSERT_TRUE(config);
  EXPECT_EQ(config->version, 2u);
  EXPECT_EQ(normal.warnings().size(), 1u);
  ParseContext strict({}, Strictness::Strict);
  EXPECT_FALSE(parse_bifs_config(bytes, 0x01, strict));
}

TEST(BifsConfig, AnimationMaskRoundTrip) {
  BifsConfig config;
  config.version = 1;
  config.node_id_bits = 6;
  config.is_command_stream = false;
  config.random_access = true;
  config.animated_node_ids = {5, 63};
  const auto bytes = encode_bifs_config(config);
  ParseContext context;
  auto decoded = parse_bifs_config(bytes, 0x01, context);
  ASSERT_TRUE(decoded) << decoded.error().describe();
  EXPECT_EQ(*decoded, config);
}

TEST(BifsConfig, TruncatedIsReported) {
  const std::vector<std::uint8_t> bytes = {0x08, 0x28};
  ParseContext context;
  auto config = parse_bifs_config(bytes, 0x01, context);
  ASSERT_FALSE(config);
  EXPECT_EQ(config.error().code, Errc::Truncated);
  EXPECT_EQ(config.error().context, "BIFSConfig");
}

}  // namespace
}  // namespace m4f::systems::od
