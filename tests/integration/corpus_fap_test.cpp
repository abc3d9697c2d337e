// Every .fap file of the corpus (fap/greta, fap/semaine, fap/xface) reads, and writing what was
// read then reading it back gives the same frames. Prints `corpus fap round trip: N passed, M
// failed` with each file's frame count and warnings; then pins what each kind of file holds.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "tests/support/corpus.hpp"
#include "visual/fap/fap_file.hpp"

namespace m4f::test {
namespace {

namespace fs = std::filesystem;
using visual::FapSequence;

std::vector<fs::path> fap_files(const fs::path& root) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(root / "fap")) {
    if (entry.is_regular_file() && entry.path().extension() == ".fap") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// "" when the file reads and round-trips; otherwise what went wrong.
std::string round_trip(const fs::path& path, FapSequence& sequence, std::vector<systems::Warning>& warnings) {
  auto read = visual::read_fap_file(path.string(), {}, &warnings);
  if (!read) return read.error().describe();
  sequence = std::move(*read);
  auto text = visual::format_fap(sequence);
  if (!text) return "write: " + text.error().describe();
  auto back = visual::read_fap(systems::memory_source(std::vector<std::uint8_t>(text->begin(), text->end()), "rewritten"));
  if (!back) return "read back: " + back.error().describe();
  if (back->header.name != sequence.header.name || back->header.frame_rate != sequence.header.frame_rate ||
      back->header.version != sequence.header.version) {
    return "the header changed";
  }
  if (back->frames.size() != sequence.frames.size()) return "the frame count changed";
  for (std::size_t i = 0; i < sequence.frames.size(); ++i) {
    if (!(back->frames[i] == sequence.frames[i])) return "frame " + std::to_string(i) + " changed";
  }
  return {};
}

TEST(CorpusFap, EveryFileReadsAndRoundTrips) {
  M4F_REQUIRE_CORPUS(root);
  const auto files = fap_files(root);
  ASSERT_FALSE(files.empty()) << "no .fap file under " << root / "fap";
  unsigned passed = 0;
  std::uint64_t frames = 0;
  std::vector<std::string> failures;
  std::vector<std::string> lines;
  for (const auto& path : files) {
    const std::string name = fs::relative(path, root / "fap").string();
    FapSequence sequence;
    std::vector<systems::Warning> warnings;
    const std::string problem = round_trip(path, sequence, warnings);
    if (!problem.empty()) {
      failures.push_back(name + ": " + problem);
      continue;
    }
    ++passed;
    frames += sequence.frames.size();
    std::string line = "  " + name + ": " + std::to_string(sequence.frames.size()) + " frames";
    for (const auto& warning : warnings) line += "; warning: " + warning.describe();
    lines.push_back(line);
  }
  std::cout << "corpus fap round trip: " << passed << " passed, " << failures.size() << " failed (" << frames
            << " frames)\n";
  for (const auto& line : lines) std::cout << line << "\n";
  for (const auto& failure : failures) std::cout << "  FAILED " << failure << "\n";
  RecordProperty("passed", int(passed));
  RecordProperty("failed", int(failures.size()));
  EXPECT_TRUE(failures.empty());
}

visual::FapSequence read_or_fail(const fs::path& path, std::vector<systems::Warning>* warnings = nullptr) {
  auto sequence = visual::read_fap_file(path.string(), {}, warnings);
  EXPECT_TRUE(sequence) << sequence.error().describe();
  return sequence ? std::move(*sequence) : FapSequence{};
}

bool has_warning(const std::vector<systems::Warning>& warnings, const std::string& part) {
  return std::any_of(warnings.begin(), warnings.end(),
                     [&](const systems::Warning& w) { return w.message.find(part) != std::string::npos; });
}

TEST(CorpusFap, XfaceFiles) {
  M4F_REQUIRE_CORPUS(root);
  // CRLF, a trailing blank on every line, a Windows path as the name, constant masks.
  std::vector<systems::Warning> warnings;
  const FapSequence joy = read_or_fail(root / "fap/xface/joy.fap", &warnings);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(joy.header.name, "C:\\Users\\balci\\Work\\FACE\\exml2fap\\files\\TempFile");
  EXPECT_EQ(joy.header.frame_rate, 25.0);
  EXPECT_EQ(joy.header.frame_count, 108u);
  ASSERT_EQ(joy.frames.size(), 108u);
  EXPECT_EQ(joy.frames.front().number, 0u);
  EXPECT_EQ(joy.frames.back().number, 107u);
  EXPECT_EQ(joy.frames[0].count(visual::FapState::Set), 42);
  EXPECT_EQ(joy.frames[0].value(3), 0);  // "0 0 10 10 …": frame 0, then FAPs 3, 4, 5
  EXPECT_EQ(joy.frames[0].value(4), 10);
  EXPECT_EQ(read_or_fail(root / "fap/xface/test.fap").frames.size(), 43u);
  EXPECT_EQ(read_or_fail(root / "fap/xface/beg.fap").frames.size(), 107u);
}

TEST(CorpusFap, SemaineFiles) {
  M4F_REQUIRE_CORPUS(root);
  // example2: no header line; masks alternate between 66 and 34 FAPs.
  std::vector<systems::Warning> warnings;
  const FapSequence two = read_or_fail(root / "fap/semaine/example2.fap", &warnings);
  EXPECT_FALSE(two.header.present);
  EXPECT_EQ(two.header.frame_rate, 25.0);
  EXPECT_EQ(two.frames.size(), 50u);
  EXPECT_TRUE(has_warning(warnings, "no header line"));
  // example3: a lone "960" first, then three frames numbered 1720, 1760, 1800.
  const FapSequence three = read_or_fail(root / "fap/semaine/example3.fap", &warnings);
  EXPECT_TRUE(has_warning(warnings, "a lone number '960'"));
  ASSERT_EQ(three.frames.size(), 3u);
  EXPECT_EQ(three.frames[0].number, 1720u);
  EXPECT_EQ(three.frames[2].number, 1800u);
  EXPECT_EQ(three.frames[0].value(23), 31);
  EXPECT_EQ(three.frames[0].value(48), -14);
}

TEST(CorpusFap, GretaFiles) {
  M4F_REQUIRE_CORPUS(root);
  // empty.fap: comment lines (one a lone '#') and one frame with an empty mask.
  std::vector<systems::Warning> warnings;
  const FapSequence empty = read_or_fail(root / "fap/greta/empty.fap", &warnings);
  EXPECT_TRUE(warnings.empty());
  ASSERT_EQ(empty.frames.size(), 1u);
  EXPECT_EQ(empty.frames[0].count(visual::FapState::Unset), 68);
  // 69-entry masks (the 69th is 0) and a name with a blank.
  const FapSequence au = read_or_fail(root / "fap/greta/AU_Interpolation_1131.fap", &warnings);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(au.header.name, "AU Interpolation_1131.fap");
  ASSERT_EQ(au.frames.size(), 1u);
  EXPECT_EQ(au.frames[0].count(visual::FapState::Set), 4);
  EXPECT_EQ(au.frames[0].value(19), 626);
  EXPECT_EQ(au.frames[0].value(22), 133);
}

}  // namespace
}  // namespace m4f::test
