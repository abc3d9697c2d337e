#include "systems/od/bifs_config.hpp"

#include <fmt/format.h>

#include "systems/core/bit_reader.hpp"
#include "systems/core/bit_writer.hpp"

namespace m4f::systems::od {
namespace {

constexpr std::size_t kMaxAnimationMasks = 4096;

enum class Fit { Exact, TrailingBytes, TooShort };

// Reads one layout and says how it fits the bytes.
Fit read_layout(BitReader& in, unsigned version, BifsConfig& config) {
  config = BifsConfig{};
  config.version = version;
  if (version == 2) {
    config.use_3d_mesh_coding = in.read_bit();
    config.use_predictive_mf_field = in.read_bit();
  }
  config.node_id_bits = unsigned(in.read(5));
  config.route_id_bits = unsigned(in.read(5));
  if (version == 2) config.proto_id_bits = unsigned(in.read(5));
  config.is_command_stream = in.read_bit();
  if (config.is_command_stream) {
    config.pixel_metric = in.read_bit();
    config.has_size = in.read_bit();
    if (config.has_size) {
      config.pixel_width = unsigned(in.read(16));
      config.pixel_height = unsigned(in.read(16));
    }
  } else {
    config.random_access = in.read_bit();
    bool more = true;
    while (more && !in.failed()) {
      if (config.animated_node_ids.size() >= kMaxAnimationMasks) return Fit::TooShort;
      config.animated_node_ids.push_back(std::uint32_t(in.read(config.node_id_bits)));
      more = in.read_bit();
    }
  }
  if (in.failed()) return Fit::TooShort;
  in.align();
  return in.bits_left() == 0 ? Fit::Exact : Fit::TrailingBytes;
}

}  // namespace

Result<BifsConfig> parse_bifs_config(std::span<const std::uint8_t> bytes, std::uint8_t object_type_indication,
                                     ParseContext& context, std::uint64_t base_bit_offset) {
  ScopedPath path(context, "BIFSConfig");
  const unsigned chosen = object_type_indication == 0x01 ? 1 : 2;
  BifsConfig config;
  BitReader in(bytes, base_bit_offset);
  const Fit fit = read_layout(in, chosen, config);
  if (fit == Fit::Exact) return config;
  const unsigned other = chosen == 1 ? 2 : 1;
  BitReader retry(bytes, base_bit_offset);
  BifsConfig fallback;
  if (read_layout(retry, other, fallback) == Fit::Exact) {
    const std::string message = fmt::format(
        "OTI 0x{:02X} selects the version {} layout, but the bytes fit version {}", object_type_indication, chosen, other);
    if (context.strict()) return context.error(Errc::Invalid, base_bit_offset, message);
    context.warn(base_bit_offset, message);
    return fallback;
  }
  if (fit == Fit::TrailingBytes) {
    const std::string message = fmt::format("{} bytes left after the version {} BIFSConfig", in.bits_left() / 8, chosen);
    if (context.strict()) return context.error(Errc::Invalid, in.file_bit_offset(), message);
    context.warn(in.file_bit_offset(), message);
    return config;
  }
  return context.error(Errc::Truncated, base_bit_offset,
                       fmt::format("{} bytes are too few for a version {} BIFSConfig", bytes.size(), chosen));
}

std::vector<std::uint8_t> encode_bifs_config(const BifsConfig& config) {
  BitWriter out;
  if (config.version == 2) {
    out.write_bit(config.use_3d_mesh_coding);
    out.write_bit(config.use_predictive_mf_field);
  }
  out.write(config.node_id_bits, 5);
  out.write(config.route_id_bits, 5);
  if (config.version == 2) out.write(config.proto_id_bits, 5);
  out.write_bit(config.is_command_stream);
  if (config.is_command_stream) {
    out.write_bit(config.pixel_metric);
    out.write_bit(config.has_size);
    if (config.has_size) {
      out.write(config.pixel_width, 16);
      out.write(config.pixel_height, 16);
    }
  } else {
    out.write_bit(config.random_access);
    for (std::size_t i = 0; i < config.animated_node_ids.size(); ++i) {
      out.write(config.animated_node_ids[i], config.node_id_bits);
      out.write_bit(i + 1 < config.animated_node_ids.size());
    }
  }
  out.align();
  return out.take();
}

}  // namespace m4f::systems::od
