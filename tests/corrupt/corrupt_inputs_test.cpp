// Corrupt-input regression tests. Every file in tests/corrupt/files (written by
// make_corrupt_files.py, which prints the offsets asserted here) must give one Error naming the
// file, the offset of the defect (for .fap text files its line and column; images have none), the
// context path and what was wrong. A valid sample file cut or mutated anywhere must open and read
// cleanly or fail the same way, and never crash.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apps/sample/sample_file.hpp"
#include "bifs/decoder/decoder.hpp"
#include "compositor/render/image_loader.hpp"
#include "systems/core/byte_source.hpp"
#include "systems/core/fourcc.hpp"
#include "systems/demux/demuxer.hpp"
#include "systems/demux/od_table.hpp"
#include "systems/demux/report.hpp"
#include "systems/mp4/mp4_reader.hpp"
#include "systems/od/bifs_config.hpp"
#include "systems/od/commands.hpp"
#include "systems/od/ui_config.hpp"
#include "systems/sl/sl_packet.hpp"
#include "tests/support/scene_file.hpp"
#include "visual/face/default_model.hpp"
#include "visual/fap/fap_file.hpp"
#include "visual/fba/fba_decoder.hpp"

namespace m4f::systems {
namespace {

namespace fs = std::filesystem;

fs::path files_dir() {
  // ctest sets M4FACE_SOURCE_DIR; the compiled-in path serves a binary started by hand.
  const char* root = std::getenv("M4FACE_SOURCE_DIR");
  return root != nullptr ? fs::path(root) / "tests" / "corrupt" / "files" : fs::path(M4FACE_CORRUPT_FILES_DIR);
}

// Test name -> regression file. Filled by static initializers, so it is complete in every
// process, including the one-test-per-process runs of ctest.
std::map<std::string, std::string>& registry() {
  static std::map<std::string, std::string> files;
  return files;
}

bool register_file(const char* test, const char* file) {
  registry()[test] = file;
  return true;
}

// A test of one regression file; inside it, this_file() is the file's path.
#define CORRUPT_FILE_TEST(test_name, file_name)                                            \
  [[maybe_unused]] const bool test_name##_registered = register_file(#test_name, file_name); \
  TEST(CorruptFile, test_name)

std::string this_file() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return (files_dir() / registry().at(info->name())).string();
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// What was wrong with an error, or "" when it follows the rule: one Error naming the file and an
// offset inside [0, max_byte].
std::string error_problem(const Error& error, const std::string& path, std::uint64_t max_byte) {
  if (error.file != path || !contains(error.describe(), path)) return "the file is not named";
  if (error.bit_offset == Error::kNoOffset) return "no offset";
  if (error.bit_offset / 8 > max_byte) return "offset past the end of the file";
  return {};
}

constexpr std::uint64_t at_byte(std::uint64_t n) { return n * 8; }

std::string offset_text(std::uint64_t bit) {
  return bit % 8 == 0 ? fmt::format("byte {}", bit / 8) : fmt::format("byte {} (bit {})", bit / 8, bit % 8);
}

struct Want {
  Errc code;
  std::uint64_t bit_offset;
  std::string context;
  std::string fragment;  // part of the message
};

void expect_error(const Error& error, const std::string& file, const Want& want) {
  const std::string text = error.describe();
  SCOPED_TRACE(text);
  EXPECT_EQ(errc_name(error.code), std::string(errc_name(want.code)));
  if (!file.empty()) {
    EXPECT_EQ(error.file, file);
    EXPECT_TRUE(contains(text, file)) << "the file is not named";
  }
  EXPECT_EQ(error.bit_offset, want.bit_offset) << "wanted " << offset_text(want.bit_offset);
  EXPECT_TRUE(contains(text, offset_text(want.bit_offset) + ": ")) << "wanted " << offset_text(want.bit_offset);
  EXPECT_EQ(error.context, want.context);
  EXPECT_TRUE(contains(error.message, want.fragment)) << "wanted \"" << want.fragment << "\"";
}

// Mp4Reader::open_file must fail, and Demuxer::open_file with the same error.
Error mp4_error(const std::string& path, Limits limits = {}, Strictness strictness = Strictness::Normal) {
  auto reader = mp4::Mp4Reader::open_file(path, limits, strictness);
  if (reader) {
    ADD_FAILURE() << path << " opened";
    return Error{};
  }
  auto demuxer = demux::Demuxer::open_file(path, limits, strictness);
  EXPECT_FALSE(demuxer);
  if (!demuxer) {
    EXPECT_EQ(demuxer.error().describe(), reader.error().describe());
  }
  return reader.error();
}

std::vector<std::uint8_t> bytes_of(const std::string& path) {
  auto bytes = read_file(path, 1 << 16);
  if (!bytes) {
    ADD_FAILURE() << bytes.error().describe();
    return {};
  }
  return *bytes;
}

Error od_error(const std::string& path, Limits limits = {}, Strictness strictness = Strictness::Normal) {
  ParseContext context(limits, strictness, path);
  const auto bytes = bytes_of(path);
  auto commands = od::decode_od_commands(bytes, context);
  if (commands) {
    ADD_FAILURE() << path << " decoded";
    return Error{};
  }
  return commands.error();
}

const std::string kStbl = "moov/trak[1]/mdia/minf/stbl";

// ---------------------------------------------------------------------------------------------
// Box framing.

CORRUPT_FILE_TEST(BoxSizePastEof, "mp4-box-size-past-eof.mp4") {
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::Truncated, at_byte(24), "mdat", "box 'mdat' of 1048576 bytes runs past the end of the file"});
}

CORRUPT_FILE_TEST(BoxSizeSmallerThanHeader, "mp4-box-size-smaller-than-header.mp4") {
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(375), "moov/trak[1]/mdia/minf", "box 'nmhd' has size 4, smaller than its 8-byte header"});
}

CORRUPT_FILE_TEST(LargesizeOverflow, "mp4-largesize-overflow.mp4") {
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::Truncated, at_byte(602), "free", "box 'free' of 18446744073709551608 bytes runs past the end of the file"});
}

CORRUPT_FILE_TEST(LargesizeOverflowInMoov, "mp4-largesize-overflow-in-moov.mp4") {
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(602), "moov", "box 'udta' of 18446744073709551608 bytes runs past its parent"});
}

CORRUPT_FILE_TEST(SizeZeroInsideMoov, "mp4-size-zero-inside-moov.mp4") {
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(602), "moov", "box 'udta' has size 0 (to end of file), allowed only at top level"});
}

CORRUPT_FILE_TEST(TruncatedInMoov, "mp4-truncated-in-moov.mp4") {
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::Truncated, at_byte(39), "moov", "box 'moov' of 563 bytes runs past the end of the file (281 bytes left)"});
}

CORRUPT_FILE_TEST(FtypTooShort, "mp4-ftyp-too-short.mp4") {
  expect_error(mp4_error(this_file()), this_file(), {Errc::Truncated, at_byte(8), "ftyp", "ftyp shorter than 8 bytes"});
}

CORRUPT_FILE_TEST(NestingTooDeep, "mp4-nesting-too-deep.mp4") {
  // The reader never descends into udta children (nor tref, edts or dref entries): its deepest
  // box path is moov/trak/mdia/minf/stbl/stsd/<entry>/esds, 8 levels, so the default limit of 32
  // cannot be reached and 40 nested udta boxes open fine.
  auto reader = mp4::Mp4Reader::open_file(this_file());
  ASSERT_TRUE(reader) << reader.error().describe();
  EXPECT_EQ(reader->movie().user_data_types, std::vector<std::uint32_t>{fourcc("udta")});
  // The limit itself works where the reader does recurse.
  Limits two;
  two.max_box_depth = 2;
  expect_error(mp4_error(this_file(), two), this_file(),
               {Errc::LimitExceeded, at_byte(163), "moov/udta", "boxes nested deeper than 2"});
  Limits seven;
  seven.max_box_depth = 7;
  expect_error(mp4_error(this_file(), seven), this_file(),
               {Errc::LimitExceeded, at_byte(779), kStbl + "/stsd/mp4s", "boxes nested deeper than 7"});
  Limits eight;
  eight.max_box_depth = 8;
  EXPECT_TRUE(mp4::Mp4Reader::open_file(this_file(), eight));
}

