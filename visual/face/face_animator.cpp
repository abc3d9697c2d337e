#include "visual/face/face_animator.hpp"

#include <utility>

#include "visual/fba/fap_completion.hpp"

namespace m4f::visual::face {

namespace {

// One side of a pair serves both when only one is sent, and an inner lip FAP its outer
// counterpart (and back): a half-sent lip would otherwise fold between its contours (decision I5).
constexpr fba::FapCompletion kFaceCompletion{true, true, true, true};

// What the stream left free: never sent and not completed from a sent counterpart, or marked for
// interpolation by the stream itself.
bool reachable_by_high_level(FapState sent, FapState completed) {
  return completed == FapState::Unset || (sent == FapState::Interpolated && completed == FapState::Interpolated);
}

}  // namespace

FaceAnimator::FaceAnimator(FapInterpretation interpretation, FaceAnimatorOptions options)
    : interpretation_(std::make_unique<FapInterpretation>(std::move(interpretation))), options_(options) {}

systems::Result<FaceAnimator> FaceAnimator::create(const FaceModel& model, FaceAnimatorOptions options) {
  auto interpretation = FapInterpretation::create(model);
  if (!interpretation) return std::move(interpretation).error();
  return FaceAnimator(std::move(*interpretation), options);
}

FapValues FaceAnimator::resolve(const FapFrame& frame) {
  const FapFrame completed = fba::complete_faps(frame, kFaceCompletion);
  FapValues values{};
  FapValues sent{};
  for (int fap = kFirstLowLevelFap; fap <= kFapCount; ++fap) {
    values[std::size_t(fap)] = float(completed.value(fap));
    if (frame.state(fap) == FapState::Set) sent[std::size_t(fap)] = float(frame.value(fap));
  }
  const bool has_viseme = completed.state(kVisemeFap) != FapState::Unset;
  const bool has_expression = completed.state(kExpressionFap) != FapState::Unset;
  if (options_.honour_def_bits) {
    // The low-level FAPs sent with a set definition bit define select1 for later planes.
    if (has_viseme && frame.state(kVisemeFap) == FapState::Set && frame.viseme().define) {
      sets_.define_viseme(frame.viseme().select1, sent);
    }
    if (has_expression && frame.state(kExpressionFap) == FapState::Set && frame.expression().define) {
      sets_.define_expression(frame.expression().select1, sent);
    }
  }
  FapValues high_level{};
  if (has_viseme) high_level = sets_.blend(completed.viseme());
  if (has_expression) {
    const FapValues expression = sets_.blend(completed.expression());
    if (options_.honour_def_bits && frame.state(kExpressionFap) == FapState::Set && frame.expression().init_face) {
      // The expression becomes the face later FAPs displace.
      initial_face_ = expression;
    } else {
      for (std::size_t f = kFirstLowLevelFap; f < high_level.size(); ++f) high_level[f] += expression[f];
    }
  }
  for (int fap = kFirstLowLevelFap; fap <= kFapCount; ++fap) {
    const auto f = std::size_t(fap);
    if (reachable_by_high_level(frame.state(fap), completed.state(fap))) values[f] += high_level[f];
    values[f] += initial_face_[f];
  }
  return values;
}

const DeformedFace& FaceAnimator::animate(const FapFrame& frame) { return animate(resolve(frame)); }

const DeformedFace& FaceAnimator::animate(const FapValues& values) {
  interpretation_->deform(values, face_);
  return face_;
}

}  // namespace m4f::visual::face
