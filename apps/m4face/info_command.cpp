// m4face info FILE [--json] [--link FACE=ES_ID]: the systems layer of an MP4 file and which Face
// each FBA stream animates (schema: docs/info-json.md).
#include <cstdio>
#include <iostream>

#include <fmt/format.h>

#include "apps/m4face/commands.hpp"
#include "apps/m4face/descriptor_json.hpp"
#include "compositor/player/player.hpp"
#include "systems/demux/report.hpp"

namespace m4f::app {
namespace {

namespace sys = systems;
namespace od = systems::od;
using json = nlohmann::ordered_json;

struct InfoOptions {
  std::string path;
  bool json = false;
  bool strict = false;
  std::vector<std::string> links;
};

// The Face bindings the player makes at time 0, or why there are none.
struct FaceBinding {
  std::vector<std::uint32_t> fba_streams;
  compositor::FaceLinks links;
  std::string error;  // the player did not open (no scene, a bad --link, …)
};

FaceBinding face_binding(const InfoOptions& options) {
  FaceBinding out;
  compositor::PlayerOptions player_options;
  player_options.strictness = options.strict ? sys::Strictness::Strict : sys::Strictness::Normal;
  for (const std::string& text : options.links) {
    auto link = compositor::parse_face_link(text);
    if (!link) {
      out.error = link.error().describe();
      return out;
    }
    player_options.face_links.push_back(std::move(*link));
  }
  auto player = compositor::Player::open(options.path, player_options);
  if (!player) {
    out.error = player.error().describe();
    return out;
  }
  out.fba_streams = (*player)->fba_streams();
  out.links = (*player)->face_links();
  return out;
}

json binding_json(const FaceBinding& binding) {
  json links = json::array();
  for (const auto& link : binding.links.links) {
    links.push_back({{"es_id", link.es_id},
                     {"face", link.face->name().empty() ? json(nullptr) : json(link.face->name())},
                     {"face_node_id", link.face->id() != 0 ? json(link.face->id()) : json(nullptr)},
                     {"reason", compositor::face_link_reason_name(link.reason)},
                     {"why", link.why}});
  }
  return {{"fba_streams", binding.fba_streams},
          {"links", links},
          {"warnings", binding.links.warnings},
          {"error", binding.error.empty() ? json(nullptr) : json(binding.error)}};
}

std::string binding_text(const FaceBinding& binding) {
  if (!binding.error.empty()) return fmt::format("Face binding: not resolved: {}\n", binding.error);
  if (binding.fba_streams.empty()) return "Face binding: no FBA stream\n";
  std::string out;
  for (const auto& link : binding.links.links)
    out += fmt::format("Face binding: ES {} animates Face {} ({}: {})\n", link.es_id, compositor::describe_face(*link.face),
                       compositor::face_link_reason_name(link.reason), link.why);
  for (const auto& warning : binding.links.warnings) out += fmt::format("Face binding: {}\n", warning);
  return out;
}

const char* media_header_name(sys::mp4::MediaHeaderKind kind) {
  switch (kind) {
    case sys::mp4::MediaHeaderKind::Video: return "vmhd";
    case sys::mp4::MediaHeaderKind::Sound: return "smhd";
    case sys::mp4::MediaHeaderKind::Null: return "nmhd";
    case sys::mp4::MediaHeaderKind::Hint: return "hmhd";
    case sys::mp4::MediaHeaderKind::Subtitle: return "sthd";
    case sys::mp4::MediaHeaderKind::Other: return "other";
    case sys::mp4::MediaHeaderKind::None: break;
  }
  return "none";
}

json stream_json(const sys::demux::StreamReport& s) {
  const od::DecoderConfig& dc = s.esd.decoder_config;
  const sys::mp4::Track& track = *s.track;
  json dsi = nullptr;
  if (s.has_esd && dc.decoder_specific_info) {
    if (s.decoded_info) {
      dsi = to_json(*s.decoded_info);
    } else {
      dsi = json::object();
      if (!s.decoded_info_error.empty()) dsi["error"] = s.decoded_info_error;
    }
    dsi["hex"] = hex(*dc.decoder_specific_info);
  }
  json references = json::object();
  for (const auto& ref : track.references) references[sys::fourcc_to_string(ref.type)] = ref.track_ids;
  json edits = json::array();
  for (const auto& edit : track.edits) {
    edits.push_back({{"segment_duration", edit.segment_duration}, {"media_time", edit.media_time},
                     {"rate", edit.rate_integer + edit.rate_fraction / 65536.0}});
  }
  json out{{"es_id", s.es_id},
           {"track_id", s.track_id},
           {"handler", sys::fourcc_to_string(s.handler_type)},
           {"media_header", media_header_name(track.media_header)},
           {"sample_entry", sys::fourcc_to_string(s.sample_entry)},
           {"in_root_od", s.in_root_od},
           {"stream_type", s.has_esd ? json(dc.stream_type) : json(nullptr)},
           {"stream_type_name", s.has_esd ? json(od::stream_type_name(dc.stream_type)) : json(nullptr)},
           {"object_type_indication", s.has_esd ? json(dc.object_type_indication) : json(nullptr)},
           {"object_type_name", s.has_esd ? json(od::object_type_name(dc.object_type_indication)) : json(nullptr)},
           {"decoder_specific_info", dsi},
           {"es_descriptor", s.has_esd ? to_json(s.esd) : json(nullptr)},
           {"sl_config_stored", s.has_esd ? to_json(s.stored_sl_config) : json(nullptr)},
           {"sample_count", s.sample_count},
           {"sync_sample_count", s.sync_sample_count},
           {"total_bytes", s.total_bytes},
           {"max_sample_bytes", s.max_sample_bytes},
           {"timescale", s.timescale},
           {"duration_s", s.duration_s},
           {"bitrate_bps", s.bitrate_bps},
           {"language", track.language},
           {"handler_name", track.handler_name},
           {"references", references},
           {"edits", edits}};
  if (const auto* entry = track.first_entry(); entry != nullptr) {
    if (entry->width != 0 || entry->height != 0) out["width"] = entry->width, out["height"] = entry->height;
    if (entry->channel_count != 0) out["channels"] = entry->channel_count, out["sample_rate"] = entry->sample_rate;
    if (entry->codec_configuration) {
      out["codec_configuration"] = {{"box", sys::fourcc_to_string(entry->codec_configuration_type)},
                                    {"hex", hex(*entry->codec_configuration)}};
    }
  }
  return out;
}

json report_json(const sys::demux::FileReport& report, const sys::mp4::Movie& movie, const FaceBinding& binding) {
  json brands = json::array();
  json file_type = nullptr;
  if (movie.file_type) {
    for (auto brand : movie.file_type->compatible_brands) brands.push_back(sys::fourcc_to_string(brand));
    file_type = {{"major_brand", sys::fourcc_to_string(movie.file_type->major_brand)},
                 {"minor_version", movie.file_type->minor_version},
                 {"compatible_brands", brands}};
  }
  json streams = json::array();
  for (const auto& s : report.streams) streams.push_back(stream_json(s));
  json units = json::array();
  for (const auto& u : report.od_access_units) {
    json commands = json::array();
    for (const auto& c : u.commands) commands.push_back(to_json(c));
    json unit{{"es_id", u.es_id}, {"index", u.index}, {"dts_s", u.dts_s}, {"cts_s", u.cts_s},
              {"random_access_point", u.random_access_point}, {"commands", commands}};
    if (!u.error.empty()) unit["error"] = u.error;
    units.push_back(unit);
  }
  json warnings = json::array();
  for (const auto& w : report.warnings) warnings.push_back(w.describe());
  return {{"schema", "m4face-info/1"},
          {"file", report.path},
          {"file_size", report.file_size},
          {"file_type", file_type},
          {"timescale", movie.header.timescale},
          {"duration_s", movie.header.timescale ? double(movie.header.duration) / movie.header.timescale : 0.0},
          {"fragmented", movie.fragmented},
          {"iod", report.iod ? to_json(*report.iod) : json(nullptr)},
          {"streams", streams},
          {"od_access_units", units},
          {"face_binding", binding_json(binding)},
          {"warnings", warnings}};
}

void print_text(const sys::demux::FileReport& report, const sys::mp4::Movie& movie, const FaceBinding& binding) {
  std::string out = fmt::format("{}: {} bytes", report.path, report.file_size);
  if (movie.file_type) {
    out += fmt::format(", brand {}", sys::fourcc_to_string(movie.file_type->major_brand));
    std::string brands;
    for (auto b : movie.file_type->compatible_brands) {
      if (!brands.empty()) brands += ' ';
      brands += sys::fourcc_to_string(b);
    }
    out += fmt::format(" ({})", brands);
  }
  const double duration = movie.header.timescale ? double(movie.header.duration) / movie.header.timescale : 0.0;
  out += fmt::format(", {} tracks, movie timescale {}, duration {:.3f} s{}\n", movie.tracks.size(), movie.header.timescale,
                     duration, movie.fragmented ? ", fragmented (fragments not read)" : "");
  if (report.iod) {
    const auto& iod = *report.iod;
    out += fmt::format("IOD ({}): ODID {}", od::descriptor_tag_name(iod.tag), iod.od_id);
    if (iod.url) out += fmt::format(", URL \"{}\"", *iod.url);
    if (iod.profile_levels) {
      const auto& p = *iod.profile_levels;
      const auto visual = od::visual_profile_level_name(p.visual);
      out += fmt::format(", profile-levels OD 0x{:02X} scene 0x{:02X} audio 0x{:02X} visual 0x{:02X}{} graphics 0x{:02X}", p.od,
                         p.scene, p.audio, p.visual, visual ? fmt::format(" ({})", visual) : "", p.graphics);
    }
    std::string root;
    for (auto id : iod.es_id_incs) root += " " + std::to_string(id);
    for (const auto& esd : iod.es_descriptors) root += " " + std::to_string(esd.es_id);
    out += fmt::format(", root streams:{}\n", root.empty() ? " none" : root);
  } else {
    out += "no IOD\n";
  }
  for (const auto& s : report.streams) {
    const auto& track = *s.track;
    out += fmt::format("stream ES_ID {} (track {}, {}/{}{})\n", s.es_id, s.track_id, sys::fourcc_to_string(s.handler_type),
                       sys::fourcc_to_string(s.sample_entry), s.in_root_od ? ", in root OD" : "");
    if (s.has_esd) {
      out += "  " + describe(s.esd) + "\n";
      if (s.decoded_info) out += "  " + describe(*s.decoded_info) + "\n";
      else if (!s.decoded_info_error.empty()) out += "  DecoderSpecificInfo error: " + s.decoded_info_error + "\n";
      else if (s.esd.decoder_config.decoder_specific_info) {
        out += "  DecoderSpecificInfo: " + hex(*s.esd.decoder_config.decoder_specific_info) + "\n";
      }
      out += "  SL: " + describe(s.stored_sl_config) + "\n";
    }
    out += fmt::format("  {} samples ({} sync), {} bytes, {:.3f} s at timescale {}, {:.0f} bit/s\n", s.sample_count,
                       s.sync_sample_count, s.total_bytes, s.duration_s, s.timescale, s.bitrate_bps);
    for (const auto& ref : track.references) {
      std::string ids;
      for (auto id : ref.track_ids) ids += " " + std::to_string(id);
      out += fmt::format("  tref {}:{}\n", sys::fourcc_to_string(ref.type), ids.empty() ? " (empty)" : ids);
    }
  }
  for (const auto& u : report.od_access_units) {
    out += fmt::format("OD AU {} of ES_ID {} at {:.3f} s{}\n", u.index + 1, u.es_id, u.cts_s, u.random_access_point ? " (RAP)" : "");
    if (!u.error.empty()) out += "  error: " + u.error + "\n";
    for (const auto& c : u.commands) out += describe(c, "  ");
  }
  out += binding_text(binding);
  std::fputs(out.c_str(), stdout);
}

int run_info(const InfoOptions& options) {
  const auto strictness = options.strict ? sys::Strictness::Strict : sys::Strictness::Normal;
  auto demuxer = sys::demux::Demuxer::open_file(options.path, {}, strictness);
  if (!demuxer) {
    std::fprintf(stderr, "m4face info: %s\n", demuxer.error().describe().c_str());
    return 1;
  }
  sys::ParseContext context({}, strictness, options.path);
  auto report = sys::demux::build_report(*demuxer, context);
  if (!report) {
    std::fprintf(stderr, "m4face info: %s\n", report.error().describe().c_str());
    return 1;
  }
  const FaceBinding binding = face_binding(options);
  if (options.json) {
    std::cout << report_json(*report, demuxer->movie(), binding).dump(2) << "\n";
  } else {
    print_text(*report, demuxer->movie(), binding);
  }
  for (const auto& warning : report->warnings) std::fprintf(stderr, "m4face info: warning: %s\n", warning.describe().c_str());
  if (!binding.error.empty() && !options.links.empty()) {
    std::fprintf(stderr, "m4face info: %s\n", binding.error.c_str());
    return 1;
  }
  int failures = 0;
  for (const auto& s : report->streams) failures += s.decoded_info_error.empty() ? 0 : 1;
  for (const auto& u : report->od_access_units) failures += u.error.empty() ? 0 : 1;
  if (failures > 0) {
    std::fprintf(stderr, "m4face info: %s: %d part(s) did not decode (shown above)\n", options.path.c_str(), failures);
    return 1;
  }
  return 0;
}

}  // namespace

Runner add_info_command(CLI::App& app) {
  auto options = std::make_shared<InfoOptions>();
  app.add_option("file", options->path, "MP4 file")->required();
  app.add_flag("--json", options->json, "print JSON (schema m4face-info/1, docs/info-json.md)");
  app.add_flag("--strict", options->strict, "report every deviation from the standard (conformance mode)");
  add_link_option(app, options->links);
  return [options] { return run_info(*options); };
}

}  // namespace m4f::app
