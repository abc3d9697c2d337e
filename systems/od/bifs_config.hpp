// BIFSConfig (OTI 0x01) and BIFSv2Config (OTI 0x02), the DecoderSpecificInfo of scene streams:
// ISO/IEC 14496-1 clause 9.3.5.2 as laid out in ../shared/spec/bifs.md §2 [high].
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "systems/core/parse_context.hpp"
#include "systems/core/result.hpp"

namespace m4f::systems::od {

struct BifsConfig {
  unsigned version = 1;  // 1: BIFSConfig, 2: BIFSv2Config
  bool use_3d_mesh_coding = false;
  bool use_predictive_mf_field = false;
  unsigned node_id_bits = 0;
  unsigned route_id_bits = 0;
  unsigned proto_id_bits = 0;
  bool is_command_stream = true;
  bool pixel_metric = false;
  bool has_size = false;
  unsigned pixel_width = 0;
  unsigned pixel_height = 0;
  bool random_access = false;               // animation streams only
  std::vector<std::uint32_t> animated_node_ids;  // the AnimationMask, raw IDs (bifs.md §2) [low]
  bool operator==(const BifsConfig&) const = default;
};

// `object_type_indication` selects the layout. As GPAC does, the other layout is tried when the
// chosen one does not fit the bytes; outside Strict mode that is a warning, in Strict an error.
Result<BifsConfig> parse_bifs_config(std::span<const std::uint8_t> bytes, std::uint8_t object_type_indication,
                                     ParseContext& context, std::uint64_t base_bit_offset = 0);

std::vector<std::uint8_t> encode_bifs_config(const BifsConfig& config);

}  // namespace m4f::systems::od
