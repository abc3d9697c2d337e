#include "visual/fba/fap_completion.hpp"

#include <span>

namespace m4f::visual::fba {

namespace {

bool received(const FapFrame& frame, int fap) {
  const FapState s = frame.state(fap);
  return s == FapState::Set || s == FapState::Retained;
}

bool to_fill(const FapFrame& frame, int fap, const FapCompletion& rules) {
  const FapState s = frame.state(fap);
  return s == FapState::Interpolated || (rules.fill_unset && s == FapState::Unset);
}

}  // namespace

FapFrame complete_faps(const FapFrame& frame, FapCompletion rules) {
  FapFrame out = frame;
  // The first rule that fills a FAP wins.
  std::array<bool, kFapCount + 1> filled{};
  auto pass = [&](const FapFrame& from, const std::array<bool, kFapCount + 1>& sources) {
    auto apply = [&](std::span<const std::pair<int, int>> pairs) {
      for (const auto& [a, b] : pairs) {
        for (const auto& [target, source] : {std::pair{a, b}, std::pair{b, a}}) {
          if (!filled[std::size_t(target)] && to_fill(frame, target, rules) &&
              (received(frame, source) || sources[std::size_t(source)])) {
            out.set_value(target, from.value(source), FapState::Interpolated);
            filled[std::size_t(target)] = true;
          }
        }
      }
    };
    if (rules.left_right) apply(kLeftRightPairs);
    if (rules.inner_outer) apply(kInnerOuterPairs);
  };
  pass(frame, {});
  if (rules.transitive) {
    const FapFrame first = out;
    const auto first_filled = filled;
    pass(first, first_filled);
  }
  return out;
}

}  // namespace m4f::visual::fba
