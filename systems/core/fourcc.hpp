// Four-character codes of ISO base media boxes.
#pragma once

#include <cstdint>
#include <string>

namespace m4f::systems {

constexpr std::uint32_t fourcc(const char (&code)[5]) {
  return (std::uint32_t(std::uint8_t(code[0])) << 24) | (std::uint32_t(std::uint8_t(code[1])) << 16) |
         (std::uint32_t(std::uint8_t(code[2])) << 8) | std::uint32_t(std::uint8_t(code[3]));
}

// Printable form; bytes outside ASCII 0x20..0x7E are written as \xNN.
std::string fourcc_to_string(std::uint32_t code);

}  // namespace m4f::systems
