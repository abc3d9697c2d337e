#include "systems/core/result.hpp"

#include <fmt/format.h>

namespace m4f::systems {

const char* errc_name(Errc code) {
  switch (code) {
    case Errc::Truncated: return "Truncated";
    case Errc::Invalid: return "Invalid";
    case Errc::Unsupported: return "Unsupported";
    case Errc::LimitExceeded: return "LimitExceeded";
    case Errc::Io: return "Io";
  }
  return "Unknown";
}

std::string Error::describe() const {
  std::string out;
  if (!file.empty()) out += file + ": ";
  if (line != 0) {
    out += fmt::format("line {}, column {}: ", line, column);
  } else if (bit_offset != kNoOffset) {
    out += fmt::format("byte {}", bit_offset / 8);
    if (bit_offset % 8 != 0) out += fmt::format(" (bit {})", bit_offset % 8);
    out += ": ";
  }
  if (!context.empty()) out += context + ": ";
  out += errc_name(code);
  out += ": ";
  out += message;
  return out;
}

Error make_error(Errc code, std::string message, std::uint64_t bit_offset, std::string context) {
  Error error;
  error.code = code;
  error.message = std::move(message);
  error.bit_offset = bit_offset;
  error.context = std::move(context);
  return error;
}

}  // namespace m4f::systems