// ---------------------------------------------------------------------------------------------
// Movie structure.

CORRUPT_FILE_TEST(NoMoov, "mp4-no-moov.mp4") {
  const Error error = mp4_error(this_file());
  SCOPED_TRACE(error.describe());
  EXPECT_EQ(error.code, Errc::Invalid);
  EXPECT_EQ(error.file, this_file());
  EXPECT_TRUE(contains(error.message, "no moov box"));
  // Every error names an offset; for a box that is missing, where the search ended (the end of
  // the file) is the natural one.
  EXPECT_EQ(error.bit_offset, at_byte(55)) << "no offset in " << error.describe();
}

CORRUPT_FILE_TEST(TwoMoov, "mp4-two-moov.mp4") {
  expect_error(mp4_error(this_file()), this_file(), {Errc::Invalid, at_byte(602), "moov", "a second moov box"});
}

CORRUPT_FILE_TEST(TrackIdZero, "mp4-track-id-zero.mp4") {
  // tkhd v0: track_ID follows version/flags, creation and modification time: byte 198 + 12.
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(210), "moov/trak[1]/tkhd", "track_ID 0 is not allowed"});
}

CORRUPT_FILE_TEST(DuplicateTrackId, "mp4-duplicate-track-id.mp4") {
  // A cross-box check: the position is the payload of the second trak.
  expect_error(mp4_error(this_file()), this_file(), {Errc::Invalid, at_byte(609), "moov/trak[2]", "track_ID 1 used twice"});
}

CORRUPT_FILE_TEST(MissingStbl, "mp4-missing-stbl.mp4") {
  expect_error(mp4_error(this_file()), this_file(), {Errc::Invalid, at_byte(190), "moov/trak[1]", "track has no 'stbl' box"});
}

CORRUPT_FILE_TEST(IodsTruncated, "iods-truncated.mp4") {
  // The 3-byte MP4_IOD ends at byte 172, 4 bytes short of its profile-level indications.
  expect_error(mp4_error(this_file()), this_file(), {Errc::Truncated, at_byte(172), "moov/iods/MP4_IOD", "profile-level"});
}

CORRUPT_FILE_TEST(EsdsDescriptorPastBox, "esds-descriptor-past-box.mp4") {
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(472), kStbl + "/stsd/mp4s/esds/ES_Descriptor",
                "descriptor size 35 runs past its parent, which has 25 bytes left"});
}

// ---------------------------------------------------------------------------------------------
// Sample tables.

CORRUPT_FILE_TEST(StszCountOverflow, "mp4-stsz-count-overflow.mp4") {
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(570), kStbl + "/stsz", "stsz entry count 4294967295 needs 17179869180 bytes"});
}

CORRUPT_FILE_TEST(StszConstantCountOverLimit, "mp4-stsz-constant-count-over-limit.mp4") {
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::LimitExceeded, at_byte(570), kStbl + "/stsz", "4294967295 samples, above the limit"});
}

CORRUPT_FILE_TEST(StscFirstChunkZero, "mp4-stsc-first-chunk-zero.mp4") {
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(542), kStbl + "/stsc", "entry 0: first_chunk 0 does not increase from 1"});
}

CORRUPT_FILE_TEST(StscZeroSamplesPerChunk, "mp4-stsc-zero-samples-per-chunk.mp4") {
  expect_error(mp4_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(554), kStbl + "/stsc", "entry 1: samples_per_chunk is 0"});
}

CORRUPT_FILE_TEST(StscChunkPastStco, "mp4-stsc-chunk-past-stco.mp4") {
  // stsc puts samples 2 and 3 in chunks 2 and 3; stco lists one chunk. Either the file is
  // refused, or only sample 1 is read: a sample must never be read from outside the mdat
  // payload, bytes [32, 38).
  auto reader = mp4::Mp4Reader::open_file(this_file());
  if (!reader) {
    EXPECT_EQ(reader.error().file, this_file());
    EXPECT_NE(reader.error().bit_offset, Error::kNoOffset);
    return;
  }
  const mp4::Track& track = reader->movie().tracks.at(0);
  EXPECT_LE(track.samples.sample_count, 1u);
  mp4::SampleCursor cursor(track);
  while (!cursor.done()) {
    const mp4::SampleInfo sample = cursor.next();
    EXPECT_GE(sample.offset, 32u) << "sample " << sample.index + 1 << " read from outside mdat";
  }
}

CORRUPT_FILE_TEST(StcoOffsetPastEof, "mp4-stco-offset-past-eof.mp4") {
  // The tables are consistent, so the file opens; reading the second sample must fail.
  auto demuxer = demux::Demuxer::open_file(this_file());
  ASSERT_TRUE(demuxer) << demuxer.error().describe();
  ParseContext context({}, Strictness::Normal, this_file());
  EXPECT_TRUE(demux::build_report(*demuxer, context));
  demux::AccessUnit unit;
  auto first = demuxer->next(unit);
  ASSERT_TRUE(first) << first.error().describe();
  EXPECT_TRUE(*first);
  auto second = demuxer->next(unit);
  ASSERT_FALSE(second);
  // The offset named is the sample's, as stco gives it.
  expect_error(second.error(), this_file(),
               {Errc::Truncated, at_byte(65536), "track 1 sample 2", "runs past the end of the file (606 bytes)"});
}

CORRUPT_FILE_TEST(SttsCountMismatch, "mp4-stts-count-mismatch.mp4") {
  // Normal: the samples all tables cover are read, with a warning. Strict: an error.
  auto reader = mp4::Mp4Reader::open_file(this_file());
  ASSERT_TRUE(reader) << reader.error().describe();
  EXPECT_EQ(reader->movie().tracks.at(0).samples.sample_count, 1u);
  bool warned = false;
  for (const auto& warning : reader->warnings()) {
    if (contains(warning.message, "stts covers 1 samples, stsz has 2")) {
      warned = true;
      EXPECT_EQ(warning.context, "moov/trak[1]");
      EXPECT_EQ(warning.bit_offset, at_byte(190));
    }
  }
  EXPECT_TRUE(warned);
  expect_error(mp4_error(this_file(), {}, Strictness::Strict), this_file(),
               {Errc::Invalid, at_byte(190), "moov/trak[1]", "stts covers 1 samples, stsz has 2"});
}

// "" when the file is refused by the rule or its AUs have sane DTS; otherwise what went wrong.
std::string timeline_problem(const std::string& path) {
  auto demuxer = demux::Demuxer::open_file(path);
  if (!demuxer) return error_problem(demuxer.error(), path, ~std::uint64_t{0});
  demux::AccessUnit unit;
  for (;;) {
    auto more = demuxer->next(unit);
    if (!more) return more.error().describe();
    if (!*more) return {};
    if (unit.dts < 0) return fmt::format("AU {} has DTS {}", unit.index, unit.dts);
  }
}

