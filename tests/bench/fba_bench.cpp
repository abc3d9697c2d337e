// FBA encode and decode throughput on long synthetic sequences: 25 Hz, one hour (90000 frames),
// fap_quant 1, intra period 25, with two masks: every low-level FAP moving with a viseme and an
// expression (argument 0), and a speech mask: the viseme, the jaw and the inner and outer lip
// FAPs 3–18 and 51–60 (argument 1). Reports frames/s and MB/s of FBA bytes.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <vector>

#include "visual/fba/fba_decoder.hpp"
#include "visual/fba/fba_encoder.hpp"

namespace {

using namespace m4f::visual;
using namespace m4f::visual::fba;

constexpr std::size_t kFrames = 90000;

enum Mask : int { kAllFaps = 0, kSpeech = 1 };

bool in_mask(Mask mask, int fap) { return mask == kAllFaps || (fap >= 3 && fap <= 18) || (fap >= 51 && fap <= 60); }

std::vector<FapFrame> make_frames(Mask mask) {
  std::vector<FapFrame> out(kFrames);
  for (std::size_t t = 0; t < kFrames; ++t) {
    for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
      if (!in_mask(mask, f)) continue;
      const FapInfo& fap = *fap_info(f);
      const double amplitude = 0.4 * fap.i_max * fap.quant_step;
      out[t].set_value(f, std::int32_t(std::lround(amplitude * std::sin(0.05 * double(t) + f) * std::sin(0.003 * double(t) * f))));
    }
    out[t].set_viseme({std::uint8_t(t / 4 % 15), std::uint8_t(t / 6 % 15), std::uint8_t(t % 64), false});
    if (mask == kAllFaps) out[t].set_expression({std::uint8_t(t / 50 % 7), std::uint8_t(t / 2 % 64), 0, 0, false, false});
  }
  return out;
}

const std::vector<FapFrame>& frames(Mask mask) {
  static const std::vector<FapFrame> all = make_frames(kAllFaps), speech = make_frames(kSpeech);
  return mask == kAllFaps ? all : speech;
}

const std::vector<std::uint8_t>& stream(Mask mask) {
  const auto encode = [](Mask m) {
    auto encoded = encode_raw_fba(frames(m), FbaEncoderOptions{});
    if (!encoded) std::abort();
    return *encoded;
  };
  static const std::vector<std::uint8_t> all = encode(kAllFaps), speech = encode(kSpeech);
  return mask == kAllFaps ? all : speech;
}

void BM_FbaEncode(benchmark::State& state) {
  const auto mask = Mask(state.range(0));
  const auto& input = frames(mask);
  for (auto _ : state) {
    auto bytes = encode_raw_fba(input, FbaEncoderOptions{});
    if (!bytes) std::abort();
    benchmark::DoNotOptimize(bytes->data());
  }
  state.counters["frames/s"] = benchmark::Counter(double(kFrames), benchmark::Counter::kIsIterationInvariantRate);
  state.SetBytesProcessed(std::int64_t(state.iterations() * stream(mask).size()));
  state.counters["bits/frame"] = double(stream(mask).size()) * 8 / kFrames;
}

void BM_FbaDecode(benchmark::State& state) {
  const auto& bytes = stream(Mask(state.range(0)));
  for (auto _ : state) {
    FbaDecoder decoder;
    decoder.feed(bytes);
    decoder.end_of_input();
    FbaFrame frame;
    std::size_t count = 0;
    for (;;) {
      auto more = decoder.next(frame);
      if (!more) std::abort();
      if (!*more) break;
      ++count;
    }
    if (count != kFrames) std::abort();
  }
  state.counters["frames/s"] = benchmark::Counter(double(kFrames), benchmark::Counter::kIsIterationInvariantRate);
  state.SetBytesProcessed(std::int64_t(state.iterations() * bytes.size()));
}

BENCHMARK(BM_FbaEncode)->ArgName("speech")->Arg(kAllFaps)->Arg(kSpeech)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FbaDecode)->ArgName("speech")->Arg(kAllFaps)->Arg(kSpeech)->Unit(benchmark::kMillisecond);

}  // namespace
BENCHMARK_MAIN();
