#include "visual/fap/fap_frame.hpp"

#include <algorithm>

namespace m4f::visual {

namespace {

std::size_t slot(int fap, const char* what) {
  if (fap < 1 || fap > kFapCount) detail::precondition_failed(what);
  return std::size_t(fap - 1);
}

std::size_t low_level_slot(int fap, const char* what) {
  if (fap < kFirstLowLevelFap || fap > kFapCount) detail::precondition_failed(what);
  return std::size_t(fap - 1);
}

void require_not_unset(FapState state, const char* what) {
  if (state == FapState::Unset) detail::precondition_failed(what);
}

}  // namespace

FapState FapFrame::state(int fap) const { return states_[slot(fap, "FapFrame::state: FAP outside 1..68")]; }

std::int32_t FapFrame::value(int fap) const {
  return values_[low_level_slot(fap, "FapFrame::value: FAP outside 3..68")];
}

void FapFrame::set_value(int fap, std::int32_t value, FapState state) {
  const std::size_t i = low_level_slot(fap, "FapFrame::set_value: FAP outside 3..68");
  require_not_unset(state, "FapFrame::set_value with state Unset");
  values_[i] = value;
  states_[i] = state;
}

void FapFrame::set_viseme(const VisemeParams& viseme, FapState state) {
  require_not_unset(state, "FapFrame::set_viseme with state Unset");
  viseme_ = viseme;
  states_[kVisemeFap - 1] = state;
}

void FapFrame::set_expression(const ExpressionParams& expression, FapState state) {
  require_not_unset(state, "FapFrame::set_expression with state Unset");
  expression_ = expression;
  states_[kExpressionFap - 1] = state;
}

void FapFrame::unset(int fap) {
  const std::size_t i = slot(fap, "FapFrame::unset: FAP outside 1..68");
  states_[i] = FapState::Unset;
  values_[i] = 0;
  if (fap == kVisemeFap) viseme_ = {};
  if (fap == kExpressionFap) expression_ = {};
}

int FapFrame::count(FapState state) const { return int(std::count(states_.begin(), states_.end(), state)); }

}  // namespace m4f::visual
