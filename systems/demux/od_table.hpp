// The object descriptor table a terminal keeps (14496-1 §7.2.5): OD commands applied in order,
// so that an SFURL "od:N" can be resolved to the elementary streams of OD N at any time.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <vector>

#include "systems/od/commands.hpp"

namespace m4f::systems::demux {

class OdTable {
 public:
  // Commands must be in the 14496-1 form (Demuxer::resolve_od_commands for MP4 files).
  void apply(std::span<const od::Command> commands);
  const od::ObjectDescriptor* find(std::uint16_t od_id) const;
  // ES_IDs of the streams OD `od_id` names, in order; empty when unknown.
  std::vector<std::uint16_t> stream_ids(std::uint16_t od_id) const;
  std::size_t size() const { return descriptors_.size(); }

 private:
  std::map<std::uint16_t, od::ObjectDescriptor> descriptors_;
};

}  // namespace m4f::systems::demux
