// Object descriptor framework of ISO/IEC 14496-1 clause 7.2.6 (descriptors) and, for MP4 files,
// ISO/IEC 14496-14 clause 3.1.2 (MP4_IOD, MP4_OD, ES_ID_Inc, ES_ID_Ref).
// Layouts follow ../shared/spec/systems.md §1-§2 [high]: GPAC's odf code and mp4v2 agree.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "systems/core/bit_reader.hpp"
#include "systems/core/bit_writer.hpp"
#include "systems/core/parse_context.hpp"
#include "systems/core/result.hpp"

namespace m4f::systems::od {

// Descriptor tags (14496-1 Table 1; 14496-14 for the MP4-only ones).
enum Tag : std::uint8_t {
  kObjectDescriptorTag = 0x01,
  kInitialObjectDescriptorTag = 0x02,
  kEsDescriptorTag = 0x03,
  kDecoderConfigDescriptorTag = 0x04,
  kDecoderSpecificInfoTag = 0x05,
  kSlConfigDescriptorTag = 0x06,
  kIpmpDescriptorPointerTag = 0x0A,
  kIpmpDescriptorTag = 0x0B,
  kEsIdIncTag = 0x0E,
  kEsIdRefTag = 0x0F,
  kMp4IodTag = 0x10,
  kMp4OdTag = 0x11,
  kProfileLevelIndicationIndexTag = 0x14,
  kLanguageDescriptorTag = 0x43,
  kSegmentDescriptorTag = 0x4B,
  kFirstOciTag = 0x40,
  kLastOciTag = 0x5F,
};

const char* descriptor_tag_name(std::uint8_t tag);

// A descriptor we keep as bytes: unknown tags, OCI, IPMP pointers, QoS and the like.
struct RawDescriptor {
  std::uint8_t tag = 0;
  std::vector<std::uint8_t> payload;
  bool operator==(const RawDescriptor&) const = default;
};

// LanguageDescriptor, an OCI descriptor (14496-1 §7.2.6, OCI descriptors; tag 0x43 of Table 1):
// languageCode : 24, three ISO 639-2 letters [medium: GPAC's odf_code.c gf_odf_read_lang].
struct LanguageDescriptor {
  std::uint32_t code = 0;
  std::string letters() const;  // the three bytes as text, up to the first NUL
  bool operator==(const LanguageDescriptor&) const = default;
};

// SegmentDescriptor, an OCI descriptor (14496-1 §7.2.6, OCI descriptors; tag 0x4B of Table 1), the
// segments MediaControl plays: startTime, duration : double(64) seconds; segmentNameLength : 8;
// segmentName [medium: GPAC's odf_code.c gf_odf_read_segment].
struct SegmentDescriptor {
  double start_time = 0;
  double duration = 0;
  std::string name;
  bool operator==(const SegmentDescriptor&) const = default;
};

// The OCI descriptors of an OD (tags 0x40-0x5F); those not decoded stay raw.
using OciDescriptor = std::variant<LanguageDescriptor, SegmentDescriptor, RawDescriptor>;

// 14496-1 §7.3.2.3; predefined tables of systems.md §2.5.
struct SlConfig {
  std::uint8_t predefined = 2;
  bool use_access_unit_start = false;
  bool use_access_unit_end = false;
  bool use_random_access_point = false;
  bool has_random_access_units_only = false;
  bool use_padding = false;
  bool use_timestamps = true;
  bool use_idle = false;
  bool duration_flag = false;
  std::uint32_t timestamp_resolution = 0;
  std::uint32_t ocr_resolution = 0;
  std::uint8_t timestamp_length = 0;
  std::uint8_t ocr_length = 0;
  std::uint8_t au_length = 0;
  std::uint8_t instant_bitrate_length = 0;
  std::uint8_t degradation_priority_length = 0;
  std::uint8_t au_seq_num_length = 0;
  std::uint8_t packet_seq_num_length = 0;
  std::uint32_t time_scale = 0;
  std::uint16_t access_unit_duration = 0;
  std::uint16_t composition_unit_duration = 0;
  std::uint64_t start_decoding_timestamp = 0;
  std::uint64_t start_composition_timestamp = 0;
  bool has_start_timestamps = false;  // present in the bytes (useTimeStamps == 0)
  bool operator==(const SlConfig&) const = default;