CORRUPT_FILE_TEST(ElstMediaTimeOverflow, "mp4-elst-media-time-overflow.mp4") {
  // media_time -2^63 is no valid edit (only -1 is special). Refusing or ignoring it are both
  // fine; the timeline must not overflow. Run in a child process, because UBSan aborts on the
  // overflow and the other tests must still run.
  const std::string path = this_file();
  EXPECT_EXIT(
      {
        const std::string problem = timeline_problem(path);
        std::fprintf(stderr, "%s\n", problem.c_str());
        std::exit(problem.empty() ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

CORRUPT_FILE_TEST(BifsConfigTruncatedInEsds, "mp4-bifsconfig-truncated-in-esds.mp4") {
  // build_report decodes the DSI; its error must place the DSI in the file (byte 492).
  auto demuxer = demux::Demuxer::open_file(this_file());
  ASSERT_TRUE(demuxer) << demuxer.error().describe();
  ParseContext context({}, Strictness::Normal, this_file());
  auto report = demux::build_report(*demuxer, context);
  ASSERT_TRUE(report) << report.error().describe();
  ASSERT_EQ(report->streams.size(), 1u);
  const std::string& text = report->streams[0].decoded_info_error;
  EXPECT_TRUE(contains(text, this_file())) << text;
  EXPECT_TRUE(contains(text, "DecoderSpecificInfo/BIFSConfig: Truncated: 1 bytes are too few")) << text;
  EXPECT_TRUE(contains(text, "byte 492: ")) << text;
}

CORRUPT_FILE_TEST(UiConfigDeviceNamePastDsi, "mp4-uiconfig-device-name-past-dsi.mp4") {
  // The InputSensor track's UIConfig (byte 915) says 9 bytes of deviceName and has 3.
  auto demuxer = demux::Demuxer::open_file(this_file());
  ASSERT_TRUE(demuxer) << demuxer.error().describe();
  ParseContext context({}, Strictness::Normal, this_file());
  auto report = demux::build_report(*demuxer, context);
  ASSERT_TRUE(report) << report.error().describe();
  ASSERT_EQ(report->streams.size(), 2u);
  const std::string& text = report->streams[1].decoded_info_error;
  EXPECT_TRUE(contains(text, this_file())) << text;
  EXPECT_TRUE(contains(text, "DecoderSpecificInfo/UIConfig: Truncated: deviceName of 9 bytes runs past the UIConfig, which has 3 left")) << text;
  EXPECT_TRUE(contains(text, "byte 915: ")) << text;
}

CORRUPT_FILE_TEST(OdEsIdRefOutsideMpod, "mp4-od-es-id-ref-outside-mpod.mp4") {
  // The OD track's first AU (bytes [34, 44)) names ES_ID_Ref 5; tref/mpod lists one track. The
  // report keeps the error per AU; it must still place it in the file.
  auto demuxer = demux::Demuxer::open_file(this_file());
  ASSERT_TRUE(demuxer) << demuxer.error().describe();
  ParseContext context({}, Strictness::Normal, this_file());
  auto report = demux::build_report(*demuxer, context);
  ASSERT_TRUE(report) << report.error().describe();
  ASSERT_EQ(report->od_access_units.size(), 1u);
  const std::string& text = report->od_access_units[0].error;
  EXPECT_TRUE(contains(text, this_file())) << text;
  EXPECT_TRUE(contains(text, "track 2 (OD stream): Invalid: ES_ID_Ref 5 is outside the track's mpod list")) << text;
  const auto at = text.find(": byte ");
  ASSERT_NE(at, std::string::npos) << "no offset in " << text;
  const auto byte = std::stoull(text.substr(at + 7));
  EXPECT_GE(byte, 34u) << text;
  EXPECT_LT(byte, 44u) << text;
}

// ---------------------------------------------------------------------------------------------
// OD access units.

CORRUPT_FILE_TEST(OdDescriptorSizePastParent, "od-descriptor-size-past-parent.od") {
  expect_error(od_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(8), "command[0]/ObjectDescriptorUpdate/MP4_OD/ES_ID_Ref",
                "descriptor size 5 runs past its parent, which has 2 bytes left"});
}

CORRUPT_FILE_TEST(OdSizeFieldFiveBytes, "od-size-field-five-bytes.od") {
  expect_error(od_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(2), "command[0]/ObjectDescriptorUpdate", "descriptor size field longer than 4 bytes"});
}

CORRUPT_FILE_TEST(OdForbiddenTagZero, "od-forbidden-tag-zero.od") {
  expect_error(od_error(this_file()), this_file(), {Errc::Invalid, at_byte(4), "command[1]", "forbidden descriptor tag 0x00"});
}

CORRUPT_FILE_TEST(OdCommandSizePastAu, "od-command-size-past-au.od") {
  expect_error(od_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(0), "command[0]/ObjectDescriptorUpdate",
                "command size 127 runs past the end of the access unit (8 bytes left)"});
}

CORRUPT_FILE_TEST(OdEsDescriptorWithoutDecoderConfig, "od-es-descriptor-without-decoder-config.od") {
  // ES_DescriptorUpdate's ES_Descriptor starts at bit 10, so its payload is at bit 42.
  expect_error(od_error(this_file()), this_file(),
               {Errc::Invalid, 42, "command[0]/ES_DescriptorUpdate/ES_Descriptor", "no DecoderConfigDescriptor"});
}

CORRUPT_FILE_TEST(OdSegmentNamePastDescriptor, "od-segment-name-past-descriptor.od") {
  expect_error(od_error(this_file()), this_file(),
               {Errc::Truncated, at_byte(24), "command[0]/ObjectDescriptorUpdate/ObjectDescriptor/SegmentDescriptor",
                "segmentName of 9 bytes runs past the descriptor, which has 2 left"});
}

CORRUPT_FILE_TEST(OdLanguageDescriptorOfTwoBytes, "od-language-descriptor-of-two-bytes.od") {
  expect_error(od_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(8), "command[0]/ObjectDescriptorUpdate/ObjectDescriptor/LanguageDescriptor",
                "size is 2, the syntax has 3 bytes"});
}

CORRUPT_FILE_TEST(OdSlTimestampLengthOver64, "od-sl-timestamp-length-over-64.od") {
  // timeStampLength is the SLConfig payload's 11th byte: byte 42.
  expect_error(od_error(this_file()), this_file(),
               {Errc::Invalid, at_byte(42),
                "command[0]/ObjectDescriptorUpdate/ObjectDescriptor/ES_Descriptor/SLConfigDescriptor",
                "timeStampLength is 65, at most 64 allowed"});
}

CORRUPT_FILE_TEST(OdNestingTooDeep, "od-nesting-too-deep.od") {
  // Only ObjectDescriptor > ES_Descriptor nest (DecoderConfig and SLConfig do not count, and
  // anything inside an ES_Descriptor is kept as bytes), so the depth never passes 2 and the
  // default limit of 16 cannot be reached: the 20 nested ES_Descriptors are one extension.
  {
    ParseContext context({}, Strictness::Normal, this_file());
    const auto bytes = bytes_of(this_file());
    auto commands = od::decode_od_commands(bytes, context);
    ASSERT_TRUE(commands) << commands.error().describe();
    ASSERT_EQ(commands->size(), 1u);
    const auto& update = std::get<od::ObjectDescriptorUpdate>(commands->front());
    ASSERT_EQ(update.descriptors.size(), 1u);
    ASSERT_EQ(update.descriptors[0].es_descriptors.size(), 1u);
    ASSERT_EQ(update.descriptors[0].es_descriptors[0].extensions.size(), 1u);
    EXPECT_EQ(update.descriptors[0].es_descriptors[0].extensions[0].tag, od::kEsDescriptorTag);
  }
  // The limit itself: with depth 1 the ES_Descriptor (tag at byte 8) is one level too deep.
  Limits one;
  one.max_descriptor_depth = 1;
  expect_error(od_error(this_file(), one), this_file(),
               {Errc::LimitExceeded, at_byte(8), "command[0]/ObjectDescriptorUpdate/ObjectDescriptor",
                "descriptors nested deeper than 1"});
}

// ---------------------------------------------------------------------------------------------
// Decoder configuration and SL packets.

