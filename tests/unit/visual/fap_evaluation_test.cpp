// FAP PSNR against numbers worked out by hand (fap-semantics.md §13, decision F25), the
// alignment of held and skipped frames, the coding evaluation of the sweep, FbaFileReader on
// both file forms, and a raw stream cut at every byte.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "apps/sample/sample_file.hpp"
#include "systems/mp4/mp4_writer.hpp"
#include "visual/fba/fap_evaluation.hpp"
#include "visual/fba/fba_decoder.hpp"
#include "visual/fba/fba_reader.hpp"

namespace m4f::visual::fba {
namespace {

constexpr int kOpenJaw = 3, kLowerTopMidlip = 4, kRaiseBottomMidlip = 5;

FapFrame frame_of(std::initializer_list<std::pair<int, int>> values, std::uint64_t number = 0) {
  FapFrame frame;
  frame.number = number;
  for (const auto& [fap, value] : values) frame.set_value(fap, value);
  return frame;
}

FapFrameSource source_of(const std::vector<FapFrame>& frames) {
  return [&frames, next = std::size_t{0}](FapFrame& frame) mutable -> systems::Result<bool> {
    if (next == frames.size()) return false;
    frame = frames[next++];
    return true;
  };
}

// Smooth motion of the three mouth FAPs and the four lip corners, left equal to right.
std::vector<FapFrame> talking(std::size_t count) {
  std::vector<FapFrame> frames;
  for (std::size_t t = 0; t < count; ++t) {
    const double phase = 0.2 * double(t);
    const int corner = int(std::lround(80 * std::sin(phase)));
    frames.push_back(frame_of({{kOpenJaw, int(std::lround(300 * std::sin(phase)))},
                               {kLowerTopMidlip, int(std::lround(-90 * std::cos(phase)))},
                               {kRaiseBottomMidlip, int(std::lround(200 * std::sin(phase + 1)))},
                               {6, corner}, {7, corner}, {12, corner / 2}, {13, corner / 2}}));
  }
  return frames;
}

TEST(FapPsnr, TheFormulaOnTwoFaps) {
  // open_jaw: 0, 10, 20 against 1, 10, 18: R = 20, MSE = (1 + 0 + 4) / 3, R²/MSE = 240.
  // lower_t_midlip: 0, 4, 0 against 0, 4, 2: R = 4, MSE = 4/3, R²/MSE = 12.
  FapPsnrAccumulator psnr;
  psnr.add(frame_of({{kOpenJaw, 0}, {kLowerTopMidlip, 0}}), frame_of({{kOpenJaw, 1}, {kLowerTopMidlip, 0}}));
  psnr.add(frame_of({{kOpenJaw, 10}, {kLowerTopMidlip, 4}}), frame_of({{kOpenJaw, 10}, {kLowerTopMidlip, 4}}));
  psnr.add(frame_of({{kOpenJaw, 20}, {kLowerTopMidlip, 0}}), frame_of({{kOpenJaw, 18}, {kLowerTopMidlip, 2}}));
  const FapPsnr result = psnr.result();
  ASSERT_EQ(result.fap_count(), 2);
  EXPECT_EQ(result.frames, 3u);
  EXPECT_DOUBLE_EQ(result.terms[0].ratio, 240);
  EXPECT_DOUBLE_EQ(result.terms[1].ratio, 12);
  // The mean of the ratios inside the logarithm, not the mean of the dB values.
  EXPECT_NEAR(result.db, 10 * std::log10((240.0 + 12.0) / 2), 1e-12);
  EXPECT_NEAR(result.terms[0].psnr_db(), 10 * std::log10(240.0), 1e-12);
  EXPECT_FALSE(result.floored);
}

TEST(FapPsnr, ConstantFapsAreLeftOutAndExactOnesFloored) {
  FapPsnrAccumulator psnr;
  // open_jaw moves and is off by 3 once; raise_b_midlip moves and is exact; FAP 6 never moves.
  psnr.add(frame_of({{kOpenJaw, 0}, {kRaiseBottomMidlip, 0}, {6, 5}}), frame_of({{kOpenJaw, 3}, {kRaiseBottomMidlip, 0}, {6, 9}}));
  psnr.add(frame_of({{kOpenJaw, 30}, {kRaiseBottomMidlip, 6}, {6, 5}}), frame_of({{kOpenJaw, 30}, {kRaiseBottomMidlip, 6}, {6, 5}}));
  const FapPsnr result = psnr.result();
  ASSERT_EQ(result.fap_count(), 2);
  EXPECT_EQ(result.constant_faps, std::vector<int>{6});
  EXPECT_TRUE(result.floored);
  EXPECT_DOUBLE_EQ(result.terms[0].ratio, 900 / 4.5);
  EXPECT_DOUBLE_EQ(result.terms[1].ratio, 36 / kFapMseFloor);
  EXPECT_NEAR(result.db, 10 * std::log10((200.0 + 432.0) / 2), 1e-12);
}

TEST(FapPsnr, LosslessIsInfiniteAndNothingUsedIsNotANumber) {
  FapPsnrAccumulator lossless;
  lossless.add(frame_of({{kOpenJaw, 0}}), frame_of({{kOpenJaw, 0}}));
  lossless.add(frame_of({{kOpenJaw, 9}}), frame_of({{kOpenJaw, 9}}));
  EXPECT_TRUE(std::isinf(lossless.result().db));
  FapPsnrAccumulator empty;
  empty.add(FapFrame{}, frame_of({{kOpenJaw, 4}}));
  EXPECT_TRUE(std::isnan(empty.result().db));
  EXPECT_EQ(empty.result().fap_count(), 0);
}

TEST(FapPsnr, OnlyFramesThatSetTheFapCount) {
  // A FAP the original leaves unset in a frame is not compared there (decision F25).
  FapPsnrAccumulator psnr;
  psnr.add(frame_of({{kOpenJaw, 0}}), frame_of({{kOpenJaw, 2}}));
  psnr.add(FapFrame{}, frame_of({{kOpenJaw, 100}}));
  psnr.add(frame_of({{kOpenJaw, 10}}), frame_of({{kOpenJaw, 10}}));
  const FapPsnr result = psnr.result();
  ASSERT_EQ(result.fap_count(), 1);
  EXPECT_EQ(result.terms[0].frames, 2u);
  EXPECT_DOUBLE_EQ(result.terms[0].mse, 2.0);
}

TEST(FapComparison, ReconstructedFramesAreHeldUntilTheNext) {
  // The reconstruction has frames 10 and 12 (numbered from 10): frame 1 of the original shows 10.
  const std::vector<FapFrame> original{frame_of({{kOpenJaw, 0}}), frame_of({{kOpenJaw, 4}}), frame_of({{kOpenJaw, 8}}),
                                       frame_of({{kOpenJaw, 12}})};
  const std::vector<FapFrame> reconstructed{frame_of({{kOpenJaw, 0}}, 10), frame_of({{kOpenJaw, 8}}, 12)};
  auto result = compare_fap_sequences(source_of(original), source_of(reconstructed), std::nullopt);
  ASSERT_TRUE(result) << result.error().describe();
  ASSERT_EQ(result->fap_count(), 1);
  EXPECT_EQ(result->frames, 4u);
  EXPECT_DOUBLE_EQ(result->terms[0].mse, (16.0 + 16.0) / 4);
}

TEST(FapComparison, CompletionFillsInterpolatedRightFaps) {
  FapFrame decoded = frame_of({{6, 40}});
  decoded.set_value(7, 0, FapState::Interpolated);
  const std::vector<FapFrame> original{frame_of({{6, 40}, {7, 40}}), frame_of({{6, 0}, {7, 0}})};
  const std::vector<FapFrame> reconstructed{decoded, frame_of({{6, 0}, {7, 0}}, 1)};
  auto completed = compare_fap_sequences(source_of(original), source_of(reconstructed));
  ASSERT_TRUE(completed);
  EXPECT_TRUE(std::isinf(completed->db));
  auto as_decoded = compare_fap_sequences(source_of(original), source_of(reconstructed), std::nullopt);
  ASSERT_TRUE(as_decoded);
  EXPECT_FALSE(std::isinf(as_decoded->db));
}

TEST(CodingEvaluation, LosslessExactAndLossyWithinTheStep) {
  const auto frames = talking(100);
  EvaluationOptions options;
  options.encoder.fap_quant = 0;
  auto lossless = evaluate_coding(source_of(frames), options);
  ASSERT_TRUE(lossless) << lossless.error().describe();
  EXPECT_TRUE(std::isinf(lossless->psnr.db));
  EXPECT_EQ(lossless->psnr.frames, 100u);
  options.encoder.fap_quant = 8;
  auto lossy = evaluate_coding(source_of(frames), options);
  ASSERT_TRUE(lossy);
  EXPECT_TRUE(std::isfinite(lossy->psnr.db));
  for (const auto& term : lossy->psnr.terms) {
    const double half = double(fap_step(term.fap, 8)) / 2;
    EXPECT_LE(term.mse, half * half) << "FAP " << term.fap;
  }
  EXPECT_LT(lossy->bitrate_bps, lossless->bitrate_bps);
  EXPECT_DOUBLE_EQ(lossy->seconds, 4.0);
  EXPECT_DOUBLE_EQ(lossy->bitrate_bps, double(lossy->stats.packet_bits) / 4.0);
}

TEST(CodingEvaluation, WindowsAddUpToThePacketBits) {
  const auto frames = talking(90);  // 3.6 s: three whole windows and a 0.6 s one
  auto result = evaluate_coding(source_of(frames), EvaluationOptions{});
  ASSERT_TRUE(result);
  ASSERT_EQ(result->bitrate_per_window.size(), 4u);
  const double bits = result->bitrate_per_window[0] + result->bitrate_per_window[1] + result->bitrate_per_window[2] +
                      result->bitrate_per_window[3] * 0.6;
  EXPECT_NEAR(bits, double(result->stats.packet_bits), 1e-6);
}

TEST(CodingEvaluation, SkippedFramesShowTheHeldFrame) {
  const auto frames = talking(100);
  EvaluationOptions options;
  options.encoder.fap_quant = 0;
  options.encoder.coding_frame_rate = 12.5;
  auto result = evaluate_coding(source_of(frames), options);
  ASSERT_TRUE(result);
  EXPECT_EQ(result->stats.frames_skipped, 50u);
  // Frame 2k+1 shows frame 2k: the error is the motion over one frame period.
  FapPsnrAccumulator expected;
  for (std::size_t t = 0; t < frames.size(); ++t) expected.add(frames[t], frames[t - t % 2]);
  EXPECT_DOUBLE_EQ(result->psnr.db, expected.result().db);
}

TEST(CodingEvaluation, SymmetrySavesBitsAndLosesNothing) {
  const auto frames = talking(100);
  EvaluationOptions options;
  auto plain = evaluate_coding(source_of(frames), options);
  options.encoder.left_right_symmetry = true;
  auto symmetric = evaluate_coding(source_of(frames), options);
  ASSERT_TRUE(plain && symmetric);
  EXPECT_LT(symmetric->stats.packet_bits, plain->stats.packet_bits);
  EXPECT_GT(symmetric->stats.symmetric_faps, 0u);
  EXPECT_DOUBLE_EQ(symmetric->psnr.db, plain->psnr.db);
}

TEST(CodingEvaluation, EncoderErrorsComeThrough) {
  std::vector<FapFrame> frames{frame_of({{kOpenJaw, 5000}})};
  EvaluationOptions options;
  options.encoder.fap_quant = 0;
  auto result = evaluate_coding(source_of(frames), options);
  ASSERT_FALSE(result);
  EXPECT_NE(result.error().message.find("open_jaw"), std::string::npos) << result.error().describe();
}

class TempFile {
 public:
  explicit TempFile(const std::string& name)
      : path_((std::filesystem::temp_directory_path() / ("m4face-" + std::to_string(::getpid()) + "-" + name)).string()) {}
  ~TempFile() { std::filesystem::remove(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::vector<FbaFrame> read_all(FbaFileReader& reader) {
  std::vector<FbaFrame> frames;
  FbaFrame frame;
  for (;;) {
    auto got = reader.next(frame);
    EXPECT_TRUE(got) << got.error().describe();
    if (!got || !*got) return frames;
    frames.push_back(frame);
  }
}

TEST(FbaFileReader, RawAndMp4GiveTheSameFrames) {
  const auto frames = talking(60);
  auto encoder = FbaEncoder::create(FbaEncoderOptions{});
  ASSERT_TRUE(encoder);
  auto coded = encode_all(*encoder, frames);
  ASSERT_TRUE(coded) << coded.error().describe();
  const std::vector<FbaPacket>& packets = *coded;

  TempFile raw("reader.fba"), mp4("reader.mp4");
  std::uint64_t packet_bits = 0;
  {
    std::ofstream out(raw.path(), std::ios::binary);
    const auto put = [&](const std::vector<std::uint8_t>& bytes) { out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size())); };
    FbaRawWriter raw_writer(*encoder);
    for (const auto& packet : packets) put(raw_writer.append(packet));
    put(raw_writer.finish());
  }
  {
    auto writer = systems::mp4::Mp4Writer::create(mp4.path());
    ASSERT_TRUE(writer);
    systems::mp4::TrackConfig audio_like;  // a stream that is not FBA comes first
    audio_like.track_id = 1;
    audio_like.esd.decoder_config.stream_type = 5;
    audio_like.esd.decoder_config.object_type_indication = 0x40;
    const auto other = writer->add_track(audio_like);
    ASSERT_TRUE(writer->write_sample(other, std::vector<std::uint8_t>{1, 2, 3}, 1000, true));
    systems::mp4::TrackConfig track;
    track.track_id = 2;
    track.timescale = 25;
    track.esd.decoder_config.stream_type = 4;
    track.esd.decoder_config.object_type_indication = 0x20;
    track.esd.decoder_config.decoder_specific_info = encoder->decoder_specific_info();
    const auto index = writer->add_track(track);
    for (const auto& packet : packets) {
      packet_bits += packet.bytes.size() * 8;
      ASSERT_TRUE(writer->write_sample(index, packet.bytes, 1, packet.intra));
    }
    ASSERT_TRUE(writer->finish());
  }
  auto from_raw = FbaFileReader::open_file(raw.path());
  ASSERT_TRUE(from_raw) << from_raw.error().describe();
  auto from_mp4 = FbaFileReader::open_file(mp4.path());
  ASSERT_TRUE(from_mp4) << from_mp4.error().describe();
  EXPECT_FALSE(from_raw->is_mp4());
  EXPECT_TRUE(from_mp4->is_mp4());
  EXPECT_EQ(from_mp4->es_id(), 2u);
  const auto raw_frames = read_all(*from_raw);
  const auto mp4_frames = read_all(*from_mp4);
  ASSERT_EQ(raw_frames.size(), frames.size());
  ASSERT_EQ(mp4_frames.size(), frames.size());
  for (std::size_t t = 0; t < frames.size(); ++t) {
    EXPECT_EQ(raw_frames[t].faps, mp4_frames[t].faps) << "frame " << t;
    EXPECT_DOUBLE_EQ(raw_frames[t].time, mp4_frames[t].time) << "frame " << t;
  }
  EXPECT_EQ(from_mp4->stream_bits(), packet_bits);
  EXPECT_DOUBLE_EQ(from_mp4->frame_rate(), 25);

  auto wrong = FbaFileReader::open_file(mp4.path(), {}, 1u);
  ASSERT_FALSE(wrong);
  EXPECT_EQ(wrong.error().file, mp4.path());
  auto missing = FbaFileReader::open_file(mp4.path(), {}, 9u);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("no stream with ES_ID 9"), std::string::npos);
  auto raw_with_id = FbaFileReader::open_file(raw.path(), {}, 2u);
  EXPECT_FALSE(raw_with_id);
}

TEST(FbaFileReader, TheBundledSampleTalksAndBlinks) {
  TempFile file("sample.mp4");
  ASSERT_TRUE(sample::write_sample_file(file.path()));
  auto reader = FbaFileReader::open_file(file.path());
  ASSERT_TRUE(reader) << reader.error().describe();
  EXPECT_EQ(reader->es_id(), 3u);
  const auto frames = read_all(*reader);
  ASSERT_EQ(frames.size(), 50u);
  int open_mouth = 0, closed_eyes = 0;
  for (const auto& frame : frames) {
    open_mouth += frame.faps.value(3) > 200 ? 1 : 0;
    closed_eyes += frame.faps.value(19) > 1000 ? 1 : 0;
    EXPECT_EQ(frame.faps.value(6), frame.faps.value(7));
  }
  EXPECT_GT(open_mouth, 10);
  EXPECT_EQ(closed_eyes, 4);
  EXPECT_DOUBLE_EQ(frames[25].time, 1.0);
}

TEST(FbaFileReader, AFileThatIsNeither) {
  TempFile text("neither.fba");
  std::ofstream(text.path()) << "2.1 not a stream 25 1\n";
  auto reader = FbaFileReader::open_file(text.path());
  ASSERT_FALSE(reader);
  EXPECT_EQ(reader.error().file, text.path());
}

// Every prefix of a raw stream: the frames before the cut come out as in the whole stream, then
// either the stream ends (a cut between planes) or one error placed inside the file.
TEST(FbaTruncation, EveryByteKeepsTheFramesBefore) {
  const auto frames = talking(30);
  auto bytes = encode_raw_fba(frames, FbaEncoderOptions{});
  ASSERT_TRUE(bytes);
  auto whole = decode_raw_fba(*bytes);
  ASSERT_TRUE(whole);
  std::size_t previous = 0, errors = 0;
  for (std::size_t length = 0; length < bytes->size(); ++length) {
    SCOPED_TRACE("cut at byte " + std::to_string(length));
    auto reader = FbaRawReader::open(systems::memory_source({bytes->begin(), bytes->begin() + std::ptrdiff_t(length)}, "cut.fba"));
    std::vector<FbaFrame> got;
    std::optional<systems::Error> error;
    if (!reader) {
      error = reader.error();
    } else {
      FbaFrame frame;
      for (;;) {
        auto more = reader->next(frame);
        if (!more) {
          error = more.error();
          break;
        }
        if (!*more) break;
        got.push_back(frame);
      }
    }
    ASSERT_LE(got.size(), whole->frames.size());
    for (std::size_t t = 0; t < got.size(); ++t) ASSERT_EQ(got[t].faps, whole->frames[t].faps) << "frame " << t;
    EXPECT_GE(got.size() + 1, previous);  // a cut may lose the plane it ends in, never more
    previous = got.size();
    if (error) {
      ++errors;
      EXPECT_EQ(error->code, systems::Errc::Truncated) << error->describe();
      EXPECT_EQ(error->file, "cut.fba");
      EXPECT_NE(error->bit_offset, systems::Error::kNoOffset) << error->describe();
      EXPECT_LE(error->bit_offset, length * 8 + 8) << error->describe();
    }
  }
  EXPECT_GT(errors, bytes->size() / 2);
}

}  // namespace
}  // namespace m4f::visual::fba
