#include "systems/core/fourcc.hpp"

#include <fmt/format.h>

namespace m4f::systems {

std::string fourcc_to_string(std::uint32_t code) {
  std::string out;
  for (int shift = 24; shift >= 0; shift -= 8) {
    const unsigned byte = (code >> shift) & 0xFFu;
    if (byte >= 0x20 && byte <= 0x7E) out += char(byte);
    else out += fmt::format("\\x{:02X}", byte);
  }
  return out;
}

}  // namespace m4f::systems