CORRUPT_FILE_TEST(BifsConfigTruncated, "bifsconfig-truncated.bin") {
  // hasSize is set in both layouts, so neither fits 3 bytes; the error is at the DSI's start.
  ParseContext context({}, Strictness::Normal, this_file());
  const auto bytes = bytes_of(this_file());
  auto config = od::parse_bifs_config(bytes, 0x01, context);
  ASSERT_FALSE(config);
  expect_error(config.error(), this_file(),
               {Errc::Truncated, at_byte(0), "BIFSConfig", "3 bytes are too few for a version 1 BIFSConfig"});
}

CORRUPT_FILE_TEST(UiConfigStringSensorWithoutDelChar, "uiconfig-string-sensor-without-del-char.bin") {
  ParseContext context({}, Strictness::Normal, this_file());
  const auto bytes = bytes_of(this_file());
  auto config = od::parse_ui_config(bytes, context);
  ASSERT_FALSE(config);
  expect_error(config.error(), this_file(), {Errc::Truncated, at_byte(13), "UIConfig", "StringSensor termChar without its delChar"});
}

// BIFS inputs in the fuzz target's framing: two config bytes, then AUs separated by 0xA5
// (tests/fuzz/fuzz_bifs.cpp), decoded in order into one graph. Errors are placed in the file.
struct FuzzFramedBifs {
  explicit FuzzFramedBifs(const std::string& path, bool trace = false) : context({}, Strictness::Normal, path) {
    const auto data = bytes_of(path);
    if (data.size() < 3) {
      ADD_FAILURE() << path << " is too short";
      return;
    }
    od::BifsConfig config;
    config.version = (data[0] & 0x80) != 0 ? 2 : 1;
    config.node_id_bits = data[0] & 0x1F;
    config.route_id_bits = data[1] & 0x1F;
    config.proto_id_bits = (data[1] >> 5) & 0x07;
    config.use_predictive_mf_field = (data[0] & 0x40) != 0;
    bifs::Decoder decoder(config, graph, context);
    if (trace) {
      decoder.set_trace([this](const bifs::TraceElement& element) { deepest_trace = std::max(deepest_trace, element.depth); });
    }
    const std::span<const std::uint8_t> rest(data.data() + 2, data.size() - 2);
    std::size_t start = 0;
    for (std::size_t i = 0; i <= rest.size(); ++i) {
      if (i < rest.size() && rest[i] != 0xA5) continue;
      auto decoded = decoder.decode_access_unit(rest.subspan(start, i - start), std::uint32_t(errors.size() + 1),
                                                8 * (2 + start));
      errors.push_back(decoded ? std::nullopt : std::optional<Error>(decoded.error()));
      start = i + 1;
    }
  }
  bifs::SceneGraph graph;
  ParseContext context;
  std::vector<std::optional<Error>> errors;  // one per AU
  unsigned deepest_trace = 0;
};

// Inputs the fuzzer found. Each once leaked a reference cycle of nodes; run under ASan
// (make asan-test), LeakSanitizer checks that no node outlives the graph.
void decode_fuzz_framed_bifs(const std::string& path) {
  const FuzzFramedBifs run(path);
  unsigned errors = 0;
  for (const auto& error : run.errors) {
    if (!error) continue;
    ++errors;
    EXPECT_NE(error->describe().find("BIFS AU"), std::string::npos) << error->describe();
  }
  EXPECT_GT(errors, 0u);
}

CORRUPT_FILE_TEST(BifsEventInValueMakesACycle, "bifs-eventin-value-makes-a-cycle.fuzz") {
  decode_fuzz_framed_bifs(this_file());
}

CORRUPT_FILE_TEST(BifsNodeReplaceContainsItself, "bifs-node-replace-contains-itself.fuzz") {
  decode_fuzz_framed_bifs(this_file());
}

// A field id of a Script with declared fields once resolved into a list freed before use
// (heap-use-after-free under ASan).
CORRUPT_FILE_TEST(BifsScriptFieldIdAfterFree, "bifs-script-field-id-after-free.fuzz") {
  decode_fuzz_framed_bifs(this_file());
}

// Inside a PROTO body every field is coded (ALL ids), eventIns too: a Transform's addChildren
// held a USE of the Transform itself, a reference cycle that outlived the graph.
CORRUPT_FILE_TEST(BifsProtoBodyEventInUsesItsNode, "bifs-proto-body-eventin-uses-its-node.fuzz") {
  decode_fuzz_framed_bifs(this_file());
}

// A forward USE inside an FDP kept the index of its MFNode item; the field was coded again with
// fewer items before the FDP ended, and binding the USE wrote past the new list (fuzz_bifs).
CORRUPT_FILE_TEST(BifsFdpForwardUseSlotRecoded, "bifs-fdp-forward-use-slot-recoded.fuzz") {
  decode_fuzz_framed_bifs(this_file());
}

// An instance of a nested PROTO, made while its enclosing body decodes (before check_proto),
// bound an SFString interface field to an MF body field: a precondition abort.
CORRUPT_FILE_TEST(BifsNestedProtoIsBindingTypeMismatch, "bifs-nested-proto-is-binding-type-mismatch.fuzz") {
  decode_fuzz_framed_bifs(this_file());
}

// GPAC's decoder bug classes (tests/unit/bifs_gpac_regressions_test.cpp has them at full size),
// and the ones found with them: each stops at its limit, where make_corrupt_files.py says.

std::string repeated(const std::string& part, std::size_t times) {
  std::string text;
  for (std::size_t i = 0; i < times; ++i) text += part;
  return text;
}

std::optional<Error> only_error(const FuzzFramedBifs& run) {
  EXPECT_EQ(run.errors.size(), 1u);
  if (run.errors.empty() || !run.errors[0]) {
    ADD_FAILURE() << "decoded";
    return std::nullopt;
  }
  return run.errors[0];
}

// gpac/gpac#3324: Groups nested 600 deep.
CORRUPT_FILE_TEST(BifsNodesNestedPastTheDepthLimit, "bifs-nodes-nested-past-the-depth-limit.fuzz") {
  const FuzzFramedBifs run(this_file());
  if (const auto error = only_error(run)) {
    expect_error(*error, this_file(), {Errc::LimitExceeded, 3351,
                                       "BIFS AU 1/command[0]/SceneReplace" + repeated("/Group/children/[0]", 256),
                                       "nodes nested deeper than 256"});
  }
}

// Conditionals nested 279 deep through their buffers: the AU applies (buffers are not decoded
// then); its trace goes 8 buffers deep, and below shows their bytes only.
CORRUPT_FILE_TEST(BifsCommandBuffersNestedPastTheLimit, "bifs-command-buffers-nested-past-the-limit.fuzz") {
  const FuzzFramedBifs run(this_file(), true);
  ASSERT_EQ(run.errors.size(), 1u);
  EXPECT_FALSE(run.errors[0]);
  EXPECT_EQ(run.deepest_trace, Limits{}.max_command_buffer_nesting);
}

// gpac/gpac#1970: PROTOs nested 200 deep.
CORRUPT_FILE_TEST(BifsProtosNestedPastTheLimit, "bifs-protos-nested-past-the-limit.fuzz") {
  const FuzzFramedBifs run(this_file());
  if (const auto error = only_error(run)) {
    expect_error(*error, this_file(), {Errc::LimitExceeded, 282,
                                       "BIFS AU 1/command[0]/SceneReplace" + repeated("/PROTO Proto0", 64),
                                       "PROTOs nested deeper than 64"});
  }
}

CORRUPT_FILE_TEST(BifsProtoListPastTheLimit, "bifs-proto-list-past-the-limit.fuzz") {
  const FuzzFramedBifs run(this_file());
  if (const auto error = only_error(run)) {
    expect_error(*error, this_file(),
                 {Errc::LimitExceeded, 36890, "BIFS AU 1/command[0]/SceneReplace", "more than 4096 PROTOs in one list"});
  }
}

