#include "visual/fba/arith_coder.hpp"

#include <algorithm>

namespace m4f::visual::fba {

void AdaptiveModel::reset(std::uint32_t size) {
  freq_.assign(size, 1);
  cum_.resize(std::size_t{size} + 1);
  for (std::uint32_t k = 0; k <= size; ++k) cum_[k] = std::uint16_t(size - k);
}

std::uint32_t AdaptiveModel::find(std::uint32_t target) const {
  // cum_ decreases; the symbol is k − 1 for the smallest k >= 1 with cum_[k] <= target.
  const auto first = cum_.begin() + 1;
  const auto k = std::partition_point(first, cum_.end(), [target](std::uint16_t c) { return c > target; });
  return std::uint32_t(k - first);
}

void AdaptiveModel::update(std::uint32_t symbol) {
  const std::uint32_t n = size();
  if (cum_[0] == kMaxFrequency) {
    std::uint32_t sum = 0;
    for (std::uint32_t i = n; i-- > 0;) {
      freq_[i] = std::uint16_t((freq_[i] + 1) / 2);
      sum += freq_[i];
      cum_[i] = std::uint16_t(sum);
    }
    cum_[n] = 0;
  }
  ++freq_[symbol];
  for (std::uint32_t k = 0; k <= symbol; ++k) ++cum_[k];
}

void ArithEncoder::put(unsigned bit) {
  out_.write(bit, 1);
  if (bit == 1) {
    zero_run_ = 0;
  } else if (++zero_run_ == kMaxZeroRun) {
    out_.write(1, 1);  // emulation prevention
    zero_run_ = 0;
  }
}

void ArithEncoder::emit(unsigned bit) {
  put(bit);
  for (; opposite_ > 0; --opposite_) put(1 - bit);
}

void ArithEncoder::renormalise() {
  for (;;) {
    if (high_ < kHalf) {
      emit(0);
    } else if (low_ >= kHalf) {
      emit(1);
      low_ -= kHalf;
      high_ -= kHalf;
    } else if (low_ >= kFirstQuarter && high_ < kThirdQuarter) {
      ++opposite_;
      low_ -= kFirstQuarter;
      high_ -= kFirstQuarter;
    } else {
      break;
    }
    low_ = 2 * low_;
    high_ = 2 * high_ + 1;
  }
}

void ArithEncoder::flush() {
  ++opposite_;
  emit(low_ < kFirstQuarter ? 0 : 1);
  low_ = 0;
  high_ = kTop;
  zero_run_ = 0;
}

ArithDecoder::ArithDecoder(std::span<const std::uint8_t> data, std::uint64_t start_bit)
    : data_(data), size_bits_(std::uint64_t{data.size()} * 8), pos_(start_bit) {
  for (int i = 0; i < 16; ++i) code_ = 2 * code_ + next_bit();
}

unsigned ArithDecoder::raw_bit() {
  const std::uint64_t at = pos_++;
  if (at >= size_bits_) {
    read_past_end_ = true;
    return 0;
  }
  return (data_[at >> 3] >> (7 - (at & 7))) & 1u;
}

unsigned ArithDecoder::next_bit() {
  if (zero_run_ == kMaxZeroRun) {
    const std::uint64_t at = pos_;
    if (raw_bit() != 1 && !missing_logical_) {
      missing_logical_ = logical_;
      missing_position_ = at;
    }
    zero_run_ = 0;
  }
  const unsigned bit = raw_bit();
  zero_run_ = bit == 0 ? zero_run_ + 1 : 0;
  ++logical_;
  // The stuffing 1 an encoder writes after a 22nd zero is part of that zero's segment.
  after_[logical_ % 16] = pos_ + (zero_run_ == kMaxZeroRun ? 1 : 0);
  return bit;
}

void ArithDecoder::renormalise() {
  for (;;) {
    if (high_ < kHalf) {
      // nothing to subtract
    } else if (low_ >= kHalf) {
      code_ -= kHalf;
      low_ -= kHalf;
      high_ -= kHalf;
    } else if (low_ >= kFirstQuarter && high_ < kThirdQuarter) {
      code_ -= kFirstQuarter;
      low_ -= kFirstQuarter;
      high_ -= kFirstQuarter;
    } else {
      break;
    }
    low_ = 2 * low_;
    high_ = 2 * high_ + 1;
    code_ = 2 * code_ + next_bit();
  }
}

ArithDecoder::End ArithDecoder::finish() const {
  End end;
  const std::uint64_t last = logical_ - kRewindBits;  // logical_ >= 16
  end.position = after_[last % 16];
  end.past_end = end.position > size_bits_;
  end.read_past_end = read_past_end_;
  // A missing stuffing bit in the look-ahead belongs to the next fields, which are not stuffed.
  if (missing_logical_ && *missing_logical_ <= last) end.missing_stuffing = missing_position_;
  return end;
}

}  // namespace m4f::visual::fba
