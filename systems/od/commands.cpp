#include "systems/od/commands.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace m4f::systems::od {
namespace {

std::vector<std::uint16_t> read_id_list(BitReader& in, unsigned width, std::uint64_t count) {
  std::vector<std::uint16_t> ids;
  ids.reserve(count);
  for (std::uint64_t i = 0; i < count; ++i) ids.push_back(std::uint16_t(in.read(width)));
  return ids;
}

Result<Command> decode_command(const DescriptorHeader& header, BitReader& in, ParseContext& context) {
  const std::uint64_t size = header.size;
  switch (header.tag) {
    case kObjectDescriptorUpdateTag: {
      ObjectDescriptorUpdate update;
      while (in.bits_left() >= 16) {
        if (update.descriptors.size() >= context.limits().max_descriptors_per_command) {
          return context.error(Errc::LimitExceeded, in.file_bit_offset(), "too many object descriptors");
        }
        M4F_TRY_ASSIGN(auto descriptor, read_object_descriptor(in, context));
        update.descriptors.push_back(std::move(descriptor));
      }
      return Command{std::move(update)};
    }
    case kObjectDescriptorRemoveTag:
      return Command{ObjectDescriptorRemove{read_id_list(in, 10, size * 8 / 10)}};
    case kObjectDescriptorExecuteTag:
      return Command{ObjectDescriptorExecute{read_id_list(in, 10, size * 8 / 10)}};
    case kEsDescriptorUpdateTag: {
      EsDescriptorUpdate update;
      update.od_id = std::uint16_t(in.read(10));
      // The ES_Descriptors start at bit 10: the descriptor reader works unaligned.
      while (in.bits_left() >= 16) {
        if (update.descriptors.size() + update.es_id_refs.size() >= context.limits().max_descriptors_per_command) {
          return context.error(Errc::LimitExceeded, in.file_bit_offset(), "too many ES descriptors");
        }
        if (in.peek(8) == kEsIdRefTag) {
          M4F_TRY_ASSIGN(auto ref, read_descriptor_header(in, context));
          if (ref.size != 2) return context.error(Errc::Invalid, ref.start_bit_offset, "ES_ID_Ref size is not 2");
          update.es_id_refs.push_back(std::uint16_t(in.read(16)));
          continue;
        }
        M4F_TRY_ASSIGN(auto descriptor, read_es_descriptor(in, context));
        update.descriptors.push_back(std::move(descriptor));
      }
      if (in.failed()) return context.error(Errc::Truncated, in.file_bit_offset(), "ES_DescriptorUpdate");
      return Command{std::move(update)};
    }
    case kEsDescriptorRemoveTag:
    case kEsDescriptorRemoveRefTag: {
      EsDescriptorRemove remove;
      remove.by_reference = header.tag == kEsDescriptorRemoveRefTag;
      if (size < 2) return context.error(Errc::Truncated, header.payload_bit_offset, "no objectDescriptorId");
      remove.od_id = std::uint16_t(in.read(10));
      in.skip(6);
      remove.es_ids = read_id_list(in, 16, (size - 2) / 2);
      return Command{std::move(remove)};
    }
    default: {
      OtherCommand other;
      other.tag = header.tag;
      other.payload.resize(size);
      in.read_bytes(other.payload);
      return Command{std::move(other)};
    }
  }
}

void write_id_list(BitWriter& body, const std::vector<std::uint16_t>& ids, unsigned width) {
  for (auto id : ids) body.write(id, width);
  body.align();
}

}  // namespace

const char* command_tag_name(std::uint8_t tag) {
  switch (tag) {
    case kObjectDescriptorUpdateTag: return "ObjectDescriptorUpdate";
    case kObjectDescriptorRemoveTag: return "ObjectDescriptorRemove";
    case kEsDescriptorUpdateTag: return "ES_DescriptorUpdate";
    case kEsDescriptorRemoveTag: return "ES_DescriptorRemove";
    case kIpmpDescriptorUpdateTag: return "IPMP_DescriptorUpdate";
    case kIpmpDescriptorRemoveTag: return "IPMP_DescriptorRemove";
    case kEsDescriptorRemoveRefTag: return "ES_DescriptorRemoveRef";
    case kObjectDescriptorExecuteTag: return "ObjectDescriptorExecute";
    default: return "UnknownCommand";
  }
}

