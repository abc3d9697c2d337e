#include "systems/od/descriptors.hpp"

#include <bit>

#include <fmt/format.h>

namespace m4f::systems::od {
namespace {

constexpr unsigned kMinHeaderBits = 16;  // tag + one size byte

// The payload of one descriptor, copied out so that children cannot read past it.
struct Payload {
  std::vector<std::uint8_t> bytes;
  BitReader reader;
};

Result<Payload> take_payload(BitReader& reader, const DescriptorHeader& header) {
  Payload payload;
  payload.bytes.resize(header.size);
  reader.read_bytes(payload.bytes);
  payload.reader = BitReader(payload.bytes, header.payload_bit_offset);
  return payload;
}

class DepthGuard {
 public:
  DepthGuard(unsigned& depth) : depth_(depth) { ++depth_; }
  ~DepthGuard() { --depth_; }
  DepthGuard(const DepthGuard&) = delete;
  DepthGuard& operator=(const DepthGuard&) = delete;

 private:
  unsigned& depth_;
};

class DescriptorParser {
 public:
  explicit DescriptorParser(ParseContext& context) : context_(context) {}

  Result<ObjectDescriptor> object_descriptor(BitReader& reader) {
    M4F_TRY_ASSIGN(auto header, header_of(reader));
    if (header.tag != kObjectDescriptorTag && header.tag != kInitialObjectDescriptorTag &&
        header.tag != kMp4IodTag && header.tag != kMp4OdTag) {
      return context_.error(Errc::Invalid, header.start_bit_offset,
                            fmt::format("expected an object descriptor, found tag 0x{:02X} ({})", header.tag,
                                        descriptor_tag_name(header.tag)));
    }
    return object_descriptor_body(reader, header);
  }

  Result<EsDescriptor> es_descriptor(BitReader& reader) {
    M4F_TRY_ASSIGN(auto header, header_of(reader));
    if (header.tag != kEsDescriptorTag) {
      return context_.error(Errc::Invalid, header.start_bit_offset,
                            fmt::format("expected ES_Descriptor (0x03), found tag 0x{:02X} ({})", header.tag,
                                        descriptor_tag_name(header.tag)));
    }
    return es_descriptor_body(reader, header);
  }

  Result<DescriptorHeader> header_of(BitReader& reader) {
    M4F_TRY_ASSIGN(auto header, read_descriptor_header(reader, context_));
    if (std::uint64_t{header.size} * 8 > reader.bits_left()) {
      ScopedPath path(context_, descriptor_tag_name(header.tag));
      return context_.error(Errc::Invalid, header.payload_bit_offset,
                            fmt::format("descriptor size {} runs past its parent, which has {} bytes left",
                                        header.size, reader.bits_left() / 8));
    }
    return header;
  }

 private:
  Result<void> enter(const DescriptorHeader& header) {
    if (depth_ >= context_.limits().max_descriptor_depth) {
      return context_.error(Errc::LimitExceeded, header.start_bit_offset,
                            fmt::format("descriptors nested deeper than {}", context_.limits().max_descriptor_depth));
    }
    return {};
  }

  Result<std::string> url(BitReader& reader) {
    std::uint64_t length = reader.read(8);
    if (length == 0 && context_.permissive()) length = reader.read(32);  // GPAC extension, systems.md §2.1
    if (length * 8 > reader.bits_left()) {
      return context_.error(Errc::Truncated, reader.file_bit_offset(),
                            fmt::format("URL of {} bytes runs past the descriptor", length));
    }
    std::string text(length, '\0');
    reader.read_bytes({reinterpret_cast<std::uint8_t*>(text.data()), text.size()});
    return text;
  }

  void trailing(BitReader& reader, const char* what) {
    if (reader.bits_left() > 0 && context_.strict()) {
      context_.warn(reader.file_bit_offset(), fmt::format("{} bits left over at the end of {}", reader.bits_left(), what));
    }
  }

  Result<RawDescriptor> raw(BitReader& reader, const DescriptorHeader& header) {
    RawDescriptor descriptor;
    descriptor.tag = header.tag;
    descriptor.payload.resize(header.size);
    reader.read_bytes(descriptor.payload);
    return descriptor;
  }

