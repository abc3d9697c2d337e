// Our systems layer against GPAC's own reports, for every scene of the corpus (bifs/face/*,
// bifs/testsuite/*): `MP4Box -info` (mp4info.txt), the IOD and the OD commands of GPAC's BT dump
// (dump.bt), and the DecoderSpecificInfo bytes GPAC extracted (au/scene_track<ID>.info).
// One test walks every scene and prints `corpus systems: N passed, M failed`.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string_view>
#include <sstream>
#include <variant>

#include <fmt/format.h>

#include "systems/demux/demuxer.hpp"
#include "systems/demux/report.hpp"
#include "systems/od/bifs_config.hpp"
#include "tests/integration/gpac_reports.hpp"
#include "tests/support/corpus.hpp"

namespace m4f::test {
namespace {

namespace fs = std::filesystem;
namespace sys = m4f::systems;
namespace od = m4f::systems::od;
using sys::demux::FileReport;
using sys::demux::StreamReport;

// ---- mismatch collection ----

std::string hex_bytes(const std::vector<std::uint8_t>& bytes) {
  constexpr std::size_t kShown = 24;
  std::string out;
  for (std::size_t i = 0; i < std::min(bytes.size(), kShown); ++i) out += fmt::format("{}{:02X}", i == 0 ? "" : " ", bytes[i]);
  if (bytes.size() > kShown) out += fmt::format(" ... ({} bytes)", bytes.size());
  return bytes.empty() ? "(none)" : out;
}

std::string optional_text(const std::optional<std::string>& text) { return text ? fmt::format("\"{}\"", *text) : "(none)"; }

template <class T>
std::string id_list(const std::vector<T>& ids) {
  return fmt::format("[{}]", fmt::join(ids, " "));
}

// What differs in one scene, in the order found; "GPAC" is the expected side.
class Mismatches {
 public:
  void add(std::string what) { items_.push_back(std::move(what)); }
  void number(const std::string& what, std::uint64_t gpac, std::uint64_t ours) {
    if (gpac != ours) add(fmt::format("{}: GPAC {}, ours {}", what, gpac, ours));
  }
  void code(const std::string& what, std::uint64_t gpac, std::uint64_t ours) {
    if (gpac != ours) add(fmt::format("{}: GPAC {:#04x}, ours {:#04x}", what, gpac, ours));
  }
  void flag(const std::string& what, bool gpac, bool ours) {
    if (gpac != ours) add(fmt::format("{}: GPAC {}, ours {}", what, gpac, ours));
  }
  void text(const std::string& what, const std::string& gpac, const std::string& ours) {
    if (gpac != ours) add(fmt::format("{}: GPAC {}, ours {}", what, gpac, ours));
  }
  void bytes(const std::string& what, const std::vector<std::uint8_t>& gpac, const std::vector<std::uint8_t>& ours) {
    if (gpac != ours) add(fmt::format("{}: GPAC {}, ours {}", what, hex_bytes(gpac), hex_bytes(ours)));
  }
  const std::vector<std::string>& items() const { return items_; }

 private:
  std::vector<std::string> items_;
};

// ---- corpus files ----

std::optional<std::string> read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// bifs/face/* and bifs/testsuite/* (without the media folder), each group sorted.
std::vector<fs::path> scene_folders(const fs::path& root) {
  std::vector<fs::path> scenes;
  for (const char* group : {"face", "testsuite"}) {
    std::vector<fs::path> folders;
    const fs::path dir = root / "bifs" / group;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.is_directory() && entry.path().filename() != "auxiliary_files") folders.push_back(entry.path());
    }
    std::sort(folders.begin(), folders.end());
    scenes.insert(scenes.end(), folders.begin(), folders.end());
  }
  return scenes;
}

std::size_t manifest_rows(const fs::path& root) {
  const auto text = read_file(root / "bifs" / "manifest.csv");
  if (!text) return 0;
  std::istringstream lines(*text);
  std::size_t rows = 0;
  for (std::string line; std::getline(lines, line);) rows += line.empty() ? 0 : 1;
  return rows > 0 ? rows - 1 : 0;  // the header
}

const StreamReport* stream_with_track_id(const FileReport& report, std::uint32_t track_id) {
  for (const auto& stream : report.streams) {
    if (stream.track_id == track_id) return &stream;
  }
  return nullptr;
}

