// The .fap reader and writer (../shared/spec/fap-semantics.md §11) and FapFrame: the layout, the
// quirks of real files (decisions F8–F14), exact error positions, streaming in bounded memory,
// and write/read round trips. Fixtures: quirks.fap and viseme_expression.fap beside this file.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "visual/fap/fap_file.hpp"

namespace m4f::visual {
namespace {

namespace fs = std::filesystem;
using systems::Errc;

fs::path fixture(const char* name) {
  // ctest sets M4FACE_SOURCE_DIR; the compiled-in path serves a binary started by hand.
  const char* root = std::getenv("M4FACE_SOURCE_DIR");
  const fs::path dir = root != nullptr ? fs::path(root) / "tests" / "unit" / "visual" : fs::path(M4FACE_VISUAL_FIXTURES);
  return dir / name;
}

std::string mask(const std::set<int>& faps, int entries = 68) {
  std::string out;
  for (int fap = 1; fap <= entries; ++fap) {
    if (fap > 1) out += ' ';
    out += faps.count(fap) ? '1' : '0';
  }
  return out;
}

std::shared_ptr<systems::ByteSource> text(const std::string& content, const char* name = "t.fap") {
  return systems::memory_source(std::vector<std::uint8_t>(content.begin(), content.end()), name);
}

systems::Result<FapSequence> read_text(const std::string& content, std::vector<systems::Warning>* warnings = nullptr,
                                       FapReadOptions options = {}) {
  return read_fap(text(content), options, warnings);
}

struct Want {
  Errc code;
  std::uint32_t line;
  std::uint32_t column;
  std::string context;
  std::string message;
};

void expect_error(const systems::Result<FapSequence>& result, const Want& want) {
  ASSERT_FALSE(result) << "read without error";
  const systems::Error& error = result.error();
  SCOPED_TRACE(error.describe());
  EXPECT_EQ(systems::errc_name(error.code), std::string(systems::errc_name(want.code)));
  EXPECT_EQ(error.file, "t.fap");
  EXPECT_EQ(error.line, want.line);
  EXPECT_EQ(error.column, want.column);
  EXPECT_EQ(error.context, want.context);
  EXPECT_EQ(error.message, want.message);
  EXPECT_NE(error.bit_offset, systems::Error::kNoOffset);
}

bool has_warning(const std::vector<systems::Warning>& warnings, const std::string& part) {
  for (const auto& warning : warnings) {
    if (warning.message.find(part) != std::string::npos) return true;
  }
  return false;
}

// --- FapFrame -----------------------------------------------------------------------------------

TEST(FapFrame, StatesAndValues) {
  FapFrame frame;
  EXPECT_EQ(frame.count(FapState::Unset), 68);
  frame.set_value(3, 120);
  frame.set_value(19, -4, FapState::Retained);
  frame.set_value(20, 7, FapState::Interpolated);
  frame.set_viseme({3, 7, 32, true});
  EXPECT_EQ(frame.state(3), FapState::Set);
  EXPECT_EQ(frame.value(3), 120);
  EXPECT_EQ(frame.state(19), FapState::Retained);
  EXPECT_EQ(frame.state(1), FapState::Set);
  EXPECT_EQ(frame.viseme().blend, 32);
  EXPECT_EQ(frame.count(FapState::Set), 2);
  EXPECT_EQ(frame.count(FapState::Unset), 64);
  frame.unset(3);
  frame.unset(1);
  EXPECT_EQ(frame.state(3), FapState::Unset);
  EXPECT_EQ(frame.value(3), 0);
  EXPECT_EQ(frame.viseme(), VisemeParams{});
  FapFrame other;
  other.set_value(19, -4, FapState::Retained);
  other.set_value(20, 7, FapState::Interpolated);
  EXPECT_EQ(frame, other);
}

TEST(FapFrameDeathTest, MisuseIsAPreconditionFailure) {
  FapFrame frame;
  EXPECT_DEATH((void)frame.value(1), "FAP outside 3..68");
  EXPECT_DEATH((void)frame.state(69), "FAP outside 1..68");
  EXPECT_DEATH(frame.set_value(3, 1, FapState::Unset), "state Unset");
}

// --- Reading ------------------------------------------------------------------------------------

TEST(FapRead, TheLayout) {
  const std::string file = "2.1 TempFile 25 2\n" + mask({3, 48}) + "\n0 120 -3000\n" + mask({19}) + "\n1 -7\n";
  std::vector<systems::Warning> warnings;
  auto sequence = read_text(file, &warnings);
  ASSERT_TRUE(sequence) << sequence.error().describe();
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(sequence->header.version, FapFileVersion::V2_1);
  EXPECT_EQ(sequence->header.name, "TempFile");
  EXPECT_EQ(sequence->header.frame_rate, 25.0);
  EXPECT_EQ(sequence->header.frame_count, 2u);
  EXPECT_TRUE(sequence->header.present);
  ASSERT_EQ(sequence->frames.size(), 2u);
  const FapFrame& first = sequence->frames[0];
  EXPECT_EQ(first.number, 0u);
  EXPECT_EQ(first.value(3), 120);
  EXPECT_EQ(first.value(48), -3000);
  EXPECT_EQ(first.count(FapState::Set), 2);
  EXPECT_EQ(first.state(19), FapState::Unset);
  const FapFrame& second = sequence->frames[1];
  EXPECT_EQ(second.number, 1u);
  EXPECT_EQ(second.value(19), -7);
  EXPECT_EQ(second.state(3), FapState::Unset);  // a .fap mask is per frame: nothing is retained
}

TEST(FapRead, QuirksOfRealFiles) {
  std::vector<systems::Warning> warnings;
  auto sequence = read_fap_file(fixture("quirks.fap").string(), {}, &warnings);
  ASSERT_TRUE(sequence) << sequence.error().describe();
  EXPECT_EQ(sequence->header.name, "C:\\faces\\my take 2");
  EXPECT_EQ(sequence->header.frame_rate, 29.97);
  EXPECT_EQ(sequence->header.frame_count, 3u);
  ASSERT_EQ(sequence->frames.size(), 3u);
  EXPECT_EQ(sequence->frames[0].number, 1720u);
  EXPECT_EQ(sequence->frames[0].value(48), 3000);
  EXPECT_EQ(sequence->frames[1].number, 1760u);
  EXPECT_EQ(sequence->frames[1].value(19), -19);   // -18.5 rounds half away from zero
  EXPECT_EQ(sequence->frames[1].value(48), 3000);  // 2999.5 too
  EXPECT_EQ(sequence->frames[1].count(FapState::Set), 4);  // the 69th entry's 77 is skipped
  EXPECT_EQ(sequence->frames[2].number, 1800u);
  EXPECT_EQ(sequence->frames[2].count(FapState::Unset), 68);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].message, "the 69th mask entry is set: its value is skipped (here and later)");
  EXPECT_EQ(warnings[0].line, 8u);
  EXPECT_EQ(warnings[0].column, 137u);
  EXPECT_EQ(warnings[0].context, "frame[1]/mask");
  // Floats are rounded silently except in Strict mode.
  FapReadOptions strict;
  strict.strictness = systems::Strictness::Strict;
  sequence = read_fap_file(fixture("quirks.fap").string(), strict, &warnings);
  ASSERT_TRUE(sequence);
  EXPECT_TRUE(has_warning(warnings, "FAP 19 close_t_l_eyelid: '-18.5' is not an integer; it and later ones are rounded"));
}

