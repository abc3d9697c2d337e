#include "systems/core/bit_reader.hpp"

#include <algorithm>
#include <cassert>

namespace m4f::systems {

std::uint64_t BitReader::peek(unsigned bit_count) const {
  assert(bit_count <= 64);
  if (failed_ || bit_count > size_bits_ - pos_) return 0;
  std::uint64_t value = 0;
  std::uint64_t pos = pos_;
  unsigned remaining = bit_count;
  while (remaining > 0) {
    const unsigned bit_in_byte = unsigned(pos & 7u);
    const unsigned take = std::min(remaining, 8u - bit_in_byte);
    const unsigned byte = data_[pos >> 3];
    const unsigned chunk = (byte >> (8u - bit_in_byte - take)) & ((1u << take) - 1u);
    value = (value << take) | chunk;
    pos += take;
    remaining -= take;
  }
  return value;
}

std::uint64_t BitReader::read(unsigned bit_count) {
  if (failed_) return 0;
  if (bit_count > size_bits_ - pos_) {
    failed_ = true;
    pos_ = size_bits_;
    return 0;
  }
  const std::uint64_t value = peek(bit_count);
  if (observer_ != nullptr) (*observer_)(pos_, bit_count, value);
  pos_ += bit_count;
  return value;
}

void BitReader::skip(std::uint64_t bit_count) {
  if (failed_) return;
  if (bit_count > size_bits_ - pos_) {
    failed_ = true;
    pos_ = size_bits_;
    return;
  }
  pos_ += bit_count;
}

void BitReader::align() {
  if (!failed_) pos_ = std::min(size_bits_, (pos_ + 7u) & ~std::uint64_t{7});
}

void BitReader::read_bytes(std::span<std::uint8_t> out) {
  if (failed_) return;
  if (std::uint64_t{out.size()} * 8 > size_bits_ - pos_) {
    failed_ = true;
    pos_ = size_bits_;
    return;
  }
  if (aligned()) {
    std::copy_n(data_.begin() + std::ptrdiff_t(pos_ >> 3), out.size(), out.begin());
    pos_ += std::uint64_t{out.size()} * 8;
    return;
  }
  for (auto& byte : out) byte = std::uint8_t(read(8));
}

void BitReader::seek(std::uint64_t bit_position) {
  failed_ = bit_position > size_bits_;
  pos_ = std::min(bit_position, size_bits_);
}

}  // namespace m4f::systems