  Result<ObjectDescriptor> object_descriptor_body(BitReader& reader, const DescriptorHeader& header) {
    M4F_TRY(enter(header));
    DepthGuard guard(depth_);
    ScopedPath path(context_, descriptor_tag_name(header.tag));
    M4F_TRY_ASSIGN(auto payload, take_payload(reader, header));
    BitReader& in = payload.reader;
    ObjectDescriptor od;
    od.tag = header.tag;
    od.od_id = std::uint16_t(in.read(10));
    const bool url_flag = in.read_bit();
    if (od.is_initial()) {
      od.include_inline_profile_level = in.read_bit();
      in.skip(4);
    } else {
      in.skip(5);
    }
    if (in.failed()) return context_.error(Errc::Truncated, in.file_bit_offset(), "object descriptor header");
    if (url_flag) {
      M4F_TRY_ASSIGN(od.url, url(in));
    } else if (od.is_initial()) {
      ProfileLevels levels;
      levels.od = std::uint8_t(in.read(8));
      levels.scene = std::uint8_t(in.read(8));
      levels.audio = std::uint8_t(in.read(8));
      levels.visual = std::uint8_t(in.read(8));
      levels.graphics = std::uint8_t(in.read(8));
      if (in.failed()) return context_.error(Errc::Truncated, in.file_bit_offset(), "profile-level indications");
      od.profile_levels = levels;
    }
    while (in.bits_left() >= kMinHeaderBits) {
      if (od.es_descriptors.size() + od.es_id_incs.size() + od.es_id_refs.size() + od.oci_descriptors.size() +
              od.extensions.size() >=
          context_.limits().max_descriptors_per_command) {
        return context_.error(Errc::LimitExceeded, in.file_bit_offset(), "too many sub-descriptors");
      }
      M4F_TRY_ASSIGN(auto child, header_of(in));
      switch (child.tag) {
        case kEsDescriptorTag: {
          M4F_TRY_ASSIGN(auto es, es_descriptor_body(in, child));
          od.es_descriptors.push_back(std::move(es));
          break;
        }
        case kEsIdIncTag:
          if (child.size != 4) return fixed_size_error(child, "ES_ID_Inc", 4);
          od.es_id_incs.push_back(std::uint32_t(in.read(32)));
          break;
        case kEsIdRefTag:
          if (child.size != 2) return fixed_size_error(child, "ES_ID_Ref", 2);
          od.es_id_refs.push_back(std::uint16_t(in.read(16)));
          break;
        default: {
          if (child.tag >= kFirstOciTag && child.tag <= kLastOciTag) {
            M4F_TRY_ASSIGN(auto oci, oci_descriptor(in, child));
            od.oci_descriptors.push_back(std::move(oci));
            break;
          }
          M4F_TRY_ASSIGN(auto other, raw(in, child));
          od.extensions.push_back(std::move(other));
        }
      }
    }
    trailing(in, descriptor_tag_name(header.tag));
    return od;
  }

  Error fixed_size_error(const DescriptorHeader& header, const char* name, unsigned expected) {
    ScopedPath path(context_, name);
    return context_.error(Errc::Invalid, header.payload_bit_offset,
                          fmt::format("size is {}, the syntax has {} bytes", header.size, expected));
  }