TEST(FapRead, VisemeAndExpressionParameters) {
  std::vector<systems::Warning> warnings;
  auto sequence = read_fap_file(fixture("viseme_expression.fap").string(), {}, &warnings);
  ASSERT_TRUE(sequence) << sequence.error().describe();
  EXPECT_EQ(sequence->header.version, FapFileVersion::V2_0);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].message, "version 2.0 is read as 2.1");
  ASSERT_EQ(sequence->frames.size(), 2u);
  const FapFrame& first = sequence->frames[0];
  EXPECT_EQ(first.viseme(), (VisemeParams{3, 7, 32, true}));
  EXPECT_EQ(first.expression(), (ExpressionParams{2, 40, 6, 20, false, true}));
  EXPECT_EQ(first.value(3), 200);
  EXPECT_EQ(first.value(51), -10);
  const FapFrame& second = sequence->frames[1];
  EXPECT_EQ(second.viseme(), (VisemeParams{14, 0, 63, false}));
  EXPECT_EQ(second.state(2), FapState::Unset);
  EXPECT_EQ(second.value(4), -5);
}

TEST(FapRead, NoHeaderLine) {
  const std::string file = mask({3}) + "\n1720 5\n" + mask({3}) + "\n1760 6";  // no final newline
  std::vector<systems::Warning> warnings;
  auto sequence = read_text(file, &warnings);
  ASSERT_TRUE(sequence) << sequence.error().describe();
  EXPECT_FALSE(sequence->header.present);
  EXPECT_EQ(sequence->header.frame_rate, 25.0);
  EXPECT_EQ(sequence->frames.size(), 2u);
  EXPECT_EQ(sequence->frames[1].value(3), 6);
  ASSERT_EQ(warnings.size(), 1u);  // no count to compare with
  EXPECT_EQ(warnings[0].message, "no header line; the frame rate is taken as 25");
  EXPECT_EQ(warnings[0].line, 1u);
  FapReadOptions options;
  options.default_frame_rate = 30;
  sequence = read_text(file, nullptr, options);
  ASSERT_TRUE(sequence);
  EXPECT_EQ(sequence->header.frame_rate, 30.0);
}

