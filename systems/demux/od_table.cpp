#include "systems/demux/od_table.hpp"

#include <algorithm>

namespace m4f::systems::demux {

void OdTable::apply(std::span<const od::Command> commands) {
  for (const auto& command : commands) {
    if (const auto* update = std::get_if<od::ObjectDescriptorUpdate>(&command)) {
      for (const auto& descriptor : update->descriptors) descriptors_[descriptor.od_id] = descriptor;
    } else if (const auto* remove = std::get_if<od::ObjectDescriptorRemove>(&command)) {
      for (auto id : remove->od_ids) descriptors_.erase(id);
    } else if (const auto* es_update = std::get_if<od::EsDescriptorUpdate>(&command)) {
      auto& streams = descriptors_[es_update->od_id];
      streams.od_id = es_update->od_id;
      for (const auto& esd : es_update->descriptors) {
        auto same = std::find_if(streams.es_descriptors.begin(), streams.es_descriptors.end(),
                                 [&](const od::EsDescriptor& existing) { return existing.es_id == esd.es_id; });
        if (same != streams.es_descriptors.end()) *same = esd;
        else streams.es_descriptors.push_back(esd);
      }
    } else if (const auto* es_remove = std::get_if<od::EsDescriptorRemove>(&command)) {
      auto found = descriptors_.find(es_remove->od_id);
      if (found == descriptors_.end()) continue;
      std::erase_if(found->second.es_descriptors, [&](const od::EsDescriptor& esd) {
        return std::find(es_remove->es_ids.begin(), es_remove->es_ids.end(), esd.es_id) != es_remove->es_ids.end();
      });
    }
  }
}

const od::ObjectDescriptor* OdTable::find(std::uint16_t od_id) const {
  const auto found = descriptors_.find(od_id);
  return found == descriptors_.end() ? nullptr : &found->second;
}

std::vector<std::uint16_t> OdTable::stream_ids(std::uint16_t od_id) const {
  std::vector<std::uint16_t> ids;
  if (const auto* descriptor = find(od_id)) {
    for (const auto& esd : descriptor->es_descriptors) ids.push_back(esd.es_id);
  }
  return ids;
}

}  // namespace m4f::systems::demux
