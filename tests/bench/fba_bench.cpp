// FBA encode and decode throughput on a long synthetic sequence: 25 Hz, one hour (90000
// frames), every low-level FAP moving, a viseme and an expression, fap_quant 1, intra period 25.
// Reports frames/s and MB/s of FBA bytes.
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

const std::vector<FapFrame>& frames() {
  static const std::vector<FapFrame> sequence = [] {
    std::vector<FapFrame> out(kFrames);
    for (std::size_t t = 0; t < kFrames; ++t) {
      for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
        const FapInfo& fap = *fap_info(f);
        const double amplitude = 0.4 * fap.i_max * fap.quant_step;
        out[t].set_value(f, std::int32_t(std::lround(amplitude * std::sin(0.05 * double(t) + f) * std::sin(0.003 * double(t) * f))));
      }
      out[t].set_viseme({std::uint8_t(t / 4 % 15), std::uint8_t(t / 6 % 15), std::uint8_t(t % 64), false});
      out[t].set_expression({std::uint8_t(t / 50 % 7), std::uint8_t(t / 2 % 64), 0, 0, false, false});
    }
    return out;
  }();
  return sequence;
}

const std::vector<std::uint8_t>& stream() {
  static const std::vector<std::uint8_t> bytes = [] {
    auto encoded = encode_raw_fba(frames(), FbaEncoderOptions{});
    if (!encoded) std::abort();
    return *encoded;
  }();
  return bytes;
}

void BM_FbaEncode(benchmark::State& state) {
  const auto& input = frames();
  for (auto _ : state) {
    auto bytes = encode_raw_fba(input, FbaEncoderOptions{});
    if (!bytes) std::abort();
    benchmark::DoNotOptimize(bytes->data());
  }
  state.counters["frames/s"] = benchmark::Counter(double(kFrames), benchmark::Counter::kIsIterationInvariantRate);
  state.SetBytesProcessed(std::int64_t(state.iterations() * stream().size()));
  state.counters["bits/frame"] = double(stream().size()) * 8 / kFrames;
}

void BM_FbaDecode(benchmark::State& state) {
  const auto& bytes = stream();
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

BENCHMARK(BM_FbaEncode)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FbaDecode)->Unit(benchmark::kMillisecond);

}  // namespace
BENCHMARK_MAIN();