TEST(FapRead, StrayNumberBeforeTheFirstMask) {
  std::vector<systems::Warning> warnings;
  auto sequence = read_text("960\r\n" + mask({3}) + "\r\n1720 5\r\n", &warnings);
  ASSERT_TRUE(sequence) << sequence.error().describe();
  EXPECT_FALSE(sequence->header.present);
  EXPECT_EQ(sequence->frames.at(0).number, 1720u);
  EXPECT_TRUE(has_warning(warnings, "a lone number '960' before the first mask is skipped"));
  EXPECT_TRUE(has_warning(warnings, "no header line"));
}

TEST(FapRead, HeaderVariants) {
  auto sequence = read_text("2.1 AU Interpolation_1131.fap 25 0\n");
  ASSERT_TRUE(sequence) << sequence.error().describe();
  EXPECT_EQ(sequence->header.name, "AU Interpolation_1131.fap");
  EXPECT_TRUE(sequence->frames.empty());
  sequence = read_text("2.1 25 0\n");  // no name
  ASSERT_TRUE(sequence) << sequence.error().describe();
  EXPECT_EQ(sequence->header.name, "");
  sequence = read_text("2.1 a \t b  12.5 0");
  ASSERT_TRUE(sequence) << sequence.error().describe();
  EXPECT_EQ(sequence->header.name, "a \t b");
  EXPECT_EQ(sequence->header.frame_rate, 12.5);
}

TEST(FapRead, FrameCountDifferentFromTheHeader) {
  std::vector<systems::Warning> warnings;
  auto sequence = read_text("2.1 x 25 5\n" + mask({}) + "\n0\n", &warnings);
  ASSERT_TRUE(sequence) << sequence.error().describe();
  EXPECT_EQ(sequence->frames.size(), 1u);
  EXPECT_EQ(sequence->header.frame_count, 5u);  // as declared
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].message, "the header declares 5 frames; the file has 1");
  EXPECT_EQ(warnings[0].line, 4u);  // the end of the file
  EXPECT_EQ(warnings[0].column, 1u);
}

TEST(FapRead, NumberSyntax) {
  auto sequence = read_text("2.1 x 25 1\n" + mask({3, 4, 5, 6, 7, 8}) + "\n0 +5 -0 1e2 2.5e0 -2.5 .4\n");
  ASSERT_TRUE(sequence) << sequence.error().describe();
  const FapFrame& frame = sequence->frames[0];
  EXPECT_EQ(frame.value(3), 5);
  EXPECT_EQ(frame.value(4), 0);
  EXPECT_EQ(frame.value(5), 100);
  EXPECT_EQ(frame.value(6), 3);
  EXPECT_EQ(frame.value(7), -3);
  EXPECT_EQ(frame.value(8), 0);
  sequence = read_text("2.1 x 25 1\n" + mask({3, 4}) + "\n0 2147483647 -2147483647\n");
  ASSERT_TRUE(sequence) << sequence.error().describe();
  EXPECT_EQ(sequence->frames[0].value(3), 2147483647);
  EXPECT_EQ(sequence->frames[0].value(4), -2147483647);
}

// --- Errors, each placed by line and column -------------------------------------------------------

const std::string kHeader = "2.1 x 25 1\n";

