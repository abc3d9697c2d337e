// BIFS command decoder: ISO/IEC 14496-1 §9.3 (BIFS-Command) as laid out in
// ../shared/spec/bifs.md §3 (command frames), §4 (node coding with NDT version escapes, DEF/USE,
// mask and list field coding) and §5 (field coding). It applies each command to a SceneGraph.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string_view>

#include "bifs/scene/scene_graph.hpp"
#include "systems/core/parse_context.hpp"
#include "systems/od/bifs_config.hpp"

namespace m4f::bifs {

// One decoded syntax element, for `m4face scene --trace` (laid out like GPAC's encoder trace).
struct TraceElement {
  std::uint64_t bit_position = 0;  // from the start of the AU
  unsigned width = 0;
  std::int64_t value = 0;
  std::string_view element;  // "USE", "ndt", "DEF", "isMask", "field", "SFInt32", …
  std::string_view detail;   // node or field name, when there is one
};
using TraceSink = std::function<void(const TraceElement&)>;

class Decoder {
 public:
  Decoder(systems::od::BifsConfig config, SceneGraph& graph, systems::ParseContext& context)
      : config_(std::move(config)), graph_(graph), context_(context) {}

  void set_trace(TraceSink sink) { trace_ = std::move(sink); }

  // Decodes one access unit (a command frame) and applies its commands in order. On error the
  // commands before the failing one stay applied.
  systems::Result<void> decode_access_unit(std::span<const std::uint8_t> access_unit, std::uint32_t au_number,
                                           std::uint64_t base_bit_offset = 0);

  const systems::od::BifsConfig& config() const { return config_; }

 private:
  systems::od::BifsConfig config_;
  SceneGraph& graph_;
  systems::ParseContext& context_;
  TraceSink trace_;
};

}  // namespace m4f::bifs
