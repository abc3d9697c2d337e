// Constants and alphabets of the FBA object bitstream, frame-based mode (ISO/IEC 14496-2, the
// FBA object clauses; the text was not available). Source: ../shared/spec/fba-bitstream.md
// §2–§8, data/start_codes.csv, data/viseme_expression_coding.csv. Start codes and widths are
// [high]; the choices for [low] facts are decisions F15–F24 in docs/DECISIONS.md.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "visual/fap/fap_frame.hpp"
#include "visual/fap/fap_table.hpp"

namespace m4f::visual::fba {

// Start-code values: the byte after the 0x000001 prefix (fba-bitstream.md §3).
inline constexpr std::uint8_t kVisualObjectSequenceStart = 0xB0;
inline constexpr std::uint8_t kVisualObjectSequenceEnd = 0xB1;
inline constexpr std::uint8_t kUserDataStart = 0xB2;
inline constexpr std::uint8_t kVisualObjectStart = 0xB5;
inline constexpr std::uint8_t kFbaObjectStart = 0xBA;
inline constexpr std::uint8_t kFbaObjectPlaneStart = 0xBB;
// VisageSDK's pre-standard codes 0x00000101 / 0x00000103: read in Permissive mode only.
inline constexpr std::uint8_t kLegacyFbaObjectStart = 0x01;
inline constexpr std::uint8_t kLegacyFbaObjectPlaneStart = 0x03;

inline constexpr unsigned kFbaVisualObjectType = 4;  // 0100, "face" / "FBA"
inline constexpr std::uint8_t kStuffingByte = 0x7F;  // next_start_code() when already aligned

inline constexpr unsigned kMaxFapQuant = 31;
inline constexpr int kRangeDelta = 60;     // new_minmax units (VisageSDK RANGE_DELTA)
inline constexpr unsigned kNewMinmaxBits = 5;
inline constexpr int kMaxNewMinmax = 31;   // so the widest bound is 31·60 = 1860 quantised units
inline constexpr int kGroupCount = 10;

// The four new_minmax lists in the order they are sent (§6).
enum class BoundList : std::uint8_t { IntraMax, IntraMin, InterMax, InterMin };

// roundup_to_multiple_of_60(|bound|), divided by fap_quant when it is not 0 (truncating:
// conflict C7, decision F19). A bound in quantised units gives the largest |q| of that side.
constexpr int alphabet_bound(int bound, unsigned fap_quant) {
  const int magnitude = bound < 0 ? -bound : bound;
  const int rounded = (magnitude + kRangeDelta - 1) / kRangeDelta * kRangeDelta;
  return fap_quant > 0 ? rounded / int(fap_quant) : rounded;
}

// The widest |q| new_minmax allows at this fap_quant.
constexpr int widest_bound(unsigned fap_quant) { return alphabet_bound(kMaxNewMinmax * kRangeDelta, fap_quant); }

// Largest q of viseme_blend and expression_intensity1/2 (§8.1): (63 + fq/2) / fq, or 63.
constexpr int blend_bound(unsigned fap_quant) {
  return fap_quant > 0 ? (kBlendMax + int(fap_quant) / 2) / int(fap_quant) : kBlendMax;
}

// The FAP 1 and FAP 2 sub-fields in the order they are coded (data/viseme_expression_coding.csv):
// viseme_select1, viseme_select2, viseme_blend, expression_select1, expression_intensity1,
// expression_select2, expression_intensity2.
inline constexpr int kSubFieldCount = 7;

// Largest intra value of a sub-field; its inter alphabet of differences is −max..max (§8.1).
constexpr int subfield_max(int field, unsigned fap_quant) {
  if (field <= 1) return kVisemeSelectMax;
  if (field == 3 || field == 5) return kExpressionSelectMax;
  return blend_bound(fap_quant);
}

// The dequantisation step of a low-level FAP, QP · fap_quant; 0 means lossless (value = q).
constexpr std::int64_t fap_step(int fap, unsigned fap_quant) {
  return std::int64_t{fap_info(fap)->quant_step} * fap_quant;
}

struct FbaFrameRate {
  std::uint8_t integer = 25;     // frame_rate
  std::uint8_t sixteenths = 0;   // seconds: the fractional part in 1/16
  bool drop = false;             // frequency_offset: × 1000/1001
  // Computed in floating point (VisageSDK's integer 1000/1001 gives 0).
  double value() const { return (integer + sixteenths / 16.0) * (drop ? 1000.0 / 1001.0 : 1.0); }
  bool operator==(const FbaFrameRate&) const = default;
};

// The representable rate nearest to `rate`; nullopt outside 1/16 .. 255 15/16 per second.
std::optional<FbaFrameRate> nearest_frame_rate(double rate);

struct FbaTimeCode {
  std::uint8_t hours = 0, minutes = 0, seconds = 0;
  bool operator==(const FbaTimeCode&) const = default;
};

// The fields of one fba_object_plane (§4–§6) that the animation stage and tools see.
struct FbaPlaneInfo {
  bool intra = false;
  std::optional<FbaFrameRate> frame_rate;  // sent in this (intra) plane
  std::optional<FbaTimeCode> time_code;    // sent in this (intra) plane
  unsigned skipped_frames = 0;             // number_of_frames_to_skip
  // Those of the last intra plane, which inter planes reuse:
  unsigned fap_quant = 0;
  std::array<FapMaskType, kGroupCount> mask_types{};
  std::array<bool, kFapCount> coded{};     // [fap − 1]
  bool suggested_gender = false;           // advisory only; its mapping is not known
  std::array<bool, 4> new_minmax{};        // lists sent, in BoundList order (intra planes)
  bool start_code = false;                 // the plane began with fba_object_plane_start_code
  std::uint64_t bit_offset = 0;            // where the plane (its start code) begins
  std::uint64_t bits = 0;                  // from its start code to its last bit, before next_start_code()
};

// One decoded time instant.
struct FbaFrame {
  FapFrame faps;        // number: the frame index at the stream's rate, skipped frames counted
  double time = 0;      // seconds
  FbaPlaneInfo plane;
};

}  // namespace m4f::visual::fba
