// FbaEncoder → FbaDecoder on synthetic sequences: lossless at fap_quant 0, within half a step at
// 1..3, the masks, new_minmax, skipping, the symmetry tool, clamping, chunked raw input and an
// MP4 track written with our own box writer; and the decoder-side completion rules.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include <unistd.h>
#include <vector>

#include "systems/demux/demuxer.hpp"
#include "systems/mp4/mp4_writer.hpp"
#include "visual/fba/fap_completion.hpp"
#include "visual/fba/fba_decoder.hpp"
#include "visual/fba/fba_encoder.hpp"

namespace m4f::visual::fba {
namespace {

// A smooth random walk of FAPs 3..68 (a few unset), with visemes and expressions.
std::vector<FapFrame> synthetic(std::size_t count, unsigned seed, bool high_level = true, int scale = 1) {
  std::mt19937 random(seed);
  std::vector<FapFrame> frames(count);
  std::array<double, kFapCount + 1> phase{};
  for (auto& p : phase) p = std::uniform_real_distribution<double>(0, 6.28)(random);
  for (std::size_t t = 0; t < count; ++t) {
    FapFrame& frame = frames[t];
    for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
      if (f % 11 == 0) continue;
      const FapInfo& fap = *fap_info(f);
      const double amplitude = 0.3 * fap.i_max * std::min<int>(fap.quant_step, 8) * scale / 8.0;
      frame.set_value(f, std::int32_t(std::lround(amplitude * std::sin(phase[std::size_t(f)] + 0.07 * double(t)) +
                                                  std::uniform_int_distribution<int>(-3, 3)(random))));
    }
    if (high_level) {
      frame.set_viseme({std::uint8_t(t / 7 % 15), std::uint8_t(t / 5 % 15), std::uint8_t(t * 3 % 64), t % 9 == 0});
      frame.set_expression({std::uint8_t(t / 13 % 7), std::uint8_t(t % 64), std::uint8_t(t / 3 % 7), std::uint8_t(63 - t % 64),
                            t == 0, false});
    }
  }
  return frames;
}

FbaSequence round_trip(const std::vector<FapFrame>& frames, const FbaEncoderOptions& options, FbaEncoderStats* stats = nullptr) {
  auto bytes = encode_raw_fba(frames, options, stats);
  EXPECT_TRUE(bytes) << bytes.error().describe();
  if (!bytes) return {};
  FbaDecoderOptions strict;
  strict.strictness = systems::Strictness::Strict;
  auto decoded = decode_raw_fba(*bytes, strict);
  EXPECT_TRUE(decoded) << decoded.error().describe();
  return decoded ? *decoded : FbaSequence{};
}

int half_step(unsigned fap_quant, int fap) { return int(fap_step(fap, fap_quant) / 2); }

// `completed`: the decoder's output went through complete_faps, so a FAP may be Interpolated.
void expect_close(const FapFrame& in, const FapFrame& out, unsigned fap_quant, const std::string& where, bool completed = false) {
  SCOPED_TRACE(where);
  for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
    if (in.state(f) == FapState::Unset) {
      EXPECT_NE(out.state(f), FapState::Set) << "FAP " << f;
      continue;
    }
    if (!completed || out.state(f) != FapState::Interpolated) {
      EXPECT_EQ(out.state(f), FapState::Set) << "FAP " << f;
    }
    EXPECT_LE(std::abs(in.value(f) - out.value(f)), half_step(fap_quant, f)) << "FAP " << f;
  }
  const int blend = int(fap_quant) / 2;
  EXPECT_EQ(out.viseme().select1, in.viseme().select1);
  EXPECT_EQ(out.viseme().select2, in.viseme().select2);
  EXPECT_LE(std::abs(in.viseme().blend - out.viseme().blend), blend);
  EXPECT_EQ(out.viseme().define, in.viseme().define);
  EXPECT_EQ(out.expression().select1, in.expression().select1);
  EXPECT_LE(std::abs(in.expression().intensity1 - out.expression().intensity1), blend);
  EXPECT_LE(std::abs(in.expression().intensity2 - out.expression().intensity2), blend);
  EXPECT_EQ(out.expression().init_face, in.expression().init_face);
}

