// The default model's visemes (FAP 1) and expressions (FAP 2) as sets of low-level FAPs, and the
// blend formulas of fap-semantics.md §6: V = V[select1]·blend/63 + V[select2]·(1 − blend/63) [high]
// and E = E[select1]·intensity1/63 + E[select2]·intensity2/63 [medium]. The sets themselves are
// not normative (Abrantes & Pereira 1999 §V-A.3): ours are drawn from the articulation of each
// viseme's phonemes and the facial action descriptions of the six expressions (decision I6).
#pragma once
#include <array>
#include <optional>
#include <span>
#include <utility>

#include "visual/face/fap_interpretation.hpp"
#include "visual/fap/fap_frame.hpp"

namespace m4f::visual::face {

// The low-level FAPs of viseme `code` (0..14; 0 is neutral) at full strength.
FapValues viseme_faps(int code);
// The low-level FAPs of expression `code` (0..6; 0 is neutral) at intensity 63.
FapValues expression_faps(int code);

// The tables a face uses: the built-in sets, replaced one by one by the sets a stream defines
// with viseme_def / expression_def (decision I7).
class HighLevelSets {
 public:
  const FapValues& viseme(int code) const;
  const FapValues& expression(int code) const;
  void define_viseme(int code, const FapValues& faps);
  void define_expression(int code, const FapValues& faps);

  FapValues blend(const VisemeParams& viseme) const;
  FapValues blend(const ExpressionParams& expression) const;

 private:
  std::array<std::optional<FapValues>, kVisemeSelectMax + 1> visemes_;
  std::array<std::optional<FapValues>, kExpressionSelectMax + 1> expressions_;
};

}  // namespace m4f::visual::face
