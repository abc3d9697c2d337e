// SL packet headers under an SLConfig taken from the input, and AU reassembly; FlexMux framing.
#include <cstdint>
#include <span>

#include "systems/core/bit_reader.hpp"
#include "systems/sl/sl_packet.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace m4f::systems;
  if (size < 8) return 0;
  BitReader in(std::span<const std::uint8_t>(data, 8));
  od::SlConfig config = od::SlConfig::from_predefined(0);
  config.use_access_unit_start = in.read_bit();
  config.use_access_unit_end = in.read_bit();
  config.use_random_access_point = in.read_bit();
  config.use_padding = in.read_bit();
  config.use_timestamps = in.read_bit();
  config.use_idle = in.read_bit();
  config.timestamp_length = std::uint8_t(in.read(6));
  config.ocr_length = std::uint8_t(in.read(6));
  config.au_length = std::uint8_t(in.read(5));
  config.instant_bitrate_length = std::uint8_t(in.read(5));
  config.degradation_priority_length = std::uint8_t(in.read(4));
  config.au_seq_num_length = std::uint8_t(in.read(4));
  config.packet_seq_num_length = std::uint8_t(in.read(4));
  const auto rest = std::span<const std::uint8_t>(data + 8, size - 8);
  Limits limits;
  limits.max_access_unit_bytes = 1 << 16;
  sl::Depacketizer depacketizer(config, limits);
  ParseContext context(limits);
  std::size_t offset = 0;
  while (offset < rest.size()) {
    const std::size_t length = std::min<std::size_t>(rest[offset] + 1u, rest.size() - offset - 1);
    const auto packet = rest.subspan(offset + 1, length);
    (void)depacketizer.push(packet, context);
    offset += 1 + length;
  }
  (void)depacketizer.flush();
  sl::FlexMuxReader reader(memory_source({rest.begin(), rest.end()}, "fuzz.fmx"), data[0]);
  for (int i = 0; i < 1000; ++i) {
    auto packet = reader.next_packet();
    if (!packet || !packet->has_value()) break;
  }
  return 0;
}
