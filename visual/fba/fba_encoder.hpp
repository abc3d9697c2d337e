// The FBA object encoder, frame-based mode: the mirror of FbaDecoder (ISO/IEC 14496-2 FBA
// object syntax as ../shared/spec/fba-bitstream.md §2–§9 and §13.2 describe it). It writes
// visual_object_sequence / visual_object / fba_object headers and one fba_object_plane per
// coded frame, each plane an access unit that starts with fba_object_plane_start_code and ends
// with next_start_code() stuffing (decision F16).
//
// Frames are buffered up to one intra period: an intra plane starts a group whenever the
// period is full, the set of FAPs present changes (a mask changes only at an intra plane), or
// a difference leaves the widest inter alphabet. For each group the encoder picks the masks
// from the data, and sends each new_minmax list when the data need it or it saves bits
// (decision F23). Values are quantised once (q = round(value / step)), so predicting from
// the reconstruction is exact and every value is within half a step.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "systems/core/bit_writer.hpp"
#include "systems/core/parse_context.hpp"
#include "systems/core/result.hpp"
#include "visual/fap/fap_frame.hpp"
#include "visual/fba/fba_syntax.hpp"

namespace m4f::visual::fba {

struct FbaEncoderOptions {
  unsigned fap_quant = 1;         // 0 = lossless, 1..31 scale every FAP's step
  unsigned intra_period = 25;     // planes from one intra plane to the next, 1..1024
  double source_frame_rate = 25;  // the rate of the frames given to encode()
  // Below the source rate, frames are skipped (number_of_frames_to_skip); nullopt: every frame.
  std::optional<double> coding_frame_rate;
  // Send only the left FAP of a left/right pair whose values are equal in a whole group of
  // planes; its group's mask type is then "interpolate" (Abrantes & Pereira 1999 §V-A.2).
  bool left_right_symmetry = false;
  // Values the widest alphabet cannot hold: an error naming frame and FAP, or clamped and counted.
  bool clamp = false;
  bool time_code = false;  // a time code in every intra plane
  // fba_object_plane_start_code is optional (fba-bitstream.md §4). false: only intra planes carry
  // one, so inter planes save its 32 bits; an AU then holds the plane and its stuffing, and a raw
  // stream chains inter planes at bit level (decision F27).
  bool start_code_every_plane = true;
  std::uint8_t profile_and_level = 0x62;  // Simple Facial Animation L2
};

// One plane: an access unit of an MP4 track, or, through FbaRawWriter, part of a raw stream.
struct FbaPacket {
  std::vector<std::uint8_t> bytes;  // the AU: the plane start code (when it has one), the plane, stuffing
  std::vector<std::uint8_t> plane;  // the plane's plane_bits bits alone, the last byte zero-padded
  bool start_code = true;
  std::uint64_t frame_index = 0;  // of the source frame (the order of encode() calls, from 0)
  double time = 0;                // frame_index / source rate, in seconds
  bool intra = false;
  std::uint64_t plane_bits = 0;   // the plane itself, without start code and stuffing
};

struct FbaEncoderStats {
  std::uint64_t frames_in = 0, frames_coded = 0, frames_skipped = 0;
  std::uint64_t intra_planes = 0, inter_planes = 0;
  std::uint64_t packet_bits = 0;  // all packet bytes × 8
  std::uint64_t plane_bits = 0;   // without start codes and stuffing
  std::uint64_t clamped_values = 0;
  std::uint64_t symmetric_faps = 0;  // right-side FAP values not sent (summed over planes)
};

class FbaEncoder {
 public:
  static systems::Result<FbaEncoder> create(const FbaEncoderOptions& options);

  // Packets become available when a group of planes is complete.
  systems::Result<std::vector<FbaPacket>> encode(const FapFrame& frame);
  systems::Result<std::vector<FbaPacket>> finish();

  // visual_object_sequence_start_code, profile, visual_object header, fba_object_start_code.
  std::vector<std::uint8_t> decoder_specific_info() const;

  const FbaEncoderStats& stats() const { return stats_; }
  const FbaFrameRate& frame_rate() const { return rate_; }
  const std::vector<systems::Warning>& warnings() const { return warnings_; }

 private:
  struct Entry {
    std::uint64_t index = 0;
    std::array<bool, kFapCount> present{};
    std::array<std::int32_t, kFapCount> q{};
    std::array<int, kSubFieldCount> sub_q{};
    bool viseme_def = false, init_face = false, expression_def = false;
  };
  explicit FbaEncoder(const FbaEncoderOptions& options, FbaFrameRate rate) : options_(options), rate_(rate) {}
  systems::Result<Entry> quantise(const FapFrame& frame, std::uint64_t index);
  bool fits(const Entry& entry) const;
  std::vector<FbaPacket> encode_group();

  FbaEncoderOptions options_;
  FbaFrameRate rate_;
  std::vector<Entry> group_;
  std::uint64_t next_index_ = 0;
  std::optional<std::uint64_t> last_coded_;  // frame index of the last plane written
  std::int64_t last_coded_slot_ = -1;        // coding-rate slot of the last frame kept
  FbaEncoderStats stats_;
  std::vector<systems::Warning> warnings_;
};

// Every packet of `frames`, finish() included.
systems::Result<std::vector<FbaPacket>> encode_all(FbaEncoder& encoder, std::span<const FapFrame> frames);

// A raw stream made of packets: the DecoderSpecificInfo, then each plane, after
// next_start_code() and its start code where it has one, else right after the previous plane,
// then next_start_code() and visual_object_sequence_end_code (decisions F16, F27).
class FbaRawWriter {
 public:
  explicit FbaRawWriter(const FbaEncoder& encoder);
  std::vector<std::uint8_t> append(const FbaPacket& packet);  // the bytes now complete
  std::vector<std::uint8_t> finish();

 private:
  std::vector<std::uint8_t> whole_bytes();
  systems::BitWriter out_;
};

// A whole raw stream, through FbaRawWriter.
systems::Result<std::vector<std::uint8_t>> encode_raw_fba(std::span<const FapFrame> frames, const FbaEncoderOptions& options,
                                                          FbaEncoderStats* stats = nullptr);

}  // namespace m4f::visual::fba