  // The values a predefined code stands for (14496-1 Table 13; systems.md §2.5).
  static SlConfig from_predefined(std::uint8_t predefined);
};

struct DecoderConfig {
  std::uint8_t object_type_indication = 0xFF;
  std::uint8_t stream_type = 0;
  bool up_stream = false;
  std::uint32_t buffer_size_db = 0;
  std::uint32_t max_bitrate = 0;
  std::uint32_t avg_bitrate = 0;
  std::optional<std::vector<std::uint8_t>> decoder_specific_info;
  std::uint64_t decoder_specific_info_bit_offset = 0;  // where it was read; not part of the value
  std::vector<RawDescriptor> extensions;  // ProfileLevelIndicationIndex and others
  bool operator==(const DecoderConfig& other) const;
};

struct EsDescriptor {
  std::uint16_t es_id = 0;
  std::uint8_t stream_priority = 0;
  std::optional<std::uint16_t> depends_on_es_id;
  std::optional<std::string> url;
  std::optional<std::uint16_t> ocr_es_id;
  DecoderConfig decoder_config;
  SlConfig sl_config;
  std::optional<LanguageDescriptor> language;  // the first one; a second stays in `extensions`
  std::vector<RawDescriptor> extensions;  // IPI, IPMP pointers, QoS, registration…
  bool operator==(const EsDescriptor&) const = default;
};

struct ProfileLevels {
  std::uint8_t od = 0xFF;
  std::uint8_t scene = 0xFF;
  std::uint8_t audio = 0xFF;
  std::uint8_t visual = 0xFF;
  std::uint8_t graphics = 0xFF;
  bool operator==(const ProfileLevels&) const = default;
};

// ObjectDescriptor, InitialObjectDescriptor and their MP4 forms share one structure; `tag` says
// which it was. ES streams are named by full ES_Descriptors (OD/IOD), by track ID (ES_ID_Inc in
// MP4_IOD) or by 1-based mpod reference index (ES_ID_Ref in MP4_OD).
struct ObjectDescriptor {
  std::uint8_t tag = kObjectDescriptorTag;
  std::uint16_t od_id = 0;
  std::optional<std::string> url;
  bool include_inline_profile_level = false;     // IOD only
  std::optional<ProfileLevels> profile_levels;  // IOD only, absent with a URL
  std::vector<EsDescriptor> es_descriptors;
  std::vector<std::uint32_t> es_id_incs;
  std::vector<std::uint16_t> es_id_refs;
  std::vector<OciDescriptor> oci_descriptors;
  std::vector<RawDescriptor> extensions;
  bool operator==(const ObjectDescriptor&) const = default;

  bool is_initial() const { return tag == kInitialObjectDescriptorTag || tag == kMp4IodTag; }
};

// The SL length fields have ranges (systems.md §2.5); returns the first one out of range, with
// its bit position from timeStampLength.
struct SlLengthProblem {
  unsigned bit_position;
  std::string message;
};
std::optional<SlLengthProblem> sl_length_problem(const SlConfig& config);

// Expandable size (14496-1 §8.3.3): 1 to 4 bytes of 7 bits each.
struct DescriptorHeader {
  std::uint8_t tag = 0;
  std::uint32_t size = 0;
  std::uint64_t start_bit_offset = 0;    // position of the tag
  std::uint64_t payload_bit_offset = 0;  // position of the payload
};

Result<DescriptorHeader> read_descriptor_header(BitReader& reader, ParseContext& context);

// Read one descriptor at the reader's position; its size must fit in what the reader has left.
Result<ObjectDescriptor> read_object_descriptor(BitReader& reader, ParseContext& context);
Result<EsDescriptor> read_es_descriptor(BitReader& reader, ParseContext& context);

// Convenience: one descriptor occupying a whole buffer (the payload of iods, esds…).
Result<ObjectDescriptor> parse_object_descriptor(std::span<const std::uint8_t> bytes, ParseContext& context,
                                                 std::uint64_t base_bit_offset = 0);
Result<EsDescriptor> parse_es_descriptor(std::span<const std::uint8_t> bytes, ParseContext& context,
                                         std::uint64_t base_bit_offset = 0);

// Writers, shortest size form; the inverse of the readers.
void write_descriptor_header(BitWriter& writer, std::uint8_t tag, std::uint32_t size);
void write_object_descriptor(BitWriter& writer, const ObjectDescriptor& descriptor);
void write_es_descriptor(BitWriter& writer, const EsDescriptor& descriptor);
void write_sl_config(BitWriter& writer, const SlConfig& config);
std::vector<std::uint8_t> encode_object_descriptor(const ObjectDescriptor& descriptor);
std::vector<std::uint8_t> encode_es_descriptor(const EsDescriptor& descriptor);

}  // namespace m4f::systems::od
