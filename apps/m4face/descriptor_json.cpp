#include "apps/m4face/descriptor_json.hpp"

#include <fmt/format.h>

namespace m4f::app {
namespace od = systems::od;
using json = nlohmann::ordered_json;

namespace {

template <class T>
json optional_value(const std::optional<T>& value) {
  return value ? json(*value) : json(nullptr);
}

json raw_list(const std::vector<od::RawDescriptor>& list) {
  json out = json::array();
  for (const auto& raw : list) {
    out.push_back({{"tag", raw.tag}, {"name", od::descriptor_tag_name(raw.tag)}, {"hex", hex(raw.payload)}});
  }
  return out;
}

json to_json(const od::LanguageDescriptor& language) {
  return {{"tag", od::kLanguageDescriptorTag}, {"name", "LanguageDescriptor"}, {"language_code", language.letters()}};
}

json oci_list(const std::vector<od::OciDescriptor>& list) {
  json out = json::array();
  for (const auto& descriptor : list) {
    if (const auto* language = std::get_if<od::LanguageDescriptor>(&descriptor)) {
      out.push_back(to_json(*language));
    } else if (const auto* segment = std::get_if<od::SegmentDescriptor>(&descriptor)) {
      out.push_back({{"tag", od::kSegmentDescriptorTag}, {"name", "SegmentDescriptor"}, {"start_time", segment->start_time},
                     {"duration", segment->duration}, {"segment_name", segment->name}});
    } else {
      const auto& raw = std::get<od::RawDescriptor>(descriptor);
      out.push_back({{"tag", raw.tag}, {"name", od::descriptor_tag_name(raw.tag)}, {"hex", hex(raw.payload)}});
    }
  }
  return out;
}

std::string value_text(const od::InfoField& field) {
  if (const auto* number = std::get_if<std::int64_t>(&field.value)) return std::to_string(*number);
  if (const auto* flag = std::get_if<bool>(&field.value)) return *flag ? "true" : "false";
  return "\"" + std::get<std::string>(field.value) + "\"";
}

}  // namespace

std::string hex(std::span<const std::uint8_t> bytes) {
  std::string out;
  out.reserve(bytes.size() * 2);
  for (auto byte : bytes) out += fmt::format("{:02x}", byte);
  return out;
}

json to_json(const od::SlConfig& c) {
  json out{{"predefined", c.predefined}};
  out["use_access_unit_start"] = c.use_access_unit_start;
  out["use_access_unit_end"] = c.use_access_unit_end;
  out["use_random_access_point"] = c.use_random_access_point;
  out["has_random_access_units_only"] = c.has_random_access_units_only;
  out["use_padding"] = c.use_padding;
  out["use_timestamps"] = c.use_timestamps;
  out["use_idle"] = c.use_idle;
  out["duration_flag"] = c.duration_flag;
  out["timestamp_resolution"] = c.timestamp_resolution;
  out["ocr_resolution"] = c.ocr_resolution;
  out["timestamp_length"] = c.timestamp_length;
  out["ocr_length"] = c.ocr_length;
  out["au_length"] = c.au_length;
  out["instant_bitrate_length"] = c.instant_bitrate_length;
  out["degradation_priority_length"] = c.degradation_priority_length;
  out["au_seq_num_length"] = c.au_seq_num_length;
  out["packet_seq_num_length"] = c.packet_seq_num_length;
  if (c.duration_flag) {
    out["time_scale"] = c.time_scale;
    out["access_unit_duration"] = c.access_unit_duration;
    out["composition_unit_duration"] = c.composition_unit_duration;
  }
  if (c.has_start_timestamps) {
    out["start_decoding_timestamp"] = c.start_decoding_timestamp;
    out["start_composition_timestamp"] = c.start_composition_timestamp;
  }
  return out;
}

json to_json(const od::DecodedInfo& info) {
  json fields = json::object();
  for (const auto& field : info.fields) {
    std::visit([&](const auto& value) { fields[field.name] = value; }, field.value);
  }
  return {{"kind", info.kind}, {"fields", fields}};
}

json to_json(const od::EsDescriptor& esd) {
  const od::DecoderConfig& dc = esd.decoder_config;
  json config{{"object_type_indication", dc.object_type_indication},
              {"object_type_name", od::object_type_name(dc.object_type_indication)},
              {"stream_type", dc.stream_type},
              {"stream_type_name", od::stream_type_name(dc.stream_type)},
              {"up_stream", dc.up_stream},
              {"buffer_size_db", dc.buffer_size_db},
              {"max_bitrate", dc.max_bitrate},
              {"avg_bitrate", dc.avg_bitrate},
              {"decoder_specific_info_hex", dc.decoder_specific_info ? json(hex(*dc.decoder_specific_info)) : json(nullptr)}};
  if (!dc.extensions.empty()) config["extensions"] = raw_list(dc.extensions);
  json out{{"es_id", esd.es_id},
           {"stream_priority", esd.stream_priority},
           {"depends_on_es_id", optional_value(esd.depends_on_es_id)},
           {"url", optional_value(esd.url)},
           {"ocr_es_id", optional_value(esd.ocr_es_id)},
           {"decoder_config", config},
           {"sl_config", to_json(esd.sl_config)}};
  if (esd.language) out["language"] = to_json(*esd.language);
  if (!esd.extensions.empty()) out["extensions"] = raw_list(esd.extensions);
  return out;
}

json to_json(const od::ObjectDescriptor& d) {
  json out{{"tag", od::descriptor_tag_name(d.tag)}, {"od_id", d.od_id}, {"url", optional_value(d.url)}};
  if (d.is_initial()) {
    out["include_inline_profile_level"] = d.include_inline_profile_level;
    if (d.profile_levels) {
      const auto& p = *d.profile_levels;
      out["profile_levels"] = {{"od", p.od}, {"scene", p.scene}, {"audio", p.audio}, {"visual", p.visual}, {"graphics", p.graphics}};
    }
  }
  json streams = json::array();
  for (const auto& esd : d.es_descriptors) streams.push_back(to_json(esd));
  out["es_descriptors"] = streams;
  if (!d.es_id_incs.empty()) out["es_id_incs"] = d.es_id_incs;
  if (!d.es_id_refs.empty()) out["es_id_refs"] = d.es_id_refs;
  if (!d.oci_descriptors.empty()) out["oci_descriptors"] = oci_list(d.oci_descriptors);
  if (!d.extensions.empty()) out["extensions"] = raw_list(d.extensions);
  return out;
}

json to_json(const od::Command& command) {
  return std::visit(
      [](const auto& c) -> json {
        using T = std::decay_t<decltype(c)>;
        if constexpr (std::is_same_v<T, od::ObjectDescriptorUpdate>) {
          json list = json::array();
          for (const auto& d : c.descriptors) list.push_back(to_json(d));
          return {{"command", "ObjectDescriptorUpdate"}, {"descriptors", list}};
        } else if constexpr (std::is_same_v<T, od::ObjectDescriptorRemove>) {
          return {{"command", "ObjectDescriptorRemove"}, {"od_ids", c.od_ids}};
        } else if constexpr (std::is_same_v<T, od::ObjectDescriptorExecute>) {
          return {{"command", "ObjectDescriptorExecute"}, {"od_ids", c.od_ids}};
        } else if constexpr (std::is_same_v<T, od::EsDescriptorUpdate>) {
          json list = json::array();
          for (const auto& d : c.descriptors) list.push_back(to_json(d));
          json out{{"command", "ES_DescriptorUpdate"}, {"od_id", c.od_id}, {"descriptors", list}};
          if (!c.es_id_refs.empty()) out["es_id_refs"] = c.es_id_refs;
          return out;
        } else if constexpr (std::is_same_v<T, od::EsDescriptorRemove>) {
          return {{"command", c.by_reference ? "ES_DescriptorRemoveRef" : "ES_DescriptorRemove"},
                  {"od_id", c.od_id},
                  {c.by_reference ? "es_id_refs" : "es_ids", c.es_ids}};
        } else {
          return {{"command", od::command_tag_name(c.tag)}, {"tag", c.tag}, {"hex", hex(c.payload)}};
        }
      },
      command);
}

std::string describe(const od::SlConfig& c) {
  if (c.predefined != 0) {
    return fmt::format("predefined {}{}", c.predefined, c.predefined == 2 ? " (MP4: timing from the sample tables)" : c.predefined == 1 ? " (null header)" : " (reserved)");
  }
  std::string flags;
  const auto flag = [&](bool on, const char* name) { if (on) flags += std::string(flags.empty() ? "" : ",") + name; };
  flag(c.use_access_unit_start, "AUstart");
  flag(c.use_access_unit_end, "AUend");
  flag(c.use_random_access_point, "RAP");
  flag(c.has_random_access_units_only, "RAPonly");
  flag(c.use_padding, "padding");
  flag(c.use_timestamps, "timestamps");
  flag(c.use_idle, "idle");
  flag(c.duration_flag, "duration");
  return fmt::format("custom [{}] timestamps {} bits at {} Hz, OCR {} bits, AU length {} bits, AU seq {} bits, packet seq {} bits",
                     flags, c.timestamp_length, c.timestamp_resolution, c.ocr_length, c.au_length, c.au_seq_num_length,
                     c.packet_seq_num_length);
}

std::string describe(const od::DecodedInfo& info) {
  std::string out = info.kind + ":";
  for (const auto& field : info.fields) out += " " + field.name + "=" + value_text(field);
  return out;
}

std::string describe(const od::EsDescriptor& esd) {
  const od::DecoderConfig& dc = esd.decoder_config;
  std::string out = fmt::format("ES_ID {}: {} (0x{:02X}), OTI 0x{:02X} {}", esd.es_id, od::stream_type_name(dc.stream_type),
                                dc.stream_type, dc.object_type_indication, od::object_type_name(dc.object_type_indication));
  if (esd.depends_on_es_id) out += fmt::format(", depends on {}", *esd.depends_on_es_id);
  if (esd.ocr_es_id) out += fmt::format(", OCR {}", *esd.ocr_es_id);
  if (esd.url) out += fmt::format(", URL \"{}\"", *esd.url);
  out += fmt::format(", buffer {} B, bitrate max {} avg {}", dc.buffer_size_db, dc.max_bitrate, dc.avg_bitrate);
  return out;
}

std::string describe(const od::Command& command, const std::string& indent) {
  return std::visit(
      [&](const auto& c) -> std::string {
        using T = std::decay_t<decltype(c)>;
        if constexpr (std::is_same_v<T, od::ObjectDescriptorUpdate>) {
          std::string out = indent + "ObjectDescriptorUpdate\n";
          for (const auto& d : c.descriptors) {
            out += fmt::format("{}  {} {}", indent, od::descriptor_tag_name(d.tag), d.od_id);
            if (d.url) out += fmt::format(" URL \"{}\"", *d.url);
            out += "\n";
            for (const auto& esd : d.es_descriptors) out += indent + "    " + describe(esd) + "\n";
            for (auto ref : d.es_id_refs) out += fmt::format("{}    ES_ID_Ref {}\n", indent, ref);
          }
          return out;
        } else if constexpr (std::is_same_v<T, od::ObjectDescriptorRemove> || std::is_same_v<T, od::ObjectDescriptorExecute>) {
          std::string ids;
          for (auto id : c.od_ids) ids += " " + std::to_string(id);
          return fmt::format("{}{} OD{}\n", indent,
                             std::is_same_v<T, od::ObjectDescriptorRemove> ? "ObjectDescriptorRemove" : "ObjectDescriptorExecute", ids);
        } else if constexpr (std::is_same_v<T, od::EsDescriptorUpdate>) {
          std::string out = fmt::format("{}ES_DescriptorUpdate in OD {}\n", indent, c.od_id);
          for (const auto& esd : c.descriptors) out += indent + "  " + describe(esd) + "\n";
          return out;
        } else if constexpr (std::is_same_v<T, od::EsDescriptorRemove>) {
          std::string ids;
          for (auto id : c.es_ids) ids += " " + std::to_string(id);
          return fmt::format("{}{} from OD {}:{}\n", indent, c.by_reference ? "ES_DescriptorRemoveRef" : "ES_DescriptorRemove",
                             c.od_id, ids);
        } else {
          return fmt::format("{}{} (tag 0x{:02X}, {} bytes)\n", indent, od::command_tag_name(c.tag), c.tag, c.payload.size());
        }
      },
      command);
}

}  // namespace m4f::app
