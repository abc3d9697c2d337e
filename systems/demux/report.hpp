// Everything the systems layer says about a file, gathered for `m4face info` and for tools that
// embed the library: the IOD, each elementary stream with its decoded configuration, and the
// decoded OD commands of every OD access unit.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "systems/demux/demuxer.hpp"
#include "systems/od/decoder_specific_info.hpp"

namespace m4f::systems::demux {

struct StreamReport {
  std::uint32_t es_id = 0;
  std::uint32_t track_id = 0;
  std::uint32_t handler_type = 0;
  std::uint32_t sample_entry = 0;
  od::EsDescriptor esd;           // rebuilt for a terminal (demux::rebuild_es_descriptor)
  od::SlConfig stored_sl_config;  // as the esds holds it (predefined 2 in MP4 files)
  bool has_esd = false;
  bool in_root_od = false;
  std::optional<od::DecodedInfo> decoded_info;  // decoder_specific_info, when we know its syntax
  std::string decoded_info_error;               // set when the syntax is known and the bytes are wrong
  std::uint32_t sample_count = 0;
  std::uint32_t sync_sample_count = 0;
  std::uint64_t total_bytes = 0;
  std::uint32_t max_sample_bytes = 0;
  std::uint32_t timescale = 0;
  double duration_s = 0;   // sum of sample durations
  double bitrate_bps = 0;  // total_bytes * 8 / duration_s, 0 when the duration is 0
  const mp4::Track* track = nullptr;
};

struct OdAccessUnitReport {
  std::uint32_t es_id = 0;
  std::uint32_t index = 0;
  double dts_s = 0;
  double cts_s = 0;
  bool random_access_point = false;
  std::vector<od::Command> commands;  // MP4 references resolved into ES_Descriptors
  std::string error;                  // the AU did not decode; commands holds nothing then
};

struct FileReport {
  std::string path;
  std::uint64_t file_size = 0;
  std::optional<od::ObjectDescriptor> iod;  // as stored (MP4_IOD with ES_ID_Inc)
  std::vector<StreamReport> streams;
  std::vector<OdAccessUnitReport> od_access_units;
  std::vector<Warning> warnings;
};

// Reads every OD access unit (they are small) and sums every sample table; sample data of other
// streams is not read.
Result<FileReport> build_report(const Demuxer& demuxer, ParseContext& context);

}  // namespace m4f::systems::demux
