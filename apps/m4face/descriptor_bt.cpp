#include "apps/m4face/descriptor_bt.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "systems/od/bifs_config.hpp"
#include "systems/od/ui_config.hpp"
#include "systems/core/parse_context.hpp"

namespace m4f::app {
namespace od = systems::od;
namespace {

constexpr std::uint8_t kSceneDescriptionStream = 0x03;
constexpr std::uint8_t kClockReferenceStream = 0x02;
constexpr std::uint8_t kInteractionStream = 0x0A;

class Lines {
 public:
  explicit Lines(int indent) : indent_(indent) {}
  void line(const std::string& text) { out_ += std::string(std::size_t(indent_), ' ') + text + "\n"; }
  void number(const char* name, std::uint64_t value) {
    if (value != 0) line(fmt::format("{} {}", name, value));
  }
  void flag(const char* name, bool value) {
    if (value) line(fmt::format("{} true", name));
  }
  void open(const std::string& text) { line(text); ++indent_; }
  void close(const char* text) { --indent_; line(text); }
  int indent() const { return indent_; }
  std::string take() { return std::move(out_); }
  void append(const std::string& text) { out_ += text; }

 private:
  int indent_;
  std::string out_;
};

// As the BT writer writes SFStrings: only '"' is escaped.
std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string percent_hex(const std::vector<std::uint8_t>& bytes) {
  std::string out;
  for (auto byte : bytes) out += fmt::format("%{:02X}", byte);
  return out;
}

// False when the bytes are no UIConfig; the caller then prints them raw.
bool ui_config(Lines& out, const std::vector<std::uint8_t>& bytes) {
  systems::ParseContext context;
  auto config = od::parse_ui_config(bytes, context);
  if (!config) return false;
  out.open("decSpecificInfo UIConfig {");
  out.line("deviceName " + quoted(config->device_name));
  // GPAC prints each as a one-character string, a NUL as "".
  const auto character = [](std::uint8_t c) { return c == 0 ? std::string() : std::string(1, char(c)); };
  if (config->term_char) out.line("termChar " + quoted(character(*config->term_char)));
  if (config->del_char) out.line("delChar " + quoted(character(*config->del_char)));
  // GPAC spells an HTKSensor's data as its word and phoneme list; it stays hex here.
  if (!config->ui_data.empty()) out.line("uiData " + percent_hex(config->ui_data));
  out.close("}");
  return true;
}

void bifs_config(Lines& out, const std::vector<std::uint8_t>& bytes, std::uint8_t oti) {
  systems::ParseContext context;
  auto config = od::parse_bifs_config(bytes, oti, context);
  if (!config) return;
  out.open(oti == 0x01 ? "decSpecificInfo BIFSConfig {" : "decSpecificInfo BIFSv2Config {");
  out.number("nodeIDbits", config->node_id_bits);
  out.number("routeIDbits", config->route_id_bits);
  out.number("protoIDbits", config->proto_id_bits);
  out.flag("isCommandStream", config->is_command_stream);
  out.flag("pixelMetric", config->pixel_metric);
  if (config->has_size) {
    out.number("pixelWidth", config->pixel_width);
    out.number("pixelHeight", config->pixel_height);
  }
  out.close("}");
}

void es_descriptor(Lines& out, const od::EsDescriptor& esd, const MuxSource& mux) {
  out.open("ES_Descriptor {");
  out.line(fmt::format("ES_ID {}", esd.es_id));
  if (esd.depends_on_es_id) out.line(fmt::format("dependsOn_ES_ID {}", *esd.depends_on_es_id));
  if (esd.ocr_es_id) out.line(fmt::format("OCR_ES_ID {}", *esd.ocr_es_id));
  const od::DecoderConfig& dc = esd.decoder_config;
  out.open("decConfigDescr DecoderConfigDescriptor {");
  out.line(fmt::format("objectTypeIndication {}", dc.object_type_indication));
  out.number("streamType", dc.stream_type);
  out.flag("upStream", dc.up_stream);
  out.number("bufferSizeDB", dc.buffer_size_db);
  out.number("maxBitrate", dc.max_bitrate);
  out.number("avgBitrate", dc.avg_bitrate);
  if (dc.decoder_specific_info && !dc.decoder_specific_info->empty()) {
    if (dc.stream_type == kSceneDescriptionStream && (dc.object_type_indication == 1 || dc.object_type_indication == 2)) {
      bifs_config(out, *dc.decoder_specific_info, dc.object_type_indication);
    } else if (dc.stream_type != kInteractionStream || !ui_config(out, *dc.decoder_specific_info)) {
      out.open("decSpecificInfo DecoderSpecificInfo {");
      out.line("info " + percent_hex(*dc.decoder_specific_info));
      out.close("}");
    }
  }
  out.close("}");
  const od::SlConfig& sl = esd.sl_config;
  out.open("slConfigDescr SLConfigDescriptor {");
  if (sl.predefined != 0) out.line(fmt::format("predefined {}", sl.predefined));
  out.flag("useAccessUnitStartFlag", sl.use_access_unit_start);
  out.flag("useAccessUnitEndFlag", sl.use_access_unit_end);
  out.flag("useRandomAccessPointFlag", sl.use_random_access_point);
  out.flag("usePaddingFlag", sl.use_padding);
  out.flag("useTimeStampsFlag", sl.use_timestamps);
  out.flag("useIdleFlag", sl.use_idle);
  out.number("timeStampResolution", sl.timestamp_resolution);
  out.number("OCRResolution", sl.ocr_resolution);
  out.number("timeStampLength", sl.timestamp_length);
  out.number("OCRLength", sl.ocr_length);
  out.number("AU_Length", sl.au_length);
  out.close("}");
  if (esd.language) {
    out.open("langDescr LanguageDescriptor {");
    out.line("languageCode " + quoted(esd.language->letters()));
    out.close("}");
  }
  // GPAC's importer names the track of media streams only: a scene stream carries none.
  if (!mux.file.empty() && esd.decoder_config.stream_type == kClockReferenceStream) {
    const auto found = mux.track_duration_ms.find(esd.es_id);
    out.open("muxInfo MuxInfo {");
    out.number("duration", found != mux.track_duration_ms.end() ? found->second : 0);
    out.close("}");
  } else if (!mux.file.empty() && esd.decoder_config.stream_type != kSceneDescriptionStream) {
    out.open("muxInfo MuxInfo {");
    out.line(fmt::format("fileName \"{}#{}\"", mux.file, esd.es_id));
    out.line("streamFormat \"MP4\"");
    out.close("}");
  }
  out.close("}");
}

// As GPAC's full OD dumper writes them (odf_dump.c; its MP4Box build has GPAC_MINIMAL_ODF and
// prints these through its DefaultDescriptor dumper, unbalanced).
void oci_descriptor(Lines& out, const od::OciDescriptor& descriptor) {
  if (const auto* language = std::get_if<od::LanguageDescriptor>(&descriptor)) {
    out.open("LanguageDescriptor {");
    out.line("languageCode " + quoted(language->letters()));
  } else if (const auto* segment = std::get_if<od::SegmentDescriptor>(&descriptor)) {
    out.open("SegmentDescriptor {");
    out.line(fmt::format("startTime {:g}", segment->start_time));
    out.line(fmt::format("duration {:g}", segment->duration));
    if (!segment->name.empty()) out.line("name " + quoted(segment->name));
  } else {
    const auto& raw = std::get<od::RawDescriptor>(descriptor);
    out.open("DefaultDescriptor {");
    if (!raw.payload.empty()) out.line("data " + percent_hex(raw.payload));
  }
  out.close("}");
}

void descriptor_body(Lines& out, const od::ObjectDescriptor& d, const MuxSource& mux) {
  out.line(fmt::format("objectDescriptorID {}", d.od_id));
  if (d.url) out.line(fmt::format("URLstring \"{}\"", *d.url));
  if (d.profile_levels) {
    const auto& p = *d.profile_levels;
    out.number("audioProfileLevelIndication", p.audio);
    out.number("visualProfileLevelIndication", p.visual);
    out.number("sceneProfileLevelIndication", p.scene);
    out.number("graphicsProfileLevelIndication", p.graphics);
    out.number("ODProfileLevelIndication", p.od);
  }
  if (!d.es_descriptors.empty()) {
    out.open("esDescr [");
    for (const auto& esd : d.es_descriptors) es_descriptor(out, esd, mux);
    out.close("]");
  }
  if (!d.oci_descriptors.empty()) {
    out.open("ociDescr [");
    for (const auto& oci : d.oci_descriptors) oci_descriptor(out, oci);
    out.close("]");
  }
}

std::string object_descriptor(const od::ObjectDescriptor& d, int indent, const MuxSource& mux, bool as_mp4_od) {
  Lines out(indent);
  out.open(d.is_initial() ? "InitialObjectDescriptor {" : as_mp4_od ? "MP4ObjectDescriptor {" : "ObjectDescriptor {");
  descriptor_body(out, d, mux);
  out.close("}");
  return out.take();
}

bool url_only(const od::ObjectDescriptor& d) { return d.url && d.es_descriptors.empty(); }

}  // namespace

std::string bt_object_descriptor(const od::ObjectDescriptor& d, int indent, const MuxSource& mux) {
  return object_descriptor(d, indent, mux, url_only(d));
}

std::string bt_od_command(const od::Command& command, int indent, const MuxSource& mux) {
  Lines out(indent);
  const auto ids = [](const std::vector<std::uint16_t>& list) { return fmt::format("{}", fmt::join(list, " ")); };
  if (const auto* update = std::get_if<od::ObjectDescriptorUpdate>(&command)) {
    // GPAC rewrites an update whose ODs reference the file's tracks into plain ODs, the URL-only
    // ones with them; an update of URL-only ODs keeps their MP4 tag.
    const bool rewritten = std::any_of(update->descriptors.begin(), update->descriptors.end(),
                                       [](const od::ObjectDescriptor& d) { return !d.es_descriptors.empty(); });
    out.open("UPDATE OD [");
    for (const auto& d : update->descriptors)
      out.append(object_descriptor(d, out.indent(), mux, url_only(d) && !rewritten));
    out.close("]");
  } else if (const auto* remove = std::get_if<od::ObjectDescriptorRemove>(&command)) {
    out.line(fmt::format("REMOVE OD [{}]", ids(remove->od_ids)));
  } else if (const auto* es_update = std::get_if<od::EsDescriptorUpdate>(&command)) {
    out.line(fmt::format("UPDATE ESD in {}", es_update->od_id));
    Lines inner(indent + 1);
    inner.open("esDescr [");
    for (const auto& esd : es_update->descriptors) es_descriptor(inner, esd, mux);
    inner.close("]");
    out.append(inner.take());
  } else if (const auto* es_remove = std::get_if<od::EsDescriptorRemove>(&command)) {
    out.line(fmt::format("REMOVE ESD FROM {} [{}]", es_remove->od_id, ids(es_remove->es_ids)));
  }
  return out.take();
}

}  // namespace m4f::app
