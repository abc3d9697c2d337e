// The FBA decoder on arbitrary bytes: as a raw stream (whole, and fed in two chunks, which must
// give the same frames) and as one AU of an MP4 track. Errors are fine; crashes, hangs and
// differences between the two raw readings are findings.
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "visual/fba/fba_decoder.hpp"

namespace {

using namespace m4f::visual::fba;

FbaDecoderOptions options() {
  FbaDecoderOptions o;
  o.limits.max_frames = 20000;
  o.limits.max_access_unit_bytes = 1 << 20;
  return o;
}

// Frames up to the first error, and whether one came.
std::pair<std::vector<FbaFrame>, bool> raw(std::span<const std::uint8_t> data, std::size_t split) {
  FbaDecoder decoder(options());
  std::vector<FbaFrame> frames;
  FbaFrame frame;
  auto drain = [&]() {
    for (;;) {
      auto more = decoder.next(frame);
      if (!more) return false;
      if (!*more) return true;
      frames.push_back(frame);
    }
  };
  decoder.feed(data.first(split));
  if (!drain()) return {frames, true};
  decoder.feed(data.subspan(split));
  if (!drain()) return {frames, true};
  decoder.end_of_input();
  return {frames, !drain()};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  const auto [whole, whole_failed] = raw(bytes, size);
  const auto [parts, parts_failed] = raw(bytes, size / 2);
  if (!whole_failed && !parts_failed) {
    if (whole.size() != parts.size()) std::abort();
    for (std::size_t i = 0; i < whole.size(); ++i) {
      if (!(whole[i].faps == parts[i].faps)) std::abort();
    }
  }
  static const std::vector<std::uint8_t> dsi = {0x00, 0x00, 0x01, 0xB0, 0x62, 0x00, 0x00, 0x01, 0xB5, 0x23, 0x00, 0x00, 0x01, 0xBA};
  auto decoder = FbaDecoder::open(dsi, options());
  if (!decoder) std::abort();
  (void)decoder->decode(bytes, 0.0);
  (void)decoder->decode(bytes, 0.04);
  return 0;
}
