#include "visual/fba/fap_evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

#include "visual/fba/fba_decoder.hpp"

namespace m4f::visual::fba {

double FapPsnrTerm::psnr_db() const { return 10 * std::log10(ratio); }

void FapPsnrAccumulator::add(const FapFrame& original, const FapFrame& reconstructed) {
  ++frames_;
  for (int fap = kFirstLowLevelFap; fap <= kFapCount; ++fap) {
    if (original.state(fap) != FapState::Set) continue;
    PerFap& term = faps_[std::size_t(fap - 1)];
    const std::int32_t value = original.value(fap);
    ++term.frames;
    term.min = std::min(term.min, value);
    term.max = std::max(term.max, value);
    const double error = double(value) - double(reconstructed.value(fap));
    term.squared_error += error * error;
  }
}

FapPsnr FapPsnrAccumulator::result() const {
  FapPsnr out;
  out.frames = frames_;
  bool every_mse_zero = true;
  for (int fap = kFirstLowLevelFap; fap <= kFapCount; ++fap) {
    const PerFap& per = faps_[std::size_t(fap - 1)];
    if (per.frames == 0) continue;
    if (per.min == per.max) {
      out.constant_faps.push_back(fap);
      continue;
    }
    FapPsnrTerm term;
    term.fap = fap;
    term.min = per.min;
    term.max = per.max;
    term.frames = per.frames;
    term.mse = per.squared_error / double(per.frames);
    if (term.mse > 0) every_mse_zero = false;
    out.terms.push_back(term);
  }
  if (out.terms.empty()) {
    out.db = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  double sum = 0;
  for (FapPsnrTerm& term : out.terms) {
    const double range = term.range();
    if (every_mse_zero) {
      term.ratio = std::numeric_limits<double>::infinity();
      continue;
    }
    if (term.mse < kFapMseFloor) out.floored = true;
    term.ratio = range * range / std::max(term.mse, kFapMseFloor);
    sum += term.ratio;
  }
  out.db = every_mse_zero ? std::numeric_limits<double>::infinity() : 10 * std::log10(sum / double(out.terms.size()));
  return out;
}

namespace {

// Source frames wait here until the decoder has shown the frame that stands for them.
class Comparison {
 public:
  void add_source(FapFrame frame) { pending_.push_back(std::move(frame)); }

  // A decoded frame: every source frame before it showed the previous one.
  void show(const FbaFrame& decoded) {
    flush_before(decoded.faps.number);
    shown_ = complete_faps(decoded.faps, kInterpolationRules);
    flush_before(decoded.faps.number + 1);
  }

  void finish() { flush_before(std::numeric_limits<std::uint64_t>::max()); }
  const FapPsnrAccumulator& psnr() const { return psnr_; }

 private:
  void flush_before(std::uint64_t number) {
    while (!pending_.empty() && next_number_ < number) {
      psnr_.add(pending_.front(), shown_);
      pending_.pop_front();
      ++next_number_;
    }
  }

  std::deque<FapFrame> pending_;
  std::uint64_t next_number_ = 0;  // of pending_.front()
  FapFrame shown_;                 // neutral until the first decoded frame
  FapPsnrAccumulator psnr_;
};

}  // namespace

systems::Result<FapPsnr> compare_fap_sequences(const FapFrameSource& original, const FapFrameSource& reconstructed,
                                               std::optional<FapCompletion> completion) {
  FapPsnrAccumulator psnr;
  FapFrame shown, source, upcoming;
  std::optional<std::uint64_t> first_number;
  M4F_TRY_ASSIGN(bool more_reconstructed, reconstructed(upcoming));
  for (std::uint64_t index = 0;; ++index) {
    M4F_TRY_ASSIGN(const bool more_original, original(source));
    if (!more_original) break;
    while (more_reconstructed) {
      if (!first_number) first_number = upcoming.number;
      if (upcoming.number < *first_number || upcoming.number - *first_number > index) break;
      shown = completion ? complete_faps(upcoming, *completion) : upcoming;
      M4F_TRY_ASSIGN(more_reconstructed, reconstructed(upcoming));
    }
    psnr.add(source, shown);
  }
  return psnr.result();
}

systems::Result<CodingEvaluation> evaluate_coding(const FapFrameSource& source, const EvaluationOptions& options) {
  if (!(options.window_seconds > 0)) return systems::make_error(systems::Errc::Invalid, "the bit-rate window must be positive");
  auto encoder = FbaEncoder::create(options.encoder);
  if (!encoder) return std::move(encoder).error();
  const auto dsi = encoder->decoder_specific_info();
  auto decoder = FbaDecoder::open(dsi);
  if (!decoder) return std::move(decoder).error();

  CodingEvaluation out;
  out.source_frame_rate = options.encoder.source_frame_rate;
  out.header_bits = dsi.size() * 8;
  Comparison comparison;
  std::vector<std::uint64_t> window_bits;
  const auto take = [&](const std::vector<FbaPacket>& packets) -> systems::Result<void> {
    for (const FbaPacket& packet : packets) {
      const auto window = std::size_t(std::floor(packet.time / options.window_seconds + 1e-9));
      if (window_bits.size() <= window) window_bits.resize(window + 1, 0);
      window_bits[window] += packet.bytes.size() * 8;
      auto frames = decoder->decode(packet.bytes, packet.time);
      if (!frames) return std::move(frames).error();
      for (const FbaFrame& frame : *frames) comparison.show(frame);
    }
    return {};
  };

  FapFrame frame;
  for (;;) {
    auto more = source(frame);
    if (!more) return std::move(more).error();
    if (!*more) break;
    comparison.add_source(frame);
    auto packets = encoder->encode(frame);
    if (!packets) return std::move(packets).error();
    if (auto taken = take(*packets); !taken) return std::move(taken).error();
  }
  auto rest = encoder->finish();
  if (!rest) return std::move(rest).error();
  if (auto taken = take(*rest); !taken) return std::move(taken).error();
  comparison.finish();

  out.stats = encoder->stats();
  out.seconds = double(out.stats.frames_in) / out.source_frame_rate;
  out.bitrate_bps = out.seconds > 0 ? double(out.stats.packet_bits) / out.seconds : 0;
  out.psnr = comparison.psnr().result();
  const auto windows = std::size_t(std::ceil(out.seconds / options.window_seconds - 1e-9));
  window_bits.resize(std::max(window_bits.size(), windows), 0);
  for (std::size_t w = 0; w < window_bits.size(); ++w) {
    const double length = std::min(options.window_seconds, out.seconds - double(w) * options.window_seconds);
    out.bitrate_per_window.push_back(length > 0 ? double(window_bits[w]) / length : 0);
  }
  return out;
}

}  // namespace m4f::visual::fba