CORRUPT_FILE_TEST(BifsProtoDeleteIdsPastTheLimit, "bifs-proto-delete-ids-past-the-limit.fuzz") {
  const FuzzFramedBifs run(this_file());
  ASSERT_EQ(run.errors.size(), 2u);
  for (const auto& [index, bit] : {std::pair{0, 4126}, std::pair{1, 4175}}) {
    ASSERT_TRUE(run.errors[index]) << "AU " << index + 1 << " decoded";
    expect_error(*run.errors[index], this_file(),
                 {Errc::LimitExceeded, std::uint64_t(bit), fmt::format("BIFS AU {}/command[0]/Insert", index + 1),
                  "too many PROTO IDs"});
  }
}

CORRUPT_FILE_TEST(BifsProtoInstancesNestedPastTheDepthLimit, "bifs-proto-instances-nested-past-the-depth-limit.fuzz") {
  const FuzzFramedBifs run(this_file());
  if (const auto error = only_error(run)) {
    expect_error(*error, this_file(),
                 {Errc::LimitExceeded, 11580,
                  "BIFS AU 1/command[0]/SceneReplace/PROTO Proto2" + repeated("/Group/children/[0]", 250) + "/Proto1",
                  "PROTO body deeper than 256 nodes"});
  }
}

// 1-bit ROUTEs are all the same path: redundant routing is ignored (VRML97 §4.10.2), so the
// list stays one route long and the scene decodes; distinct routes stop at max_route_count.
CORRUPT_FILE_TEST(BifsRouteListPastTheLimit, "bifs-route-list-past-the-limit.fuzz") {
  const FuzzFramedBifs run(this_file());
  ASSERT_EQ(run.errors.size(), 1u);
  EXPECT_FALSE(run.errors[0]) << run.errors[0]->describe();
  EXPECT_EQ(run.graph.routes().size(), 1u);
}

bifs::Vec3f translation_of_node_1(const bifs::SceneGraph& graph) {
  const bifs::NodePtr node = graph.find_by_id(1);
  if (!node || node->get_if<bifs::Vec3f>("translation") == nullptr) {
    ADD_FAILURE() << "no Transform 1";
    return {};
  }
  return *node->get_if<bifs::Vec3f>("translation");
}

// gpac/gpac#2058: the QP of a failed list is dropped with it; later values are native.
CORRUPT_FILE_TEST(BifsQuantizerOfAFailedList, "bifs-quantizer-of-a-failed-list.fuzz") {
  const FuzzFramedBifs run(this_file());
  ASSERT_EQ(run.errors.size(), 3u);
  ASSERT_TRUE(run.errors[0]);
  expect_error(*run.errors[0], this_file(),
               {Errc::Invalid, 313, "BIFS AU 1/command[0]/SceneReplace/Group/children/[1]/Transform",
                "Transform has no field with DEF id 7"});
  EXPECT_FALSE(run.errors[1]);
  EXPECT_FALSE(run.errors[2]);
  EXPECT_EQ(translation_of_node_1(run.graph), (bifs::Vec3f{4.5f, 5.5f, 6.5f}));
}

// gpac/gpac#2058: the GlobalQuantizer's node is deleted; its QP goes on quantising.
CORRUPT_FILE_TEST(BifsGlobalQuantizerOutlivesItsNode, "bifs-global-quantizer-outlives-its-node.fuzz") {
  const FuzzFramedBifs run(this_file());
  ASSERT_EQ(run.errors.size(), 3u);
  for (const auto& error : run.errors) EXPECT_FALSE(error) << error->describe();
  EXPECT_FALSE(run.graph.find_by_id(2));
  EXPECT_EQ(translation_of_node_1(run.graph), (bifs::Vec3f{1, -1, bifs::inverse_quantize(-1, 1, 2, 2)}));
}

// Ten PROTOs, each body eight instances of the one before, as an MP4 that `m4face scene` reads:
// instances are counted before they are made, so it stops at max_proto_instance_nodes (the
// bodies of P0..P5 hold 85,584 nodes; P6's first instance of P5 makes 74,898 more). Offsets are
// in the AU, as `m4face scene` gives them.
CORRUPT_FILE_TEST(BifsProtoExpansionBomb, "bifs-proto-expansion-bomb.mp4") {
  bifs::SceneGraph graph;
  const auto error = test::decode_scene_file(this_file(), graph);
  ASSERT_TRUE(error);
  expect_error(*error, this_file(),
               {Errc::LimitExceeded, 929, "BIFS AU 1/command[0]/SceneReplace/PROTO Proto6/Group/children/[0]/Proto5",
                "an instance of PROTO Proto5 makes 74898 nodes: PROTO instances would hold 160482, more than 100000"});
  EXPECT_LT(graph.nodes_created(), Limits{}.max_proto_instance_nodes);
  EXPECT_EQ(graph.node_count(), 0u);
}

CORRUPT_FILE_TEST(SlHeaderTruncated, "sl-header-truncated.bin") {
  // AU start/end and RAP flags, an 8-bit AU_sequenceNumber, 32-bit DTS and CTS: with both
  // timestamp flags set the header has 77 bits, the packet 24.
  od::SlConfig config = od::SlConfig::from_predefined(0);
  config.use_access_unit_start = true;
  config.use_access_unit_end = true;
  config.use_random_access_point = true;
  config.use_timestamps = true;
  config.timestamp_resolution = 1000;
  config.timestamp_length = 32;
  config.au_seq_num_length = 8;
  ParseContext context({}, Strictness::Normal, this_file());
  const auto bytes = bytes_of(this_file());
  auto header = sl::decode_packet_header(bytes, config, context);
  ASSERT_FALSE(header);
  expect_error(header.error(), this_file(),
               {Errc::Truncated, at_byte(0), "SL_PacketHeader", "packet of 3 bytes is shorter than its SL header"});
}

// ---------------------------------------------------------------------------------------------
// .fap text files: errors are placed by line and column (1-based), as make_corrupt_files.py
// prints them, and the byte offset of the token is kept too.

struct TextWant {
  Errc code;
  std::uint32_t line;
  std::uint32_t column;
  std::string context;
  std::string message;
};

void expect_fap_error(const std::string& path, const TextWant& want) {
  auto sequence = visual::read_fap_file(path);
  ASSERT_FALSE(sequence) << path << " read";
  const Error& error = sequence.error();
  SCOPED_TRACE(error.describe());
  EXPECT_EQ(errc_name(error.code), std::string(errc_name(want.code)));
  EXPECT_EQ(error.file, path);
  EXPECT_EQ(error.line, want.line);
  EXPECT_EQ(error.column, want.column);
  EXPECT_EQ(error.context, want.context);
  EXPECT_EQ(error.message, want.message);
  EXPECT_EQ(error_problem(error, path, fs::file_size(path)), "");
  EXPECT_TRUE(contains(error.describe(), fmt::format("{}: line {}, column {}: ", path, want.line, want.column)));
  // The streaming reader stops at the same place.
  auto reader = visual::FapFileReader::open_file(path);
  std::string streamed;
  if (!reader) {
    streamed = reader.error().describe();
  } else {
    visual::FapFrame frame;
    for (;;) {
      auto more = reader->next(frame);
      if (!more) {
        streamed = more.error().describe();
        break;
      }
      if (!*more) break;
    }
  }
  EXPECT_EQ(streamed, error.describe());
}

CORRUPT_FILE_TEST(FapNonnumericValue, "fap-nonnumeric-value.fap") {
  // CRLF line ends and a comment line before the header.
  expect_fap_error(this_file(), {Errc::Invalid, 4, 7, "frame[0]", "FAP 19 close_t_l_eyelid: 'abc' is not a number"});
}

CORRUPT_FILE_TEST(FapInfiniteValue, "fap-infinite-value.fap") {
  expect_fap_error(this_file(), {Errc::Invalid, 3, 10, "frame[0]", "FAP 48 head_pitch: '-inf' is infinite"});
}

