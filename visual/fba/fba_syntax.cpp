#include "visual/fba/fba_syntax.hpp"

#include <cmath>

namespace m4f::visual::fba {

std::optional<FbaFrameRate> nearest_frame_rate(double rate) {
  if (!(rate > 0) || !std::isfinite(rate)) return std::nullopt;
  std::optional<FbaFrameRate> best;
  double best_error = 0;
  for (const bool drop : {false, true}) {
    const double plain = drop ? rate * 1001.0 / 1000.0 : rate;
    const long sixteenths = std::lround(plain * 16);
    if (sixteenths < 1 || sixteenths > 255 * 16 + 15) continue;
    FbaFrameRate candidate{std::uint8_t(sixteenths / 16), std::uint8_t(sixteenths % 16), drop};
    const double error = std::fabs(candidate.value() - rate);
    // The plain form wins ties: 1000/1001 only for rates it fits better.
    if (!best || error < best_error - 1e-12) {
      best = candidate;
      best_error = error;
    }
  }
  return best;
}

}  // namespace m4f::visual::fba
