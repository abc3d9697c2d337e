// The ASCII .fap file of the MPEG-4 FBA tools, versions 2.0 and 2.1. It is no part of 14496-2;
// the layout follows ../shared/spec/fap-semantics.md §11 and data/fap_file_format.txt (Xface
// FapFile.cpp, Greta AnimationParametersFrameParser.java and their sample files [high]):
//
//   # comments anywhere
//   <version> <name> <frame rate> <frame count>     e.g. "2.1 TempFile 25 108"
//   <mask: 68 (or 69) tokens 0/1, FAP 1..68>
//   <frame number> <values of the masked FAPs, in FAP order>
//   … one mask line and one values line per frame
//
// FAP 1 contributes 4 integers (viseme_select1 viseme_select2 viseme_blend viseme_def), FAP 2
// contributes 6 (expression_select1 expression_intensity1 expression_select2
// expression_intensity2 init_face expression_def), every other FAP one value in its FAPU. The
// rules for real files' quirks are decisions F8–F14 in docs/DECISIONS.md.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "systems/core/byte_source.hpp"
#include "systems/core/limits.hpp"
#include "systems/core/parse_context.hpp"
#include "systems/core/result.hpp"
#include "visual/fap/fap_frame.hpp"

namespace m4f::visual {

enum class FapFileVersion : std::uint8_t { V2_0, V2_1 };

struct FapFileHeader {
  FapFileVersion version = FapFileVersion::V2_1;
  std::string name;
  double frame_rate = 25.0;      // frames per second
  std::uint64_t frame_count = 0;  // as the header line declares it
  bool present = true;            // false: the file had no header line (rate from the options)
};

struct FapSequence {
  FapFileHeader header;
  std::vector<FapFrame> frames;
};

struct FapReadOptions {
  systems::Limits limits;  // max_frames bounds the number of frames
  systems::Strictness strictness = systems::Strictness::Normal;
  double default_frame_rate = 25.0;  // for a file without a header line
};

// Reads a .fap file one frame at a time, holding one line in memory.
class FapFileReader {
 public:
  // Reads up to the first mask line; header errors surface here.
  static systems::Result<FapFileReader> open(std::shared_ptr<systems::ByteSource> source, FapReadOptions options = {});
  static systems::Result<FapFileReader> open_file(const std::string& path, FapReadOptions options = {});

  FapFileReader(FapFileReader&&) noexcept;
  FapFileReader& operator=(FapFileReader&&) noexcept;
  ~FapFileReader();

  const FapFileHeader& header() const;
  // The next frame into `frame` (every FAP Set or Unset); false at the end of the file.
  systems::Result<bool> next(FapFrame& frame);
  std::uint64_t frames_read() const;
  // What the reader accepted but did not like (no header, version 2.0, a frame count that
  // differs from the header's, …), each placed by line and column.
  const std::vector<systems::Warning>& warnings() const;

 private:
  struct State;
  explicit FapFileReader(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// The whole file. `warnings`, when given, receives the reader's warnings when it succeeds.
systems::Result<FapSequence> read_fap_file(const std::string& path, FapReadOptions options = {},
                                           std::vector<systems::Warning>* warnings = nullptr);
systems::Result<FapSequence> read_fap(std::shared_ptr<systems::ByteSource> source, FapReadOptions options = {},
                                      std::vector<systems::Warning>* warnings = nullptr);

// Writes a .fap file frame by frame: "<version> <name> <rate> <count>", LF line ends, 68 mask
// entries, integers only, no comments (fap-semantics.md §11). A FAP is written when its state is
// not Unset, with its own frame number (decision F13).
class FapFileWriter {
 public:
  // Writes the header line; header.frame_count is the number of frames finish() expects.
  static systems::Result<FapFileWriter> create(const std::string& path, const FapFileHeader& header);
  FapFileWriter(FapFileWriter&& other) noexcept;
  FapFileWriter& operator=(FapFileWriter&&) = delete;
  FapFileWriter(const FapFileWriter&) = delete;
  ~FapFileWriter();

  systems::Result<void> write(const FapFrame& frame);
  // Flushes and closes; Invalid when the number of frames written is not the header's.
  systems::Result<void> finish();

 private:
  FapFileWriter(std::FILE* file, std::string path, std::uint64_t expected)
      : file_(file), path_(std::move(path)), expected_(expected) {}
  systems::Result<void> put(const std::string& text);

  std::FILE* file_ = nullptr;
  std::string path_;
  std::uint64_t expected_ = 0;
  std::uint64_t written_ = 0;
};

// The text of a whole file; the header's frame count is the number of frames.
systems::Result<std::string> format_fap(const FapSequence& sequence);
systems::Result<void> write_fap_file(const std::string& path, const FapSequence& sequence);

}  // namespace m4f::visual