TEST(FapReadErrors, Values) {
  const std::string m = mask({3, 19, 20}) + "\n";
  expect_error(read_text(kHeader + m + "0 10 abc 3\n"),
               {Errc::Invalid, 3, 6, "frame[0]", "FAP 19 close_t_l_eyelid: 'abc' is not a number"});
  expect_error(read_text(kHeader + m + "0 10 12x 3\n"),
               {Errc::Invalid, 3, 6, "frame[0]", "FAP 19 close_t_l_eyelid: '12x' is not a number"});
  expect_error(read_text(kHeader + m + "0 10 0x10 3\n"),
               {Errc::Invalid, 3, 6, "frame[0]", "FAP 19 close_t_l_eyelid: '0x10' is not a number"});
  expect_error(read_text(kHeader + m + "0 -inf 1 3\n"),
               {Errc::Invalid, 3, 3, "frame[0]", "FAP 3 open_jaw: '-inf' is infinite"});
  expect_error(read_text(kHeader + m + "0 1 2 nan\n"),
               {Errc::Invalid, 3, 7, "frame[0]", "FAP 20 close_t_r_eyelid: 'nan' is NaN, not a number"});
  expect_error(read_text(kHeader + m + "0 1 2 1e999\n"),
               {Errc::Invalid, 3, 7, "frame[0]", "FAP 20 close_t_r_eyelid: '1e999' is out of range"});
  expect_error(read_text(kHeader + m + "0 1 2147483648 3\n"),
               {Errc::Invalid, 3, 5, "frame[0]",
                "FAP 19 close_t_l_eyelid: '2147483648' is out of range: FAP values are integers from -2147483647 to 2147483647"});
  expect_error(read_text(kHeader + m + "0 1 -2147483648 3\n"),
               {Errc::Invalid, 3, 5, "frame[0]",
                "FAP 19 close_t_l_eyelid: '-2147483648' is out of range: FAP values are integers from -2147483647 to 2147483647"});
  expect_error(read_text(kHeader + m + "0 1 2\n"),
               {Errc::Invalid, 3, 6, "frame[0]", "the mask calls for 3 values after the frame number; the line has 2"});
  expect_error(read_text(kHeader + m + "0 1 2 3 4  \n"),
               {Errc::Invalid, 3, 9, "frame[0]", "the mask calls for 3 values after the frame number; the line has 4"});
  expect_error(read_text(kHeader + m + "-1 1 2 3\n"),
               {Errc::Invalid, 3, 1, "frame[0]", "frame number '-1' is not a whole number"});
}

TEST(FapReadErrors, TokensAreQuotedSafely) {
  const std::string m = mask({3}) + "\n";
  expect_error(read_text(kHeader + m + "0 a\x01\xC3\xA9\n"),
               {Errc::Invalid, 3, 3, "frame[0]", "FAP 3 open_jaw: 'a\\x01\\xC3\\xA9' is not a number"});
  expect_error(read_text(kHeader + m + "0 " + std::string(50, '7') + "x\n"),
               {Errc::Invalid, 3, 3, "frame[0]", "FAP 3 open_jaw: '" + std::string(40, '7') + "...' is not a number"});
}

TEST(FapReadErrors, VisemeAndExpressionRanges) {
  const std::string m = mask({1, 2}) + "\n";
  expect_error(read_text(kHeader + m + "0 15 0 0 0 0 0 0 0 0 0\n"),
               {Errc::Invalid, 3, 3, "frame[0]", "FAP 1 viseme_select1: 15 is outside 0..14"});
  expect_error(read_text(kHeader + m + "0 1 1 64 0 0 0 0 0 0 0\n"),
               {Errc::Invalid, 3, 7, "frame[0]", "FAP 1 viseme_blend: 64 is outside 0..63"});
  expect_error(read_text(kHeader + m + "0 1 1 1 2 0 0 0 0 0 0\n"),
               {Errc::Invalid, 3, 9, "frame[0]", "FAP 1 viseme_def: 2 is outside 0..1"});
  expect_error(read_text(kHeader + m + "0 1 1 1 1 7 0 0 0 0 0\n"),
               {Errc::Invalid, 3, 11, "frame[0]", "FAP 2 expression_select1: 7 is outside 0..6"});
  expect_error(read_text(kHeader + m + "0 1 1 1 1 6 -1 0 0 0 0\n"),
               {Errc::Invalid, 3, 13, "frame[0]", "FAP 2 expression_intensity1: -1 is outside 0..63"});
  expect_error(read_text(kHeader + m + "0 1 1 1 1 6 1 0 0 0 1.0\n"),
               {Errc::Invalid, 3, 21, "frame[0]", "FAP 2 expression_def: '1.0' is not an integer"});
}

