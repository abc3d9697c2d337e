// OD commands carried in object-descriptor stream access units: ISO/IEC 14496-1 clause 7.2.5
// (ObjectDescriptorUpdate/Remove, ES_DescriptorUpdate/Remove, IPMP updates) and 14496-14 for
// ES_DescriptorRemoveRef. Layouts: ../shared/spec/systems.md §3 [high].
#pragma once

#include <cstdint>
#include <span>
#include <variant>
#include <vector>

#include "systems/od/descriptors.hpp"

namespace m4f::systems::od {

enum CommandTag : std::uint8_t {
  kObjectDescriptorUpdateTag = 0x01,
  kObjectDescriptorRemoveTag = 0x02,
  kEsDescriptorUpdateTag = 0x03,
  kEsDescriptorRemoveTag = 0x04,
  kIpmpDescriptorUpdateTag = 0x05,
  kIpmpDescriptorRemoveTag = 0x06,
  kEsDescriptorRemoveRefTag = 0x07,
  kObjectDescriptorExecuteTag = 0x08,
};

const char* command_tag_name(std::uint8_t tag);

struct ObjectDescriptorUpdate {
  std::vector<ObjectDescriptor> descriptors;
  bool operator==(const ObjectDescriptorUpdate&) const = default;
};
struct ObjectDescriptorRemove {
  std::vector<std::uint16_t> od_ids;
  bool operator==(const ObjectDescriptorRemove&) const = default;
};
struct EsDescriptorUpdate {
  std::uint16_t od_id = 0;
  std::vector<EsDescriptor> descriptors;
  std::vector<std::uint16_t> es_id_refs;  // MP4 form: ES_ID_Ref instead of ES_Descriptor
  bool operator==(const EsDescriptorUpdate&) const = default;
};
// Covers ES_DescriptorRemove (ES_IDs) and ES_DescriptorRemoveRef (mpod indices): `by_reference`.
struct EsDescriptorRemove {
  std::uint16_t od_id = 0;
  std::vector<std::uint16_t> es_ids;
  bool by_reference = false;
  bool operator==(const EsDescriptorRemove&) const = default;
};
struct ObjectDescriptorExecute {
  std::vector<std::uint16_t> od_ids;
  bool operator==(const ObjectDescriptorExecute&) const = default;
};
// IPMP commands and unknown tags: kept as bytes.
struct OtherCommand {
  std::uint8_t tag = 0;
  std::vector<std::uint8_t> payload;
  bool operator==(const OtherCommand&) const = default;
};

using Command = std::variant<ObjectDescriptorUpdate, ObjectDescriptorRemove, EsDescriptorUpdate, EsDescriptorRemove,
                             ObjectDescriptorExecute, OtherCommand>;

// Decodes every command of one OD access unit. The loop stops at the end of the AU even when a
// size field says otherwise (Invalid in Strict mode, a warning otherwise; systems.md §10).
Result<std::vector<Command>> decode_od_commands(std::span<const std::uint8_t> access_unit, ParseContext& context,
                                                std::uint64_t base_bit_offset = 0);

std::vector<std::uint8_t> encode_od_commands(std::span<const Command> commands);

}  // namespace m4f::systems::od
