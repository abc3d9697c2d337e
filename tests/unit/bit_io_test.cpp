#include <gtest/gtest.h>

#include "systems/core/bit_reader.hpp"
#include "systems/core/bit_writer.hpp"
#include "systems/core/checked_math.hpp"
#include "systems/core/parse_context.hpp"

namespace m4f::systems {
namespace {

TEST(BitReader, ReadsMostSignificantBitFirst) {
  const std::uint8_t bytes[] = {0b1011'0010, 0b0111'1111, 0xFF};
  BitReader in(bytes);
  EXPECT_EQ(in.read(1), 1u);
  EXPECT_EQ(in.read(3), 0b011u);
  EXPECT_EQ(in.read(6), 0b0010'01u);
  EXPECT_EQ(in.position(), 10u);
  EXPECT_EQ(in.read(14), 0b11'1111'1111'1111u);
  EXPECT_FALSE(in.failed());
  EXPECT_EQ(in.bits_left(), 0u);
}

TEST(BitReader, ReadsSixtyFourBitsAcrossBytes) {
  const std::uint8_t bytes[] = {0xF1, 0x23, 0x45, 0x67, 0x89, 0xAB, 0xCD, 0xEF, 0x80};
  BitReader in(bytes);
  in.skip(4);
  EXPECT_EQ(in.read(64), 0x123456789ABCDEF8ull);
}

TEST(BitReader, PastTheEndIsStickyAndYieldsZero) {
  const std::uint8_t bytes[] = {0xFF};
  BitReader in(bytes, 800);
  EXPECT_EQ(in.read(6), 0x3Fu);
  EXPECT_EQ(in.read(3), 0u);
  EXPECT_TRUE(in.failed());
  EXPECT_EQ(in.read(1), 0u);
  EXPECT_TRUE(in.failed());
  EXPECT_EQ(in.bits_left(), 0u);
  EXPECT_EQ(in.file_bit_offset(), 808u);
}

TEST(BitReader, UnalignedByteCopyAndAlign) {
  const std::uint8_t bytes[] = {0xAB, 0xCD, 0xEF};
  BitReader in(bytes);
  in.skip(4);
  std::uint8_t out[2];
  in.read_bytes(out);
  EXPECT_EQ(out[0], 0xBC);
  EXPECT_EQ(out[1], 0xDE);
  in.align();
  EXPECT_EQ(in.position(), 24u);
  EXPECT_EQ(in.peek(1), 0u);
}

TEST(BitReader, SeekClearsTheErrorFlag) {
  const std::uint8_t bytes[] = {0x80};
  BitReader in(bytes);
  in.read(16);
  ASSERT_TRUE(in.failed());
  in.seek(0);
  EXPECT_FALSE(in.failed());
  EXPECT_EQ(in.read(1), 1u);
}

TEST(BitWriter, MirrorsTheReaderBitForBit) {
  BitWriter out;
  out.write(1, 1);
  out.write(0b011, 3);
  out.write(0b001001, 6);
  out.write(0x3FFF, 14);
  ASSERT_EQ(out.bit_count(), 24u);
  const std::vector<std::uint8_t> expected = {0b1011'0010, 0b0111'1111, 0xFF};
  EXPECT_EQ(out.bytes(), expected);
}

TEST(BitWriter, AlignsWithZerosOrOnes) {
  BitWriter zeros;
  zeros.write(1, 1);
  zeros.align();
  BitWriter ones;
  ones.write(0, 1);
  ones.align(true);
  EXPECT_EQ(zeros.bytes(), std::vector<std::uint8_t>{0x80});
  EXPECT_EQ(ones.bytes(), std::vector<std::uint8_t>{0x7F});
}

TEST(BitWriter, UnalignedBytesAndSixtyFourBitValues) {
  BitWriter out;
  out.write(0xA, 4);
  const std::uint8_t payload[] = {0xBC, 0xDE};
  out.write_bytes(payload);
  out.write(0xF, 4);
  out.write(0x0123456789ABCDEFull, 64);
  const std::vector<std::uint8_t> expected = {0xAB, 0xCD, 0xEF, 0x01, 0x23, 0x45, 0x67, 0x89, 0xAB, 0xCD, 0xEF};
  EXPECT_EQ(out.bytes(), expected);
}

TEST(CheckedMath, DetectsOverflow) {
  EXPECT_EQ(checked_add(1, 2), 3u);
  EXPECT_FALSE(checked_add(~0ull, 1).has_value());
  EXPECT_FALSE(checked_mul(1ull << 40, 1ull << 40).has_value());
  EXPECT_TRUE(range_fits(10, 5, 15));
  EXPECT_FALSE(range_fits(10, 6, 15));
  EXPECT_FALSE(range_fits(~0ull, 2, 15));
}

TEST(Error, DescribesFileOffsetContextAndCode) {
  ParseContext context({}, Strictness::Normal, "in.mp4");
  context.push("moov");
  context.push("trak[2]");
  const Error error = context.error(Errc::Invalid, 1234 * 8 + 3, "bad size");
  EXPECT_EQ(error.describe(), "in.mp4: byte 1234 (bit 3): moov/trak[2]: Invalid: bad size");
}

}  // namespace
}  // namespace m4f::systems
