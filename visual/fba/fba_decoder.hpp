// The FBA object decoder, frame-based (arithmetic-coded) mode: ISO/IEC 14496-2's visual object
// sequence and visual object headers (as far as an FBA object needs them), fba_object and
// fba_object_plane with its temporal header, masks, new_minmax and the adaptive arithmetic
// coding of FAP 1, FAP 2 and FAPs 3–68. The standard's text was not available; the syntax is
// that of ../shared/spec/fba-bitstream.md §2–§11, data/fba_bitstream_syntax.txt and
// data/arith_coder.txt (VisageSDK, a reference-derived codec [high] unless marked), with the
// decisions F1, F2, F5 and F15–F24 of docs/DECISIONS.md for what is [low] or in conflict.
//
// The segment (DCT) mode and BAP data are Unsupported errors. Planes are decoded as
// transactions: a plane that fails leaves the decoder as it was, and the next plane must then be
// an intra plane. Memory holds the inter models (at most 66 alphabets of 3721 symbols), one
// frame and, for raw streams, the bytes of the plane being read.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "systems/core/byte_source.hpp"
#include "systems/core/limits.hpp"
#include "systems/core/parse_context.hpp"
#include "systems/core/result.hpp"
#include "visual/fba/fba_syntax.hpp"

namespace m4f::visual::fba {

struct FbaDecoderOptions {
  systems::Limits limits;  // max_frames bounds the planes; max_access_unit_bytes a raw plane
  systems::Strictness strictness = systems::Strictness::Normal;
  std::string file;                // named in errors and warnings
  double default_frame_rate = 25;  // until an intra plane sends one (decision F22)
};

// What the headers before the first plane said.
struct FbaStreamInfo {
  std::optional<std::uint8_t> profile_and_level;  // visual_object_sequence
  std::optional<std::uint8_t> visual_object_verid, visual_object_priority;
  bool visual_object = false;   // a visual_object header of type FBA was read
  bool fba_object = false;      // fba_object_start_code was read
  bool sequence_end = false;    // visual_object_sequence_end_code was read
};

class FbaDecoder {
 public:
  // A raw stream, from its first byte: headers where present, then fba_object.
  explicit FbaDecoder(FbaDecoderOptions options = {});
  // An MP4 track: the DecoderSpecificInfo holds visual_object_sequence, visual_object and
  // perhaps fba_object_start_code (decision F16); each AU then holds planes.
  static systems::Result<FbaDecoder> open(std::span<const std::uint8_t> decoder_specific_info,
                                          FbaDecoderOptions options = {});

  FbaDecoder(FbaDecoder&&) noexcept;
  FbaDecoder& operator=(FbaDecoder&&) noexcept;
  ~FbaDecoder();

  // One access unit of an MP4 track, whose first plane is at `time` seconds (the track's CTS).
  // An inter AU before the first intra plane is dropped with a warning (Strict: an error).
  systems::Result<std::vector<FbaFrame>> decode(std::span<const std::uint8_t> access_unit, double time,
                                                std::uint64_t file_bit_offset = 0);

  // A raw stream in chunks: feed() appends, next() yields one frame at a time (false: it needs
  // more bytes, or after end_of_input() the stream has ended).
  void feed(std::span<const std::uint8_t> chunk);
  void end_of_input();
  systems::Result<bool> next(FbaFrame& frame);

  const FbaStreamInfo& info() const;
  const std::vector<systems::Warning>& warnings() const;
  std::uint64_t planes_decoded() const;

 private:
  struct State;
  explicit FbaDecoder(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// Reads a raw .fba file frame by frame, 64 KiB at a time.
class FbaRawReader {
 public:
  static systems::Result<FbaRawReader> open(std::shared_ptr<systems::ByteSource> source, FbaDecoderOptions options = {});
  static systems::Result<FbaRawReader> open_file(const std::string& path, FbaDecoderOptions options = {});
  systems::Result<bool> next(FbaFrame& frame);  // false at the end of the stream
  const FbaDecoder& decoder() const { return decoder_; }

 private:
  FbaRawReader(std::shared_ptr<systems::ByteSource> source, FbaDecoder decoder)
      : source_(std::move(source)), decoder_(std::move(decoder)) {}
  std::shared_ptr<systems::ByteSource> source_;
  FbaDecoder decoder_;
  std::uint64_t offset_ = 0;
  bool input_ended_ = false;
};

struct FbaSequence {
  FbaStreamInfo info;
  std::vector<FbaFrame> frames;
  std::vector<systems::Warning> warnings;
};

systems::Result<FbaSequence> read_raw_fba(const std::string& path, FbaDecoderOptions options = {});
systems::Result<FbaSequence> decode_raw_fba(std::span<const std::uint8_t> bytes, FbaDecoderOptions options = {});

}  // namespace m4f::visual::fba