TEST(FapReadErrors, Masks) {
  expect_error(read_text(kHeader + mask({}, 67) + "\n0\n"),
               {Errc::Invalid, 2, 134, "frame[0]/mask", "a mask line has 68 entries (or 69); this one has 67"});
  expect_error(read_text(kHeader + mask({}, 70) + "\n0\n"),
               {Errc::Invalid, 2, 139, "frame[0]/mask", "a mask line has 68 entries (or 69); this one has 70"});
  std::string bad = mask({});
  bad[2 * 18] = '2';  // FAP 19
  expect_error(read_text(kHeader + bad + "\n0\n"),
               {Errc::Invalid, 2, 37, "frame[0]/mask", "the mask entry of FAP 19 close_t_l_eyelid is '2', not 0 or 1"});
  expect_error(read_text(kHeader + mask({}) + " x\n0\n"),
               {Errc::Invalid, 2, 137, "frame[0]/mask", "the 69th mask entry is 'x', not 0 or 1"});
  expect_error(read_text(kHeader + mask({3}) + "\n# the values line is missing\n"),
               {Errc::Truncated, 4, 1, "frame[0]", "the file ends after the mask on line 2; its values line is missing"});
  expect_error(read_text(kHeader + mask({}) + "\n0\n" + mask({3})),
               {Errc::Truncated, 4, 136, "frame[1]", "the file ends after the mask on line 4; its values line is missing"});
}

TEST(FapReadErrors, Headers) {
  expect_error(read_text("0.0 bari21_1 25 408\n"),
               {Errc::Unsupported, 1, 1, "header", "version 0.0 is a BAP (body animation) file, not a FAP file"});
  expect_error(read_text("  3.0 x 25 1\n"),
               {Errc::Unsupported, 1, 3, "header", "unknown .fap version '3.0' (2.0 and 2.1 are known)"});
  expect_error(read_text("2.1 x 0 1\n"), {Errc::Invalid, 1, 7, "header", "frame rate '0' is not a positive number"});
  expect_error(read_text("2.1 x inf 1\n"), {Errc::Invalid, 1, 7, "header", "frame rate 'inf' is not a positive number"});
  expect_error(read_text("2.1 x 25 1.5\n"), {Errc::Invalid, 1, 10, "header", "frame count '1.5' is not a whole number"});
  expect_error(read_text("2.1 25\n"),
               {Errc::Invalid, 1, 7, "header", "a header line is '<version> <name> <frame rate> <frame count>'"});
  expect_error(read_text(""), {Errc::Invalid, 1, 1, "", "no header line and no frame"});
  expect_error(read_text("# nothing\n\n"), {Errc::Invalid, 3, 1, "", "no header line and no frame"});
  expect_error(read_text("# nothing"), {Errc::Invalid, 1, 10, "", "no header line and no frame"});
}

TEST(FapReadErrors, DescribeNamesFileLineAndColumn) {
  auto sequence = read_text(kHeader + mask({3}) + "\n0 abc\n");
  ASSERT_FALSE(sequence);
  EXPECT_EQ(sequence.error().describe(), "t.fap: line 3, column 3: frame[0]: Invalid: FAP 3 open_jaw: 'abc' is not a number");
  // The byte offset is kept as well: the token starts at byte 11 + 136 + 2.
  EXPECT_EQ(sequence.error().bit_offset, (11u + 136u + 2u) * 8);
}

TEST(FapReadErrors, Limits) {
  FapReadOptions options;
  options.limits.max_frames = 2;
  std::string file = kHeader;
  for (int i = 0; i < 3; ++i) file += mask({}) + "\n" + std::to_string(i) + "\n";
  expect_error(read_text(file, nullptr, options), {Errc::LimitExceeded, 6, 1, "frame[2]", "more than 2 frames"});
  expect_error(read_text(kHeader + std::string(2u << 20, ' ') + "x\n"),
               {Errc::LimitExceeded, 2, 1, "", "a line longer than 1048576 bytes"});
  // A long comment or blank run below the bound is fine.
  EXPECT_TRUE(read_text(kHeader + "#" + std::string(100000, '-') + "\n"));
}

