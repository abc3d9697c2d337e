// Decoder-side completion of FAPs the stream leaves to the decoder: the left/right and
// inner/outer copies of the IST implementation (Abrantes & Pereira 1999 §IV-B: "if only one
// member of a pair is received, its value is used for both", for FAPs set to be interpolated)
// and the simple face object type's rule that one side of a left/right pair serves both
// (§III-E.2). Pairs and order: ../shared/spec/fap-semantics.md §8 (pairs [high], inner/outer
// [medium], the order of the rules [low], decision F24). FIT is the face layer's business.
#pragma once

#include <array>
#include <utility>

#include "visual/fap/fap_frame.hpp"

namespace m4f::visual::fba {

// Left FAP first; a plain copy is symmetric because the signs follow the face's own sides.
inline constexpr std::array<std::pair<int, int>, 23> kLeftRightPairs{{
    {6, 7}, {8, 9}, {10, 11}, {12, 13}, {19, 20}, {21, 22}, {23, 24}, {25, 26}, {27, 28}, {29, 30}, {31, 32}, {33, 34},
    {35, 36}, {37, 38}, {39, 40}, {41, 42}, {53, 54}, {55, 56}, {57, 58}, {59, 60}, {61, 62}, {65, 66}, {67, 68}}};

// Inner lip FAP first, its outer counterpart second.
inline constexpr std::array<std::pair<int, int>, 10> kInnerOuterPairs{{
    {4, 51}, {5, 52}, {6, 53}, {7, 54}, {8, 55}, {9, 56}, {10, 57}, {11, 58}, {12, 59}, {13, 60}}};

struct FapCompletion {
  bool left_right = true;
  bool inner_outer = true;
  // Also fill FAPs the stream never set (Unset), as a simple-face decoder must for the
  // left/right pairs; false: only FAPs the stream marks Interpolated.
  bool fill_unset = false;
  // A second pass in which the FAPs the first filled serve as counterparts too: with only FAP 6
  // sent, 7 and 53 come from it in the first pass and 54 from them in the second.
  bool transitive = false;
};

// §IV-B: Interpolated FAPs take a received (Set or Retained) counterpart, left/right first,
// then inner/outer.
inline constexpr FapCompletion kInterpolationRules{true, true, false, false};
// The simple face object type: one side of a left/right pair serves both.
inline constexpr FapCompletion kSimpleFaceRule{true, false, true, false};

// The frame with the completed FAPs in state Interpolated; counterparts are taken from the
// frame as given (and, with `transitive`, then from the first pass's result), so the result
// does not depend on the order of the pairs.
FapFrame complete_faps(const FapFrame& frame, FapCompletion rules = kInterpolationRules);

}  // namespace m4f::visual::fba