CORRUPT_FILE_TEST(FapNanValue, "fap-nan-value.fap") {
  expect_fap_error(this_file(), {Errc::Invalid, 3, 3, "frame[0]", "FAP 3 open_jaw: 'nan' is NaN, not a number"});
}

CORRUPT_FILE_TEST(FapValueOutOfRange, "fap-value-out-of-range.fap") {
  expect_fap_error(this_file(), {Errc::Invalid, 3, 7, "frame[0]",
                                 "FAP 19 close_t_l_eyelid: '4294967296' is out of range: FAP values are integers from "
                                 "-2147483647 to 2147483647"});
}

CORRUPT_FILE_TEST(FapVisemeSelectOutOfRange, "fap-viseme-select-out-of-range.fap") {
  expect_fap_error(this_file(), {Errc::Invalid, 3, 5, "frame[0]", "FAP 1 viseme_select2: 15 is outside 0..14"});
}

CORRUPT_FILE_TEST(FapMaskEntryNotBinary, "fap-mask-entry-not-binary.fap") {
  expect_fap_error(this_file(),
                   {Errc::Invalid, 2, 5, "frame[0]/mask", "the mask entry of FAP 3 open_jaw is '2', not 0 or 1"});
}

CORRUPT_FILE_TEST(FapMaskTooShort, "fap-mask-too-short.fap") {
  expect_fap_error(this_file(),
                   {Errc::Invalid, 2, 120, "frame[0]/mask", "a mask line has 68 entries (or 69); this one has 60"});
}

CORRUPT_FILE_TEST(FapTooFewValues, "fap-too-few-values.fap") {
  expect_fap_error(this_file(), {Errc::Invalid, 3, 9, "frame[0]",
                                 "the mask calls for 3 values after the frame number; the line has 2"});
}

CORRUPT_FILE_TEST(FapTooManyValues, "fap-too-many-values.fap") {
  expect_fap_error(this_file(), {Errc::Invalid, 3, 16, "frame[0]",
                                 "the mask calls for 3 values after the frame number; the line has 4"});
}

CORRUPT_FILE_TEST(FapTruncatedAfterMask, "fap-truncated-after-mask.fap") {
  expect_fap_error(this_file(), {Errc::Truncated, 5, 1, "frame[1]",
                                 "the file ends after the mask on line 4; its values line is missing"});
}

CORRUPT_FILE_TEST(FapBapFile, "fap-bap-file.fap") {
  expect_fap_error(this_file(),
                   {Errc::Unsupported, 1, 1, "header", "version 0.0 is a BAP (body animation) file, not a FAP file"});
}

CORRUPT_FILE_TEST(FapUnknownVersion, "fap-unknown-version.fap") {
  expect_fap_error(this_file(), {Errc::Unsupported, 1, 1, "header", "unknown .fap version '3.0' (2.0 and 2.1 are known)"});
}

CORRUPT_FILE_TEST(FapBadFrameRate, "fap-bad-frame-rate.fap") {
  expect_fap_error(this_file(), {Errc::Invalid, 1, 13, "header", "frame rate '-25' is not a positive number"});
}

CORRUPT_FILE_TEST(FapNegativeFrameNumber, "fap-negative-frame-number.fap") {
  expect_fap_error(this_file(), {Errc::Invalid, 3, 1, "frame[0]", "frame number '-1' is not a whole number"});
}

// Raw FBA streams (decisions F15-F17): each defect is one error at the bit of the field.

Error fba_error(const std::string& path, Strictness strictness = Strictness::Normal) {
  visual::fba::FbaDecoderOptions options;
  options.strictness = strictness;
  auto sequence = visual::fba::read_raw_fba(path, options);
  if (sequence) {
    ADD_FAILURE() << path << " decoded";
    return Error{};
  }
  return sequence.error();
}

CORRUPT_FILE_TEST(FbaTruncatedIntraPlane, "fba-truncated-intra-plane.fba") {
  expect_error(fba_error(this_file()), this_file(), {Errc::Truncated, at_byte(31), "plane[0]", "the data end inside low-level FAPs"});
}

CORRUPT_FILE_TEST(FbaSegmentMode, "fba-segment-mode.fba") {
  expect_error(fba_error(this_file()), this_file(), {Errc::Unsupported, 226, "plane[0]/header", "FBA segment (DCT) mode"});
}

CORRUPT_FILE_TEST(FbaBapData, "fba-bap-data.fba") {
  expect_error(fba_error(this_file()), this_file(), {Errc::Unsupported, 153, "plane[0]/header", "BAP data (fba_object_mask 1x)"});
}

CORRUPT_FILE_TEST(FbaFrameRateZero, "fba-frame-rate-zero.fba") {
  expect_error(fba_error(this_file()), this_file(), {Errc::Invalid, 156, "plane[0]/header", "frame_rate 0"});
}

CORRUPT_FILE_TEST(FbaMissingStuffingBit, "fba-missing-stuffing-bit.fba") {
  expect_error(fba_error(this_file()), this_file(),
               {Errc::Invalid, 253, "plane[0]/low-level FAPs", "a 0 where the stuffing 1 after 22 zeros is due"});
}

CORRUPT_FILE_TEST(FbaGroupMaskPastTheEnd, "fba-group-mask-past-the-end.fba") {
  expect_error(fba_error(this_file()), this_file(), {Errc::Truncated, at_byte(23), "plane[0]", "the data end inside the mask of group 2"});
}

CORRUPT_FILE_TEST(FbaVisualObjectNotFba, "fba-visual-object-not-fba.fba") {
  expect_error(fba_error(this_file()), this_file(),
               {Errc::Unsupported, 73, "visual_object", "visual_object_type 2 is not an FBA object (0100)"});
}

CORRUPT_FILE_TEST(FbaVisemeSelectLeavesItsRange, "fba-viseme-select-leaves-its-range.fba") {
  expect_error(fba_error(this_file()), this_file(),
               {Errc::Invalid, 276, "plane[1]/FAP 1 viseme", "viseme_select1 17 is outside 0..14"});
}

CORRUPT_FILE_TEST(FbaVideoStartCode, "fba-video-start-code.fba") {
  expect_error(fba_error(this_file()), this_file(),
               {Errc::Unsupported, at_byte(10), "stream", "start code 0x000001B6 is not part of an FBA stream"});
}

CORRUPT_FILE_TEST(FbaLegacyPlaneStartCode, "fba-legacy-plane-start-code.fba") {
  expect_error(fba_error(this_file()), this_file(),
               {Errc::Unsupported, at_byte(15), "stream", "legacy start code 0x00000103 of pre-standard FBA streams"});
}

// ---------------------------------------------------------------------------------------------
// Texture images, loaded as an ImageTexture URL would name them. Image errors have no offset:
// stb does not say where it stopped.

Error image_error(const std::string& path) {
  compositor::ImageLoader loader(path);
  const std::vector<bifs::Url> urls = {bifs::Url{false, 0, path}};
  auto image = loader.load(urls, demux::OdTable{});
  if (image) {
    ADD_FAILURE() << path << " loaded";
    return Error{};
  }
  EXPECT_EQ(image.error().file, path);
  EXPECT_EQ(image.error().context, "url \"" + path + "\"");
  return image.error();
}

CORRUPT_FILE_TEST(ImagePngSizePastTheLimit, "image-png-size-past-the-limit.png") {
  const Error error = image_error(this_file());
  EXPECT_EQ(error.code, Errc::LimitExceeded) << error.describe();
  EXPECT_TRUE(contains(error.message, "PNG of 100000x100000 pixels is larger than the limit")) << error.describe();
}

CORRUPT_FILE_TEST(ImagePngIdatCutShort, "image-png-idat-cut-short.png") {
  const Error error = image_error(this_file());
  EXPECT_EQ(error.code, Errc::Invalid) << error.describe();
  EXPECT_TRUE(contains(error.message, "cannot decode the PNG: ")) << error.describe();
}