const StreamReport* stream_with_es_id(const FileReport& report, std::uint32_t es_id) {
  for (const auto& stream : report.streams) {
    if (stream.es_id == es_id) return &stream;
  }
  return nullptr;
}

// ---- mp4info.txt ----

void compare_mp4info(const Mp4Info& info, const FileReport& report, const sys::mp4::Movie& movie, Mismatches& m) {
  m.number("mp4info track count", info.track_count, movie.tracks.size());
  m.number("mp4info track blocks (parser check)", info.tracks.size(), info.track_count);
  for (const auto& track : info.tracks) {
    const std::string where = fmt::format("mp4info track {} (ID {})", track.number, track.track_id);
    if (track.number == 0 || track.number > movie.tracks.size()) {
      m.add(where + ": we have no track at that position");
    } else {
      m.number(where + " track ID at that position", track.track_id, movie.tracks[track.number - 1].track_id);
    }
    const StreamReport* stream = stream_with_track_id(report, track.track_id);
    if (stream == nullptr) {
      m.add(where + ": we have no track with that ID");
      continue;
    }
    const od::DecoderConfig& config = stream->esd.decoder_config;
    m.number(where + " TimeScale", track.timescale, stream->timescale);
    if (track.sample_count) m.number(where + " Media Samples", *track.sample_count, stream->sample_count);
    m.text(where + " Media Type handler", track.handler, sys::fourcc_to_string(stream->handler_type));
    m.text(where + " Media Type sample entry", track.sample_entry, sys::fourcc_to_string(stream->sample_entry));
    if (track.object_type_indication) {
      m.code(where + " MPEG-4 Config ObjectTypeIndication", *track.object_type_indication, config.object_type_indication);
    }
    if (track.stream_type_name) {
      const auto stream_type = stream_type_from_gpac_name(*track.stream_type_name);
      if (!stream_type) m.add(fmt::format("{}: unknown GPAC stream type name \"{}\"", where, *track.stream_type_name));
      else m.number(fmt::format("{} MPEG-4 Config {} Stream streamType", where, *track.stream_type_name), *stream_type, config.stream_type);
    }
    m.flag(where + " Track is present in Root OD", track.in_root_od, stream->in_root_od);
  }
  m.flag("mp4info File has root IOD", info.has_root_iod, report.iod.has_value());
  if (!report.iod) return;
  const od::ProfileLevels levels = report.iod->profile_levels.value_or(od::ProfileLevels{});
  if (info.scene_pl) m.code("mp4info Scene PL", *info.scene_pl, levels.scene);
  if (info.graphics_pl) m.code("mp4info Graphics PL", *info.graphics_pl, levels.graphics);
  if (info.od_pl) m.code("mp4info OD PL", *info.od_pl, levels.od);
  if (info.visual_pl) m.code("mp4info Visual PL", *info.visual_pl, levels.visual);
  if (info.audio_pl) m.code("mp4info Audio PL", *info.audio_pl, levels.audio);
}

// ---- dump.bt descriptors ----

void compare_bifs_config(const std::string& where, const GpacBifsConfig& gpac, const od::BifsConfig& ours, Mismatches& m) {
  m.number(where + " version (BIFSConfig 1, BIFSv2Config 2)", gpac.version, ours.version);
  m.flag(where + " use3DMeshCoding", gpac.use_3d_mesh_coding, ours.use_3d_mesh_coding);
  m.flag(where + " usePredictiveMFField", gpac.use_predictive_mf_field, ours.use_predictive_mf_field);
  m.number(where + " nodeIDbits", gpac.node_id_bits, ours.node_id_bits);
  m.number(where + " routeIDbits", gpac.route_id_bits, ours.route_id_bits);
  m.number(where + " protoIDbits", gpac.proto_id_bits, ours.proto_id_bits);
  m.flag(where + " isCommandStream", gpac.is_command_stream, ours.is_command_stream);
  m.flag(where + " pixelMetric", gpac.pixel_metric, ours.pixel_metric);
  m.number(where + " pixelWidth", gpac.pixel_width, ours.has_size ? ours.pixel_width : 0);
  m.number(where + " pixelHeight", gpac.pixel_height, ours.has_size ? ours.pixel_height : 0);
}

