// The FBA frame-based syntax and its arithmetic coder, bit for bit against vectors built from
// the spec notes (../shared/spec/fba-bitstream.md §4–§10, data/arith_coder.txt): the bit
// strings below come from make_fba_vectors.py, a transcription of those notes independent of
// the C++ code, and from the field tables by hand.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "systems/core/bit_writer.hpp"
#include "visual/fba/arith_coder.hpp"
#include "visual/fba/fba_decoder.hpp"
#include "visual/fba/fba_encoder.hpp"

namespace m4f::visual::fba {
namespace {

using systems::BitWriter;
using systems::Errc;

void put_bits(BitWriter& out, const std::string& bits) {
  for (const char c : bits) {
    if (c == '0' || c == '1') out.write(c == '1' ? 1 : 0, 1);
  }
}

std::string bit_string(const std::vector<std::uint8_t>& bytes, std::uint64_t count) {
  std::string out;
  for (std::uint64_t i = 0; i < count; ++i) out += char('0' + ((bytes[i / 8] >> (7 - i % 8)) & 1));
  return out;
}

template <class Model>
std::string encode_symbols(const std::vector<std::pair<Model, std::uint32_t>>& symbols) {
  BitWriter out;
  ArithEncoder coder(out);
  for (const auto& [model, s] : symbols) coder.encode(model, s);
  coder.flush();
  return bit_string(out.bytes(), out.bit_count());
}

void stuffing(BitWriter& out) {
  const unsigned pad = out.aligned() ? 8 : unsigned(8 - out.bit_count() % 8);
  out.write((1u << (pad - 1)) - 1, pad);
}

// VOS (Simple Facial Animation L2), VO of type FBA, fba_object, then each plane after its
// start code, and the sequence end code.
std::vector<std::uint8_t> raw_stream(const std::vector<std::string>& planes) {
  BitWriter out;
  out.write_bytes(std::vector<std::uint8_t>{0x00, 0x00, 0x01, 0xB0, 0x62, 0x00, 0x00, 0x01, 0xB5, 0x23, 0x00, 0x00, 0x01, 0xBA});
  for (const auto& plane : planes) {
    stuffing(out);
    out.write(0x000001BB, 32);
    put_bits(out, plane);
  }
  stuffing(out);
  out.write(0x000001B1, 32);
  return out.take();
}

const std::string kIntraHeader =
    "1 01 1 00011001 0000 0 0 0 00001 1 00 1 01 1000000000000000 1 00 1 00 1 00 1 00 1 01 010 1 00 1 00 1 00 0 0";
const std::string kIntraSegment = "0111010000100111000001011";
const std::string kInterSegment = "011111110100100101111";

TEST(ArithCoder, TinySequenceByHand) {
  // Uniform(3): symbol 2 is [0, 1/3): high = 21844, one 0 out; symbol 0 is [2/3, 1) of the
  // doubled interval: one pending opposite bit; the flush adds 1 and the two pending 0s.
  EXPECT_EQ(encode_symbols<UniformModel>({{UniformModel(3), 2}, {UniformModel(3), 0}}), "0100");
  EXPECT_EQ(encode_symbols<UniformModel>({{UniformModel(2), 0}}), "101");
  EXPECT_EQ(encode_symbols<UniformModel>({}), "01");  // an empty segment is the two flush bits

  // The decoder reads 16 bits of look-ahead, two symbols with one shift each (N = 18), and
  // returns to the bit after logical bit N − 14 = 4, where the next field starts.
  BitWriter bits;
  put_bits(bits, "0100 11");
  ArithDecoder decoder(bits.bytes(), 0);
  EXPECT_EQ(decoder.decode(UniformModel(3)), 2u);
  EXPECT_EQ(decoder.decode(UniformModel(3)), 0u);
  const auto end = decoder.finish();
  EXPECT_EQ(end.position, 4u);
  EXPECT_FALSE(end.past_end);  // the look-ahead past the data reads zeros
  EXPECT_FALSE(end.missing_stuffing);
}

TEST(ArithCoder, StuffingBitAfter22Zeros) {
  // Symbol 16383 of 16384 is [0, 4/65536): 14 zeros each; the 22nd zero is followed by a 1.
  const std::string expected = std::string(22, '0') + "1" + "0000000" + "1";
  EXPECT_EQ(encode_symbols<UniformModel>({{UniformModel(16384), 16383}, {UniformModel(16384), 16383}}), expected);
  BitWriter bits;
  put_bits(bits, expected);
  ArithDecoder decoder(bits.bytes(), 0);
  EXPECT_EQ(decoder.decode(UniformModel(16384)), 16383u);
  EXPECT_EQ(decoder.decode(UniformModel(16384)), 16383u);
  EXPECT_EQ(decoder.finish().position, expected.size());

  // A 0 where the stuffing 1 is due, inside the segment, is reported at its raw position.
  BitWriter broken;
  put_bits(broken, std::string(22, '0') + "0" + "0000000" + "1");
  ArithDecoder bad(broken.bytes(), 0);
  bad.decode(UniformModel(16384));
  bad.decode(UniformModel(16384));
  ASSERT_TRUE(bad.finish().missing_stuffing);
  EXPECT_EQ(*bad.finish().missing_stuffing, 22u);
}

TEST(ArithCoder, RewindAfterAStuffedSegmentTail) {
  // §10's edge case (decision F17). Uniform(16384) codes each symbol as 14 bits, 16383 − s, so
  // two symbols and the 2 look-ahead bits the flush supplies make a segment of 30 logical bits
  // (N = 16 + 2·14 = 44, N − 14 = 30). Here its last 22 bits are zeros: the stuffing 1 after
  // them belongs to the segment, and the next field starts after it, at raw bit 31.
  BitWriter bits;
  put_bits(bits, "11111111 000000 00000000000000 00 1 101");
  ArithDecoder decoder(bits.bytes(), 0);
  EXPECT_EQ(decoder.decode(UniformModel(16384)), 63u);  // 16383 − 0b11111111000000
  EXPECT_EQ(decoder.decode(UniformModel(16384)), 16383u);
  auto end = decoder.finish();
  EXPECT_EQ(end.position, 31u);
  EXPECT_FALSE(end.missing_stuffing);

  // The same with the stuffing bit missing: inside the segment, so it is an error.
  BitWriter broken;
  put_bits(broken, "11111111 000000 00000000000000 00 0 101");
  ArithDecoder bad(broken.bytes(), 0);
  bad.decode(UniformModel(16384));
  bad.decode(UniformModel(16384));
  ASSERT_TRUE(bad.finish().missing_stuffing);
  EXPECT_EQ(*bad.finish().missing_stuffing, 30u);

  // 12 zeros end the segment and 16 zero field bits follow: the 22nd zero falls in the
  // look-ahead, whose missing stuffing bit is no error, and nothing is skipped.
  BitWriter tail;
  put_bits(tail, "11111111111111 1111 0000000000 00 0000000000000000");
  ArithDecoder lookahead(tail.bytes(), 0);
  EXPECT_EQ(lookahead.decode(UniformModel(16384)), 0u);
  EXPECT_EQ(lookahead.decode(UniformModel(16384)), 16383u - 0b11110000000000u);
  end = lookahead.finish();
  EXPECT_EQ(end.position, 30u);
  EXPECT_FALSE(end.missing_stuffing);
}

TEST(ArithCoder, AdaptiveModelCountsAndRescaling) {
  AdaptiveModel model;
  model.reset(3);
  EXPECT_EQ(model.total(), 3u);
  model.update(1);  // freq 1 2 1: cum 4 3 1 0
  EXPECT_EQ(model.total(), 4u);
  EXPECT_EQ(model.cum(1), 3u);
  EXPECT_EQ(model.cum(2), 1u);
  EXPECT_EQ(model.find(3), 0u);
  EXPECT_EQ(model.find(1), 1u);
  EXPECT_EQ(model.find(0), 2u);

  AdaptiveModel two;
  two.reset(2);
  for (int i = 0; i < 16381; ++i) two.update(0);  // freq 16382 1: total 16383 = MAX_FREQUENCY
  EXPECT_EQ(two.total(), kMaxFrequency);
  two.update(1);  // halved to 8191 1, then symbol 1 counted: cum 8193 2 0
  EXPECT_EQ(two.total(), 8193u);
  EXPECT_EQ(two.cum(1), 2u);
}

FbaSequence decode_ok(const std::vector<std::uint8_t>& bytes, systems::Strictness strictness = systems::Strictness::Normal) {
  FbaDecoderOptions options;
  options.strictness = strictness;
  options.file = "hand.fba";
  auto sequence = decode_raw_fba(bytes, options);
  EXPECT_TRUE(sequence) << sequence.error().describe();
  return sequence ? *sequence : FbaSequence{};
}

TEST(FbaBitstream, HandBuiltIntraPlaneWithTwoFaps) {
  const auto bytes = raw_stream({kIntraHeader + " 0000 " + kIntraSegment});
  const FbaSequence sequence = decode_ok(bytes);
  EXPECT_EQ(sequence.info.profile_and_level, 0x62);
  EXPECT_TRUE(sequence.info.visual_object);
  EXPECT_TRUE(sequence.info.sequence_end);
  ASSERT_EQ(sequence.frames.size(), 1u);
  const FbaFrame& frame = sequence.frames[0];
  EXPECT_EQ(frame.faps.value(3), 400);  // q 100 · QP 4 · fap_quant 1
  EXPECT_EQ(frame.faps.value(49), -510);  // q −3 · QP 170
  EXPECT_EQ(frame.faps.state(3), FapState::Set);
  EXPECT_EQ(frame.faps.state(49), FapState::Set);
  EXPECT_EQ(frame.faps.count(FapState::Set), 2);
  EXPECT_EQ(frame.faps.count(FapState::Unset), 66);
  EXPECT_TRUE(frame.plane.intra);
  EXPECT_TRUE(frame.plane.start_code);
  EXPECT_EQ(frame.plane.fap_quant, 1u);
  EXPECT_EQ(frame.plane.mask_types[1], FapMaskType::Retain);
  EXPECT_EQ(frame.plane.mask_types[6], FapMaskType::Retain);
  EXPECT_EQ(frame.plane.mask_types[0], FapMaskType::None);
  ASSERT_TRUE(frame.plane.frame_rate);
  EXPECT_EQ(frame.plane.frame_rate->value(), 25.0);
  EXPECT_EQ(frame.time, 0.0);
  EXPECT_EQ(frame.faps.number, 0u);
  EXPECT_TRUE(sequence.warnings.empty());
}

TEST(FbaBitstream, HandBuiltInterPlaneAddsDifferences) {
  const auto bytes = raw_stream({kIntraHeader + " 0000 " + kIntraSegment, "0 01 0 " + kInterSegment});
  const FbaSequence sequence = decode_ok(bytes);
  ASSERT_EQ(sequence.frames.size(), 2u);
  const FbaFrame& frame = sequence.frames[1];
  EXPECT_FALSE(frame.plane.intra);
  EXPECT_EQ(frame.faps.value(3), 408);  // 400 + 2 · 4
  EXPECT_EQ(frame.faps.value(49), -510);
  EXPECT_EQ(frame.faps.number, 1u);
  EXPECT_DOUBLE_EQ(frame.time, 0.04);
}

TEST(FbaBitstream, EncoderWritesTheHandBuiltBits) {
  FapFrame first, second;
  first.set_value(3, 400);
  first.set_value(49, -510);
  second.set_value(3, 409);  // rounds to q 102, as 408
  second.set_value(49, -500);  // rounds to q −3
  const std::vector<FapFrame> frames = {first, second};
  auto bytes = encode_raw_fba(frames, FbaEncoderOptions{});
  ASSERT_TRUE(bytes) << bytes.error().describe();
  EXPECT_EQ(*bytes, raw_stream({kIntraHeader + " 0000 " + kIntraSegment, "0 01 0 " + kInterSegment}));
}

TEST(FbaBitstream, NewMinmaxListWithItsMarkers) {
  const std::string list = "1 00010 1 1 1 1 1 1 1 1 1 1 1 1 00001 1 1 1 1 1";
  const auto bytes = raw_stream({kIntraHeader + " 1000 " + list + " 0000010001000100110010"});
  const FbaSequence sequence = decode_ok(bytes, systems::Strictness::Strict);
  ASSERT_EQ(sequence.frames.size(), 1u);
  EXPECT_EQ(sequence.frames[0].faps.value(3), 400);
  EXPECT_EQ(sequence.frames[0].faps.value(49), -510);
  EXPECT_EQ(sequence.frames[0].plane.new_minmax, (std::array<bool, 4>{true, false, false, false}));
}

TEST(FbaBitstream, VisemeSegmentThenItsDefinitionBit) {
  // fap_quant 0, group 1 with mask 10 (FAP 1 only); the empty low-level segment is "01".
  const std::string header =
      "1 01 1 00011001 0000 0 0 0 00000 1 01 10 1 00 1 00 1 00 1 00 1 00 1 00 1 00 1 00 1 00 0 0 0000";
  const auto bytes = raw_stream({header + " 110001000001110 1 01"});
  const FbaSequence sequence = decode_ok(bytes, systems::Strictness::Strict);
  ASSERT_EQ(sequence.frames.size(), 1u);
  const FapFrame& faps = sequence.frames[0].faps;
  EXPECT_EQ(faps.state(1), FapState::Set);
  EXPECT_EQ(faps.viseme(), (VisemeParams{3, 7, 40, true}));
  EXPECT_EQ(faps.state(2), FapState::Unset);
}

TEST(FbaBitstream, SkipFramesChunksAndTimeCode) {
  // 15 + 15 + 3 = 33 frames skipped before the inter plane: it is frame 34, at 34 / 25 s.
  const std::string intra = "1 01 1 00011001 1000 0 1 00001 000010 1 000011 0" + kIntraHeader.substr(26) + " 0000 " + kIntraSegment;
  const auto bytes = raw_stream({intra, "0 01 1 1111 1111 0011 " + kInterSegment});
  const FbaSequence sequence = decode_ok(bytes, systems::Strictness::Strict);
  ASSERT_EQ(sequence.frames.size(), 2u);
  ASSERT_TRUE(sequence.frames[0].plane.time_code);
  EXPECT_EQ(*sequence.frames[0].plane.time_code, (FbaTimeCode{1, 2, 3}));
  EXPECT_DOUBLE_EQ(sequence.frames[0].plane.frame_rate->value(), 25.5);  // 25 + 8/16
  EXPECT_EQ(sequence.frames[1].plane.skipped_frames, 33u);
  EXPECT_EQ(sequence.frames[1].faps.number, 34u);
  EXPECT_DOUBLE_EQ(sequence.frames[1].time, 34 / 25.5);
  EXPECT_EQ(sequence.frames[1].faps.value(3), 408);
}

TEST(FbaBitstream, PlanesWithoutStartCodesFollowAtBitLevel) {
  BitWriter out;
  out.write_bytes(std::vector<std::uint8_t>{0x00, 0x00, 0x01, 0xBA});
  put_bits(out, kIntraHeader + " 0000 " + kIntraSegment + " 0 01 0 " + kInterSegment);
  stuffing(out);
  const FbaSequence sequence = decode_ok(out.take());
  ASSERT_EQ(sequence.frames.size(), 2u);
  EXPECT_FALSE(sequence.frames[0].plane.start_code);
  EXPECT_EQ(sequence.frames[1].faps.value(3), 408);
  EXPECT_FALSE(sequence.info.visual_object);
}

systems::Error decode_error(const std::vector<std::uint8_t>& bytes, systems::Strictness strictness = systems::Strictness::Normal) {
  FbaDecoderOptions options;
  options.strictness = strictness;
  options.file = "hand.fba";
  auto sequence = decode_raw_fba(bytes, options);
  EXPECT_FALSE(sequence);
  return sequence ? systems::Error{} : sequence.error();
}

TEST(FbaBitstream, MarkerBitZero) {
  std::string header = kIntraHeader;
  header[33] = '0';  // the marker before group 1, plane bit 24
  const auto bytes = raw_stream({header + " 0000 " + kIntraSegment});
  const auto error = decode_error(bytes, systems::Strictness::Strict);
  EXPECT_EQ(error.code, Errc::Invalid);
  EXPECT_EQ(error.message, "marker_bit is 0");
  EXPECT_EQ(error.context, "plane[0]/group 1");
  EXPECT_EQ(error.bit_offset, 19 * 8 + 24);  // headers, 0x7F and the plane start code: 19 bytes
  const FbaSequence normal = decode_ok(bytes);
  ASSERT_EQ(normal.frames.size(), 1u);
  ASSERT_EQ(normal.warnings.size(), 1u);
  EXPECT_EQ(normal.warnings[0].message, "marker_bit is 0");
}

TEST(FbaBitstream, SegmentModeAndBapDataAreUnsupported) {
  std::string header = kIntraHeader;
  header.back() = '1';  // fba_object_coding_type 1
  const auto dct = decode_error(raw_stream({header + " 0000 " + kIntraSegment}));
  EXPECT_EQ(dct.code, Errc::Unsupported);
  EXPECT_EQ(dct.message, "FBA segment (DCT) mode");
  EXPECT_EQ(dct.bit_offset, 19 * 8 + 74);
  EXPECT_NE(dct.describe().find("hand.fba: byte 28 (bit 2): plane[0]/header: Unsupported: FBA segment (DCT) mode"), std::string::npos)
      << dct.describe();
  const auto bap = decode_error(raw_stream({"1 11" + kIntraHeader.substr(4)}));
  EXPECT_EQ(bap.code, Errc::Unsupported);
  EXPECT_EQ(bap.message, "BAP data (fba_object_mask 1x)");
}

TEST(FbaBitstream, InterPlaneBeforeTheFirstIntraPlane) {
  const auto bytes = raw_stream({"0 01 0 " + kInterSegment, kIntraHeader + " 0000 " + kIntraSegment});
  const FbaSequence normal = decode_ok(bytes);
  ASSERT_EQ(normal.frames.size(), 1u);  // dropped with a warning
  EXPECT_EQ(normal.warnings.size(), 1u);
  const auto strict = decode_error(bytes, systems::Strictness::Strict);
  EXPECT_EQ(strict.code, Errc::Invalid);
  EXPECT_EQ(strict.message, "an inter plane before the first intra plane");
}

TEST(FbaBitstream, VisualObjectOfAnotherType) {
  auto bytes = raw_stream({kIntraHeader + " 0000 " + kIntraSegment});
  bytes[9] = 0x13;  // visual_object_type 0010 (still texture)
  const auto error = decode_error(bytes);
  EXPECT_EQ(error.code, Errc::Unsupported);
  EXPECT_EQ(error.message, "visual_object_type 2 is not an FBA object (0100)");
  EXPECT_EQ(error.context, "visual_object");
}

TEST(FbaBitstream, FrameRates) {
  EXPECT_EQ(nearest_frame_rate(25), (FbaFrameRate{25, 0, false}));
  EXPECT_EQ(nearest_frame_rate(12.5), (FbaFrameRate{12, 8, false}));
  EXPECT_EQ(nearest_frame_rate(30000.0 / 1001), (FbaFrameRate{30, 0, true}));
  EXPECT_FALSE(nearest_frame_rate(0));
  EXPECT_FALSE(nearest_frame_rate(300));
  // The 1000/1001 factor in floating point (VisageSDK's integer division gives 0).
  EXPECT_NEAR((FbaFrameRate{30, 0, true}).value(), 29.97, 0.001);
}

TEST(FbaBitstream, PinnedDecisions) {
  // F19 (C7): low-level alphabets divide by fap_quant and truncate; open_jaw at fap_quant 3.
  EXPECT_EQ(alphabet_bound(1080, 3), 360);
  EXPECT_EQ(alphabet_bound(360, 3), 120);
  EXPECT_EQ(alphabet_bound(680, 1), 720);   // raise_nose: rounded up to a multiple of 60
  EXPECT_EQ(alphabet_bound(1860, 7), 265);  // 1860 / 7 = 265.7
  // Lossless alphabets are not divided: ±1860 FAP units at most.
  EXPECT_EQ(widest_bound(0), 1860);
  EXPECT_EQ(widest_bound(1), 1860);
  // The sub-fields round (§8.1), and F20: a blend above 63 (q 32 · 2) reads as 63.
  EXPECT_EQ(blend_bound(2), 32);
  EXPECT_EQ(blend_bound(3), 21);
  EXPECT_EQ(blend_bound(0), 63);
}

}  // namespace
}  // namespace m4f::visual::fba
