// The BIFS command decoder under BIFSConfig variants taken from the first two bytes, then every
// remaining chunk as one AU applied to the same scene graph (commands act on earlier scenes).
#include <cstdint>
#include <span>

#include "bifs/decoder/decoder.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace m4f;
  if (size < 3) return 0;
  systems::od::BifsConfig config;
  config.version = (data[0] & 0x80) != 0 ? 2 : 1;
  config.node_id_bits = data[0] & 0x1F;
  config.route_id_bits = data[1] & 0x1F;
  config.proto_id_bits = (data[1] >> 5) & 0x07;
  config.use_predictive_mf_field = (data[0] & 0x40) != 0;
  config.is_command_stream = true;
  systems::Limits limits;
  limits.max_node_count = 100000;
  limits.max_field_array_length = 100000;
  bifs::SceneGraph graph(limits);
  systems::ParseContext context(limits);
  bifs::Decoder decoder(config, graph, context);
  // AUs are separated by the byte 0xA5 so the fuzzer can build multi-AU streams.
  const std::span<const std::uint8_t> rest(data + 2, size - 2);
  std::size_t start = 0;
  std::uint32_t au = 0;
  for (std::size_t i = 0; i <= rest.size(); ++i) {
    if (i < rest.size() && rest[i] != 0xA5) continue;
    (void)decoder.decode_access_unit(rest.subspan(start, i - start), ++au);
    start = i + 1;
  }
  return 0;
}