TEST(FbaRoundTrip, LosslessAtFapQuantZero) {
  const auto frames = synthetic(200, 1, true, 0);
  FbaEncoderOptions options;
  options.fap_quant = 0;
  const FbaSequence decoded = round_trip(frames, options);
  ASSERT_EQ(decoded.frames.size(), frames.size());
  for (std::size_t t = 0; t < frames.size(); ++t) {
    expect_close(frames[t], decoded.frames[t].faps, 0, "frame " + std::to_string(t));
    EXPECT_EQ(decoded.frames[t].faps.number, t);
    EXPECT_DOUBLE_EQ(decoded.frames[t].time, double(t) / 25);
  }
}

TEST(FbaRoundTrip, WithinHalfAStepAtFapQuantOneToThree) {
  const auto frames = synthetic(120, 2);
  for (unsigned q = 1; q <= 3; ++q) {
    for (const unsigned period : {1u, 7u, 25u}) {
      FbaEncoderOptions options;
      options.fap_quant = q;
      options.intra_period = period;
      FbaEncoderStats stats;
      const FbaSequence decoded = round_trip(frames, options, &stats);
      ASSERT_EQ(decoded.frames.size(), frames.size());
      for (std::size_t t = 0; t < frames.size(); ++t) {
        expect_close(frames[t], decoded.frames[t].faps, q, "q " + std::to_string(q) + " frame " + std::to_string(t));
        EXPECT_EQ(decoded.frames[t].plane.intra, t % period == 0);
      }
      EXPECT_EQ(stats.intra_planes, (frames.size() + period - 1) / period);
    }
  }
}

TEST(FbaRoundTrip, WideValuesNeedNewMinmax) {
  // Beyond the default alphabets (open_jaw ±1080·4), within new_minmax's ±1860·4.
  std::vector<FapFrame> frames(30);
  for (std::size_t t = 0; t < frames.size(); ++t) {
    frames[t].set_value(3, std::int32_t(7000 - 100 * t));
    frames[t].set_value(48, std::int32_t(-300000 + 997 * t));
  }
  const FbaSequence decoded = round_trip(frames, FbaEncoderOptions{});
  ASSERT_EQ(decoded.frames.size(), frames.size());
  EXPECT_TRUE(decoded.frames[0].plane.new_minmax[0]);  // open_jaw's q 1750 > 1080
  for (std::size_t t = 0; t < frames.size(); ++t) expect_close(frames[t], decoded.frames[t].faps, 1, "frame " + std::to_string(t));
}

TEST(FbaRoundTrip, OutOfRangeValuesAreAnErrorOrClamped) {
  std::vector<FapFrame> frames(3);
  for (auto& frame : frames) frame.set_value(48, 4209);  // beyond ±1860 at fap_quant 0
  FbaEncoderOptions options;
  options.fap_quant = 0;
  auto refused = encode_raw_fba(frames, options);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().context, "frame[0]");
  EXPECT_EQ(refused.error().message,
            "FAP 48 head_pitch: 4209 is outside what fap_quant 0 can code (-1860..1860); clamping is off");
  options.clamp = true;
  FbaEncoderStats stats;
  const FbaSequence decoded = round_trip(frames, options, &stats);
  EXPECT_EQ(stats.clamped_values, 3u);
  ASSERT_EQ(decoded.frames.size(), 3u);
  EXPECT_EQ(decoded.frames[2].faps.value(48), 1860);
}

