#include "tests/support/image_compare.hpp"

#include <cmath>

namespace m4f::test {

double rgb_psnr(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b) {
  double squared = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    if (i % 4 == 3) continue;
    const double d = double(a[i]) - double(b[i]);
    squared += d * d;
    ++count;
  }
  if (squared == 0) return INFINITY;
  return 10 * std::log10(255.0 * 255.0 / (squared / double(count)));
}

}  // namespace m4f::test
