// `m4face scene --trace` against GPAC's encoder trace (bits.txt) of every corpus scene: the same
// access units with the same bit counts, and line for line the same syntax elements at the same
// bit positions with the same widths (names are for people and are not compared). Prints
// `corpus scene trace: N passed, M failed`. A scene that fails must be listed, with its reason,
// in conformance/known-trace-failures.txt, and a listed scene that passes must be taken off it.
#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <sstream>

#include "tests/support/corpus.hpp"

namespace m4f::test {
namespace {

namespace fs = std::filesystem;

struct TraceLine {
  std::uint64_t position = 0;
  unsigned width = 0;
  std::string name;
};

struct TracedAu {
  std::uint64_t bits = 0;
  std::vector<TraceLine> lines;
};

// Both layouts: an AU header "--- AU … (N bits)", then "position name width …" lines. Lines
// without a leading position (GPAC's end-of-buffer and end-of-AU summaries) are not elements.
std::vector<TracedAu> parse_trace(const std::string& text) {
  static const std::regex header(R"(^--- AU .*\((\d+) bits\))");
  static const std::regex element(R"(^\s*(\d+) (\S.*?)\s+(\d+)(\s|$))");
  std::vector<TracedAu> aus;
  std::istringstream in(text);
  std::string line;
  std::smatch match;
  while (std::getline(in, line)) {
    if (std::regex_search(line, match, header)) {
      aus.push_back({std::stoull(match[1]), {}});
    } else if (!aus.empty() && std::regex_search(line, match, element)) {
      aus.back().lines.push_back({std::stoull(match[1]), unsigned(std::stoul(match[3])), match[2]});
    }
  }
  return aus;
}

std::string describe(const TraceLine& line) {
  return "'" + line.name + "' at bit " + std::to_string(line.position) + " on " + std::to_string(line.width) + " bits";
}

// Empty when the traces agree, else the first difference.
std::string compare(const std::vector<TracedAu>& ours, const std::vector<TracedAu>& gpac) {
  for (std::size_t au = 0; au < std::min(ours.size(), gpac.size()); ++au) {
    const std::string where = "AU " + std::to_string(au + 1);
    if (ours[au].bits != gpac[au].bits) {
      return where + ": ours " + std::to_string(ours[au].bits) + " bits, GPAC " + std::to_string(gpac[au].bits);
    }
    const auto& a = ours[au].lines;
    const auto& b = gpac[au].lines;
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
      if (a[i].position != b[i].position || a[i].width != b[i].width) {
        return where + " element " + std::to_string(i) + ": ours " + describe(a[i]) + ", GPAC " + describe(b[i]);
      }
    }
    if (a.size() != b.size()) {
      return where + ": ours has " + std::to_string(a.size()) + " elements, GPAC " + std::to_string(b.size());
    }
  }
  if (ours.size() != gpac.size()) {
    return "ours traces " + std::to_string(ours.size()) + " AUs, GPAC " + std::to_string(gpac.size());
  }
  return {};
}

TEST(CorpusTrace, ParsesBothLayouts) {
  const auto gpac = parse_trace(
      "--- AU 1: au/001.bifs (16 bits)\n"
      "     0 SceneReplace         2            3                                 11 \n"
      "     2 (name NUL)           8            0                           00000000 \n"
      "       >end of command buffer: traced 44 bits, buffer 48 bits, padding 4 OK\n"
      "    10 string               0                                                 \n");
  ASSERT_EQ(gpac.size(), 1u);
  EXPECT_EQ(gpac[0].bits, 16u);
  ASSERT_EQ(gpac[0].lines.size(), 3u);
  EXPECT_EQ(gpac[0].lines[1].name, "(name NUL)");
  EXPECT_EQ(gpac[0].lines[1].width, 8u);
  EXPECT_EQ(gpac[0].lines[2].width, 0u);
  const auto ours = parse_trace("--- AU 1 of ES 1 (16 bits)\n     0 SceneReplace          2            3 \n");
  ASSERT_EQ(ours.size(), 1u);
  EXPECT_EQ(compare(ours, gpac), "AU 1: ours has 1 elements, GPAC 3");
}

TEST(CorpusTrace, EverySceneMatchesGpac) {
  M4F_REQUIRE_CORPUS(root);
  check_corpus_scenes(root, "bits.txt", fs::path(M4FACE_SOURCE_ROOT) / "conformance/known-trace-failures.txt",
                      "corpus scene trace", [](const fs::path& scene) {
                        const std::string ours = command_output(std::string(M4FACE_BINARY) + " scene --trace '" +
                                                                (scene / "scene.mp4").string() + "' 2>/dev/null");
                        return compare(parse_trace(ours), parse_trace(file_text(scene / "bits.txt")));
                      });
}

}  // namespace
}  // namespace m4f::test
