// One frame of facial animation parameters: the value and state of each of the 68 FAPs
// (../shared/spec/fap-semantics.md §7). The FBA decoder fills every state; a .fap file gives
// only Set (mask 1) and Unset (mask 0).
#pragma once

#include <array>
#include <cstdint>

#include "visual/fap/fap_table.hpp"

namespace m4f::visual {

enum class FapState : std::uint8_t {
  Unset,         // never coded: neutral (0) unless completed by the animator
  Set,           // coded in this frame
  Retained,      // not coded, keeps the last value (mask type Retain or None)
  Interpolated,  // not coded, to be interpolated (mask type Interpolate)
};

// FAP 1 (fap-semantics.md §6): V = V[select1]·blend/63 + V[select2]·(1 − blend/63).
struct VisemeParams {
  std::uint8_t select1 = 0, select2 = 0;  // 0..kVisemeSelectMax
  std::uint8_t blend = 0;                 // 0..kBlendMax
  bool define = false;                    // viseme_def
  bool operator==(const VisemeParams&) const = default;
};

// FAP 2: E = E[select1]·intensity1/63 + E[select2]·intensity2/63.
struct ExpressionParams {
  std::uint8_t select1 = 0, intensity1 = 0;  // 0..kExpressionSelectMax, 0..kBlendMax
  std::uint8_t select2 = 0, intensity2 = 0;
  bool init_face = false;
  bool define = false;  // expression_def
  bool operator==(const ExpressionParams&) const = default;
};

class FapFrame {
 public:
  // The frame number of a .fap values line, or the decoder's frame index.
  std::uint64_t number = 0;

  // FAP numbers are 1..68; value() and set_value() take the low-level FAPs 3..68. Other
  // numbers are precondition failures.
  FapState state(int fap) const;
  std::int32_t value(int fap) const;  // 0 while Unset
  const VisemeParams& viseme() const { return viseme_; }
  const ExpressionParams& expression() const { return expression_; }

  // precondition: state is not Unset (use unset())
  void set_value(int fap, std::int32_t value, FapState state = FapState::Set);
  void set_viseme(const VisemeParams& viseme, FapState state = FapState::Set);
  void set_expression(const ExpressionParams& expression, FapState state = FapState::Set);
  void unset(int fap);  // back to Unset with a neutral value

  int count(FapState state) const;  // how many of the 68 FAPs are in `state`

  bool operator==(const FapFrame&) const = default;

 private:
  std::array<std::int32_t, kFapCount> values_{};  // [fap − 1]; 0 for FAPs 1 and 2
  std::array<FapState, kFapCount> states_{};
  VisemeParams viseme_;
  ExpressionParams expression_;
};

}  // namespace m4f::visual
