// MSB-first bit reader shared by the OD, SL, BIFS and FBA parsers.
// Reading past the end sets a sticky error flag and yields zeros; parsers test failed() at
// syntactic checkpoints instead of after every field.
#pragma once

#include <cstdint>
#include <functional>
#include <span>

namespace m4f::systems {

class BitReader {
 public:
  BitReader() = default;
  // base_bit_offset places the buffer in its file, so reported offsets are file offsets.
  explicit BitReader(std::span<const std::uint8_t> data, std::uint64_t base_bit_offset = 0)
      : data_(data), size_bits_(std::uint64_t{data.size()} * 8), base_(base_bit_offset) {}

  // Reads up to 64 bits, most significant first.
  std::uint64_t read(unsigned bit_count);
  bool read_bit() { return read(1) != 0; }
  std::uint64_t peek(unsigned bit_count) const;
  void skip(std::uint64_t bit_count);
  void align();  // to the next byte boundary
  // Copies whole bytes; the reader need not be byte-aligned.
  void read_bytes(std::span<std::uint8_t> out);

  bool failed() const { return failed_; }
  bool aligned() const { return (pos_ & 7u) == 0; }
  std::uint64_t position() const { return pos_; }            // in bits, from the buffer start
  std::uint64_t file_bit_offset() const { return base_ + pos_; }
  std::uint64_t bits_left() const { return failed_ ? 0 : size_bits_ - pos_; }
  std::uint64_t bytes_left() const { return bits_left() / 8; }
  std::span<const std::uint8_t> data() const { return data_; }
  std::uint64_t base_bit_offset() const { return base_; }

  // Moves to an absolute bit position inside the buffer and clears the error flag.
  void seek(std::uint64_t bit_position);

  // Told of every successful read() (position before it, width, value), for bit traces of
  // elements read deep inside a helper; null: nothing is told. The observer must outlive its use.
  using ReadObserver = std::function<void(std::uint64_t bit_position, unsigned bit_count, std::uint64_t value)>;
  void set_observer(const ReadObserver* observer) { observer_ = observer; }

 private:
  std::span<const std::uint8_t> data_;
  std::uint64_t size_bits_ = 0;
  std::uint64_t pos_ = 0;
  std::uint64_t base_ = 0;
  bool failed_ = false;
  const ReadObserver* observer_ = nullptr;
};

}  // namespace m4f::systems
