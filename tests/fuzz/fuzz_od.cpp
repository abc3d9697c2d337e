// The descriptor and OD-command decoders, BIFSConfig, UIConfig and the DecoderSpecificInfo decoders.
#include <cstdint>
#include <span>

#include "systems/od/bifs_config.hpp"
#include "systems/od/commands.hpp"
#include "systems/od/decoder_specific_info.hpp"
#include "systems/od/ui_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace m4f::systems;
  const std::span<const std::uint8_t> bytes(data, size);
  for (auto strictness : {Strictness::Permissive, Strictness::Normal, Strictness::Strict}) {
    ParseContext context({}, strictness);
    if (auto commands = od::decode_od_commands(bytes, context)) {
      const auto encoded = od::encode_od_commands(*commands);
      ParseContext again({}, strictness);
      (void)od::decode_od_commands(encoded, again);
    }
    (void)od::parse_object_descriptor(bytes, context);
    (void)od::parse_es_descriptor(bytes, context);
  }
  if (size > 0) {
    ParseContext context;
    const auto config = bytes.subspan(1);
    (void)od::parse_bifs_config(config, data[0] & 1 ? 0x01 : 0x02, context);
    (void)od::parse_ui_config(config, context);
    static constexpr std::uint8_t kKinds[][2] = {{0x03, 0x01}, {0x03, 0x02}, {0x04, 0x20}, {0x05, 0x40}, {0x0A, 0x00}};
    const auto& kind = kKinds[data[0] % std::size(kKinds)];
    (void)od::decode_decoder_specific_info(kind[0], kind[1], config, context);
  }
  return 0;
}
