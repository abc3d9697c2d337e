// The FAP measurements of Abrantes & Pereira 1999 §V-A: FAP PSNR (§V-A.1, as
// ../shared/spec/fap-semantics.md §13 writes it, with decision F25 where it is [low]) and the
// bit rate of a sequence coded by FbaEncoder and decoded back by FbaDecoder. Both work frame by
// frame, so memory does not grow with the sequence.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "systems/core/result.hpp"
#include "visual/fap/fap_frame.hpp"
#include "visual/fba/fap_completion.hpp"
#include "visual/fba/fba_encoder.hpp"

namespace m4f::visual::fba {

// One FAP's term of the PSNR sum.
struct FapPsnrTerm {
  int fap = 0;
  std::int32_t min = 0, max = 0;  // of the original; the range R_i is max − min
  std::uint64_t frames = 0;       // frames in which the original sets it
  double mse = 0;
  double ratio = 0;  // R_i² / max(MSE_i, kFapMseFloor); +inf when every MSE is 0
  double range() const { return double(max) - double(min); }
  double psnr_db() const;  // 10·log10(ratio) of this FAP alone
};

// FAP values are integers, so an error smaller than one unit cannot be told from none: an
// exact FAP among inexact ones counts with the variance of rounding to one unit (decision F25).
inline constexpr double kFapMseFloor = 1.0 / 12;

struct FapPsnr {
  std::uint64_t frames = 0;
  std::vector<FapPsnrTerm> terms;   // the N_FAP FAPs of the sum, in FAP order
  std::vector<int> constant_faps;   // set by the original but never moving (R_i = 0): excluded
  double db = 0;                    // +inf when every MSE_i is 0; NaN when N_FAP is 0
  bool floored = false;             // some MSE_i were below kFapMseFloor (exact FAPs among inexact ones)
  int fap_count() const { return int(terms.size()); }
};

// Adds frame pairs one at a time: the original and the reconstruction the decoder shows at
// the same instant (after completion).
class FapPsnrAccumulator {
 public:
  void add(const FapFrame& original, const FapFrame& reconstructed);
  FapPsnr result() const;
  std::uint64_t frames() const { return frames_; }

 private:
  struct PerFap {
    std::uint64_t frames = 0;
    std::int32_t min = std::numeric_limits<std::int32_t>::max();
    std::int32_t max = std::numeric_limits<std::int32_t>::min();
    double squared_error = 0;
  };
  std::array<PerFap, kFapCount> faps_{};
  std::uint64_t frames_ = 0;
};

// The whole measurement of one coding run.
struct CodingEvaluation {
  FbaEncoderStats stats;
  double source_frame_rate = 0;
  double seconds = 0;       // frames_in / source rate
  double bitrate_bps = 0;   // packet bits (start codes and stuffing included) / seconds
  std::uint64_t header_bits = 0;  // the DecoderSpecificInfo, not in the rate
  FapPsnr psnr;
  // Packet bits per window of `window_seconds` of source time, in bits per second (Fig. 9).
  std::vector<double> bitrate_per_window;
};

struct EvaluationOptions {
  FbaEncoderOptions encoder;
  double window_seconds = 1.0;
};

// Yields the next source frame into its argument; false at the end.
using FapFrameSource = std::function<systems::Result<bool>(FapFrame&)>;

// Compares each frame of `original` (by position) with the frame of `reconstructed` shown at
// that instant: reconstructed frames are placed by their number, counted from their first
// frame's, and held until the next one (decision F25). `completion` is applied to them.
systems::Result<FapPsnr> compare_fap_sequences(const FapFrameSource& original, const FapFrameSource& reconstructed,
                                               std::optional<FapCompletion> completion = kInterpolationRules);

// Codes the frames of `source` (at encoder.source_frame_rate), decodes every packet back, holds
// each decoded frame until the next (skipped frames show the held frame), completes FAPs left
// to interpolation (kInterpolationRules) and compares each source frame with what is shown.
systems::Result<CodingEvaluation> evaluate_coding(const FapFrameSource& source, const EvaluationOptions& options);

}  // namespace m4f::visual::fba