// --- Streaming ----------------------------------------------------------------------------------

TEST(FapStream, FramesOneByOneAcrossChunkBoundaries) {
  // About 3 MB: many 64 KiB chunks, lines cut at every kind of position.
  std::string file = "2.1 long 25 20000\n";
  for (int i = 0; i < 20000; ++i) {
    file += mask({3, 19, 48}) + "\n" + fmt::format("{} {} {} {}\n", i, i % 1000, -(i % 77), i * 3);
  }
  auto reader = FapFileReader::open(text(file));
  ASSERT_TRUE(reader) << reader.error().describe();
  EXPECT_EQ(reader->header().frame_count, 20000u);
  FapFrame frame;
  std::uint64_t count = 0;
  for (;;) {
    auto more = reader->next(frame);
    ASSERT_TRUE(more) << more.error().describe();
    if (!*more) break;
    ASSERT_EQ(frame.number, count);
    ASSERT_EQ(frame.value(3), std::int32_t(count % 1000));
    ASSERT_EQ(frame.value(19), -std::int32_t(count % 77));
    ASSERT_EQ(frame.value(48), std::int32_t(count * 3));
    ++count;
  }
  EXPECT_EQ(count, 20000u);
  EXPECT_EQ(reader->frames_read(), 20000u);
  EXPECT_TRUE(reader->warnings().empty());
  auto again = reader->next(frame);  // stays at the end
  ASSERT_TRUE(again);
  EXPECT_FALSE(*again);
}

TEST(FapStream, ErrorsComeWithTheirFrame) {
  auto reader = FapFileReader::open(text(kHeader + mask({3}) + "\n0 1\n" + mask({3}) + "\n1 x\n"));
  ASSERT_TRUE(reader);
  FapFrame frame;
  auto first = reader->next(frame);
  ASSERT_TRUE(first);
  EXPECT_TRUE(*first);
  EXPECT_EQ(frame.value(3), 1);
  auto second = reader->next(frame);
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().line, 5u);
  EXPECT_EQ(second.error().context, "frame[1]");
  auto third = reader->next(frame);  // the error sticks
  ASSERT_FALSE(third);
  EXPECT_EQ(third.error().describe(), second.error().describe());
}

TEST(FapStream, OpenFileErrors) {
  auto reader = FapFileReader::open_file("/nonexistent/m4face/x.fap");
  ASSERT_FALSE(reader);
  EXPECT_EQ(reader.error().code, Errc::Io);
  EXPECT_EQ(reader.error().file, "/nonexistent/m4face/x.fap");
}

// --- Writing ------------------------------------------------------------------------------------

FapSequence small_sequence() {
  FapSequence sequence;
  sequence.header.name = "made by hand";
  sequence.header.frame_rate = 29.97;
  FapFrame frame;
  frame.set_viseme({3, 7, 32, true});
  frame.set_expression({2, 40, 6, 20, false, true});
  frame.set_value(3, 200);
  frame.set_value(68, -2147483647);
  sequence.frames.push_back(frame);
  FapFrame empty;
  empty.number = 1760;
  sequence.frames.push_back(empty);
  return sequence;
}

TEST(FapWrite, ExactText) {
  auto written = format_fap(small_sequence());
  ASSERT_TRUE(written) << written.error().describe();
  const std::string expected = "2.1 made by hand 29.97 2\n" + mask({1, 2, 3, 68}) + "\n0 3 7 32 1 2 40 6 20 0 1 200 -2147483647\n" +
                               mask({}) + "\n1760\n";
  EXPECT_EQ(*written, expected);
  FapSequence unnamed;
  unnamed.header.version = FapFileVersion::V2_0;
  EXPECT_EQ(*format_fap(unnamed), "2.0 25 0\n");
}

