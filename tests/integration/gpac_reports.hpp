// Readers for what GPAC says about an MP4 file, to check our systems layer against it:
// `MP4Box -info` (mp4info.txt) and the object-descriptor parts of GPAC's BT dump (dump.bt): the
// IOD at the top and the OD commands of the `AT` blocks. BIFS commands and scene text are skipped.
//
// GPAC's BT dump omits every integer field equal to 0 and every boolean equal to false
// (odf_dump.c DumpInt/DumpBool); the structures below hold those defaults for omitted fields.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "systems/core/result.hpp"

namespace m4f::test {

// ---- MP4Box -info ------------------------------------------------------------------------------

struct Mp4InfoTrack {
  unsigned number = 0;  // k of "# Track k Info": the position in the file, from 1
  std::uint32_t track_id = 0;
  std::uint32_t timescale = 0;
  std::optional<std::uint32_t> sample_count;
  std::string handler;       // "sdsm" of "Media Type: sdsm:mp4s"
  std::string sample_entry;  // "mp4s"
  // From "MPEG-4 Config: <name> Stream - ObjectTypeIndication 0xNN", when printed.
  std::optional<std::string> stream_type_name;
  std::optional<std::uint8_t> object_type_indication;
  bool in_root_od = false;
};

struct Mp4Info {
  unsigned track_count = 0;
  bool has_root_iod = false;
  // Printed only with a root IOD.
  std::optional<std::uint8_t> scene_pl, graphics_pl, od_pl, visual_pl, audio_pl;
  std::vector<Mp4InfoTrack> tracks;
};

systems::Result<Mp4Info> parse_mp4info(std::string_view text);

// The streamType of GPAC's stream type names ("SceneDescription" is 3), nullopt when unknown.
std::optional<std::uint8_t> stream_type_from_gpac_name(std::string_view name);

// ---- BT dump: tokens -----------------------------------------------------------------------------

struct BtToken {
  enum class Kind { Word, String, OpenBrace, CloseBrace, OpenBracket, CloseBracket };
  Kind kind = Kind::Word;
  std::string text;  // a String without its quotes
  unsigned line = 0;    // from 1
  unsigned column = 0;  // from 0
};

// Words, quoted strings (which may span lines; `\"` inside is a quote, as GPAC writes MFString
// items) and the four brackets. Nothing else is special: `#` is not a comment in GPAC's output.
std::vector<BtToken> tokenize_bt(std::string_view text);

// ---- BT dump: object descriptors -----------------------------------------------------------------

struct GpacBifsConfig {
  unsigned version = 1;  // "BIFSConfig" 1, "BIFSv2Config" 2 (GPAC names it by the OTI)
  bool use_3d_mesh_coding = false;
  bool use_predictive_mf_field = false;
  unsigned node_id_bits = 0;
  unsigned route_id_bits = 0;
  unsigned proto_id_bits = 0;
  bool is_command_stream = false;
  bool pixel_metric = false;
  unsigned pixel_width = 0;  // 0 also when the config has no size
  unsigned pixel_height = 0;
};

struct GpacDecoderSpecificInfo {
  enum class Kind { Bytes, Bifs, UiConfig, Other };
  Kind kind = Kind::Bytes;
  std::vector<std::uint8_t> bytes;  // Bytes: `DecoderSpecificInfo { info %01%64... }`
  GpacBifsConfig bifs;              // Bifs
  std::string device_name;          // UiConfig
  std::string name;                 // the descriptor name GPAC printed
};

struct GpacSlConfig {
  std::optional<unsigned> predefined;  // printed instead of the fields when nonzero
  bool use_access_unit_start = false;
  bool use_access_unit_end = false;
  bool use_random_access_point = false;
  bool use_padding = false;
  bool use_timestamps = false;
  bool use_idle = false;
  bool duration_flag = false;
  std::uint32_t timestamp_resolution = 0;
  std::uint32_t ocr_resolution = 0;
  unsigned timestamp_length = 0;
  unsigned ocr_length = 0;
  unsigned au_length = 0;
  unsigned instant_bitrate_length = 0;
  unsigned degradation_priority_length = 0;
  unsigned au_seq_num_length = 0;
  unsigned packet_seq_num_length = 0;
};

struct GpacEsDescriptor {
  unsigned line = 0;
  std::uint16_t es_id = 0;
  unsigned stream_priority = 0;
  std::uint16_t depends_on_es_id = 0;  // 0: none
  std::uint16_t ocr_es_id = 0;         // 0: none
  std::optional<std::string> url;
  std::uint8_t object_type_indication = 0;
  std::uint8_t stream_type = 0;
  bool up_stream = false;
  std::uint32_t buffer_size_db = 0;
  std::uint32_t max_bitrate = 0;
  std::uint32_t avg_bitrate = 0;
  std::optional<GpacDecoderSpecificInfo> decoder_specific_info;  // absent also for empty bytes
  GpacSlConfig sl_config;
};

// InitialObjectDescriptor, ObjectDescriptor and MP4ObjectDescriptor (which GPAC prints when it
// left an OD in its MP4 form, for example one with a URL only).
struct GpacObjectDescriptor {
  unsigned line = 0;
  std::string name;
  std::uint16_t od_id = 0;
  std::optional<std::string> url;
  bool include_inline_profile_level = false;
  std::uint8_t od_pl = 0, scene_pl = 0, audio_pl = 0, visual_pl = 0, graphics_pl = 0;  // IOD only
  std::vector<GpacEsDescriptor> es_descriptors;
  std::vector<std::uint32_t> es_id_incs;  // MP4 forms, `esDescrInc [ ES_ID_Inc { trackID n } ]`
  std::vector<std::uint32_t> es_id_refs;  // `esDescrRef [ ES_ID_Ref { trackRef n } ]`
};

struct GpacOdCommand {
  enum class Kind { ObjectDescriptorUpdate, ObjectDescriptorRemove, EsDescriptorUpdate, EsDescriptorRemove, Other };
  Kind kind = Kind::Other;
  unsigned line = 0;
  // Of the enclosing `[RAP] AT <time> [IN <es_id>] {`: GPAC prints the AU's DTS in the ticks of
  // its stream's media timescale (loader_isom.c, scene_dump.c), not milliseconds; IN only when the
  // file has several OD streams.
  std::uint64_t time = 0;
  std::optional<std::uint32_t> stream_es_id;
  bool random_access = false;
  std::uint16_t od_id = 0;                         // EsDescriptorUpdate, EsDescriptorRemove
  std::vector<GpacObjectDescriptor> descriptors;   // ObjectDescriptorUpdate
  std::vector<GpacEsDescriptor> es_descriptors;    // EsDescriptorUpdate
  std::vector<std::uint16_t> ids;                  // OD IDs (remove OD) or ES_IDs (remove ESD)
  std::string other_name;                          // Other: what GPAC printed
};

const char* gpac_command_name(GpacOdCommand::Kind kind);

struct GpacBtDump {
  std::optional<GpacObjectDescriptor> iod;
  std::vector<GpacOdCommand> od_commands;  // in the order of the file
};

// The IOD (the first descriptor of the file, before any AT block) and every OD command of the AT
// blocks. An AT block starts at a line beginning with `AT` or `RAP AT`; it ends at its closing
// brace or, where GPAC forgot that brace (it does after a first AU that is not the scene's), at
// the next block.
systems::Result<GpacBtDump> parse_bt_dump(std::string_view text);

// `%01%64%FF` into bytes; nullopt when the text is not of that form.
std::optional<std::vector<std::uint8_t>> decode_percent_hex(std::string_view text);

}  // namespace m4f::test