TEST(FbaRoundTrip, MasksFollowTheFapsPresent) {
  auto frames = synthetic(20, 3, false);
  for (std::size_t t = 10; t < 20; ++t) frames[t].unset(19);  // a mask change forces an intra plane
  const FbaSequence decoded = round_trip(frames, FbaEncoderOptions{});
  ASSERT_EQ(decoded.frames.size(), 20u);
  EXPECT_TRUE(decoded.frames[10].plane.intra);
  EXPECT_FALSE(decoded.frames[11].plane.intra);
  EXPECT_EQ(decoded.frames[10].faps.state(19), FapState::Retained);
  EXPECT_EQ(decoded.frames[10].faps.value(19), decoded.frames[9].faps.value(19));
  EXPECT_EQ(decoded.frames[0].plane.mask_types[0], FapMaskType::None);
  EXPECT_EQ(decoded.frames[0].plane.mask_types[6], FapMaskType::All);
}

TEST(FbaRoundTrip, CodingFrameRateBelowTheSourceSkipsFrames) {
  const auto frames = synthetic(50, 4);
  FbaEncoderOptions options;
  options.coding_frame_rate = 12.5;
  FbaEncoderStats stats;
  const FbaSequence decoded = round_trip(frames, options, &stats);
  ASSERT_EQ(decoded.frames.size(), 25u);
  EXPECT_EQ(stats.frames_skipped, 25u);
  for (std::size_t k = 0; k < decoded.frames.size(); ++k) {
    EXPECT_EQ(decoded.frames[k].faps.number, 2 * k);
    EXPECT_DOUBLE_EQ(decoded.frames[k].time, double(2 * k) / 25);
    EXPECT_EQ(decoded.frames[k].plane.skipped_frames, k == 0 ? 0u : 1u);
    expect_close(frames[2 * k], decoded.frames[k].faps, 1, "frame " + std::to_string(2 * k));
  }
}

TEST(FbaRoundTrip, LeftRightSymmetryToolSendsTheLeftSide) {
  auto frames = synthetic(40, 5, false);
  for (auto& frame : frames) {
    for (const auto& [left, right] : kLeftRightPairs) {
      if (frame.state(left) == FapState::Set && frame.state(right) == FapState::Set) frame.set_value(right, frame.value(left));
    }
  }
  FbaEncoderOptions options;
  FbaEncoderStats plain, symmetric;
  const FbaSequence without = round_trip(frames, options, &plain);
  options.left_right_symmetry = true;
  const FbaSequence with = round_trip(frames, options, &symmetric);
  ASSERT_EQ(with.frames.size(), frames.size());
  EXPECT_LT(symmetric.plane_bits, plain.plane_bits);
  EXPECT_GT(symmetric.symmetric_faps, 0u);
  EXPECT_EQ(with.frames[0].plane.mask_types[1], FapMaskType::Interpolate);
  EXPECT_EQ(with.frames[3].faps.state(7), FapState::Interpolated);
  for (std::size_t t = 0; t < frames.size(); ++t) {
    expect_close(frames[t], complete_faps(with.frames[t].faps), 1, "frame " + std::to_string(t), true);
  }
}

std::vector<FbaFrame> decode_in_chunks(const std::vector<std::uint8_t>& bytes, std::size_t chunk) {
  FbaDecoder decoder;
  std::vector<FbaFrame> frames;
  FbaFrame frame;
  for (std::size_t at = 0; at < bytes.size(); at += chunk) {
    decoder.feed(std::span(bytes).subspan(at, std::min(chunk, bytes.size() - at)));
    for (;;) {
      auto more = decoder.next(frame);
      EXPECT_TRUE(more) << more.error().describe();
      if (!more || !*more) break;
      frames.push_back(frame);
    }
  }
  decoder.end_of_input();
  for (;;) {
    auto more = decoder.next(frame);
    EXPECT_TRUE(more);
    if (!more || !*more) break;
    frames.push_back(frame);
  }
  return frames;
}

bool same_frames(const std::vector<FbaFrame>& a, const std::vector<FbaFrame>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!(a[i].faps == b[i].faps) || a[i].plane.intra != b[i].plane.intra) return false;
  }
  return true;
}

