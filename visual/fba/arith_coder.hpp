// The adaptive arithmetic coder of the FBA frame-based mode: the 16-bit integer coder of H.263
// Annex E (syntax-based arithmetic coding) as the reference-derived FBA codec uses it, with its
// 22-zero emulation prevention and the 14-bit rewind at the end of each segment. Source:
// ../shared/spec/fba-bitstream.md §9–§10 and data/arith_coder.txt [high]; the rewind near
// stuffing bits follows §10's position ring (conflict C8, decision F17).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "systems/core/bit_writer.hpp"

namespace m4f::visual::fba {

inline constexpr std::uint32_t kTop = 65535;
inline constexpr std::uint32_t kFirstQuarter = 16384;
inline constexpr std::uint32_t kHalf = 32768;
inline constexpr std::uint32_t kThirdQuarter = 49152;
inline constexpr std::uint32_t kMaxFrequency = 16383;
inline constexpr unsigned kMaxZeroRun = 22;     // a stuffing 1 follows 22 coded zeros
inline constexpr unsigned kRewindBits = 14;     // 16 bits of look-ahead minus the 2 flush bits

// A model whose cumulative counts are cum(k) = n − k: the intra models, never adapted, need no
// storage.
class UniformModel {
 public:
  explicit UniformModel(std::uint32_t size) : n_(size) {}
  std::uint32_t size() const { return n_; }
  std::uint32_t total() const { return n_; }
  std::uint32_t cum(std::uint32_t k) const { return n_ - k; }
  // The symbol s with cum(s + 1) <= target < cum(s); target < total().
  std::uint32_t find(std::uint32_t target) const { return n_ - target - 1; }

 private:
  std::uint32_t n_;
};

// The adaptive inter models (§9.5): frequencies start at 1 and grow by one per coded symbol;
// the counts are halved when their total reaches kMaxFrequency.
class AdaptiveModel {
 public:
  void reset(std::uint32_t size);  // uniform, size >= 1
  std::uint32_t size() const { return std::uint32_t(freq_.size()); }
  std::uint32_t total() const { return cum_[0]; }
  std::uint32_t cum(std::uint32_t k) const { return cum_[k]; }
  std::uint32_t find(std::uint32_t target) const;
  void update(std::uint32_t symbol);

 private:
  std::vector<std::uint16_t> freq_;
  std::vector<std::uint16_t> cum_;  // cum_[k] = Σ freq_[i ≥ k], cum_[n] = 0
};

// Encodes symbols into a BitWriter; fixed-length fields go straight to the writer after
// flush(). State as in §9.6.
class ArithEncoder {
 public:
  explicit ArithEncoder(systems::BitWriter& out) : out_(out) {}

  template <class Model>
  void encode(const Model& model, std::uint32_t symbol) {
    const std::uint64_t range = std::uint64_t{high_} - low_ + 1;
    const std::uint64_t total = model.total();
    high_ = std::uint32_t(low_ + range * model.cum(symbol) / total - 1);
    low_ = std::uint32_t(low_ + range * model.cum(symbol + 1) / total);
    renormalise();
  }
  // Ends a segment (two bits, plus the pending opposite bits) and resets the state.
  void flush();

 private:
  void renormalise();
  void emit(unsigned bit);
  void put(unsigned bit);

  systems::BitWriter& out_;
  std::uint32_t low_ = 0, high_ = kTop;
  std::uint32_t opposite_ = 0;
  unsigned zero_run_ = 0;
};

// Decodes one segment from `data`, starting at a raw bit position. Bits past the end read as
// zeros: the last segment of a buffer looks 14 bits beyond its end, and finish() tells whether
// the segment itself ended inside the buffer.
class ArithDecoder {
 public:
  ArithDecoder(std::span<const std::uint8_t> data, std::uint64_t start_bit);

  template <class Model>
  std::uint32_t decode(const Model& model) {
    const std::uint64_t range = std::uint64_t{high_} - low_ + 1;
    const std::uint64_t total = model.total();
    // code stays inside [low, high] for every input; the clamps keep a broken invariant harmless.
    const std::uint64_t offset = code_ >= low_ ? std::uint64_t{code_} - low_ + 1 : 1;
    std::uint64_t target = (offset * total - 1) / range;
    if (target >= total) target = total - 1;
    const std::uint32_t symbol = model.find(std::uint32_t(target));
    high_ = std::uint32_t(low_ + range * model.cum(symbol) / total - 1);
    low_ = std::uint32_t(low_ + range * model.cum(symbol + 1) / total);
    renormalise();
    return symbol;
  }

  struct End {
    std::uint64_t position = 0;  // raw bit where the fields after the segment start
    bool past_end = false;       // the segment runs past the end of the data
    bool read_past_end = false;  // some bit was read past the end (look-ahead included)
    // A zero where a stuffing 1 was due, inside the segment: its raw bit position.
    std::optional<std::uint64_t> missing_stuffing;
  };
  // The rewind rule (§10): back to the raw position after logical bit N − 14, where N is the
  // number of logical bits read. A stuffing 1 due after that bit belongs to the segment.
  End finish() const;

 private:
  unsigned next_bit();
  unsigned raw_bit();
  void renormalise();

  std::span<const std::uint8_t> data_;
  std::uint64_t size_bits_;
  std::uint64_t pos_;
  bool read_past_end_ = false;
  std::uint32_t low_ = 0, high_ = kTop, code_ = 0;
  unsigned zero_run_ = 0;
  std::uint64_t logical_ = 0;
  std::array<std::uint64_t, 16> after_{};  // raw position after logical bit k, at [k % 16]
  std::optional<std::uint64_t> missing_logical_;  // the logical bit a missing stuffing 1 followed
  std::uint64_t missing_position_ = 0;
};

}  // namespace m4f::visual::fba
