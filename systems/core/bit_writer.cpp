#include "systems/core/bit_writer.hpp"

#include <cassert>

namespace m4f::systems {

void BitWriter::write(std::uint64_t value, unsigned bit_count) {
  assert(bit_count <= 64);
  while (bit_count > 0) {
    const unsigned bit_in_byte = unsigned(bits_ & 7u);
    if (bit_in_byte == 0) bytes_.push_back(0);
    const unsigned room = 8u - bit_in_byte;
    const unsigned take = bit_count < room ? bit_count : room;
    const unsigned chunk = unsigned((value >> (bit_count - take)) & ((1u << take) - 1u));
    bytes_.back() = std::uint8_t(bytes_.back() | (chunk << (room - take)));
    bits_ += take;
    bit_count -= take;
  }
}

void BitWriter::write_bytes(std::span<const std::uint8_t> bytes) {
  if (aligned()) {
    bytes_.insert(bytes_.end(), bytes.begin(), bytes.end());
    bits_ += std::uint64_t{bytes.size()} * 8;
    return;
  }
  for (auto byte : bytes) write(byte, 8);
}

void BitWriter::align(bool fill_with_ones) {
  const unsigned pad = unsigned((8u - (bits_ & 7u)) & 7u);
  if (pad > 0) write(fill_with_ones ? (1u << pad) - 1u : 0u, pad);
}

}  // namespace m4f::systems