TEST(FbaRoundTrip, RawStreamInAnyChunkSize) {
  const auto frames = synthetic(60, 6);
  auto bytes = encode_raw_fba(frames, FbaEncoderOptions{});
  ASSERT_TRUE(bytes);
  const auto whole = decode_in_chunks(*bytes, bytes->size());
  ASSERT_EQ(whole.size(), frames.size());
  EXPECT_TRUE(same_frames(whole, decode_in_chunks(*bytes, 1)));
  EXPECT_TRUE(same_frames(whole, decode_in_chunks(*bytes, 7)));
}

TEST(FbaRoundTrip, RawStreamAndMp4TrackDecodeToTheSameFrames) {
  const auto frames = synthetic(80, 7);
  auto encoder = FbaEncoder::create(FbaEncoderOptions{});
  ASSERT_TRUE(encoder);
  auto coded = encode_all(*encoder, frames);
  ASSERT_TRUE(coded) << coded.error().describe();
  const std::vector<FbaPacket>& packets = *coded;

  // With a start code in every plane, a raw stream is the DSI, the stuffing byte before the first
  // plane start code, the AUs as they are, and the sequence end code.
  std::vector<std::uint8_t> raw = encoder->decoder_specific_info();
  raw.push_back(kStuffingByte);
  for (const auto& packet : packets) raw.insert(raw.end(), packet.bytes.begin(), packet.bytes.end());
  const std::vector<std::uint8_t> sequence_end{0x00, 0x00, 0x01, kVisualObjectSequenceEnd};
  raw.insert(raw.end(), sequence_end.begin(), sequence_end.end());
  FbaRawWriter raw_writer(*encoder);
  std::vector<std::uint8_t> written;
  for (const auto& packet : packets) {
    const auto bytes = raw_writer.append(packet);
    written.insert(written.end(), bytes.begin(), bytes.end());
  }
  const auto tail = raw_writer.finish();
  written.insert(written.end(), tail.begin(), tail.end());
  EXPECT_EQ(written, raw);
  auto from_raw = decode_raw_fba(raw);
  ASSERT_TRUE(from_raw) << from_raw.error().describe();

  // An mp4v track (OTI 0x20, stream type 4) with the DSI, as apps/sample writes one.
  const auto path = (std::filesystem::temp_directory_path() / ("m4face-fba-" + std::to_string(::getpid()) + ".mp4")).string();
  {
    auto writer = systems::mp4::Mp4Writer::create(path);
    ASSERT_TRUE(writer);
    systems::mp4::TrackConfig track;
    track.track_id = 1;
    track.timescale = 25;
    track.in_root_od = true;
    track.esd.decoder_config.stream_type = 4;
    track.esd.decoder_config.object_type_indication = 0x20;
    track.esd.decoder_config.decoder_specific_info = encoder->decoder_specific_info();
    const auto index = writer->add_track(track);
    for (std::size_t i = 0; i < packets.size(); ++i) {
      const std::uint64_t next = i + 1 < packets.size() ? packets[i + 1].frame_index : packets[i].frame_index + 1;
      ASSERT_TRUE(writer->write_sample(index, packets[i].bytes, std::uint32_t(next - packets[i].frame_index), packets[i].intra));
    }
    ASSERT_TRUE(writer->finish());
  }
  auto demuxer = systems::demux::Demuxer::open_file(path);
  ASSERT_TRUE(demuxer) << demuxer.error().describe();
  ASSERT_EQ(demuxer->streams().size(), 1u);
  const auto& dsi = demuxer->streams()[0].esd.decoder_config.decoder_specific_info;
  ASSERT_TRUE(dsi);
  auto decoder = FbaDecoder::open(*dsi);
  ASSERT_TRUE(decoder) << decoder.error().describe();
  std::vector<FbaFrame> from_mp4;
  systems::demux::AccessUnit unit;
  while (auto more = demuxer->next(unit)) {
    if (!*more) break;
    auto decoded = decoder->decode(unit.bytes, unit.cts_seconds());
    ASSERT_TRUE(decoded) << decoded.error().describe();
    from_mp4.insert(from_mp4.end(), decoded->begin(), decoded->end());
  }
  std::filesystem::remove(path);
  ASSERT_EQ(from_mp4.size(), frames.size());
  EXPECT_TRUE(same_frames(from_raw->frames, from_mp4));
  for (std::size_t i = 0; i < from_mp4.size(); ++i) EXPECT_DOUBLE_EQ(from_mp4[i].time, from_raw->frames[i].time);
}

