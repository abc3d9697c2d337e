#include "systems/core/parse_context.hpp"

#include <fmt/format.h>

namespace m4f::systems {

std::string Warning::describe() const {
  std::string out;
  if (line != 0) {
    out += fmt::format("line {}, column {}: ", line, column);
  } else if (bit_offset != Error::kNoOffset) {
    out += fmt::format("byte {}", bit_offset / 8);
    if (bit_offset % 8 != 0) out += fmt::format(" (bit {})", bit_offset % 8);
    out += ": ";
  }
  if (!context.empty()) out += context + ": ";
  return out + message;
}

std::string ParseContext::path() const {
  std::string joined;
  for (const auto& segment : path_) {
    if (!joined.empty()) joined += '/';
    joined += segment;
  }
  return joined;
}

Error ParseContext::error(Errc code, std::uint64_t bit_offset, std::string message) const {
  Error error = make_error(code, std::move(message), bit_offset, path());
  error.file = file_;
  return error;
}

Error ParseContext::error(Errc code, TextPosition at, std::string message) const {
  Error error = this->error(code, at.byte * 8, std::move(message));
  error.line = at.line;
  error.column = at.column;
  return error;
}

void ParseContext::warn(std::uint64_t bit_offset, std::string message) {
  record(Warning{path(), bit_offset, std::move(message)});
}

void ParseContext::warn(TextPosition at, std::string message) {
  record(Warning{path(), at.byte * 8, std::move(message), at.line, at.column});
}

void ParseContext::record(Warning warning) {
  if (warnings_.size() >= kMaxWarnings) {
    ++dropped_warnings_;
    return;
  }
  warnings_.push_back(std::move(warning));
}

}  // namespace m4f::systems
