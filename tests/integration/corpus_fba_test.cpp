// Every .fap file of the corpus through the FBA encoder and decoder at fap_quant 0..3: at 0 the
// decoded values equal the file's (a file beyond what lossless coding can hold must be refused
// with an error naming frame and FAP, and then succeed with clamping, reporting the count), at
// 1..3 every value is within half a step. Prints `corpus fba round trip: N passed, M failed` and
// each file's bits per frame.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "tests/support/corpus.hpp"
#include "visual/fap/fap_file.hpp"
#include "visual/fba/fba_decoder.hpp"
#include "visual/fba/fba_encoder.hpp"

namespace m4f::test {
namespace {

namespace fs = std::filesystem;
using namespace visual;
using namespace visual::fba;

// "" when the decoded frames match `frames` at this fap_quant; clamped values may differ.
std::string compare(const std::vector<FapFrame>& frames, const FbaSequence& decoded, unsigned fap_quant, bool clamped) {
  if (decoded.frames.size() != frames.size()) return fmt::format("{} frames decoded of {}", decoded.frames.size(), frames.size());
  for (std::size_t t = 0; t < frames.size(); ++t) {
    for (int f = kFirstLowLevelFap; f <= kFapCount; ++f) {
      const FapFrame& out = decoded.frames[t].faps;
      if (frames[t].state(f) == FapState::Unset) continue;
      if (out.state(f) != FapState::Set) return fmt::format("frame {} FAP {}: not set", t, f);
      const std::int64_t error = std::abs(std::int64_t{frames[t].value(f)} - out.value(f));
      if (error > fap_step(f, fap_quant) / 2 && !clamped) {
        return fmt::format("frame {} FAP {}: {} decoded as {}", t, f, frames[t].value(f), out.value(f));
      }
    }
  }
  return {};
}

TEST(CorpusFba, EveryFapFileRoundTrips) {
  M4F_REQUIRE_CORPUS(root);
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(root / "fap")) {
    if (entry.is_regular_file() && entry.path().extension() == ".fap") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty());
  unsigned passed = 0;
  std::vector<std::string> failures, lines;
  for (const auto& path : files) {
    const std::string name = fs::relative(path, root / "fap").string();
    auto sequence = read_fap_file(path.string());
    if (!sequence) {
      failures.push_back(name + ": " + sequence.error().describe());
      continue;
    }
    std::string line = fmt::format("  {} ({} frames):", name, sequence->frames.size());
    std::string problem;
    for (unsigned q = 0; q <= 3 && problem.empty(); ++q) {
      FbaEncoderOptions options;
      options.fap_quant = q;
      options.source_frame_rate = sequence->header.frame_rate;
      FbaEncoderStats stats;
      auto bytes = encode_raw_fba(sequence->frames, options, &stats);
      bool clamped = false;
      if (!bytes) {
        // Only lossless coding has a range smaller than the files' values (±1860 FAP units).
        const auto& error = bytes.error();
        if (q != 0 || error.context.rfind("frame[", 0) != 0 || error.message.find("FAP ") != 0) {
          problem = fmt::format("q {}: {}", q, error.describe());
          break;
        }
        options.clamp = true;
        bytes = encode_raw_fba(sequence->frames, options, &stats);
        if (!bytes || stats.clamped_values == 0) {
          problem = fmt::format("q {} with clamping: {}", q, bytes ? "nothing clamped" : bytes.error().describe());
          break;
        }
        clamped = true;
      }
      auto decoded = decode_raw_fba(*bytes);
      if (!decoded) {
        problem = fmt::format("q {}: decode: {}", q, decoded.error().describe());
        break;
      }
      problem = compare(sequence->frames, *decoded, q, clamped);
      if (!problem.empty()) problem = fmt::format("q {}: {}", q, problem);
      const double frames = double(std::max<std::uint64_t>(1, stats.frames_coded));
      line += fmt::format(" q{} {:.1f} bits/frame ({:.1f} in planes){}", q, double(stats.packet_bits) / frames,
                          double(stats.plane_bits) / frames,
                          clamped ? fmt::format(" [refused; clamped {} values]", stats.clamped_values) : "");
    }
    if (!problem.empty()) {
      failures.push_back(name + ": " + problem);
      continue;
    }
    ++passed;
    lines.push_back(line);
  }
  std::cout << "corpus fba round trip: " << passed << " passed, " << failures.size() << " failed\n";
  for (const auto& line : lines) std::cout << line << "\n";
  for (const auto& failure : failures) std::cout << "  FAILED " << failure << "\n";
  RecordProperty("passed", int(passed));
  RecordProperty("failed", int(failures.size()));
  EXPECT_TRUE(failures.empty());
}

}  // namespace
}  // namespace m4f::test