  Result<EsDescriptor> es_descriptor_body(BitReader& reader, const DescriptorHeader& header) {
    M4F_TRY(enter(header));
    DepthGuard guard(depth_);
    ScopedPath path(context_, "ES_Descriptor");
    M4F_TRY_ASSIGN(auto payload, take_payload(reader, header));
    BitReader& in = payload.reader;
    EsDescriptor es;
    es.es_id = std::uint16_t(in.read(16));
    const bool depends = in.read_bit();
    const bool url_flag = in.read_bit();
    const bool ocr = in.read_bit();
    es.stream_priority = std::uint8_t(in.read(5));
    if (depends) es.depends_on_es_id = std::uint16_t(in.read(16));
    if (in.failed()) return context_.error(Errc::Truncated, in.file_bit_offset(), "ES_Descriptor header");
    if (url_flag) {
      M4F_TRY_ASSIGN(es.url, url(in));
    }
    if (ocr) es.ocr_es_id = std::uint16_t(in.read(16));
    if (in.failed()) return context_.error(Errc::Truncated, in.file_bit_offset(), "ES_Descriptor header");
    bool have_decoder_config = false;
    bool have_sl_config = false;
    while (in.bits_left() >= kMinHeaderBits) {
      if (es.extensions.size() >= context_.limits().max_descriptors_per_command) {
        return context_.error(Errc::LimitExceeded, in.file_bit_offset(), "too many sub-descriptors");
      }
      M4F_TRY_ASSIGN(auto child, header_of(in));
      if (child.tag == kDecoderConfigDescriptorTag && !have_decoder_config) {
        M4F_TRY_ASSIGN(es.decoder_config, decoder_config(in, child));
        have_decoder_config = true;
      } else if (child.tag == kSlConfigDescriptorTag && !have_sl_config) {
        M4F_TRY_ASSIGN(es.sl_config, sl_config(in, child));
        have_sl_config = true;
      } else if (child.tag == kLanguageDescriptorTag && !es.language) {
        M4F_TRY_ASSIGN(es.language, language(in, child));
      } else {
        M4F_TRY_ASSIGN(auto other, raw(in, child));
        es.extensions.push_back(std::move(other));
      }
    }
    if (!have_decoder_config) {
      return context_.error(Errc::Invalid, header.payload_bit_offset, "no DecoderConfigDescriptor");
    }
    if (!have_sl_config) {
      if (context_.strict()) {
        return context_.error(Errc::Invalid, header.payload_bit_offset, "no SLConfigDescriptor");
      }
      context_.warn(header.payload_bit_offset, "no SLConfigDescriptor; taking predefined 2 (MP4)");
    }
    trailing(in, "ES_Descriptor");
    return es;
  }

  Result<LanguageDescriptor> language(BitReader& in, const DescriptorHeader& header) {
    if (header.size != 3) return fixed_size_error(header, "LanguageDescriptor", 3);
    return LanguageDescriptor{std::uint32_t(in.read(24))};
  }

  Result<SegmentDescriptor> segment(BitReader& reader, const DescriptorHeader& header) {
    ScopedPath path(context_, "SegmentDescriptor");
    M4F_TRY_ASSIGN(auto payload, take_payload(reader, header));
    BitReader& in = payload.reader;
    SegmentDescriptor descriptor;
    descriptor.start_time = std::bit_cast<double>(in.read(64));
    descriptor.duration = std::bit_cast<double>(in.read(64));
    const std::uint64_t name_offset = in.file_bit_offset();
    const auto name_length = std::size_t(in.read(8));
    if (in.failed()) {
      return context_.error(Errc::Truncated, header.payload_bit_offset,
                            fmt::format("{} bytes, the fixed fields need 17", header.size));
    }
    if (std::uint64_t{name_length} * 8 > in.bits_left()) {
      return context_.error(Errc::Truncated, name_offset,
                            fmt::format("segmentName of {} bytes runs past the descriptor, which has {} left",
                                        name_length, in.bits_left() / 8));
    }
    descriptor.name.resize(name_length);
    in.read_bytes({reinterpret_cast<std::uint8_t*>(descriptor.name.data()), descriptor.name.size()});
    trailing(in, "SegmentDescriptor");
    return descriptor;
  }

  Result<OciDescriptor> oci_descriptor(BitReader& in, const DescriptorHeader& header) {
    if (header.tag == kLanguageDescriptorTag) {
      M4F_TRY_ASSIGN(auto descriptor, language(in, header));
      return OciDescriptor(descriptor);
    }
    if (header.tag == kSegmentDescriptorTag) {
      M4F_TRY_ASSIGN(auto descriptor, segment(in, header));
      return OciDescriptor(std::move(descriptor));
    }
    M4F_TRY_ASSIGN(auto other, raw(in, header));
    return OciDescriptor(std::move(other));
  }