void compare_decoder_specific_info(const std::string& where, const std::optional<GpacDecoderSpecificInfo>& gpac,
                                   const od::DecoderConfig& config, Mismatches& m) {
  const auto& ours = config.decoder_specific_info;
  // GPAC prints no decSpecificInfo for empty bytes.
  if (!gpac) {
    if (ours && !ours->empty()) m.add(fmt::format("{}: GPAC none, ours {}", where, hex_bytes(*ours)));
    return;
  }
  if (!ours) {
    m.add(fmt::format("{}: GPAC {}, ours none", where, gpac->name));
    return;
  }
  switch (gpac->kind) {
    case GpacDecoderSpecificInfo::Kind::Bytes:
      m.bytes(where + " info", gpac->bytes, *ours);
      break;
    case GpacDecoderSpecificInfo::Kind::Bifs: {
      sys::ParseContext context;
      const auto bifs = od::parse_bifs_config(*ours, config.object_type_indication, context);
      if (!bifs) m.add(fmt::format("{} {}: ours does not parse: {}", where, gpac->name, bifs.error().describe()));
      else compare_bifs_config(fmt::format("{} {}", where, gpac->name), gpac->bifs, *bifs, m);
      break;
    }
    case GpacDecoderSpecificInfo::Kind::UiConfig: {
      // UIConfig: deviceNameLength (8 bits), deviceName, then device data (14496-1 §9.3.5.6).
      const std::size_t length = ours->empty() ? 0 : (*ours)[0];
      if (ours->empty() || 1 + length > ours->size()) {
        m.add(fmt::format("{} UIConfig: ours too short: {}", where, hex_bytes(*ours)));
      } else {
        m.text(where + " UIConfig deviceName", gpac->device_name, std::string(ours->begin() + 1, ours->begin() + 1 + std::ptrdiff_t(length)));
      }
      break;
    }
    case GpacDecoderSpecificInfo::Kind::Other:
      break;  // a configuration GPAC decodes and we do not check (TextConfig and the like)
  }
}

void compare_sl_config(const std::string& where, const GpacSlConfig& gpac, const od::SlConfig& ours, Mismatches& m) {
  if (gpac.predefined) {
    m.number(where + " predefined", *gpac.predefined, ours.predefined);
    return;
  }
  m.number(where + " predefined", 0, ours.predefined);
  m.flag(where + " useAccessUnitStartFlag", gpac.use_access_unit_start, ours.use_access_unit_start);
  m.flag(where + " useAccessUnitEndFlag", gpac.use_access_unit_end, ours.use_access_unit_end);
  m.flag(where + " useRandomAccessPointFlag", gpac.use_random_access_point, ours.use_random_access_point);
  m.flag(where + " usePaddingFlag", gpac.use_padding, ours.use_padding);
  m.flag(where + " useTimeStampsFlag", gpac.use_timestamps, ours.use_timestamps);
  m.flag(where + " useIdleFlag", gpac.use_idle, ours.use_idle);
  m.flag(where + " durationFlag", gpac.duration_flag, ours.duration_flag);
  m.number(where + " timeStampResolution", gpac.timestamp_resolution, ours.timestamp_resolution);
  m.number(where + " OCRResolution", gpac.ocr_resolution, ours.ocr_resolution);
  m.number(where + " timeStampLength", gpac.timestamp_length, ours.timestamp_length);
  m.number(where + " OCRLength", gpac.ocr_length, ours.ocr_length);
  m.number(where + " AU_Length", gpac.au_length, ours.au_length);
  m.number(where + " instantBitrateLength", gpac.instant_bitrate_length, ours.instant_bitrate_length);
  m.number(where + " degradationPriorityLength", gpac.degradation_priority_length, ours.degradation_priority_length);
  m.number(where + " AU_SeqNumLength", gpac.au_seq_num_length, ours.au_seq_num_length);
  m.number(where + " packetSeqNumLength", gpac.packet_seq_num_length, ours.packet_seq_num_length);
}