CORRUPT_FILE_TEST(ImagePngChunkLengthPastEof, "image-png-chunk-length-past-eof.png") {
  const Error error = image_error(this_file());
  EXPECT_EQ(error.code, Errc::Truncated) << error.describe();
  EXPECT_EQ(error.bit_offset, 57u * 8) << error.describe();
  EXPECT_TRUE(contains(error.message, "PNG chunk \"IDAT\" claims 1711279181 bytes of data and CRC, 9 remain"))
      << error.describe();
}

CORRUPT_FILE_TEST(ImageJpegFrameWithoutScan, "image-jpeg-frame-without-scan.jpg") {
  const Error error = image_error(this_file());
  EXPECT_EQ(error.code, Errc::Invalid) << error.describe();
  EXPECT_TRUE(contains(error.message, "JPEG frame header without a scan (SOS)")) << error.describe();
}

CORRUPT_FILE_TEST(ImageJpegHuffmanTableOver256Codes, "image-jpeg-huffman-table-over-256-codes.jpg") {
  const Error error = image_error(this_file());
  EXPECT_EQ(error.code, Errc::Invalid) << error.describe();
  EXPECT_EQ(error.bit_offset, 37u * 8) << error.describe();
  EXPECT_EQ(error.message, "JPEG Huffman table (DHT) of more than 256 codes") << error.describe();
}

CORRUPT_FILE_TEST(ImageJpegFillBeforeSoiThenHuffmanTableOver256Codes,
                  "image-jpeg-fill-before-soi-then-huffman-table-over-256-codes.jpg") {
  const Error error = image_error(this_file());
  EXPECT_EQ(error.code, Errc::Invalid) << error.describe();
  EXPECT_EQ(error.bit_offset, 39u * 8) << error.describe();
  EXPECT_EQ(error.message, "JPEG Huffman table (DHT) of more than 256 codes") << error.describe();
}

// Face models (binary glTF, visual/face/default_model.hpp), read as read_face_model_glb reads
// any .glb: the error names the input and what was wrong.

Error face_model_error(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto model = visual::face::read_face_model_glb(bytes, path);
  if (model) {
    ADD_FAILURE() << path << " read";
    return Error{};
  }
  EXPECT_TRUE(contains(model.error().describe(), path)) << model.error().describe();
  return model.error();
}

CORRUPT_FILE_TEST(FaceModelJsonChunkPastEof, "face-model-json-chunk-past-eof.glb") {
  const Error error = face_model_error(this_file());
  EXPECT_EQ(error.code, Errc::Invalid) << error.describe();
  EXPECT_TRUE(contains(error.message, "not a valid binary glTF file")) << error.describe();
}

CORRUPT_FILE_TEST(FaceModelWithoutMeshes, "face-model-without-meshes.glb") {
  const Error error = face_model_error(this_file());
  EXPECT_EQ(error.code, Errc::Invalid) << error.describe();
  EXPECT_TRUE(contains(error.message, "0 meshes, expected 1 to 64")) << error.describe();
}

// Every file in files/ has a test, and every test's file exists.
TEST(CorruptFiles, EveryFileHasATest) {
  std::set<std::string> tested;
  for (const auto& [test, file] : registry()) tested.insert(file);
  std::set<std::string> present;
  for (const auto& entry : fs::directory_iterator(files_dir())) present.insert(entry.path().filename().string());
  for (const auto& file : present) EXPECT_TRUE(tested.count(file)) << file << " has no CORRUPT_FILE_TEST";
  for (const auto& file : tested) EXPECT_TRUE(present.count(file)) << file << " is tested but missing";
  // A list past a limit of thousands of entries cannot be short: those files may take 16 KiB.
  const std::set<std::string> long_lists = {"bifs-proto-list-past-the-limit.fuzz", "bifs-route-list-past-the-limit.fuzz"};
  for (const auto& file : present)
    EXPECT_LT(fs::file_size(files_dir() / file), long_lists.count(file) != 0 ? 16384u : 2048u) << file;
}

// ---------------------------------------------------------------------------------------------
// The sample file, cut and mutated.

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / fmt::format("m4face-corrupt-{}", ::getpid())) {
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const char* name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes, std::size_t count) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(count));
}

std::uint32_t be32(const std::vector<std::uint8_t>& d, std::uint64_t at) {
  return std::uint32_t(d[at]) << 24 | std::uint32_t(d[at + 1]) << 16 | std::uint32_t(d[at + 2]) << 8 | d[at + 3];
}

void put_be32(std::vector<std::uint8_t>& d, std::uint64_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) d[at + std::uint64_t(i)] = std::uint8_t(v >> (24 - 8 * i));
}

struct BoxSpan {
  std::uint64_t offset = 0;
  std::uint64_t size = 0;
  std::uint32_t type = 0;
};

// The box tree of a valid file (ours), for the containers the writer produces.
void walk_boxes(const std::vector<std::uint8_t>& d, std::uint64_t begin, std::uint64_t end, std::vector<BoxSpan>& out) {
  std::uint64_t at = begin;
  while (at + 8 <= end) {
    std::uint64_t size = be32(d, at);
    const std::uint32_t type = be32(d, at + 4);
    std::uint64_t header = 8;
    if (size == 1) {
      size = std::uint64_t(be32(d, at + 8)) << 32 | be32(d, at + 12);
      header = 16;
    } else if (size == 0) {
      size = end - at;
    }
    out.push_back({at, size, type});
    std::uint64_t skip = 0;
    bool container = true;
    switch (type) {
      case fourcc("moov"): case fourcc("trak"): case fourcc("edts"): case fourcc("mdia"): case fourcc("minf"):
      case fourcc("dinf"): case fourcc("stbl"): case fourcc("tref"): break;
      case fourcc("dref"): case fourcc("stsd"): case fourcc("mp4s"): skip = 8; break;
      case fourcc("mp4a"): skip = 28; break;
      case fourcc("mp4v"): skip = 78; break;
      default: container = false;
    }
    if (container) walk_boxes(d, at + header + skip, at + size, out);
    at += size;
  }
}

struct Sample {
  TempDir dir;
  std::string path = dir.file("sample.mp4");
  std::string cut = dir.file("cut.mp4");
  std::vector<std::uint8_t> bytes;
  std::vector<BoxSpan> boxes;

  Sample() {
    auto written = sample::write_sample_file(path);
    EXPECT_TRUE(written) << written.error().describe();
    bytes = bytes_of(path);
    walk_boxes(bytes, 0, bytes.size(), boxes);
  }
  const BoxSpan& top(std::uint32_t type) const {
    for (const auto& box : boxes) {
      if (box.type == type) return box;
    }
    throw std::runtime_error("no such box");
  }
};

// Builds the report and reads every access unit of an opened file (or checks why it did not
// open). Returns "" when each step succeeded or failed by the rule; otherwise what went wrong.
std::string exercise(Result<demux::Demuxer> demuxer, const std::string& path, std::uint64_t file_size) {
  if (!demuxer) {
    const std::string problem = error_problem(demuxer.error(), path, file_size);
    return problem.empty() ? problem : problem + ": " + demuxer.error().describe();
  }
  ParseContext context({}, Strictness::Normal, path);
  auto report = demux::build_report(*demuxer, context);
  if (!report) return "build_report failed: " + report.error().describe();
  for (const auto& stream : report->streams) {
    if (!stream.decoded_info_error.empty() && !contains(stream.decoded_info_error, path)) {
      return "the file is not named: " + stream.decoded_info_error;
    }
  }
  for (const auto& unit : report->od_access_units) {
    if (unit.error.empty()) continue;
    if (!contains(unit.error, path)) return "the file is not named: " + unit.error;
    if (!contains(unit.error, path + ": byte ")) return "no offset: " + unit.error;
  }
  std::uint64_t total = 0;
  for (const auto& track : demuxer->movie().tracks) total += track.samples.sample_count;
  // Every AU from the start, then again after a seek (which walks the tables another way).
  for (const double seek_to : {-1.0, 1.0}) {
    if (seek_to >= 0) demuxer->seek(seek_to);
    demux::AccessUnit unit;
    for (std::uint64_t i = 0;; ++i) {
      if (i > total) return "next() yields more access units than the tables hold";
      auto more = demuxer->next(unit);
      if (!more) {
        // A sample offset from a damaged table may lie anywhere, so any offset is fine here.
        const std::string problem = error_problem(more.error(), path, ~std::uint64_t{0});
        if (!problem.empty()) return problem + ": " + more.error().describe();
        break;
      }
      if (!*more) break;
    }
  }
  return {};
}