TEST(FapWrite, RoundTrip) {
  const FapSequence sequence = small_sequence();
  auto back = read_text(*format_fap(sequence));
  ASSERT_TRUE(back) << back.error().describe();
  EXPECT_EQ(back->header.name, sequence.header.name);
  EXPECT_EQ(back->header.frame_rate, sequence.header.frame_rate);
  EXPECT_EQ(back->frames, sequence.frames);
  // A CR inside a name is a blank to the tokenizer but part of the name: it must write back.
  auto odd = read_text("2.1 a\rb 25 0\n");
  ASSERT_TRUE(odd) << odd.error().describe();
  EXPECT_EQ(odd->header.name, "a\rb");
  auto odd_back = read_text(*format_fap(*odd));
  ASSERT_TRUE(odd_back);
  EXPECT_EQ(odd_back->header.name, "a\rb");
  // The fixtures too, and 2.0 stays 2.0.
  for (const char* name : {"quirks.fap", "viseme_expression.fap"}) {
    auto original = read_fap_file(fixture(name).string());
    ASSERT_TRUE(original) << original.error().describe();
    auto again = read_text(*format_fap(*original));
    ASSERT_TRUE(again) << again.error().describe();
    EXPECT_EQ(again->frames, original->frames) << name;
    EXPECT_EQ(again->header.version, original->header.version) << name;
    EXPECT_EQ(again->header.name, original->header.name) << name;
  }
}

TEST(FapWrite, DecoderStatesAreWrittenAsValues) {
  // F13: Retained and Interpolated FAPs carry the value in effect, so they are written.
  FapSequence sequence;
  FapFrame frame;
  frame.set_value(3, 5, FapState::Retained);
  frame.set_value(4, 6, FapState::Interpolated);
  sequence.frames.push_back(frame);
  auto back = read_text(*format_fap(sequence));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->frames[0].state(3), FapState::Set);
  EXPECT_EQ(back->frames[0].value(4), 6);
}

TEST(FapWrite, Refusals) {
  FapSequence sequence = small_sequence();
  sequence.header.name = "two\nlines";
  EXPECT_EQ(format_fap(sequence).error().message, "the name holds a line break");
  sequence.header.name = " padded";
  EXPECT_EQ(format_fap(sequence).error().message, "the name starts or ends with a blank, which a reader drops");
  sequence = small_sequence();
  sequence.header.frame_rate = 0;
  EXPECT_EQ(format_fap(sequence).error().message, "frame rate 0 is not a positive number");
  sequence = small_sequence();
  sequence.frames[1].set_viseme({15, 0, 0, false});
  auto refused = format_fap(sequence);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().message, "FAP 1 viseme_select1 is 15, above 14");
  EXPECT_EQ(refused.error().context, "frame[1]");
  sequence = small_sequence();
  sequence.frames[0].set_expression({0, 64, 0, 0, false, false});
  EXPECT_EQ(format_fap(sequence).error().message, "FAP 2 expression_intensity1 is 64, above 63");
  sequence = small_sequence();
  sequence.frames[0].set_value(5, std::numeric_limits<std::int32_t>::min());
  EXPECT_EQ(format_fap(sequence).error().message,
            "FAP 5 raise_b_midlip is -2147483648, the BIFS 'unset' marker, which no reader takes");
}

class TempFile {
 public:
  TempFile() : path_(fs::temp_directory_path() / fmt::format("m4face-fap-{}.fap", ::getpid())) {}
  ~TempFile() {
    std::error_code ignored;
    fs::remove(path_, ignored);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  std::string path() const { return path_.string(); }

 private:
  fs::path path_;
};

TEST(FapWrite, StreamingWriterAndFiles) {
  TempFile file;
  const FapSequence sequence = small_sequence();
  ASSERT_TRUE(write_fap_file(file.path(), sequence));
  auto back = read_fap_file(file.path());
  ASSERT_TRUE(back) << back.error().describe();
  EXPECT_EQ(back->frames, sequence.frames);
  EXPECT_EQ(back->header.frame_count, 2u);

  FapFileHeader header = sequence.header;
  header.frame_count = 3;
  auto writer = FapFileWriter::create(file.path(), header);
  ASSERT_TRUE(writer) << writer.error().describe();
  ASSERT_TRUE(writer->write(sequence.frames[0]));
  auto finished = writer->finish();
  ASSERT_FALSE(finished);
  EXPECT_EQ(finished.error().message, "the header declares 3 frames; 1 were written");
  EXPECT_EQ(finished.error().file, file.path());

  auto nowhere = FapFileWriter::create("/nonexistent/m4face/x.fap", header);
  ASSERT_FALSE(nowhere);
  EXPECT_EQ(nowhere.error().code, Errc::Io);
}

}  // namespace
}  // namespace m4f::visual