void compare_es_descriptor(const GpacEsDescriptor& gpac, const od::EsDescriptor& ours, Mismatches& m) {
  const std::string where = fmt::format("dump.bt line {} ES_Descriptor ES_ID {}", gpac.line, gpac.es_id);
  const od::DecoderConfig& config = ours.decoder_config;
  m.number(where + " ES_ID", gpac.es_id, ours.es_id);
  m.number(where + " streamPriority", gpac.stream_priority, ours.stream_priority);
  m.number(where + " dependsOn_ES_ID", gpac.depends_on_es_id, ours.depends_on_es_id.value_or(0));
  // OCR_ES_ID is not compared: GPAC derives it by rules of its own (systems.md §7).
  m.text(where + " URLstring", optional_text(gpac.url), optional_text(ours.url));
  m.code(where + " objectTypeIndication", gpac.object_type_indication, config.object_type_indication);
  m.number(where + " streamType", gpac.stream_type, config.stream_type);
  m.flag(where + " upStream", gpac.up_stream, config.up_stream);
  m.number(where + " bufferSizeDB", gpac.buffer_size_db, config.buffer_size_db);
  m.number(where + " maxBitrate", gpac.max_bitrate, config.max_bitrate);
  m.number(where + " avgBitrate", gpac.avg_bitrate, config.avg_bitrate);
  compare_decoder_specific_info(where + " decSpecificInfo", gpac.decoder_specific_info, config, m);
  compare_sl_config(where + " slConfigDescr", gpac.sl_config, ours.sl_config, m);
}

void compare_es_descriptors(const std::string& where, const std::vector<GpacEsDescriptor>& gpac,
                            const std::vector<od::EsDescriptor>& ours, Mismatches& m) {
  m.number(where + " ES_Descriptor count", gpac.size(), ours.size());
  for (std::size_t i = 0; i < std::min(gpac.size(), ours.size()); ++i) compare_es_descriptor(gpac[i], ours[i], m);
}

void compare_object_descriptor(const GpacObjectDescriptor& gpac, const od::ObjectDescriptor& ours, Mismatches& m) {
  const std::string where = fmt::format("dump.bt line {} {} {}", gpac.line, gpac.name, gpac.od_id);
  m.number(where + " objectDescriptorID", gpac.od_id, ours.od_id);
  m.text(where + " URLstring", optional_text(gpac.url), optional_text(ours.url));
  if (!gpac.es_id_incs.empty() || !gpac.es_id_refs.empty()) {
    // GPAC left MP4 references unresolved; ours are ES_Descriptors by now: only count them.
    m.number(where + " streams", gpac.es_id_incs.size() + gpac.es_id_refs.size() + gpac.es_descriptors.size(),
             ours.es_descriptors.size());
    return;
  }
  compare_es_descriptors(where, gpac.es_descriptors, ours.es_descriptors, m);
}

void compare_iod(const std::optional<GpacObjectDescriptor>& gpac, const std::optional<od::ObjectDescriptor>& ours, Mismatches& m) {
  if (gpac.has_value() != ours.has_value()) {
    m.add(fmt::format("dump.bt IOD: GPAC {}, ours {}", gpac ? "present" : "none", ours ? "present" : "none"));
    return;
  }
  if (!gpac) return;
  compare_object_descriptor(*gpac, *ours, m);
  const std::string where = fmt::format("dump.bt line {} {}", gpac->line, gpac->name);
  // Without profile levels (a URL IOD) GPAC holds zeros, which it omits.
  const od::ProfileLevels levels = ours->profile_levels.value_or(od::ProfileLevels{0, 0, 0, 0, 0});
  m.code(where + " ODProfileLevelIndication", gpac->od_pl, levels.od);
  m.code(where + " sceneProfileLevelIndication", gpac->scene_pl, levels.scene);
  m.code(where + " audioProfileLevelIndication", gpac->audio_pl, levels.audio);
  m.code(where + " visualProfileLevelIndication", gpac->visual_pl, levels.visual);
  m.code(where + " graphicsProfileLevelIndication", gpac->graphics_pl, levels.graphics);
  m.flag(where + " includeInlineProfileLevelFlag", gpac->include_inline_profile_level, ours->include_inline_profile_level);
}

// ---- dump.bt OD commands ----

struct OurOdCommand {
  const od::Command* command = nullptr;
  const sys::demux::OdAccessUnitReport* unit = nullptr;
  std::uint64_t dts_ticks = 0;  // in the OD track's media timescale, as GPAC's AT
};

