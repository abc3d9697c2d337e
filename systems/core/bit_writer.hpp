// MSB-first bit writer, the mirror of BitReader.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace m4f::systems {

class BitWriter {
 public:
  // Writes the low bit_count bits of value (bit_count <= 64), most significant first.
  void write(std::uint64_t value, unsigned bit_count);
  void write_bit(bool bit) { write(bit ? 1 : 0, 1); }
  void write_bytes(std::span<const std::uint8_t> bytes);
  void align(bool fill_with_ones = false);

  std::uint64_t bit_count() const { return bits_; }
  bool aligned() const { return (bits_ & 7u) == 0; }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }
  std::vector<std::uint8_t> take() { bits_ = 0; return std::exchange(bytes_, {}); }

 private:
  std::vector<std::uint8_t> bytes_;
  std::uint64_t bits_ = 0;
};

}  // namespace m4f::systems