TEST(FbaRoundTrip, StartCodesOnlyAtIntraPlanes) {
  const auto frames = synthetic(100, 9);
  FbaEncoderOptions every, intra_only;
  intra_only.start_code_every_plane = false;
  FbaEncoderStats every_stats, intra_stats;
  const FbaSequence with_codes = round_trip(frames, every, &every_stats);
  const FbaSequence chained = round_trip(frames, intra_only, &intra_stats);
  ASSERT_EQ(chained.frames.size(), frames.size());
  EXPECT_TRUE(same_frames(with_codes.frames, chained.frames));
  for (std::size_t t = 0; t < frames.size(); ++t) EXPECT_EQ(chained.frames[t].plane.start_code, t % 25 == 0) << t;
  // Each AU keeps its stuffing; only the 32 bits of the inter planes' start codes go.
  EXPECT_EQ(every_stats.packet_bits - intra_stats.packet_bits, 32 * every_stats.inter_planes);
  EXPECT_EQ(every_stats.plane_bits, intra_stats.plane_bits);

  // The MP4 form: every AU alone, as a track delivers it.
  auto encoder = FbaEncoder::create(intra_only);
  ASSERT_TRUE(encoder);
  FbaDecoderOptions strict;
  strict.strictness = systems::Strictness::Strict;
  auto decoder = FbaDecoder::open(encoder->decoder_specific_info(), strict);
  ASSERT_TRUE(decoder);
  std::vector<FbaFrame> from_units;
  auto coded = encode_all(*encoder, frames);
  ASSERT_TRUE(coded) << coded.error().describe();
  const std::vector<FbaPacket>& packets = *coded;
  for (const auto& packet : packets) {
    EXPECT_EQ(packet.start_code, packet.intra);
    auto decoded = decoder->decode(packet.bytes, packet.time);
    ASSERT_TRUE(decoded) << decoded.error().describe();
    from_units.insert(from_units.end(), decoded->begin(), decoded->end());
  }
  EXPECT_TRUE(same_frames(with_codes.frames, from_units));
  EXPECT_TRUE(decoder->warnings().empty());
}

TEST(FapCompletion, LeftRightThenInnerOuterForInterpolatedFaps) {
  FapFrame frame;
  frame.set_value(6, 100);                              // stretch_l_cornerlip received
  frame.set_value(7, 0, FapState::Interpolated);       // its right side to interpolate
  frame.set_value(9, 0, FapState::Interpolated);       // lower_t_lip_rm: no right/left value …
  frame.set_value(56, -40, FapState::Retained);        // … but its outer lip counterpart
  frame.set_value(8, 0, FapState::Interpolated);
  frame.set_value(55, 70);
  frame.set_value(23, 500, FapState::Retained);
  const FapFrame done = complete_faps(frame);
  EXPECT_EQ(done.value(7), 100);
  EXPECT_EQ(done.state(7), FapState::Interpolated);
  EXPECT_EQ(done.value(9), -40);  // from 56, inner/outer
  EXPECT_EQ(done.value(8), 70);   // 9 was not received, so 8 takes 55
  EXPECT_EQ(done.state(24), FapState::Unset);  // Unset stays unset under §IV-B
  const FapFrame simple = complete_faps(frame, kSimpleFaceRule);
  EXPECT_EQ(simple.value(24), 500);  // the simple face rule: one side serves both
  EXPECT_EQ(simple.state(24), FapState::Interpolated);
  EXPECT_EQ(simple.value(9), 0);     // no inner/outer rule
  EXPECT_EQ(simple.state(51), FapState::Unset);
}

}  // namespace
}  // namespace m4f::visual::fba