Result<std::vector<Command>> decode_od_commands(std::span<const std::uint8_t> access_unit, ParseContext& context,
                                                std::uint64_t base_bit_offset) {
  BitReader reader(access_unit, base_bit_offset);
  std::vector<Command> commands;
  while (reader.bits_left() > 0) {
    const std::uint64_t rest = reader.position() / 8;
    if (std::all_of(access_unit.begin() + std::ptrdiff_t(rest), access_unit.end(), [](auto b) { return b == 0; })) {
      if (context.strict()) context.warn(reader.file_bit_offset(), "zero padding at the end of the OD access unit");
      break;
    }
    if (commands.size() >= context.limits().max_od_commands_per_au) {
      return context.error(Errc::LimitExceeded, reader.file_bit_offset(), "too many OD commands in one AU");
    }
    ScopedPath path(context, fmt::format("command[{}]", commands.size()));
    M4F_TRY_ASSIGN(auto header, read_descriptor_header(reader, context));
    ScopedPath name(context, command_tag_name(header.tag));
    if (std::uint64_t{header.size} * 8 > reader.bits_left()) {
      const std::string message =
          fmt::format("command size {} runs past the end of the access unit ({} bytes left)", header.size, reader.bytes_left());
      if (context.strict() || commands.empty()) return context.error(Errc::Invalid, header.start_bit_offset, message);
      context.warn(header.start_bit_offset, message + "; the rest of the AU is ignored");
      break;
    }
    std::vector<std::uint8_t> payload(header.size);
    reader.read_bytes(payload);
    BitReader in(payload, header.payload_bit_offset);
    M4F_TRY_ASSIGN(auto command, decode_command(header, in, context));
    commands.push_back(std::move(command));
  }
  return commands;
}

std::vector<std::uint8_t> encode_od_commands(std::span<const Command> commands) {
  BitWriter out;
  for (const auto& command : commands) {
    BitWriter body;
    std::uint8_t tag = 0;
    if (const auto* update = std::get_if<ObjectDescriptorUpdate>(&command)) {
      tag = kObjectDescriptorUpdateTag;
      for (const auto& descriptor : update->descriptors) write_object_descriptor(body, descriptor);
    } else if (const auto* remove = std::get_if<ObjectDescriptorRemove>(&command)) {
      tag = kObjectDescriptorRemoveTag;
      write_id_list(body, remove->od_ids, 10);
    } else if (const auto* execute = std::get_if<ObjectDescriptorExecute>(&command)) {
      tag = kObjectDescriptorExecuteTag;
      write_id_list(body, execute->od_ids, 10);
    } else if (const auto* es_update = std::get_if<EsDescriptorUpdate>(&command)) {
      tag = kEsDescriptorUpdateTag;
      body.write(es_update->od_id, 10);
      for (const auto& descriptor : es_update->descriptors) write_es_descriptor(body, descriptor);
      for (auto ref : es_update->es_id_refs) {
        write_descriptor_header(body, kEsIdRefTag, 2);
        body.write(ref, 16);
      }
      body.align();
    } else if (const auto* es_remove = std::get_if<EsDescriptorRemove>(&command)) {
      tag = es_remove->by_reference ? kEsDescriptorRemoveRefTag : kEsDescriptorRemoveTag;
      body.write(es_remove->od_id, 10);
      body.write(0, 6);
      for (auto id : es_remove->es_ids) body.write(id, 16);
    } else {
      const auto& other = std::get<OtherCommand>(command);
      tag = other.tag;
      body.write_bytes(other.payload);
    }
    write_descriptor_header(out, tag, std::uint32_t(body.bytes().size()));
    out.write_bytes(body.bytes());
  }
  return out.take();
}

}  // namespace m4f::systems::od
