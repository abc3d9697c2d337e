// FapFrame → animated face: completes the frame (the simple face object type's left/right rule
// and the inner/outer lip copy, fap-semantics.md §8), adds the viseme and expression to the FAPs
// they may reach (§6 scope: those not set or retained by the stream), honours viseme_def,
// expression_def and init_face (§6, [low], decision I7), and deforms the model through the FAP
// interpretation.
#pragma once
#include <memory>

#include "systems/core/result.hpp"
#include "visual/face/face_expressions.hpp"
#include "visual/face/fap_interpretation.hpp"
#include "visual/fap/fap_frame.hpp"

namespace m4f::visual::face {

struct FaceAnimatorOptions {
  // fap-semantics.md §6: the definition bits store or re-base the high-level sets.
  bool honour_def_bits = true;
};

class FaceAnimator {
 public:
  // The model must outlive the animator (default_face_model() lives for the program).
  static systems::Result<FaceAnimator> create(const FaceModel& model, FaceAnimatorOptions options = {});

  // The low-level FAP values `frame` resolves to; updates the stored definitions and the initial
  // face as the frame's definition bits say.
  FapValues resolve(const FapFrame& frame);
  // resolve() and deform; the result stays valid until the next call.
  const DeformedFace& animate(const FapFrame& frame);
  // The face for explicit low-level values, with no completion or high-level FAPs.
  const DeformedFace& animate(const FapValues& values);

  const FapInterpretation& interpretation() const { return *interpretation_; }
  const HighLevelSets& high_level_sets() const { return sets_; }

 private:
  explicit FaceAnimator(FapInterpretation interpretation, FaceAnimatorOptions options);

  std::unique_ptr<FapInterpretation> interpretation_;
  FaceAnimatorOptions options_;
  HighLevelSets sets_;
  FapValues initial_face_{};  // the offsets an init_face expression made the new neutral
  DeformedFace face_;
};

}  // namespace m4f::visual::face