  Result<DecoderConfig> decoder_config(BitReader& reader, const DescriptorHeader& header) {
    ScopedPath path(context_, "DecoderConfigDescriptor");
    M4F_TRY_ASSIGN(auto payload, take_payload(reader, header));
    BitReader& in = payload.reader;
    DecoderConfig config;
    config.object_type_indication = std::uint8_t(in.read(8));
    config.stream_type = std::uint8_t(in.read(6));
    config.up_stream = in.read_bit();
    in.skip(1);
    config.buffer_size_db = std::uint32_t(in.read(24));
    config.max_bitrate = std::uint32_t(in.read(32));
    config.avg_bitrate = std::uint32_t(in.read(32));
    if (in.failed()) return context_.error(Errc::Truncated, in.file_bit_offset(), "13 bytes of fixed fields");
    while (in.bits_left() >= kMinHeaderBits) {
      if (config.extensions.size() >= context_.limits().max_descriptors_per_command) {
        return context_.error(Errc::LimitExceeded, in.file_bit_offset(), "too many sub-descriptors");
      }
      M4F_TRY_ASSIGN(auto child, header_of(in));
      if (child.tag == kDecoderSpecificInfoTag && !config.decoder_specific_info) {
        config.decoder_specific_info_bit_offset = child.payload_bit_offset;
        std::vector<std::uint8_t> info(child.size);
        in.read_bytes(info);
        config.decoder_specific_info = std::move(info);
      } else {
        M4F_TRY_ASSIGN(auto other, raw(in, child));
        config.extensions.push_back(std::move(other));
      }
    }
    trailing(in, "DecoderConfigDescriptor");
    return config;
  }

  Result<SlConfig> sl_config(BitReader& reader, const DescriptorHeader& header) {
    ScopedPath path(context_, "SLConfigDescriptor");
    M4F_TRY_ASSIGN(auto payload, take_payload(reader, header));
    BitReader& in = payload.reader;
    const auto predefined = std::uint8_t(in.read(8));
    if (in.failed()) return context_.error(Errc::Truncated, in.file_bit_offset(), "predefined");
    SlConfig config = SlConfig::from_predefined(predefined);
    if (predefined == 0) {
      config.use_access_unit_start = in.read_bit();
      config.use_access_unit_end = in.read_bit();
      config.use_random_access_point = in.read_bit();
      config.has_random_access_units_only = in.read_bit();
      config.use_padding = in.read_bit();
      config.use_timestamps = in.read_bit();
      config.use_idle = in.read_bit();
      config.duration_flag = in.read_bit();
      config.timestamp_resolution = std::uint32_t(in.read(32));
      config.ocr_resolution = std::uint32_t(in.read(32));
      const std::uint64_t lengths_offset = in.file_bit_offset();
      config.timestamp_length = std::uint8_t(in.read(8));
      config.ocr_length = std::uint8_t(in.read(8));
      config.au_length = std::uint8_t(in.read(8));
      config.instant_bitrate_length = std::uint8_t(in.read(8));
      config.degradation_priority_length = std::uint8_t(in.read(4));
      config.au_seq_num_length = std::uint8_t(in.read(5));
      config.packet_seq_num_length = std::uint8_t(in.read(5));
      in.skip(2);
      if (in.failed()) return context_.error(Errc::Truncated, in.file_bit_offset(), "custom SL fields");
      if (auto problem = sl_length_problem(config)) {
        return context_.error(Errc::Invalid, lengths_offset + problem->bit_position, problem->message);
      }
    }
    // These two blocks sit outside the predefined == 0 branch (systems.md §2.5).
    if (config.duration_flag && in.bits_left() >= 64) {
      config.time_scale = std::uint32_t(in.read(32));
      config.access_unit_duration = std::uint16_t(in.read(16));
      config.composition_unit_duration = std::uint16_t(in.read(16));
    }
    // A predefined descriptor may stop after its first byte: the size is authoritative.
    if (!config.use_timestamps && in.bits_left() >= 2u * config.timestamp_length && config.timestamp_length > 0) {
      config.start_decoding_timestamp = in.read(config.timestamp_length);
      config.start_composition_timestamp = in.read(config.timestamp_length);
      config.has_start_timestamps = true;
    }
    trailing(in, "SLConfigDescriptor");
    return config;
  }