std::string exercise_file(const std::string& path, std::uint64_t file_size) {
  return exercise(demux::Demuxer::open_file(path), path, file_size);
}

// The same from memory, which spares thousands of file writes; `name` stands for the file.
std::string exercise_bytes(std::vector<std::uint8_t> bytes, const std::string& name,
                           Strictness strictness = Strictness::Normal) {
  const std::uint64_t size = bytes.size();
  auto reader = mp4::Mp4Reader::open(memory_source(std::move(bytes), name), {}, strictness);
  if (!reader) return exercise(std::move(reader).error(), name, size);
  return exercise(demux::Demuxer::open(std::move(*reader)), name, size);
}

// Collects rule violations, one example per distinct problem.
class Violations {
 public:
  void add(const std::string& where, const std::string& problem) {
    if (problem.empty()) return;
    ++count_;
    const std::string key = problem.substr(0, problem.find(':'));
    auto& example = examples_[key + " | " + strip_digits(problem)];
    if (example.empty()) example = where + ": " + problem;
  }
  void expect_none() const {
    std::string all;
    for (const auto& [key, example] : examples_) all += "\n  " + example;
    EXPECT_EQ(count_, 0u) << "distinct problems:" << all;
  }

 private:
  static std::string strip_digits(const std::string& text) {
    std::string out;
    for (char c : text) {
      if (c < '0' || c > '9') out += c;
    }
    return out;
  }
  std::size_t count_ = 0;
  std::map<std::string, std::string> examples_;
};

TEST(SampleFile, OpensAndReadsCleanly) {
  Sample sample;
  ASSERT_GT(sample.bytes.size(), 500u);
  EXPECT_EQ(exercise_file(sample.path, sample.bytes.size()), "");
  EXPECT_EQ(exercise_bytes(sample.bytes, "sample.mp4"), "");
  auto demuxer = demux::Demuxer::open_file(sample.path);
  ASSERT_TRUE(demuxer);
  EXPECT_EQ(demuxer->movie().tracks.size(), 3u);
}

// Cut at every byte: top-level boxes run past the end of the file.
TEST(SampleFile, TruncatedAtEveryByte) {
  Sample sample;
  Violations violations;
  for (std::size_t length = 0; length < sample.bytes.size(); ++length) {
    std::vector<std::uint8_t> bytes(sample.bytes.begin(), sample.bytes.begin() + std::ptrdiff_t(length));
    violations.add(fmt::format("cut at {}", length), exercise_bytes(std::move(bytes), "cut.mp4"));
  }
  violations.expect_none();
}

// The same through real files (FileSource), at and around every box boundary.
TEST(SampleFile, TruncatedFilesAtBoxBoundaries) {
  Sample sample;
  std::set<std::uint64_t> cuts;
  for (const auto& box : sample.boxes) {
    for (const std::uint64_t at : {box.offset, box.offset + 4, box.offset + 8, box.offset + box.size - 1}) {
      if (at < sample.bytes.size()) cuts.insert(at);
    }
  }
  Violations violations;
  for (const std::uint64_t length : cuts) {
    write_bytes(sample.cut, sample.bytes, length);
    violations.add(fmt::format("file cut at {}", length), exercise_file(sample.cut, length));
  }
  violations.expect_none();
}

// Cut at every byte inside moov, with the size of every box around the cut shortened to end
// there: the innermost box loses its last fields, so every field reader meets the end.
TEST(SampleFile, BoxTreeTruncatedAtEveryByte) {
  Sample sample;
  const BoxSpan& moov = sample.top(fourcc("moov"));
  ASSERT_EQ(moov.offset + moov.size, sample.bytes.size()) << "the writer puts moov last";
  Violations violations;
  for (std::uint64_t cut = moov.offset + 8; cut < sample.bytes.size(); ++cut) {
    std::vector<std::uint8_t> bytes(sample.bytes.begin(), sample.bytes.begin() + std::ptrdiff_t(cut));
    for (const auto& box : sample.boxes) {
      if (box.offset + 8 <= cut && cut < box.offset + box.size) put_be32(bytes, box.offset, std::uint32_t(cut - box.offset));
    }
    violations.add(fmt::format("box tree cut at {}", cut), exercise_bytes(std::move(bytes), "box-tree-cut.mp4"));
  }
  violations.expect_none();
}

// Every byte set to 0x00, to 0xFF and with its top bit flipped, read in each strictness.
TEST(SampleFile, MutatedAtEveryByte) {
  Sample sample;
  Violations violations;
  std::vector<std::uint8_t> bytes = sample.bytes;
  for (const Strictness strictness : {Strictness::Permissive, Strictness::Normal, Strictness::Strict}) {
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      const std::uint8_t original = bytes[i];
      for (const std::uint8_t value : {std::uint8_t(0x00), std::uint8_t(0xFF), std::uint8_t(original ^ 0x80)}) {
        if (value == original) continue;
        bytes[i] = value;
        violations.add(fmt::format("byte {} = 0x{:02X} (strictness {})", i, value, int(strictness)),
                       exercise_bytes(bytes, "mutated.mp4", strictness));
      }
      bytes[i] = original;
    }
  }
  violations.expect_none();
}

// Valid edge cases of the box header: size 0 on the last box, and the 64-bit form on moov.
TEST(SampleFile, MoovWithSizeZeroAtTheEndOpens) {
  Sample sample;
  const BoxSpan& moov = sample.top(fourcc("moov"));
  std::vector<std::uint8_t> bytes = sample.bytes;
  put_be32(bytes, moov.offset, 0);
  write_bytes(sample.cut, bytes, bytes.size());
  auto demuxer = demux::Demuxer::open_file(sample.cut);
  ASSERT_TRUE(demuxer) << demuxer.error().describe();
  EXPECT_EQ(demuxer->movie().tracks.size(), 3u);
}

TEST(SampleFile, MoovWithLargesizeOpens) {
  Sample sample;
  const BoxSpan& moov = sample.top(fourcc("moov"));
  std::vector<std::uint8_t> bytes(sample.bytes.begin(), sample.bytes.begin() + std::ptrdiff_t(moov.offset));
  const std::uint64_t size = moov.size + 8;
  for (std::uint32_t word : {1u, fourcc("moov"), std::uint32_t(size >> 32), std::uint32_t(size)}) {
    bytes.resize(bytes.size() + 4);
    put_be32(bytes, bytes.size() - 4, word);
  }
  bytes.insert(bytes.end(), sample.bytes.begin() + std::ptrdiff_t(moov.offset + 8), sample.bytes.end());
  write_bytes(sample.cut, bytes, bytes.size());
  auto demuxer = demux::Demuxer::open_file(sample.cut);
  ASSERT_TRUE(demuxer) << demuxer.error().describe();
  EXPECT_EQ(demuxer->movie().tracks.size(), 3u);
  EXPECT_EQ(exercise_file(sample.cut, bytes.size()), "");
}

}  // namespace
}  // namespace m4f::systems