std::vector<OurOdCommand> our_od_commands(const FileReport& report) {
  std::vector<OurOdCommand> out;
  for (const auto& unit : report.od_access_units) {
    const StreamReport* stream = stream_with_es_id(report, unit.es_id);
    const double timescale = stream != nullptr ? stream->timescale : 1000.0;
    const auto ticks = std::uint64_t(std::llround(unit.dts_s * timescale));
    for (const auto& command : unit.commands) out.push_back({&command, &unit, ticks});
  }
  return out;
}

std::string our_command_name(const od::Command& command) {
  if (std::holds_alternative<od::ObjectDescriptorUpdate>(command)) return gpac_command_name(GpacOdCommand::Kind::ObjectDescriptorUpdate);
  if (std::holds_alternative<od::ObjectDescriptorRemove>(command)) return gpac_command_name(GpacOdCommand::Kind::ObjectDescriptorRemove);
  if (std::holds_alternative<od::EsDescriptorUpdate>(command)) return gpac_command_name(GpacOdCommand::Kind::EsDescriptorUpdate);
  if (std::holds_alternative<od::EsDescriptorRemove>(command)) return gpac_command_name(GpacOdCommand::Kind::EsDescriptorRemove);
  return gpac_command_name(GpacOdCommand::Kind::Other);
}

void compare_od_command(const GpacOdCommand& gpac, const OurOdCommand& ours, Mismatches& m) {
  const std::string where = fmt::format("dump.bt line {} {} (AT {})", gpac.line, gpac_command_name(gpac.kind), gpac.time);
  m.number(where + " AT (DTS in OD-track ticks)", gpac.time, ours.dts_ticks);
  m.flag(where + " RAP", gpac.random_access, ours.unit->random_access_point);
  if (gpac.stream_es_id) m.number(where + " IN (OD stream ES_ID)", *gpac.stream_es_id, ours.unit->es_id);
  const std::string name = our_command_name(*ours.command);
  if (name != gpac_command_name(gpac.kind)) {
    m.text(where + " command", gpac_command_name(gpac.kind), name);
    return;
  }
  if (const auto* update = std::get_if<od::ObjectDescriptorUpdate>(ours.command)) {
    m.number(where + " descriptor count", gpac.descriptors.size(), update->descriptors.size());
    for (std::size_t i = 0; i < std::min(gpac.descriptors.size(), update->descriptors.size()); ++i) {
      compare_object_descriptor(gpac.descriptors[i], update->descriptors[i], m);
    }
  } else if (const auto* remove = std::get_if<od::ObjectDescriptorRemove>(ours.command)) {
    m.text(where + " OD IDs", id_list(gpac.ids), id_list(remove->od_ids));
  } else if (const auto* es_update = std::get_if<od::EsDescriptorUpdate>(ours.command)) {
    m.number(where + " OD ID", gpac.od_id, es_update->od_id);
    if (!es_update->es_id_refs.empty()) m.add(where + ": ours still holds ES_ID_Refs");
    compare_es_descriptors(where, gpac.es_descriptors, es_update->descriptors, m);
  } else if (const auto* es_remove = std::get_if<od::EsDescriptorRemove>(ours.command)) {
    m.number(where + " OD ID", gpac.od_id, es_remove->od_id);
    m.flag(where + " by reference (unresolved)", false, es_remove->by_reference);
    m.text(where + " ES_IDs", id_list(gpac.ids), id_list(es_remove->es_ids));
  }
}

void compare_od_commands(const std::vector<GpacOdCommand>& gpac, const FileReport& report, Mismatches& m) {
  // One OD stream per file in practice: GPAC's blocks of one stream come in DTS order, as our AUs.
  std::vector<GpacOdCommand> expected = gpac;
  std::stable_sort(expected.begin(), expected.end(), [](const GpacOdCommand& a, const GpacOdCommand& b) {
    return a.stream_es_id.value_or(0) < b.stream_es_id.value_or(0);
  });
  const std::vector<OurOdCommand> ours = our_od_commands(report);
  m.number("dump.bt OD command count", expected.size(), ours.size());
  for (std::size_t i = 0; i < std::min(expected.size(), ours.size()); ++i) compare_od_command(expected[i], ours[i], m);
}