  ParseContext& context_;
  unsigned depth_ = 0;
};

std::vector<std::uint8_t> with_header(std::uint8_t tag, const BitWriter& body) {
  BitWriter out;
  write_descriptor_header(out, tag, std::uint32_t(body.bytes().size()));
  out.write_bytes(body.bytes());
  return out.take();
}

void write_url(BitWriter& writer, const std::string& url) {
  writer.write(url.size(), 8);
  writer.write_bytes({reinterpret_cast<const std::uint8_t*>(url.data()), url.size()});
}

void write_raw(BitWriter& writer, const RawDescriptor& descriptor) {
  write_descriptor_header(writer, descriptor.tag, std::uint32_t(descriptor.payload.size()));
  writer.write_bytes(descriptor.payload);
}

void write_language(BitWriter& writer, const LanguageDescriptor& descriptor) {
  write_descriptor_header(writer, kLanguageDescriptorTag, 3);
  writer.write(descriptor.code, 24);
}

void write_oci(BitWriter& writer, const OciDescriptor& descriptor) {
  if (const auto* language = std::get_if<LanguageDescriptor>(&descriptor)) {
    write_language(writer, *language);
  } else if (const auto* segment = std::get_if<SegmentDescriptor>(&descriptor)) {
    BitWriter body;
    body.write(std::bit_cast<std::uint64_t>(segment->start_time), 64);
    body.write(std::bit_cast<std::uint64_t>(segment->duration), 64);
    write_url(body, segment->name);  // the same length-prefixed form
    writer.write_bytes(with_header(kSegmentDescriptorTag, body));
  } else {
    write_raw(writer, std::get<RawDescriptor>(descriptor));
  }
}

}  // namespace

std::optional<SlLengthProblem> sl_length_problem(const SlConfig& config) {
  struct Check { unsigned value, max, bit_position; const char* name; };
  const Check checks[] = {{config.timestamp_length, 64, 0, "timeStampLength"},
                          {config.ocr_length, 64, 8, "OCRLength"},
                          {config.au_length, 32, 16, "AU_Length"},
                          {config.instant_bitrate_length, 32, 24, "instantBitrateLength"},
                          {config.degradation_priority_length, 15, 32, "degradationPriorityLength"},
                          {config.au_seq_num_length, 16, 36, "AU_seqNumLength"},
                          {config.packet_seq_num_length, 16, 41, "packetSeqNumLength"}};
  for (const auto& check : checks) {
    if (check.value > check.max) {
      return SlLengthProblem{check.bit_position, fmt::format("{} is {}, at most {} allowed", check.name, check.value, check.max)};
    }
  }
  return std::nullopt;
}

bool DecoderConfig::operator==(const DecoderConfig& other) const {
  return object_type_indication == other.object_type_indication && stream_type == other.stream_type &&
         up_stream == other.up_stream && buffer_size_db == other.buffer_size_db && max_bitrate == other.max_bitrate &&
         avg_bitrate == other.avg_bitrate && decoder_specific_info == other.decoder_specific_info &&
         extensions == other.extensions;
}

std::string LanguageDescriptor::letters() const {
  std::string text;
  for (int shift : {16, 8, 0}) {
    const char c = char((code >> shift) & 0xFF);
    if (c == '\0') break;
    text += c;
  }
  return text;
}

const char* descriptor_tag_name(std::uint8_t tag) {
  switch (tag) {
    case 0x01: return "ObjectDescriptor";
    case 0x02: return "InitialObjectDescriptor";
    case 0x03: return "ES_Descriptor";
    case 0x04: return "DecoderConfigDescriptor";
    case 0x05: return "DecoderSpecificInfo";
    case 0x06: return "SLConfigDescriptor";
    case 0x07: return "ContentIdentificationDescriptor";
    case 0x08: return "SupplementaryContentIdentificationDescriptor";
    case 0x09: return "IPI_DescriptorPointer";
    case 0x0A: return "IPMP_DescriptorPointer";
    case 0x0B: return "IPMP_Descriptor";
    case 0x0C: return "QoS_Descriptor";
    case 0x0D: return "RegistrationDescriptor";
    case 0x0E: return "ES_ID_Inc";
    case 0x0F: return "ES_ID_Ref";
    case 0x10: return "MP4_IOD";
    case 0x11: return "MP4_OD";
    case 0x12: return "IPI_DescriptorPointerRef";
    case 0x13: return "ExtendedProfileLevelDescriptor";
    case 0x14: return "ProfileLevelIndicationIndexDescriptor";
    case 0x43: return "LanguageDescriptor";
    case 0x4B: return "SegmentDescriptor";
    case 0x60: return "IPMP_ToolsListDescriptor";
    case 0x61: return "IPMP_Tool";
    default: break;
  }
  if (tag >= 0x40 && tag <= 0x5F) return "OCI_Descriptor";
  if (tag >= 0xC0 && tag <= 0xFE) return "UserPrivateDescriptor";
  return "UnknownDescriptor";
}

SlConfig SlConfig::from_predefined(std::uint8_t predefined) {
  SlConfig config;
  config.predefined = predefined;
  switch (predefined) {
    case 0: break;
    case 1:  // null SL packet header [medium]
      config.use_timestamps = false;
      config.timestamp_resolution = 1000;
      config.timestamp_length = 32;
      break;
    case 2:  // MP4 files: timing comes from the sample tables [high]
      config.use_timestamps = true;
      break;
    default:  // reserved: like null with timestamps, as GPAC does
      config.use_timestamps = true;
      config.timestamp_resolution = 1000;
      config.timestamp_length = 32;
      break;
  }
  return config;
}

Result<DescriptorHeader> read_descriptor_header(BitReader& reader, ParseContext& context) {
  DescriptorHeader header;
  const std::uint64_t start = reader.file_bit_offset();
  header.tag = std::uint8_t(reader.read(8));
  std::uint32_t size = 0;
  for (int i = 0;; ++i) {
    if (i == 4) {
      return context.error(Errc::Invalid, start, "descriptor size field longer than 4 bytes");
    }
    const auto byte = unsigned(reader.read(8));
    size = (size << 7) | (byte & 0x7Fu);
    if ((byte & 0x80u) == 0) break;
  }
  if (reader.failed()) return context.error(Errc::Truncated, start, "descriptor header cut short");
  if (header.tag == 0x00 || header.tag == 0xFF) {
    return context.error(Errc::Invalid, start, fmt::format("forbidden descriptor tag 0x{:02X}", header.tag));
  }
  header.size = size;
  header.start_bit_offset = start;
  header.payload_bit_offset = reader.file_bit_offset();
  return header;
}

Result<ObjectDescriptor> read_object_descriptor(BitReader& reader, ParseContext& context) {
  return DescriptorParser(context).object_descriptor(reader);
}

Result<EsDescriptor> read_es_descriptor(BitReader& reader, ParseContext& context) {
  return DescriptorParser(context).es_descriptor(reader);
}

Result<ObjectDescriptor> parse_object_descriptor(std::span<const std::uint8_t> bytes, ParseContext& context,
                                                 std::uint64_t base_bit_offset) {
  BitReader reader(bytes, base_bit_offset);
  return read_object_descriptor(reader, context);
}

Result<EsDescriptor> parse_es_descriptor(std::span<const std::uint8_t> bytes, ParseContext& context,
                                         std::uint64_t base_bit_offset) {
  BitReader reader(bytes, base_bit_offset);
  return read_es_descriptor(reader, context);
}

void write_descriptor_header(BitWriter& writer, std::uint8_t tag, std::uint32_t size) {
  writer.write(tag, 8);
  int groups = 1;
  while (groups < 4 && (size >> (7 * groups)) != 0) ++groups;
  for (int i = groups - 1; i >= 0; --i) {
    const unsigned more = i > 0 ? 0x80u : 0u;
    writer.write(more | ((size >> (7 * i)) & 0x7Fu), 8);
  }
}

void write_sl_config(BitWriter& writer, const SlConfig& config) {
  BitWriter body;
  body.write(config.predefined, 8);
  if (config.predefined == 0) {
    body.write_bit(config.use_access_unit_start);
    body.write_bit(config.use_access_unit_end);
    body.write_bit(config.use_random_access_point);
    body.write_bit(config.has_random_access_units_only);
    body.write_bit(config.use_padding);
    body.write_bit(config.use_timestamps);
    body.write_bit(config.use_idle);
    body.write_bit(config.duration_flag);
    body.write(config.timestamp_resolution, 32);
    body.write(config.ocr_resolution, 32);
    body.write(config.timestamp_length, 8);
    body.write(config.ocr_length, 8);
    body.write(config.au_length, 8);
    body.write(config.instant_bitrate_length, 8);
    body.write(config.degradation_priority_length, 4);
    body.write(config.au_seq_num_length, 5);
    body.write(config.packet_seq_num_length, 5);
    body.write(3, 2);
  }
  if (config.duration_flag) {
    body.write(config.time_scale, 32);
    body.write(config.access_unit_duration, 16);
    body.write(config.composition_unit_duration, 16);
  }
  if (config.has_start_timestamps && !config.use_timestamps) {
    body.write(config.start_decoding_timestamp, config.timestamp_length);
    body.write(config.start_composition_timestamp, config.timestamp_length);
  }
  writer.write_bytes(with_header(kSlConfigDescriptorTag, body));
}

void write_es_descriptor(BitWriter& writer, const EsDescriptor& es) {
  BitWriter body;
  body.write(es.es_id, 16);
  body.write_bit(es.depends_on_es_id.has_value());
  body.write_bit(es.url.has_value());
  body.write_bit(es.ocr_es_id.has_value());
  body.write(es.stream_priority, 5);
  if (es.depends_on_es_id) body.write(*es.depends_on_es_id, 16);
  if (es.url) write_url(body, *es.url);
  if (es.ocr_es_id) body.write(*es.ocr_es_id, 16);

  BitWriter config;
  const DecoderConfig& dc = es.decoder_config;
  config.write(dc.object_type_indication, 8);
  config.write(dc.stream_type, 6);
  config.write_bit(dc.up_stream);
  config.write(1, 1);
  config.write(dc.buffer_size_db, 24);
  config.write(dc.max_bitrate, 32);
  config.write(dc.avg_bitrate, 32);
  if (dc.decoder_specific_info) {
    write_descriptor_header(config, kDecoderSpecificInfoTag, std::uint32_t(dc.decoder_specific_info->size()));
    config.write_bytes(*dc.decoder_specific_info);
  }
  for (const auto& extension : dc.extensions) write_raw(config, extension);
  body.write_bytes(with_header(kDecoderConfigDescriptorTag, config));
  write_sl_config(body, es.sl_config);
  if (es.language) write_language(body, *es.language);
  for (const auto& extension : es.extensions) write_raw(body, extension);
  writer.write_bytes(with_header(kEsDescriptorTag, body));
}

void write_object_descriptor(BitWriter& writer, const ObjectDescriptor& od) {
  BitWriter body;
  body.write(od.od_id, 10);
  body.write_bit(od.url.has_value());
  if (od.is_initial()) {
    body.write_bit(od.include_inline_profile_level);
    body.write(0xF, 4);
  } else {
    body.write(0x1F, 5);
  }
  if (od.url) {
    write_url(body, *od.url);
  } else if (od.is_initial()) {
    const ProfileLevels levels = od.profile_levels.value_or(ProfileLevels{});
    body.write(levels.od, 8);
    body.write(levels.scene, 8);
    body.write(levels.audio, 8);
    body.write(levels.visual, 8);
    body.write(levels.graphics, 8);
  }
  for (const auto& es : od.es_descriptors) write_es_descriptor(body, es);
  for (auto track_id : od.es_id_incs) {
    write_descriptor_header(body, kEsIdIncTag, 4);
    body.write(track_id, 32);
  }
  for (auto ref : od.es_id_refs) {
    write_descriptor_header(body, kEsIdRefTag, 2);
    body.write(ref, 16);
  }
  for (const auto& oci : od.oci_descriptors) write_oci(body, oci);
  for (const auto& extension : od.extensions) write_raw(body, extension);
  writer.write_bytes(with_header(od.tag, body));
}

std::vector<std::uint8_t> encode_object_descriptor(const ObjectDescriptor& descriptor) {
  BitWriter writer;
  write_object_descriptor(writer, descriptor);
  return writer.take();
}

std::vector<std::uint8_t> encode_es_descriptor(const EsDescriptor& descriptor) {
  BitWriter writer;
  write_es_descriptor(writer, descriptor);
  return writer.take();
}

}  // namespace m4f::systems::od