// ---- au/scene_track<ID>.info ----

void compare_info_files(const fs::path& au_dir, const FileReport& report, Mismatches& m) {
  if (!fs::is_directory(au_dir)) return;
  constexpr std::string_view kPrefix = "scene_track", kSuffix = ".info";
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(au_dir)) {
    const std::string name = entry.path().filename().string();
    if (name.starts_with(kPrefix) && name.ends_with(kSuffix)) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& path : files) {
    const std::string name = path.filename().string();
    const std::string id_text = name.substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
    const std::uint32_t track_id = std::uint32_t(std::strtoul(id_text.c_str(), nullptr, 10));
    const StreamReport* stream = stream_with_track_id(report, track_id);
    if (stream == nullptr) {
      m.add(fmt::format("au/{}: we have no track {}", name, track_id));
      continue;
    }
    const auto text = read_file(path);
    const std::vector<std::uint8_t> expected = text ? std::vector<std::uint8_t>(text->begin(), text->end()) : std::vector<std::uint8_t>{};
    m.bytes(fmt::format("au/{} DecoderSpecificInfo of track {}", name, track_id), expected,
            stream->esd.decoder_config.decoder_specific_info.value_or(std::vector<std::uint8_t>{}));
  }
}

// ---- one scene ----

void check_scene(const fs::path& folder, Mismatches& m) {
  auto demuxer = sys::demux::Demuxer::open_file((folder / "scene.mp4").string());
  if (!demuxer) {
    m.add("scene.mp4 does not open: " + demuxer.error().describe());
    return;
  }
  sys::ParseContext context;
  auto report = sys::demux::build_report(*demuxer, context);
  if (!report) {
    m.add("build_report fails: " + report.error().describe());
    return;
  }
  for (const auto& unit : report->od_access_units) {
    if (!unit.error.empty()) m.add(fmt::format("OD AU {} of ES {}: {}", unit.index + 1, unit.es_id, unit.error));
  }

  if (const auto text = read_file(folder / "mp4info.txt"); !text) {
    m.add("mp4info.txt is missing");
  } else if (const auto info = parse_mp4info(*text); !info) {
    m.add("mp4info.txt does not parse: " + info.error().describe());
  } else {
    compare_mp4info(*info, *report, demuxer->movie(), m);
  }

  if (const auto text = read_file(folder / "dump.bt"); !text) {
    m.add("dump.bt is missing");
  } else if (const auto dump = parse_bt_dump(*text); !dump) {
    m.add("dump.bt does not parse: " + dump.error().describe());
  } else {
    compare_iod(dump->iod, demuxer->initial_object_descriptor(), m);
    compare_od_commands(dump->od_commands, *report, m);
  }

  compare_info_files(folder / "au", *report, m);
}

TEST(CorpusSystems, EveryScene) {
  M4F_REQUIRE_CORPUS(root);
  const std::vector<fs::path> scenes = scene_folders(root);
  EXPECT_EQ(scenes.size(), manifest_rows(root)) << "scene folders against the rows of bifs/manifest.csv";
  // M4FACE_CORPUS_VERBOSE=1 lists every mismatch, not only the first of each scene.
  const bool verbose = std::getenv("M4FACE_CORPUS_VERBOSE") != nullptr;
  std::size_t passed = 0;
  std::string failures;
  for (const auto& folder : scenes) {
    Mismatches mismatches;
    check_scene(folder, mismatches);
    const auto& items = mismatches.items();
    if (items.empty()) {
      ++passed;
      continue;
    }
    const std::string name = folder.parent_path().filename().string() + "/" + folder.filename().string();
    failures += fmt::format("  {}: {}", name, items.front());
    if (items.size() > 1) failures += fmt::format(" (+{} more)", items.size() - 1);
    failures += "\n";
    if (verbose) {
      for (const auto& item : items) std::cerr << name << ": " << item << "\n";
    }
  }
  const std::size_t failed = scenes.size() - passed;
  std::cout << fmt::format("corpus systems: {} passed, {} failed", passed, failed) << std::endl;
  EXPECT_EQ(failed, 0u) << "scenes that differ from GPAC's reports (first mismatch of each):\n" << failures;
}

}  // namespace
}  // namespace m4f::test
